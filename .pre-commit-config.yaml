# pre-commit (https://pre-commit.com): `pip install pre-commit && pre-commit install` runs these
# on every `git commit`.  Local hooks only: they run the project's own pinned tools from .venv
# (scripts/setup.sh installs them), so pre-commit downloads nothing.
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff (scripts/lint.sh, ruff.toml)
        entry: scripts/lint.sh
        language: system
        types: [python]
      # The type checker of issue 25 part B goes here, run as make test runs it, e.g.:
      # - id: typecheck
      #   name: type checker (core, motion, kinematics, robot)
      #   entry: scripts/typecheck.sh
      #   language: system
      #   types: [python]
      #   pass_filenames: false
