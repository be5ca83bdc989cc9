"""package.xml is complete for rosdep, and README says what rosdep cannot install.

Every module the package imports (``act_interface/``, ``launch/``; function-level imports and
``importlib.import_module`` names included, read from the syntax tree) is the standard library,
the package itself, a ROS package declared in package.xml, a Python library whose rosdep key
package.xml declares, or one README lists as having no key, pinned as in requirements.txt.  The
tests' imports likewise (test dependencies).  And the README's parameter table says read-only
exactly where the node's parameter schema does."""

from __future__ import annotations

import ast
import os
import pathlib
import re
import sys
import xml.etree.ElementTree as ET

import pytest

from act_interface.ros import params

REPO = pathlib.Path(__file__).resolve().parents[1]
README = (REPO / 'README.md').read_text()
#: Python libraries with a rosdep key: import name -> key (rosdistro's rosdep/python.yaml,
#: or the ROS 2 Jazzy package of the same library).
PYTHON_KEYS = {'numpy': 'python3-numpy', 'yaml': 'python3-yaml', 'pinocchio': 'pinocchio',
               'coal': 'coal', 'pybullet': 'python3-pybullet-pip',
               'pybullet_data': 'python3-pybullet-pip',  # ships in the pybullet wheel
               'matplotlib': 'python3-matplotlib', 'PIL': 'python3-pil',
               'pytest': 'python3-pytest', 'scipy': 'python3-scipy', 'tqdm': 'python3-tqdm'}
#: ROS packages a full Jazzy install has and this environment (PyPI wheels) does not.
ROS_ELSEWHERE = {'launch', 'launch_ros'}
#: Import name -> pip name of the libraries README lists as having no rosdep key.
PIP_NAMES = {'mcap': 'mcap', 'rosbags': 'rosbags', 'ruckig': 'ruckig',
             'imageio_ffmpeg': 'imageio-ffmpeg', 'toppra': 'toppra',
             'example_robot_data': 'example-robot-data', 'eaik': 'eaik',
             'pytracik': 'pytracik', 'viser': 'viser', 'yourdfpy': 'yourdfpy',
             'trimesh': 'trimesh', 'websockets': 'websockets', 'playwright': 'playwright'}
#: The README sentence that lists them.
NO_KEY_LINE = 'Python libraries without a rosdep key'


def imported_modules(paths) -> dict[str, set[str]]:
    """``{top-level module: {files importing it}}`` of absolute imports and literal
    ``importlib.import_module`` names."""
    out: dict[str, set[str]] = {}
    for path in paths:
        tree = ast.parse(path.read_text(), str(path))
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names = [node.module]
            elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                  and node.func.attr == 'import_module' and node.args
                  and isinstance(node.args[0], ast.Constant)):
                names = [node.args[0].value]
            for name in names:
                out.setdefault(name.split('.')[0], set()).add(str(path.relative_to(REPO)))
    return out


def manifest() -> dict[str, set[str]]:
    root = ET.parse(REPO / 'package.xml').getroot()
    deps = {tag: {e.text for e in root.findall(tag)}
            for tag in ('depend', 'exec_depend', 'build_depend', 'test_depend')}
    deps['run'] = deps['depend'] | deps['exec_depend']
    deps['all'] = deps['run'] | deps['build_depend'] | deps['test_depend']
    return deps


def ros_packages() -> set[str]:
    """Every package of the ament indexes of this environment: the prefixes of
    ``AMENT_PREFIX_PATH`` (install/) and the interpreter's (the ROS wheels)."""
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    found = set()
    for prefix in prefixes + [sys.prefix]:
        index = pathlib.Path(prefix) / 'share' / 'ament_index' / 'resource_index' / 'packages'
        if index.is_dir():
            found |= {p.name for p in index.iterdir()}
    return found


def no_key_pins() -> dict[str, str]:
    """``{pip name: version}`` of README's list of libraries without a rosdep key."""
    (paragraph,) = [p for p in README.split('\n\n') if NO_KEY_LINE in ' '.join(p.split())]
    text = ' '.join(paragraph.split())
    listed = text.split(NO_KEY_LINE, 1)[1].split('. ', 1)[0]
    return dict(re.findall(r'`([A-Za-z0-9_.-]+)==([0-9][^`]*)`', listed))


def requirement_pins() -> dict[str, str]:
    pins = {}
    for ln in (REPO / 'requirements.txt').read_text().splitlines():
        m = re.match(r'([A-Za-z0-9_.\-\[\]]+)==(\S+)', ln.strip())
        if m:
            pins[m.group(1).lower()] = m.group(2)
    return pins


