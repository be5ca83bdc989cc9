"""Parameter files and launch: config/params/*.yaml, the schema's checks of start values,
actctl up's reading of a file, launch/*.launch.py."""

import ast
import importlib.util
import pathlib

import pytest

from act_interface.robot import available_configs
from act_interface.ros import params
from act_interface.ros.params_file import ParamsFileError, entry_matches, read_arms
from act_interface.tools.up import arm_command

REPO = pathlib.Path(__file__).resolve().parents[1]
PARAMS = REPO / 'config' / 'params'
LAUNCH = REPO / 'launch'


def write(tmp_path, text: str) -> str:
    path = tmp_path / 'p.yaml'
    path.write_text(text)
    return str(path)


def test_one_params_file_per_kind_and_the_two_arm_example():
    assert {p.stem for p in PARAMS.glob('*.yaml')} == set(available_configs()) | {
        'two_arms', 'ros2_control_cell'}


def test_ros2_control_cell_file_is_one_arm_on_its_controllers():
    (arm,) = read_arms(str(PARAMS / 'ros2_control_cell.yaml'), namespace='/act')
    p = arm.parameters
    assert p['backend'] == 'ros2_control' and p['realtime'] is True
    assert p['controller_action'].endswith('/follow_joint_trajectory')
    assert p['controller_topic'].endswith('/joint_trajectory')
    assert params.override_reasons(p) == []


@pytest.mark.parametrize('robot', available_configs())
def test_per_kind_file_is_one_arm_of_that_kind(robot):
    (arm,) = read_arms(str(PARAMS / f'{robot}.yaml'), namespace='/arm1')
    assert (arm.namespace, arm.node_name) == ('/arm1', 'act_interface')
    assert arm.parameters['robot'] == robot
    # Every value written there is the schema's default (robot aside): the file documents them.
    for name, value in arm.parameters.items():
        if name != 'robot':
            assert value == params.PARAMS_BY_NAME[name].default, name


def test_two_arms_file():
    arms = read_arms(str(PARAMS / 'two_arms.yaml'))
    assert [(a.namespace, a.node_name, a.parameters['robot']) for a in arms] == [
        ('/left', 'act_interface', 'articulated_6axis'), ('/right', 'act_interface', 'scara_4axis')]
    assert all(a.parameters['world_frame'] == 'world' for a in arms)
    cmd = arm_command(arms[0], str(PARAMS / 'two_arms.yaml'), record_dir='/tmp/rec')
    assert cmd[-6:] == ['-r', '__ns:=/left', '--params-file', str(PARAMS / 'two_arms.yaml'),
                        '-p', 'record:=/tmp/rec/left.mcap']


@pytest.mark.parametrize('text, words', [
    ('/**:\n  ros__parameters:\n    time_scale: fast\n',
     "time_scale must be a double, not string 'fast'"),
    ('/**:\n  ros__parameters:\n    realtime: 1\n', 'realtime must be a bool, not integer 1'),
    ('/**:\n  ros__parameters:\n    base_link_in_world: [1, 2]\n',
     'base_link_in_world must be a list of 6 numbers'),
    ('/**:\n  ros__parameters:\n    robto: scara_4axis\n', 'robto (arm /): no such parameter '
     '(did you mean robot?'),
    ('/**:\n  ros__parameters:\n    frame_id: robot\n', 'frame_id (arm /): this parameter was '
     'removed: tcp_pose and status are now in the frame "<frame_prefix>robot"; set frame_prefix'),
    ('/**:\n  ros__parameters:\n    units: inch\n', 'units must be one of mm_deg, si'),
    ('/**:\n  ros__parameters:\n    tf_rate_hz: -1.0\n', 'tf_rate_hz = -1.0 is outside 0.0'),
    ('/**:\n  ros__parameters:\n    diag_period_warn: 5.0\n',
     'diag_period_warn = 5.0 is above diag_period_error = 3.0'),
    ('/**:\n  parameters: {robot: scara_4axis}\n', 'must hold exactly one key, ros__parameters'),
    ('/arm 1/act_interface:\n  ros__parameters: {}\n', 'not a node name'),
    ('- a\n- b\n', 'not a mapping'),
    ('/**: [\n', 'not valid YAML'),
    ('/a/act_interface:\n  ros__parameters: {}\n/a/*:\n  ros__parameters: {}\n', 'appears twice'),
])
def test_bad_files_are_refused_with_every_reason(tmp_path, text, words):
    with pytest.raises(ParamsFileError) as exc:
        read_arms(write(tmp_path, text))
    assert words in str(exc.value), str(exc.value)


def test_all_reasons_at_once(tmp_path):
    with pytest.raises(ParamsFileError) as exc:
        read_arms(write(tmp_path, '/**:\n  ros__parameters:\n    robto: x\n    gui: yes-please\n'
                        '/left/act_interface:\n  ros__parameters:\n    time_scale: 0.0\n'))
    assert len(exc.value.reasons) == 3, exc.value.reasons


def test_int_for_a_double_and_rclpy_own_parameters_pass(tmp_path):
    (arm,) = read_arms(write(tmp_path, '/**:\n  ros__parameters:\n    time_scale: 4\n'
                             '    use_sim_time: false\n    qos_overrides:\n      /tf:\n'
                             '        publisher: {depth: 10}\n'))
    assert params.coerce(params.PARAMS_BY_NAME['time_scale'], arm.parameters['time_scale']) == 4.0


