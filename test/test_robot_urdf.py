"""A robot from its URDF and two lines: the third-party descriptions load with every value
derived, meshes are found (package://, relative, file://) or named in a ConfigError, and bad
descriptions get a ConfigError naming the key or link, never a traceback."""

from __future__ import annotations

import math
import pathlib
import re

import numpy as np
import pytest
from arms import ARMS, CHAINS, URDFS, minimal_yaml

from act_interface.errors import ConfigError
from act_interface.robot import CONFIG_DIR, load_config
from act_interface.robot.meshes import MeshResolver

BUILTIN_URDF = CONFIG_DIR / 'urdf' / 'articulated_6axis.urdf'


@pytest.mark.parametrize('arm', ARMS)
def test_a_third_party_arm_loads_from_two_lines(arm, tmp_path):
    cfg = load_config(str(minimal_yaml(arm, tmp_path)))
    n = {'xarm6': 6, 'iiwa': 7, 'ur5': 6}[arm]
    assert (cfg.kind, cfg.axis_num) == ('articulated', n)
    assert (cfg.base_link, cfg.flange_link) == CHAINS[arm]
    assert cfg.urdf_source == URDFS[arm] and cfg.urdf_path != URDFS[arm]   # meshes resolved
    text = cfg.urdf_path.read_text()
    uris = re.findall(r'<mesh filename="([^"]+)"', text)
    assert uris and all(u.startswith('file:///') and pathlib.Path(u[7:]).is_file()
                        for u in uris)
    assert cfg.shoulder_link and cfg.elbow_link and cfg.wrist_link   # 6-axis too
    lim = cfg.joint_soft_limits
    assert np.all(lim[:, 0] < lim[:, 1]) and np.all(cfg.max_speeds > 0)
    assert np.all(cfg.max_efforts > 0) and np.all(cfg.max_jerks > 0)
    box = cfg.cart_soft_limits
    assert box[2, 0] == 0.0 and np.all(box[:, 1] - box[:, 0] > 1.0)   # reach ~0.7-0.9 m


def test_limits_speeds_and_efforts_are_the_urdfs(tmp_path):
    cfg = load_config(str(minimal_yaml('ur5', tmp_path)))
    assert cfg.joint_names == ['shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint',
                               'wrist_1_joint', 'wrist_2_joint', 'wrist_3_joint']
    np.testing.assert_allclose(cfg.joint_soft_limits[2], [-math.pi, math.pi], atol=1e-9)
    np.testing.assert_allclose(cfg.max_speeds, [3.15, 3.15, 3.15, 3.2, 3.2, 3.2])
    np.testing.assert_allclose(cfg.max_efforts, [150, 150, 150, 28, 28, 28])


def test_base_below_the_root_cuts_the_tree(tmp_path):
    # the xArm's root is a 'world' link on a fixed joint above link_base
    cfg = load_config(str(minimal_yaml('xarm6', tmp_path)))
    text = cfg.urdf_path.read_text()
    assert '<link name="world"' not in text and 'world_joint' not in text
    np.testing.assert_allclose(cfg.base_in_root, np.eye(4))


def test_the_yaml_overrides_what_it_names(tmp_path):
    extra = ('name: my_ur5\ncmd_cycle_ms: 8\nhome: [0, -90, 90, -90, -90, 0]\n'
             'joints:\n  - {name: shoulder_pan_joint, soft_limits: [-180, 180]}\n'
             '  - {}\n  - {}\n  - {}\n  - {}\n  - {max_speed: 100}\n'
             'cartesian: {soft_limits: {z: [0, 900]}}\n')
    cfg = load_config(str(minimal_yaml('ur5', tmp_path, extra)))
    assert cfg.name == 'my_ur5' and cfg.cmd_cycle_ms == 8
    np.testing.assert_allclose(np.degrees(cfg.home), [0, -90, 90, -90, -90, 0])
    np.testing.assert_allclose(np.degrees(cfg.joint_soft_limits[0]), [-180, 180])
    assert cfg.max_speeds[5] == pytest.approx(math.radians(100))
    np.testing.assert_allclose(cfg.cart_soft_limits[2], [0.0, 0.9])


# ---------------------------------------------------------------- meshes


def test_package_uri_through_the_packages_map_and_ros_package_path(tmp_path, monkeypatch):
    meshes = URDFS['xarm6'].parent / 'xarm_description'
    urdf = tmp_path / 'elsewhere' / 'xarm6.urdf'
    urdf.parent.mkdir()
    urdf.write_text(URDFS['xarm6'].read_text())
    res = MeshResolver(urdf, {'xarm_description': meshes}, env={})
    uri = 'package://xarm_description/meshes/xarm6/collision/link1_vhacd.obj'
    assert res.resolve(uri, 'link1') == (meshes / 'meshes/xarm6/collision/link1_vhacd.obj')
    res = MeshResolver(urdf, env={'ROS_PACKAGE_PATH': f'/nowhere:{meshes.parent}'})
    assert res.resolve(uri, 'link1').is_file()
    res = MeshResolver(urdf, env={'AMENT_PREFIX_PATH': str(tmp_path / 'prefix')})
    share = tmp_path / 'prefix' / 'share'
    share.mkdir(parents=True)
    (share / 'xarm_description').symlink_to(meshes)
    assert res.resolve(uri, 'link1').is_file()


