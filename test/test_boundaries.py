"""The house's boundaries, enforced: only ``act_interface/ros/`` and ``act_interface/tools/``
may use rclpy.

- every other module imports in a fresh interpreter where rclpy cannot be imported at all;
- no other module's source imports rclpy, not even lazily inside a function (a static scan:
  a function of the core that needs rclpy is a violation even if nothing calls it at import);
- ``act_interface.ros`` and ``act_interface.tools`` themselves import nothing at load, so that
  ``act_interface.ros.env`` can put DDS on loopback before rclpy is imported;
- layers (:data:`ALLOWED`): for every subpackage (and foundation module) of act_interface, the
  others its source may import (at any depth, lazily too); any other import fails, and so does
  a subpackage the table does not list (a new one gets its row here).  The core, the motion
  planner and the kinematics import no simulator (the planning-time collision check is
  ``act_interface.collision``, usable with any backend), and no subpackage imports one above it;
- no import cycle among the modules of act_interface (:func:`import_cycles`, from the syntax
  tree, lazy imports included), :data:`KNOWN_CYCLES` aside.
"""

import ast
import json
import pathlib
import subprocess
import sys

REPO = pathlib.Path(__file__).resolve().parents[1]
PACKAGE = REPO / 'act_interface'
ROS_LAYERS = ('ros', 'tools')  # the subpackages that may use rclpy
#: The modules at the package root every layer may use: errors, unit factors, rotations and
#: transforms, state bits and alarm codes.
FOUNDATION = ('codes', 'errors', 'geometry', 'units')
#: subpackage (or root module) -> the subpackages and root modules of act_interface its source
#: may import (at any depth); bottom to top.
ALLOWED = {
    'codes': (),
    'errors': (),
    'geometry': (),
    'units': (),
    'robot': FOUNDATION,                       # what an arm is: config, the URDF reader
    # the interface every arm implements (the simulation, a ros2_control arm)
    'backend': FOUNDATION,
    'recording': FOUNDATION,                   # MCAP bags, no rclpy
    'frames': FOUNDATION + ('robot',),         # the description and TF of an arm
    'sim': FOUNDATION + ('robot', 'backend'),  # the simulated arm (PyBullet): a backend
    # the planning-time collision world loads the arm with sim's model and contact filter
    'collision': FOUNDATION + ('robot', 'sim'),
    'motion': FOUNDATION + ('robot', 'collision'),
    # ik.py takes JointLimits from motion (issue 25 part B: limits below kinematics)
    'kinematics': FOUNDATION + ('robot', 'motion'),
    # running the planned motions: the queue stepped once per cycle, replacement, read-ahead
    'executor': FOUNDATION + ('robot', 'motion'),
    'core': FOUNDATION + ('robot', 'backend', 'kinematics', 'motion', 'executor', 'collision'),
    'ros': FOUNDATION + ('robot', 'backend', 'recording', 'frames', 'sim', 'collision',
                         'motion', 'executor', 'kinematics', 'core'),
    'tools': FOUNDATION + ('robot', 'backend', 'recording', 'frames', 'sim', 'collision',
                           'motion', 'executor', 'kinematics', 'core', 'ros'),
}
#: Import cycles known and allowed (none: the conformance checks import what they share from
#: tools/conformance_check, not from the runner that loads them).
KNOWN_CYCLES: set[tuple[str, ...]] = set()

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


def _units() -> list[str]:
    """The subpackages and root modules of act_interface (the rows :data:`ALLOWED` needs)."""
    return sorted({p.name for p in PACKAGE.iterdir() if p.is_dir() and (p / '__init__.py')
                   .is_file()} | {p.stem for p in PACKAGE.glob('*.py') if p.stem != '__init__'})


def _unit_files(unit: str) -> list[pathlib.Path]:
    folder = PACKAGE / unit
    return sorted(folder.rglob('*.py')) if folder.is_dir() else [PACKAGE / f'{unit}.py']


def _layer_violations(unit: str, allowed) -> list[str]:
    """Imports in ``unit`` of another unit of act_interface not in ``allowed``."""
    units = set(_units())

    def wanted(name: str) -> bool:
        parts = name.split('.')
        return (len(parts) > 1 and parts[0] == 'act_interface' and parts[1] in units
                and parts[1] != unit and parts[1] not in allowed)
    return [hit for p in _unit_files(unit) for hit in _imports(p, wanted)]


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