def test_entries_apply_in_file_order_as_rcl_applies_them(tmp_path):
    (arm,) = read_arms(write(tmp_path, '/arm1/act_interface:\n  ros__parameters:\n'
                             '    time_scale: 2.0\n    realtime: false\n'
                             '/**:\n  ros__parameters:\n    time_scale: 3.0\n'
                             '/*/act_interface:\n  ros__parameters:\n    realtime: true\n'))
    assert (arm.namespace, arm.parameters) == ('/arm1', {'time_scale': 3.0, 'realtime': True})


def test_an_entry_no_arm_gets_is_refused(tmp_path):
    # rcl gives /* to the nodes of the root namespace only: not to the arm in /arm1
    with pytest.raises(ParamsFileError, match=r'/\*: applies to none of the arms '
                       r'\(/arm1/act_interface\)'):
        read_arms(write(tmp_path, '/*:\n  ros__parameters:\n    time_scale: 2.0\n'),
                  namespace='/arm1')
    (arm,) = read_arms(write(tmp_path, '/*:\n  ros__parameters:\n    time_scale: 2.0\n'))
    assert (arm.namespace, arm.parameters) == ('', {'time_scale': 2.0})


#: Entry keys of every form, each setting a parameter of its own name.
KEYS = ['/**', '**', '/*', '*', '/arm1/*', '/arm1/**', '/arm1/act_interface',
        'arm1/act_interface', '/act_interface', '/*/act_interface', '/**/act_interface',
        '/a/b/act_interface', '/a/**', '/arm2/act_interface']


@pytest.fixture(scope='module')
def received(tmp_path_factory) -> dict[str, set[str]]:
    """``{node fqn: the keys whose parameter it received}``: a real rclpy node per namespace,
    started with a file of every key form (rcl reads it, as it does for act_node)."""
    import rclpy
    from rclpy.node import Node
    names = {key: f'p{i}' for i, key in enumerate(KEYS)}
    path = tmp_path_factory.mktemp('params') / 'keys.yaml'
    path.write_text(''.join(f"'{key}':\n  ros__parameters:\n    {name}: 1\n"
                            for key, name in names.items()))
    out = {}
    for ns in ('/arm1', '/', '/a/b'):
        context = rclpy.Context()
        rclpy.init(args=['--ros-args', '--params-file', str(path)], context=context)
        try:
            node = Node('act_interface', namespace=ns, context=context,
                        automatically_declare_parameters_from_overrides=True)
            got = set(node.get_parameters_by_prefix(''))
            out[node.get_fully_qualified_name()] = {k for k, n in names.items() if n in got}
            node.destroy_node()
        finally:
            rclpy.shutdown(context=context)
    return out


@pytest.mark.ros
def test_entry_matching_is_what_a_node_receives(received):
    assert set(received) == {'/arm1/act_interface', '/act_interface', '/a/b/act_interface'}
    for fqn, got in received.items():
        assert {key for key in KEYS if entry_matches(key, fqn)} == got, fqn
    assert '/*' in received['/act_interface'] and '/*' not in received['/arm1/act_interface']


def test_missing_file():
    with pytest.raises(ParamsFileError, match='no such file'):
        read_arms('/nonexistent/arms.yaml')


# --- launch files ------------------------------------------------------------------------------

def _declared_arguments(path: pathlib.Path) -> set:
    """Names of DeclareLaunchArgument calls and of an ARGUMENTS table (read, not run)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, 'id', '') == \
                'DeclareLaunchArgument' and node.args and isinstance(node.args[0], ast.Constant):
            names.add(node.args[0].value)
        if isinstance(node, ast.Assign) and getattr(node.targets[0], 'id', '') == 'ARGUMENTS':
            names |= {el.elts[0].value for el in node.value.elts}
    return names


def test_launch_files_declare_their_arguments():
    assert _declared_arguments(LAUNCH / 'act.launch.py') == {'robot', 'namespace',
                                                              'params_file', 'record'}
    assert _declared_arguments(LAUNCH / 'two_arms.launch.py') == {'params_file', 'record_dir'}
    setup = (REPO / 'setup.py').read_text()
    assert "glob.glob('launch/*.launch.py')" in setup and 'share/{package_name}/launch' in setup


def _launch_or_skip():
    if importlib.util.find_spec('launch') is None or \
            importlib.util.find_spec('launch_ros') is None:
        pytest.skip('ros2 launch (the launch and launch_ros packages) is not installed here: no '
                    'PyPI wheel for Jazzy; `actctl up` is this machine\'s equivalent '
                    '(test_graph.py::test_actctl_up_starts_and_stops_two_arms)')


def _load(path: pathlib.Path):
    spec = importlib.util.spec_from_file_location(path.stem.replace('.', '_'), path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize('name', ['act.launch.py', 'two_arms.launch.py'])
def test_launch_description_builds(name):
    _launch_or_skip()
    from launch import LaunchContext, LaunchDescription  # noqa: I001 (ruff: launch/ is ours)
    from launch.actions import DeclareLaunchArgument, OpaqueFunction
    module = _load(LAUNCH / name)
    ld = module.generate_launch_description()
    assert isinstance(ld, LaunchDescription)
    args = [e for e in ld.entities if isinstance(e, DeclareLaunchArgument)]
    assert {a.name for a in args} == _declared_arguments(LAUNCH / name)
    ctx = LaunchContext()
    for a in args:
        a.visit(ctx)
    if name == 'two_arms.launch.py':
        ctx.launch_configurations['params_file'] = str(PARAMS / 'two_arms.yaml')
    else:
        ctx.launch_configurations.update(namespace='arm1', robot='scara_4axis')
    (opaque,) = [e for e in ld.entities if isinstance(e, OpaqueFunction)]
    nodes = opaque.execute(ctx)
    assert len(nodes) == (2 if name == 'two_arms.launch.py' else 1)