def test_a_missing_mesh_names_the_uri_and_every_place_searched(tmp_path):
    urdf = tmp_path / 'xarm6.urdf'
    urdf.write_text(URDFS['xarm6'].read_text())        # away from its meshes
    p = tmp_path / 'arm.yaml'
    p.write_text(f'urdf: {urdf}\nframes: {{base_link: link_base, flange_link: link6}}\n')
    with pytest.raises(ConfigError) as ei:
        load_config(str(p))
    e = ei.value
    assert e.key == 'urdf' and e.value.startswith('package://xarm_description/meshes/')
    msg = str(e)
    assert 'mesh not found; searched:' in msg and str(tmp_path / 'xarm_description') in msg
    assert 'packages:' in msg and 'ROS_PACKAGE_PATH' in msg    # the fix
    # the packages map fixes it
    p.write_text(p.read_text() + f'packages: {{xarm_description: '
                 f'{URDFS["xarm6"].parent / "xarm_description"}}}\n')
    assert load_config(str(p)).axis_num == 6


def _with_mesh(tmp_path, filename: str, content: bytes | None) -> pathlib.Path:
    text = BUILTIN_URDF.read_text().replace(
        '<link name="link3">', f'<link name="link3"><collision><geometry><mesh '
        f'filename="{filename}"/></geometry></collision>', 1)
    urdf = tmp_path / 'arm.urdf'
    urdf.write_text(text)
    if content is not None:
        (tmp_path / 'part.stl').write_bytes(content)
    p = tmp_path / 'arm.yaml'
    p.write_text(f'urdf: {urdf}\nframes: {{base_link: base_link, flange_link: flange_plate}}\n')
    return p


def test_relative_and_file_uris_resolve_next_to_the_urdf(tmp_path):
    good = pathlib.Path(URDFS['ur5'].parents[1] / 'meshes/ur5/collision/wrist3.stl').read_bytes()
    for uri in ('part.stl', f'file://{tmp_path}/part.stl'):
        cfg = load_config(str(_with_mesh(tmp_path, uri, good)))
        assert f'file://{tmp_path}/part.stl' in cfg.urdf_path.read_text()


def test_an_unreadable_mesh_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError) as ei:
        load_config(str(_with_mesh(tmp_path, 'part.stl', b'\0' * 80 + b'\xff\0\0\0' + b'x')))
    assert ei.value.key == 'urdf' and 'truncated or not an STL' in str(ei.value)
    with pytest.raises(ConfigError) as ei:
        load_config(str(_with_mesh(tmp_path, 'http://example.invalid/part.stl', None)))
    assert 'scheme not supported' in str(ei.value)


# ---------------------------------------------------------------- bad descriptions


def _urdf_yaml(tmp_path, text: str, base='base_link', tip='flange_plate', extra='') -> pathlib.Path:
    urdf = tmp_path / 'arm.urdf'
    urdf.write_text(text)
    p = tmp_path / 'arm.yaml'
    p.write_text(f'urdf: {urdf}\nframes: {{base_link: {base}, flange_link: {tip}}}\n' + extra)
    return p


def _error(path: pathlib.Path) -> ConfigError:
    with pytest.raises(ConfigError) as ei:
        load_config(str(path))
    return ei.value


def test_malformed_xml(tmp_path):
    e = _error(_urdf_yaml(tmp_path, BUILTIN_URDF.read_text()[:-40]))
    assert e.key == 'urdf' and 'not well-formed XML' in str(e)


def test_xacro_left_overs(tmp_path):
    text = BUILTIN_URDF.read_text().replace('name="link3"', 'name="${prefix}link3"')
    e = _error(_urdf_yaml(tmp_path, text))
    assert e.key == 'urdf' and e.value == '${prefix}link3' and 'run xacro' in str(e)


def test_not_a_serial_chain(tmp_path):
    # link3 the child of two joints: a closed chain
    text = BUILTIN_URDF.read_text().replace(
        '<joint name="J4"', '<joint name="extra" type="fixed"><parent link="link1"/>'
        '<child link="link3"/></joint><joint name="J4"', 1)
    e = _error(_urdf_yaml(tmp_path, text))
    assert e.key == 'urdf' and e.value == 'link3' and 'child of two joints' in str(e)


