"""The arm's frames without ROS: frame names and prefixes, the published URDF, the TF tree
against the kinematics (act_interface/frames)."""

import dataclasses
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from act_interface import geometry
from act_interface.errors import ActValueError
from act_interface.frames import (
    FrameNameError,
    FrameNames,
    FrameTree,
    default_prefix,
    frame_id_reasons,
    parse_joints,
    prefix_reasons,
)
from act_interface.kinematics import Kinematics
from act_interface.robot import available_configs, load_config

KINDS = available_configs()


def matrix_of(t) -> np.ndarray:
    """4x4 of a Transform (its own quaternion formula: independent of geometry.matrix_to_quat)."""
    x, y, z, w = t.quat
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    return geometry.transform(R, t.xyz)


def in_root(transforms, frame):
    """(root frame, pose of ``frame`` in it) by walking the parents."""
    parent = {t.child: t for t in transforms}
    T = np.eye(4)
    while frame in parent:
        t = parent[frame]
        T = matrix_of(t) @ T
        frame = t.parent
    return frame, T


def test_seven_kinds_shipped():
    assert len(KINDS) == 7


@pytest.mark.parametrize('prefix', ['', 'arm1/', 'left_', 'cell/arm_2/', 'A9_'])
def test_good_prefixes(prefix):
    assert prefix_reasons(prefix) == []
    assert FrameNames(prefix).tcp == prefix + 'tcp'


@pytest.mark.parametrize('prefix, words', [
    ('arm 1/', "' '"), ('arm-1/', "'-'"), ('/arm1/', "use 'arm1/'"), ('arm1//', '"//"'),
    ('bras\u00e9/', "'\u00e9'"), ('arm.1/', "'.'")])
def test_bad_prefixes_name_the_problem_and_the_fix(prefix, words):
    reasons = prefix_reasons(prefix)
    assert reasons and any(words in r for r in reasons), reasons
    assert "'arm1/'" in reasons[-1]  # the fix: what to write instead
    with pytest.raises(FrameNameError) as exc:
        FrameNames(prefix)
    assert exc.value.parameter == 'frame_prefix' and exc.value.value == prefix
    assert words in str(exc.value)


def test_default_prefix_and_frame_ids():
    assert default_prefix('/') == '' and default_prefix('') == ''
    assert default_prefix('/arm1') == 'arm1/' and default_prefix('/cell/arm1') == 'cell/arm1/'
    assert frame_id_reasons('world') == [] and frame_id_reasons('cell/world') == []
    assert frame_id_reasons('/world') and frame_id_reasons('world/') and frame_id_reasons('w d')


@pytest.mark.parametrize('robot', KINDS)
def test_published_description(robot):
    cfg = load_config(robot)
    tree = FrameTree(cfg, 'p/')
    root = ET.fromstring(tree.description)
    links = {el.get('name') for el in root.findall('link')}
    original = ET.fromstring(cfg.urdf_path.read_text())
    assert links == {'p/' + el.get('name') for el in original.findall('link')} | {
        'p/base', 'p/tool0'}
    joints = {j.name: j for j in parse_joints(tree.description)}
    # Joint names unchanged (the names of joint_states), every link prefixed.
    assert set(joints) == {el.get('name') for el in original.findall('joint')} | {
        'base_link-base', 'flange-tool0'}
    assert all(j.parent in links and j.child in links for j in joints.values())
    assert (joints['base_link-base'].parent, joints['flange-tool0'].parent) == (
        'p/base_link', 'p/flange')
    # The mirrored finger follows the gripper axis; every movable joint is driven or a mimic.
    axis, mirror = cfg.gripper.joints
    assert joints[mirror].mimic == (axis, 1.0, 0.0)
    driven = [j.name for j in cfg.joints] + [axis]
    for j in joints.values():
        if j.movable:
            assert j.name in driven or j.mimic[0] in driven, j


@pytest.mark.parametrize('robot', KINDS)
def test_tree_agrees_with_the_kinematics(robot):
    """robot -> tcp through the TF tree = Kinematics.tcp_in_robot, offsets included."""
    cfg = load_config(robot)
    tree = FrameTree(cfg, 'k/', 'world', (0.3, -0.2, 0.1, 0.1, -0.2, 0.7))
    kin = Kinematics(cfg)
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(50):
        q = np.array([rng.uniform(j.soft_lower, j.soft_upper) for j in cfg.joints])
        rib = geometry.transform(geometry.rpy_to_matrix(*rng.uniform(-1, 1, 3)),
                                 rng.uniform(-0.2, 0.2, 3))
        tif = geometry.transform(geometry.rpy_to_matrix(*rng.uniform(-1, 1, 3)),
                                 rng.uniform(-0.2, 0.2, 3))
        transforms = tree.static_transforms(rib, tif) + tree.moving_transforms(
            tree.joint_values(q, [0.01]))
        root_r, T_robot = in_root(transforms, 'k/robot')
        root_t, T_tcp = in_root(transforms, 'k/tcp')
        assert root_r == root_t == 'world'
        T = geometry.inv_transform(T_robot) @ T_tcp
        worst = max(worst, float(np.abs(T - kin.tcp_in_robot(q, rib, tif)).max()))
        # The world placement is on top of base_link.
        _, T_bl = in_root(transforms, 'k/base_link')
        np.testing.assert_allclose(T_bl[:3, 3], [0.3, -0.2, 0.1], atol=1e-15)
    assert worst < 1e-12


def test_world_frame_must_not_be_a_frame_of_the_arm():
    with pytest.raises(FrameNameError, match='tree would loop'):
        FrameTree(load_config('scara_4axis'), 'a/', 'a/base_link')


def test_mimic_finger_moves_with_the_axis():
    cfg = load_config('articulated_6axis')
    tree = FrameTree(cfg, '')
    q = np.radians(cfg.home)
    by = {t.child: t for t in tree.moving_transforms(tree.joint_values(q, [0.015]))}
    a, b = by['gripper_finger'], by['gripper_finger_mirror']
    # Both fingers 15 mm out, on opposite sides (the mirror's axis is -y).
    assert a.xyz[1] == pytest.approx(0.001 + 0.015) and b.xyz[1] == pytest.approx(-0.001 - 0.015)


def test_a_model_with_an_undriven_joint_is_refused(tmp_path):
    cfg = load_config('articulated_6axis')
    text = cfg.urdf_path.read_text().replace(
        '</robot>', '<link name="spare"/><joint name="spare_joint" type="revolute"><parent '
        'link="flange"/><child link="spare"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" '
        'effort="1" velocity="1"/></joint></robot>')
    path = tmp_path / 'spare.urdf'
    path.write_text(text)
    with pytest.raises(ActValueError, match='spare_joint.*nothing drives it'):
        FrameTree(dataclasses.replace(cfg, urdf_path=path), '')
    path.write_text(cfg.urdf_path.read_text().replace('name="gripper_body"', 'name="tool0"')
                    .replace('link="gripper_body"', 'link="tool0"'))
    with pytest.raises(ActValueError, match="already has a link 'tool0'"):
        FrameTree(dataclasses.replace(cfg, urdf_path=path), '')