def unmapped(modules: dict[str, set[str]], declared: set[str], local: set[str]) -> list[str]:
    ros, keys = ros_packages(), set(no_key_pins())
    problems = []
    for module, where in sorted(modules.items()):
        if module in sys.stdlib_module_names or module in local:
            continue
        if module in ros or module in ROS_ELSEWHERE or module.endswith('_msgs'):
            if module not in declared:
                problems.append(f'{module} (ROS package, imported by {sorted(where)[0]}) is '
                                f'not in package.xml')
        elif module in PYTHON_KEYS:
            if PYTHON_KEYS[module] not in declared:
                problems.append(f'{module}: its rosdep key {PYTHON_KEYS[module]} is not in '
                                f'package.xml')
        elif PIP_NAMES.get(module) not in keys:
            problems.append(f'{module} (imported by {sorted(where)[0]}) has neither a rosdep '
                            f'key in package.xml nor a place in README\'s "{NO_KEY_LINE}"')
    return problems


def test_every_import_of_the_package_has_a_rosdep_key_or_a_readme_line():
    files = sorted((REPO / 'act_interface').rglob('*.py')) + sorted(
        (REPO / 'launch').glob('*.py'))
    modules = imported_modules(files)
    assert {'rclpy', 'numpy', 'control_msgs', 'trajectory_msgs', 'action_msgs'} <= set(modules)
    assert unmapped(modules, manifest()['run'], {'act_interface'}) == []


def test_every_import_of_the_tests_is_declared_too():
    files = sorted((REPO / 'test').rglob('*.py'))
    local = {p.stem for p in files} | {p.stem for p in (REPO / 'scripts').glob('*.py')} | {
        'act_interface'}
    assert unmapped(imported_modules(files), manifest()['all'], local) == []


def test_the_libraries_without_a_key_are_pinned_as_requirements_txt_pins_them():
    pins, required = no_key_pins(), requirement_pins()
    assert set(pins) == set(PIP_NAMES.values())
    for name, version in pins.items():
        assert required.get(name.lower()) == version, (name, version)
    # ... and README's pip line for a Jazzy workspace installs them at those versions.
    (pip_line,) = [ln for ln in README.splitlines() if ln.startswith('pip install ')]
    for name, version in pins.items():
        if name not in ('toppra', 'example-robot-data', 'pytracik', 'playwright'):  # tests
            assert f'{name}=={version}' in pip_line, name


def test_rosdep_keys_are_not_invented():
    """Each key is a ROS package or one of the rosdep keys named above (no typo such as
    python-yaml)."""
    declared = manifest()['all']
    known = ros_packages() | ROS_ELSEWHERE | set(PYTHON_KEYS.values()) | {
        'act_interface_msgs', 'control_msgs', 'tf2_msgs', 'std_srvs',
        'type_description_interfaces'}
    assert declared <= known, declared - known


# ---------------------------------------------------------------- README parameters ----------

def readme_parameter_rows() -> dict[str, str]:
    """``{parameter: its README table row}`` of "Running the node"."""
    section = README.split('## Running the node', 1)[1].split('\n## ', 1)[0]
    rows = {}
    for ln in section.splitlines():
        m = re.match(r'\| (`[^|]+`) \|', ln)
        if not m:
            continue
        names = re.findall(r'`([a-z][a-z_0-9.]*)`', m.group(1))   # constraints.goal_time
        for suffix in re.findall(r'/ `(_[a-z]+)`', m.group(1)):   # `x_rad` / `_m`
            names.append(names[0].rsplit('_', 1)[0] + suffix)
        for name in names:
            rows[name] = ln
    return rows


def test_the_readme_parameter_table_says_read_only_where_the_schema_does():
    rows = readme_parameter_rows()
    assert set(rows) <= set(params.PARAMS_BY_NAME), set(rows) - set(params.PARAMS_BY_NAME)
    assert len(rows) >= 30
    wrong = [(name, params.PARAMS_BY_NAME[name].read_only) for name, row in rows.items()
             if ('read-only' in row) != params.PARAMS_BY_NAME[name].read_only
             or ('settable at run time' in row) == params.PARAMS_BY_NAME[name].read_only]
    assert wrong == [], wrong
    assert 'All of these are read-only' not in README


@pytest.mark.parametrize('name', params.RUNTIME_PARAMETERS)
def test_every_runtime_parameter_is_in_the_readme_table(name):
    assert name in readme_parameter_rows(), name