def test_a_branch_between_base_and_tip(tmp_path):
    e = _error(_urdf_yaml(tmp_path, BUILTIN_URDF.read_text(), 'gripper_finger',
                          'gripper_finger_mirror'))
    assert e.key == 'frames.flange_link' and 'different branches below' in str(e)
    assert "'gripper_body'" in str(e)


def test_unknown_links(tmp_path):
    e = _error(_urdf_yaml(tmp_path, BUILTIN_URDF.read_text(), 'base_link', 'tool9'))
    assert e.key == 'frames.flange_link' and e.value == 'tool9' and 'link6' in str(e)
    e = _error(_urdf_yaml(tmp_path, BUILTIN_URDF.read_text(), 'base', 'flange_plate'))
    assert e.key == 'frames.base_link'


def test_a_kind_the_chain_cannot_be(tmp_path):
    e = _error(_urdf_yaml(tmp_path, BUILTIN_URDF.read_text(), extra='kind: scara\n'))
    assert e.key == 'kind' and 'RRRRRR' in str(e)
    e = _error(_urdf_yaml(tmp_path, BUILTIN_URDF.read_text(), extra='axis_num: 7\n'))
    assert e.key == 'axis_num'
    # a 4R chain (base to link4) is none of the seven kinds
    e = _error(_urdf_yaml(tmp_path, BUILTIN_URDF.read_text(), 'base_link', 'link4'))
    assert e.key == 'frames' and 'RRRR' in str(e)


def test_continuous_joints_get_the_default_soft_limits(tmp_path):
    text = re.sub(r'<joint name="J6" type="revolute">', '<joint name="J6" type="continuous">',
                  BUILTIN_URDF.read_text())
    cfg = load_config(str(_urdf_yaml(tmp_path, text)))
    assert cfg.joints[5].hard_lower == -math.inf and cfg.joints[5].hard_upper == math.inf
    np.testing.assert_allclose(np.degrees(cfg.joint_soft_limits[5]), [-360, 360])


def test_mimic_fingers_follow_the_gripper_axis(tmp_path):
    text = BUILTIN_URDF.read_text().replace(
        '<axis xyz="0 -1.0 0"/>', '<axis xyz="0 -1.0 0"/><mimic joint="gripper_finger_joint" '
        'multiplier="1" offset="0"/>', 1)
    cfg = load_config(str(_urdf_yaml(tmp_path, text,
                                     extra='gripper: {joints: [gripper_finger_joint]}\n')))
    assert cfg.gripper.joints == ('gripper_finger_joint', 'gripper_finger_mirror_joint')
    assert (cfg.gripper.closed, cfg.gripper.open) == (0.0, 0.02)
    assert cfg.gripper.max_force == 40.0


def test_an_arm_joint_that_mimics_is_refused(tmp_path):
    text = BUILTIN_URDF.read_text().replace(
        '<joint name="J5" type="revolute">', '<joint name="J5" type="revolute"><mimic '
        'joint="J4"/>', 1)
    e = _error(_urdf_yaml(tmp_path, text))
    assert e.key == 'frames.flange_link' and 'J5' in str(e) and 'mimic' in str(e)


def test_joints_listed_out_of_chain_order(tmp_path):
    extra = 'joints: [{name: J2}, {name: J1}, {}, {}, {}, {}]\n'
    e = _error(_urdf_yaml(tmp_path, BUILTIN_URDF.read_text(), extra=extra))
    assert e.key == 'joints[0].name' and 'J1' in str(e)


def test_srdf_disabled_pairs(tmp_path):
    srdf = tmp_path / 'arm.srdf'
    srdf.write_text('<robot name="a"><disable_collisions link1="link3" link2="link1" '
                    'reason="Never"/></robot>')
    cfg = load_config(str(_urdf_yaml(tmp_path, BUILTIN_URDF.read_text(),
                                     extra=f'srdf: {srdf}\n')))
    assert cfg.disabled_collisions == (('link1', 'link3'),)
    srdf.write_text('<robot name="a"><disable_collisions link1="link9" link2="link1"/></robot>')
    e = _error(_urdf_yaml(tmp_path, BUILTIN_URDF.read_text(), extra=f'srdf: {srdf}\n'))
    assert e.key == 'srdf' and e.value == 'link9'


def test_an_articulated_arm_without_posture_links_is_refused(tmp_path):
    # today's failure mode: loaded, then every Cartesian operation answered NG
    extra = 'frames: {base_link: base_link, flange_link: flange_plate, elbow_link: null}\n'
    p = _urdf_yaml(tmp_path, BUILTIN_URDF.read_text())
    p.write_text(p.read_text().split('frames:')[0] + extra)
    e = _error(p)
    assert e.key == 'frames' and 'leave them out for the defaults' in str(e)
