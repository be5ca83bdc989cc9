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
      # mypy on the typed packages, as make test runs it (the packages are in mypy.ini, so
      # the staged file names are not passed)
      - id: typecheck
        name: mypy (scripts/typecheck.sh, mypy.ini)
        entry: scripts/typecheck.sh
        language: system
        types: [python]
        pass_filenames: false