def test_every_subpackage_has_a_row_of_allowed_imports():
    assert set(_units()) == set(ALLOWED), (
        'act_interface units without a row in ALLOWED (add one: what it may import), or rows '
        f'of units that are gone: {sorted(set(_units()) ^ set(ALLOWED))}')


def test_layers_import_only_what_the_table_allows():
    found = [hit for unit, allowed in ALLOWED.items() for hit in _layer_violations(unit, allowed)]
    assert not found, ('imports the layer table (ALLOWED) does not allow (core, motion and '
                       'kinematics import no simulator: planning-time collision checks live in '
                       'act_interface.collision; no layer imports one above it):\n  '
                       + '\n  '.join(found))


def test_the_layer_table_is_a_partial_order():
    """No two units may import each other, at any distance: the table itself has no cycle."""
    cycles = _cycles({unit: set(allowed) for unit, allowed in ALLOWED.items()})
    assert not cycles, f'the layer table has cycles: {cycles}'


def test_the_layer_scan_sees_imports():
    # The scan must find what is there: the collision world loads the arm with sim's model,
    # the core plans with motion.
    assert _layer_violations('collision', ())
    assert any('act_interface.motion' in hit for hit in _layer_violations('core', ()))
    assert not _layer_violations('collision', ALLOWED['collision'])


# ---------------------------------------------------------------- import cycles --------------

def import_graph() -> dict[str, set[str]]:
    """``module -> the act_interface modules it imports`` (at any depth, lazily too):
    ``from act_interface.robot import defaults`` names the module ``act_interface.robot.defaults``,
    ``from act_interface.robot import load_config`` the package ``act_interface.robot``.
    Imports under ``if TYPE_CHECKING:`` are left out: they never run (the type checker's
    only), so they make no cycle; the layer table still applies to them."""
    modules = {_module_name(p): p for p in PACKAGE.rglob('*.py')}
    graph = {}
    for name, path in modules.items():
        package = name if path.name == '__init__.py' else name.rsplit('.', 1)[0]
        targets = set()
        tree = ast.parse(path.read_text(), filename=str(path))
        type_only = {id(inner) for node in ast.walk(tree)
                     if isinstance(node, ast.If) and ast.unparse(node.test) == 'TYPE_CHECKING'
                     for stmt in node.body for inner in ast.walk(stmt)}
        for node in ast.walk(tree):
            if id(node) in type_only:
                continue
            found = []
            if isinstance(node, ast.Import):
                found = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ''
                if node.level:
                    parts = package.split('.')
                    base = '.'.join(parts[:len(parts) - node.level + 1] + ([base] if base else []))
                found = [f'{base}.{a.name}' if f'{base}.{a.name}' in modules else base
                         for a in node.names]
            for target in found:
                while target not in modules and '.' in target:
                    target = target.rsplit('.', 1)[0]
                if target in modules and target != name:
                    targets.add(target)
        graph[name] = targets
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[tuple[str, ...]]:
    """The strongly connected components of more than one node (Tarjan), each sorted."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for nxt in graph.get(node, ()):
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = []
            while True:
                top = stack.pop()
                on_stack.discard(top)
                component.append(top)
                if top == node:
                    break
            if len(component) > 1:
                out.append(tuple(sorted(component)))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return out


def import_cycles() -> set[tuple[str, ...]]:
    return set(_cycles(import_graph()))


def test_no_import_cycle_among_the_modules():
    cycles = import_cycles()
    assert cycles <= KNOWN_CYCLES, (
        'modules of act_interface that import each other (directly or around a loop): move '
        'what both need into a third module they import:\n  '
        + '\n  '.join(' <-> '.join(c) for c in sorted(cycles - KNOWN_CYCLES)))
    assert cycles == KNOWN_CYCLES, ('a known cycle is gone: remove it from KNOWN_CYCLES: '
                                    f'{sorted(KNOWN_CYCLES - cycles)}')


def test_the_cycle_finder_finds_cycles():
    assert _cycles({'a': {'b'}, 'b': {'c'}, 'c': {'a'}, 'd': {'a'}}) == [('a', 'b', 'c')]
    assert _cycles({'a': {'b'}, 'b': set()}) == []
    graph = import_graph()
    assert 'act_interface.robot.urdf' in graph['act_interface.frames.tree']
