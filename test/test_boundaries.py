"""The house's boundaries, enforced: only ``act_interface/ros/`` and ``act_interface/tools/``
may use rclpy.

- every other module imports in a fresh interpreter where rclpy cannot be imported at all;
- no other module's source imports rclpy, not even lazily inside a function (a static scan:
  a function of the core that needs rclpy is a violation even if nothing calls it at import);
- ``act_interface.ros`` and ``act_interface.tools`` themselves import nothing at load, so that
  ``act_interface.ros.env`` can put DDS on loopback before rclpy is imported;
- layers (:data:`FORBIDDEN`): the core, the motion planner and the kinematics import no
  simulator (the planning-time collision check is ``act_interface.collision``, usable with any
  backend), and no subpackage imports one above it.
"""

import ast
import json
import pathlib
import subprocess
import sys

REPO = pathlib.Path(__file__).resolve().parents[1]
PACKAGE = REPO / 'act_interface'
ROS_LAYERS = ('ros', 'tools')  # the subpackages that may use rclpy
#: subpackage -> the subpackages of act_interface its source may not import (at any depth).
FORBIDDEN = {
    'core': ('sim', 'ros', 'tools'),
    'motion': ('sim', 'core', 'ros', 'tools'),
    'kinematics': ('sim', 'core', 'collision', 'ros', 'tools'),
    'collision': ('core', 'motion', 'kinematics', 'ros', 'tools'),
    'sim': ('collision', 'core', 'motion', 'kinematics', 'ros', 'tools'),
    'robot': ('sim', 'collision', 'core', 'motion', 'kinematics', 'ros', 'tools'),
}

# Run in a fresh interpreter: a finder first on sys.meta_path refuses rclpy and its submodules;
# each module named in argv is imported, and why it failed (if it did) is printed as JSON.
_CHILD = r'''
import importlib, json, sys, traceback

MARK = 'rclpy is not importable in this process (act_interface boundary test)'


class NoRclpy:
    def find_spec(self, name, path=None, target=None):
        if name == 'rclpy' or name.startswith('rclpy.'):
            raise ImportError(f'{MARK}: import of {name}')
        return None


sys.meta_path.insert(0, NoRclpy())
sys.path.insert(0, sys.argv[1])
failures = {}
for module in sys.argv[2:]:
    try:
        importlib.import_module(module)
    except BaseException as exc:  # noqa: BLE001 - every failure is reported, none stops the run
        chain, e = [], exc
        while e is not None:
            chain.append(f'{type(e).__name__}: {e}')
            e = e.__cause__ or e.__context__
        needs_rclpy = any(MARK in c for c in chain)
        frames = [f'{f.filename}:{f.lineno}' for f in traceback.extract_tb(exc.__traceback__)
                  if '/act_interface/' in f.filename]
        failures[module] = {'needs_rclpy': needs_rclpy, 'error': chain[0],
                            'where': frames[-1] if frames else ''}
print(json.dumps(failures))
'''


def _module_name(path: pathlib.Path) -> str:
    parts = list(path.relative_to(REPO).with_suffix('').parts)
    if parts[-1] == '__init__':
        parts.pop()
    return '.'.join(parts)


def _core_files() -> list[pathlib.Path]:
    """Every source file of the package outside ros/ and tools/."""
    return sorted(p for p in PACKAGE.rglob('*.py')
                  if p.relative_to(PACKAGE).parts[0] not in ROS_LAYERS)


def _import_without_rclpy(modules: list[str]) -> dict:
    r = subprocess.run([sys.executable, '-c', _CHILD, str(REPO), *modules], cwd=REPO,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, f'the import check itself failed:\n{r.stderr}'
    return json.loads(r.stdout.strip().splitlines()[-1])


def _report(failures: dict) -> str:
    lines = []
    for module, f in sorted(failures.items()):
        why = 'needs rclpy' if f['needs_rclpy'] else 'fails to import'
        lines.append(f'  {module}: {why} ({f["error"]}) at {f["where"] or "?"}')
    return '\n'.join(lines)


def test_every_module_outside_ros_and_tools_imports_without_rclpy():
    modules = [_module_name(p) for p in _core_files()]
    assert 'act_interface.core.actcore' in modules and len(modules) > 10  # the scan found them
    failures = _import_without_rclpy(modules)
    assert not failures, ('modules outside act_interface/ros and act_interface/tools that '
                          'cannot be imported without rclpy:\n' + _report(failures))


def test_ros_and_tools_packages_and_env_load_before_rclpy():
    failures = _import_without_rclpy(['act_interface.ros', 'act_interface.tools',
                                      'act_interface.ros.env'])
    assert not failures, ('these must import nothing that needs rclpy (DDS is configured '
                          'before rclpy loads):\n' + _report(failures))


def _imports(path: pathlib.Path, wanted) -> list[str]:
    """``file:line statement`` of every import (at any depth) of a module for which
    ``wanted(module name)`` is true (``from act_interface import sim`` names
    ``act_interface.sim``)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    found = []
    for node in ast.walk(tree):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module] + [f'{node.module}.{a.name}' for a in node.names]
        elif (isinstance(node, ast.Call) and node.args
              and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)
              and ast.unparse(node.func) in ('__import__', 'importlib.import_module',
                                             'import_module')):
            names = [node.args[0].value]
        if any(wanted(n) for n in names):
            found.append(f'{path.relative_to(REPO)}:{node.lineno} {ast.unparse(node)}')
    return found


def _rclpy_imports(path: pathlib.Path) -> list[str]:
    """``file:line statement`` of every import of rclpy in the file (at any depth)."""
    return _imports(path, lambda n: n == 'rclpy' or n.startswith('rclpy.'))


def _layer_violations(layer: str, forbidden) -> list[str]:
    def wanted(name: str) -> bool:
        parts = name.split('.')
        return len(parts) > 1 and parts[0] == 'act_interface' and parts[1] in forbidden
    return [hit for p in sorted((PACKAGE / layer).rglob('*.py')) for hit in _imports(p, wanted)]


def test_only_ros_and_tools_import_rclpy_in_their_source():
    found = [hit for p in _core_files() for hit in _rclpy_imports(p)]
    assert not found, ('rclpy imported outside act_interface/ros and act_interface/tools '
                       '(move the function into the ROS layer):\n  ' + '\n  '.join(found))


def test_the_static_scan_sees_the_ros_layer_imports():
    # The scan must find what is there: the node imports rclpy.
    assert _rclpy_imports(PACKAGE / 'ros' / 'node.py')


def test_the_import_check_catches_a_module_that_needs_rclpy():
    failures = _import_without_rclpy(['act_interface.ros.node'])
    assert failures['act_interface.ros.node']['needs_rclpy'], failures


def test_layers_import_only_below_them():
    found = [hit for layer, forbidden in FORBIDDEN.items()
             for hit in _layer_violations(layer, forbidden)]
    assert not found, ('imports across the layers (core, motion and kinematics import no '
                       'simulator: planning-time collision checks live in '
                       'act_interface.collision):\n  ' + '\n  '.join(found))


def test_the_layer_scan_sees_imports():
    # The scan must find what is there: the collision world loads the arm with sim's model.
    assert _layer_violations('collision', ('sim',))
    assert _layer_violations('core', ('motion',))
