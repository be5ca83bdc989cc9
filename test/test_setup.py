"""The set-up: build products exist, a second run does nothing slow, the harness guards DDS."""

import os
import pathlib
import subprocess
import sys

REPO = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / 'scripts'))

import fix_ros_cmake_paths  # noqa: E402


def test_build_products_exist():
    msgs = REPO / 'install' / 'act_interface_msgs'
    assert (msgs / 'share' / 'act_interface_msgs' / 'package.xml').is_file()
    libs = {p.name for p in (msgs / 'lib').glob('*.so')}
    for suffix in ('rosidl_generator_c', 'rosidl_typesupport_c', 'rosidl_typesupport_fastrtps_c',
                   'rosidl_typesupport_introspection_c', 'rosidl_typesupport_cpp'):
        assert f'libact_interface_msgs__{suffix}.so' in libs
    py = msgs / 'lib' / 'python3.11' / 'site-packages' / 'act_interface_msgs'
    for sub in ('msg', 'srv', 'action'):
        assert (py / sub / '__init__.py').is_file()
    assert len(list((msgs / 'share' / 'act_interface_msgs' / 'srv').glob('*.srv'))) == 44
    assert len(list((msgs / 'share' / 'act_interface_msgs' / 'action').glob('*.action'))) == 12
    share = REPO / 'install' / 'act_interface' / 'share' / 'act_interface'
    assert (share / 'package.xml').is_file()


def test_second_setup_is_a_no_op():
    """Nothing slow runs again: no pip, no colcon (what it prints says so; no wall-clock
    bound, which a loaded machine could break)."""
    out = subprocess.run(['bash', str(REPO / 'scripts' / 'setup.sh')], capture_output=True,
                         text=True, timeout=600, check=True).stdout
    assert 'dependencies up to date' in out and 'build up to date' in out, out
    assert 'installing requirements' not in out and 'colcon build' not in out, out


def test_cmake_path_fix(tmp_path):
    share = tmp_path / 'share' / 'pkg' / 'cmake'
    share.mkdir(parents=True)
    f = share / 'export.cmake'
    host = fix_ros_cmake_paths.BUILD_HOST_PREFIX
    f.write_text(f'INTERFACE_INCLUDE_DIRECTORIES "{host}/include/python3.11;'
                 f'{host}/lib/python3.11/site-packages/numpy/_core/include"\n')
    assert fix_ros_cmake_paths.fix_tree(tmp_path) == 1
    text = f.read_text()
    assert host not in text
    assert fix_ros_cmake_paths.fix_tree(tmp_path) == 0  # idempotent


def test_harness_refuses_network_discovery():
    """Run one harmless test of this suite with discovery pointed at the network."""
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='SUBNET')
    r = subprocess.run([sys.executable, '-m', 'pytest', '-q', '-p', 'no:cacheprovider',
                        'test/test_setup.py::test_cmake_path_fix'],
                       capture_output=True, text=True, env=env, timeout=120, cwd=REPO)
    assert r.returncode != 0
    assert 'keeps DDS on loopback' in (r.stdout + r.stderr)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    r = subprocess.run([sys.executable, '-m', 'pytest', '-q', '-p', 'no:cacheprovider',
                        'test/test_setup.py::test_cmake_path_fix'],
                       capture_output=True, text=True, env=env, timeout=120, cwd=REPO)
    assert r.returncode == 0, r.stdout + r.stderr
