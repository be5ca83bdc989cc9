"""The arm's frames without ROS (act_interface/frames): frame names and prefixes, the
published URDF (REP 199 frames, no prefix), the TF tree against the kinematics and against
what robot_state_publisher would publish from the description (computed here with Pinocchio),
the REP 199 check on every kind, the frame rule on URDFs that bring their own REP frames; and
the same through a running node (robot_description, joint_states, tf, tf_static)."""

import dataclasses
import math
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

from act_interface import geometry
from act_interface.errors import ActValueError
from act_interface.frames import (
    FrameNameError,
    FrameNames,
    FrameTree,
    default_prefix,
    frame_id_reasons,
    prefix_reasons,
)
from act_interface.kinematics import Kinematics
from act_interface.robot import available_configs, load_config
from act_interface.robot.urdf import parse_urdf

KINDS = available_configs()
ADDED_LINKS = {'base_link_inertia', 'base', 'flange', 'tool0'}
ADDED_JOINTS = {'base_link-base_link_inertia', 'base_link-base', 'flange_plate-flange',
                'flange-tool0'}
REP_FRAMES = ('base', 'flange', 'tool0')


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


def xml_tree(el) -> tuple:
    """An element as (tag, attributes, children), whitespace aside."""
    return el.tag, dict(el.attrib), [xml_tree(c) for c in el]


def random_q(cfg, rng) -> np.ndarray:
    return np.array([rng.uniform(j.soft_lower, j.soft_upper) for j in cfg.joints])


class RspReference:
    """What robot_state_publisher publishes from a description and joint_states, computed with
    Pinocchio (not the project's frames code): for every URDF joint, ``prefix+parent ->
    prefix+child`` at the joint values, fixed joints static, movable ones moving; a mimic
    joint as its ``<mimic>`` says (read here from the XML)."""

    def __init__(self, description: str, prefix: str = ''):
        self.prefix = prefix
        self.model = pin.buildModelFromXML(description)
        self.data = self.model.createData()
        root = ET.fromstring(description)
        self.joints = {}     # name -> (type, parent, child)
        self.mimic = {}      # name -> (leader, multiplier, offset)
        for el in root.findall('joint'):
            self.joints[el.get('name')] = (el.get('type'), el.find('parent').get('link'),
                                           el.find('child').get('link'))
            mim = el.find('mimic')
            if mim is not None:
                self.mimic[el.get('name')] = (mim.get('joint'), float(mim.get('multiplier', 1)),
                                              float(mim.get('offset', 0)))

    def transforms(self, values: dict) -> dict:
        """``{(parent, child): (4x4, static?)}`` at ``{joint: value}`` (joint_states)."""
        m, d = self.model, self.data
        q = pin.neutral(m)
        for name, (leader, mult, off) in self.mimic.items():
            values = {**values, name: mult * values[leader] + off}
        for name, v in values.items():
            q[m.joints[m.getJointId(name)].idx_q] = v
        pin.framesForwardKinematics(m, d, q)

        def pose(link):
            return d.oMf[m.getFrameId(link, pin.BODY)].homogeneous

        p = self.prefix
        return {(p + parent, p + child): (geometry.inv_transform(pose(parent)) @ pose(child),
                                          kind == 'fixed')
                for kind, parent, child in self.joints.values()}


def node_transforms(tree, q, gripper_q, robot_in_base=None, tcp_in_flange=None) -> dict:
    """``{(parent, child): (4x4, static?)}`` of what the node publishes."""
    eye = np.eye(4)
    static = tree.static_transforms(eye if robot_in_base is None else robot_in_base,
                                    eye if tcp_in_flange is None else tcp_in_flange)
    moving = tree.moving_transforms(tree.joint_values(q, gripper_q))
    out = {(t.parent, t.child): (matrix_of(t), True) for t in static}
    out.update({(t.parent, t.child): (matrix_of(t), False) for t in moving})
    return out


# ---------------------------------------------------------------- names and prefixes ---------

def test_seven_kinds_shipped():
    assert len(KINDS) == 7


@pytest.mark.parametrize('prefix', ['', 'arm1/', 'left_', 'cell/arm_2/', 'A9_'])
def test_good_prefixes(prefix):
    assert prefix_reasons(prefix) == []
    names = FrameNames(prefix)
    assert (names.tcp, names.base_link, names.flange) == (prefix + 'tcp', prefix + 'base_link',
                                                           prefix + 'flange')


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


# ---------------------------------------------------------------- the published description --

@pytest.mark.parametrize('robot', KINDS)
def test_published_description(robot):
    """No prefix on any name, whatever the arm's prefix; the config URDF plus the REP 199
    frames it lacks and the root's inertial moved off the root; the mirror finger a mimic."""
    cfg = load_config(robot)
    tree = FrameTree(cfg, 'p/')
    assert tree.description == FrameTree(cfg, '').description == FrameTree(
        cfg, 'cell/arm_2/').description
    root = ET.fromstring(tree.description)
    links = {el.get('name'): el for el in root.findall('link')}
    original = ET.fromstring(cfg.urdf_path.read_text())
    raw_links = {el.get('name'): el for el in original.findall('link')}
    assert set(links) == set(raw_links) | ADDED_LINKS
    joints = {j.name: j for j in parse_urdf(tree.description).joints.values()}
    # Joint names unchanged (the names of joint_states); the added ones fixed.
    assert set(joints) == {el.get('name') for el in original.findall('joint')} | ADDED_JOINTS
    assert all(joints[j].type == 'fixed' for j in ADDED_JOINTS)
    assert all(j.parent in links and j.child in links for j in joints.values())
    # KDL drops a root with inertia: the inertial of base_link is on base_link_inertia now,
    # element for element; the root keeps its geometry.
    assert links['base_link'].find('inertial') is None
    assert raw_links['base_link'].find('inertial') is not None
    assert xml_tree(links['base_link_inertia'].find('inertial')) == xml_tree(
        raw_links['base_link'].find('inertial'))
    assert links['base_link'].find('collision') is not None
    # REP 199: base, flange and tool0 have no geometry.
    for name in REP_FRAMES:
        assert list(links[name]) == [], name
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
        q = random_q(cfg, rng)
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


@pytest.mark.parametrize('robot', KINDS)
@pytest.mark.parametrize('prefix', ['', 'arm1/'])
def test_tf_is_what_robot_state_publisher_makes_of_the_description(robot, prefix):
    """robot_state_publisher fed with the published description, joint_states and
    ``frame_prefix`` would publish exactly the node's URDF transforms (the same pairs, the
    same static / moving split, the same poses); the node adds only world -> base_link and
    the ACT frames robot (on base) and tcp (on flange, as REP 199 wants tool frames)."""
    cfg = load_config(robot)
    tree = FrameTree(cfg, prefix, 'world', (0.1, 0.2, 0.0, 0.0, 0.0, 0.5))
    rsp = RspReference(tree.description, prefix)
    rng = np.random.default_rng(11)
    worst = 0.0
    for _ in range(20):
        q = random_q(cfg, rng)
        gq = float(rng.uniform(cfg.gripper.closed, cfg.gripper.open))
        values = dict(zip(cfg.joint_names, q)) | {cfg.gripper.joints[0]: gq}  # joint_states
        want = rsp.transforms(values)
        got = node_transforms(tree, q, [gq])
        extra = set(got) - set(want)
        assert extra == {('world', prefix + 'base_link'), (prefix + 'base', prefix + 'robot'),
                         (prefix + 'flange', prefix + 'tcp')}, extra
        assert set(want) <= set(got), set(want) - set(got)
        for pair, (T, static) in want.items():
            assert got[pair][1] == static, pair
            worst = max(worst, float(np.abs(got[pair][0] - T).max()))
    assert worst < 1e-12, worst


# ---------------------------------------------------------------- REP 199 --------------------

@pytest.mark.parametrize('robot', KINDS)
def test_rep199_frames(robot):
    """REP 199 on the published description of every kind (they all have a flange),
    computed with Pinocchio from the URDF text: base_link the root without inertia; base fixed
    to it, X forward and Z up, the ACT base frame; flange fixed behind the arm, X+ out of the
    flange (away from the last link, towards the end effector), right-handed; tool0 on the
    flange at its origin, Z+ out (= flange X+) and exactly the ACT flange frame; the ACT tcp a
    sibling of tool0; none of base, flange, tool0 with geometry (test_published_description)."""
    cfg = load_config(robot)
    tree = FrameTree(cfg, 'r/')
    kin = Kinematics(cfg)
    model = pin.buildModelFromXML(tree.description)
    data = model.createData()
    joints = {j.child: j for j in parse_urdf(tree.description).joints.values()}
    assert 'base_link' not in joints                                  # the root
    assert joints['base'].parent == 'base_link' and joints['base'].type == 'fixed'
    assert joints['tool0'].parent == 'flange' and joints['tool0'].type == 'fixed'
    # flange hangs rigidly off the arm's last moving link.
    link, chain = joints['flange'].parent, []
    while joints[link].type == 'fixed':
        chain.append(joints[link].name)
        link = joints[link].parent
    assert joints[link].name == cfg.joint_names[-1], (link, chain)
    last_link = link
    # The centre of the last link's collision shape (its origin can lie on the flange).
    shape = next(el for el in ET.fromstring(tree.description).findall('link')
                 if el.get('name') == last_link).find('collision/origin')
    last_shape = geometry.transform(
        geometry.rpy_to_matrix(*(float(v) for v in shape.get('rpy', '0 0 0').split())),
        [float(v) for v in shape.get('xyz').split()])
    eef = [j.child for j in joints.values() if j.parent == cfg.flange_link
           and j.child not in ('flange',)]
    assert eef == ['gripper_body']
    statics = {(t.parent, t.child) for t in tree.static_transforms(np.eye(4), np.eye(4))}
    assert ('r/flange', 'r/tcp') in statics and ('r/flange', 'r/tool0') in statics
    assert ('r/base', 'r/robot') in statics
    rng = np.random.default_rng(199)
    for k in range(30):
        q = cfg.home if k == 0 else random_q(cfg, rng)
        qm = pin.neutral(model)
        for name, v in zip(cfg.joint_names, q):
            qm[model.joints[model.getJointId(name)].idx_q] = v
        pin.framesForwardKinematics(model, data, qm)

        def pose(name):
            return data.oMf[model.getFrameId(name, pin.BODY)].homogeneous

        base, flange, tool0 = pose('base'), pose('flange'), pose('tool0')
        for T in (base, flange, tool0):
            assert np.linalg.det(T[:3, :3]) == pytest.approx(1.0, abs=1e-12)   # right-handed
        np.testing.assert_allclose(base, np.eye(4), atol=1e-15)           # X forward, Z up
        act_flange = kin.tcp_in_robot(q)                                  # in the ACT base
        np.testing.assert_allclose(tool0, act_flange, atol=1e-12)         # tool0 = ACT flange
        np.testing.assert_allclose(flange[:3, 3], tool0[:3, 3], atol=1e-15)
        np.testing.assert_allclose(flange[:3, 0], tool0[:3, 2], atol=1e-15)   # X+ = Z+ out
        np.testing.assert_allclose(flange[:3, 0], act_flange[:3, 2], atol=1e-12)
        # Away from the last link, towards the end effector.
        in_flange = geometry.inv_transform(flange)
        behind = (in_flange @ pose(last_link) @ last_shape)[:3, 3]
        ahead = (in_flange @ pose('gripper_body'))[:3, 3]
        assert behind[0] < 0 and ahead[0] > 0, (behind, ahead)


# ---------------------------------------------------------------- the rule on other URDFs -----

def _with_urdf(cfg, tmp_path, text, **changes):
    path = tmp_path / f'{cfg.name}_variant.urdf'
    path.write_text(text)
    return dataclasses.replace(cfg, urdf_path=path, **changes)


def _ur_style(cfg) -> str:
    """The 6-axis URDF as a vendor writes it for ROS-Industrial: base_link without inertia
    (base_link_inertia carries it), base, flange (X out) on link6, tool0 (Z out) on flange as
    the tip, the gripper on tool0; no flange_plate."""
    text = cfg.urdf_path.read_text()
    raw = ET.fromstring(text)
    base = next(el for el in raw.findall('link') if el.get('name') == 'base_link')
    inertial = ET.tostring(base.find('inertial'), encoding='unicode')
    base.remove(base.find('inertial'))
    text = ET.tostring(raw, encoding='unicode')
    extra = (f'<link name="base_link_inertia">{inertial}</link>'
             '<joint name="base_link-base_link_inertia" type="fixed"><parent link="base_link"/>'
             '<child link="base_link_inertia"/></joint>'
             '<link name="base"/><joint name="base_link-base" type="fixed">'
             '<parent link="base_link"/><child link="base"/></joint>'
             '<link name="flange"/><joint name="link6-flange" type="fixed">'
             '<parent link="link6"/><child link="flange"/><origin xyz="0.01 0 0" rpy="0 0 0"/>'
             '</joint><joint name="flange-tool0" type="fixed"><parent link="flange"/>'
             '<child link="tool0"/><origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/></joint>')
    text = text.replace('</robot>', extra + '</robot>')
    # The flange plate becomes tool0 (its frame is REP 199's tool0), mounted on flange.
    text = text.replace('<joint name="flange_mount" type="fixed">',
                        '<joint name="flange_mount_unused" type="fixed">')
    text = text.replace('name="flange_plate"', 'name="tool0"').replace(
        'link="flange_plate"', 'link="tool0"')
    root = ET.fromstring(text)
    unused = next(el for el in root.findall('joint') if el.get('name') == 'flange_mount_unused')
    root.remove(unused)
    return ET.tostring(root, encoding='unicode')


def test_a_urdf_with_its_own_rep_frames_keeps_them(tmp_path):
    """A URDF that brings base, flange and tool0 (and base_link_inertia) gets none added and
    none moved; with tool0 as the config's flange link the TF tree still agrees with the
    kinematics and with robot_state_publisher."""
    cfg = load_config('articulated_6axis')
    vendor = _with_urdf(cfg, tmp_path, _ur_style(cfg), flange_link='tool0')
    tree = FrameTree(vendor, 'v/')
    links = [el.get('name') for el in ET.fromstring(tree.description).findall('link')]
    assert sorted(links) == sorted(el.get('name') for el in ET.fromstring(
        vendor.urdf_path.read_text()).findall('link'))                      # nothing added
    assert 'the REP 199 frames it lacked (none)' in tree.description
    kin = Kinematics(vendor)
    ours = Kinematics(cfg)
    rsp = RspReference(tree.description, 'v/')
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = random_q(cfg, rng)
        np.testing.assert_allclose(kin.tcp_in_robot(q), ours.tcp_in_robot(q), atol=1e-12)
        tif = geometry.transform(geometry.rpy_to_matrix(0.2, -0.1, 0.3), [0.01, 0.02, 0.1])
        transforms = tree.static_transforms(np.eye(4), tif) + tree.moving_transforms(
            tree.joint_values(q, [0.0]))
        _, T_tcp = in_root(transforms, 'v/tcp')
        np.testing.assert_allclose(T_tcp, kin.tcp_in_robot(q, None, tif), atol=1e-12)
        want = rsp.transforms(dict(zip(cfg.joint_names, q)) | {'gripper_finger_joint': 0.0})
        got = node_transforms(tree, q, [0.0], tcp_in_flange=tif)
        for pair, (T, static) in want.items():
            assert got[pair][1] == static, pair
            np.testing.assert_allclose(got[pair][0], T, atol=1e-12)


@pytest.mark.parametrize('case, words', [
    ('tip_named_flange', "frames.flange_link is named 'flange'"),
    ('flange_z_out', "'flange' X axis is 90 deg off"),
    ('tool0_elsewhere', "its 'tool0' is 10 mm"),
    ('base_moves', "link 'base' (REP 199's base) is not fixed"),
    ('inertia_name_taken', "a link 'base_link_inertia' exists already"),
    ('no_flange_link', "no link 'flange_plate' (the config's frames.flange_link)"),
])
def test_urdf_frames_that_contradict_rep199_are_refused_with_the_fix(tmp_path, case, words):
    cfg = load_config('articulated_6axis')
    text = cfg.urdf_path.read_text()
    changes = {}
    leaf = '<link name="{name}"/><joint name="j_{name}" type="{kind}"><parent link="{parent}"/>' \
           '<child link="{name}"/><origin xyz="{xyz}" rpy="{rpy}"/>{more}</joint></robot>'
    if case == 'tip_named_flange':
        text = text.replace('flange_plate', 'flange')
        changes['flange_link'] = 'flange'
    elif case == 'flange_z_out':
        text = text.replace('</robot>', leaf.format(name='flange', kind='fixed',
                                                    parent='flange_plate', xyz='0 0 0',
                                                    rpy='0 0 0', more=''))
    elif case == 'tool0_elsewhere':
        text = text.replace('</robot>', leaf.format(name='tool0', kind='fixed',
                                                    parent='flange_plate', xyz='0 0 0.01',
                                                    rpy='0 0 0', more=''))
    elif case == 'base_moves':
        text = text.replace('</robot>', leaf.format(
            name='base', kind='revolute', parent='base_link', xyz='0 0 0', rpy='0 0 0',
            more='<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>'))
    elif case == 'inertia_name_taken':
        text = text.replace('</robot>', leaf.format(name='base_link_inertia', kind='fixed',
                                                    parent='link1', xyz='0 0 0', rpy='0 0 0',
                                                    more=''))
    elif case == 'no_flange_link':
        text = text.replace('flange_plate', 'plate')
    with pytest.raises(ActValueError) as exc:
        FrameTree(_with_urdf(cfg, tmp_path, text, **changes), '')
    assert words in str(exc.value), str(exc.value)


def test_a_root_without_inertia_gets_no_inertia_link(tmp_path):
    cfg = load_config('scara_4axis')
    raw = ET.fromstring(cfg.urdf_path.read_text())
    base = next(el for el in raw.findall('link') if el.get('name') == 'base_link')
    base.remove(base.find('inertial'))
    tree = FrameTree(_with_urdf(cfg, tmp_path, ET.tostring(raw, encoding='unicode')), '')
    links = {el.get('name') for el in ET.fromstring(tree.description).findall('link')}
    assert 'base_link_inertia' not in links and {'base', 'flange', 'tool0'} <= links


# ---------------------------------------------------------------- bad input -----------------

def test_world_frame_must_not_be_a_frame_of_the_arm():
    with pytest.raises(FrameNameError, match='tree would loop'):
        FrameTree(load_config('scara_4axis'), 'a/', 'a/base_link')
    with pytest.raises(FrameNameError, match='tree would loop'):
        FrameTree(load_config('scara_4axis'), 'a/', 'a/tool0')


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
        'link="flange_plate"/><child link="spare"/><axis xyz="0 0 1"/><limit lower="-1" '
        'upper="1" effort="1" velocity="1"/></joint></robot>')
    with pytest.raises(ActValueError, match='spare_joint.*nothing drives it'):
        FrameTree(_with_urdf(cfg, tmp_path, text), '')


def test_a_urdf_with_two_roots_is_refused(tmp_path):
    cfg = load_config('articulated_6axis')
    text = cfg.urdf_path.read_text().replace('</robot>', '<link name="stray"/></robot>')
    with pytest.raises(ActValueError, match='2 root links'):
        FrameTree(_with_urdf(cfg, tmp_path, text), '')


# ---------------------------------------------------------------- through the node -----------

@pytest.mark.ros
@pytest.mark.parametrize('robot', ['articulated_6axis', 'scara_4axis'])
def test_the_node_publishes_what_robot_state_publisher_would(robot):
    """A node in a namespace (prefix ``<ns>/``): its robot_description (unprefixed), one of its
    joint_states and its tf / tf_static, after a move; robot_state_publisher's transforms
    computed here from that description and those joint values agree with the node's to
    1e-9 (float64 on the wire), pair by pair, static ones on tf_static."""
    from ros_helpers import NodeUnderTest, wait_until
    from test_graph import Listener, matrix_of_tf

    ns = '/rsp_' + robot.split('_')[1]
    prefix = ns.strip('/') + '/'
    n = NodeUnderTest(robot, ns)
    lis = Listener(n.client.node, ns)
    try:
        n.ok('servoON')
        n.ok('setSpeedJoint', spd_ratio=100)
        target = [0.5 * (j.soft_lower + j.soft_upper) + 0.25 * (j.soft_upper - j.soft_lower)
                  for j in n.cfg.joints]
        units = [math.degrees(v) if j.kind == 'revolute' else v * 1000.0
                 for v, j in zip(target, n.cfg.joints)]
        assert n.client.move('movePTPJointAbs', joint_points=units).return_id.id == 0
        n.wait_idle()
        description = lis.wait('description').data
        tf = lis.wait('tf', lis.count('tf'))
        static = lis.wait('static')
        stamp = tf.transforms[0].header.stamp

        def same_stamp():   # tf is stamped like the joint_states of its cycle
            with lis.lock:
                return next((m for m in lis.got['js'] if m.header.stamp == stamp), None)
        js = wait_until(same_stamp, what='joint_states with the stamp of a tf message')
        assert 'name="link1"' in description and f'"{prefix}' not in description
        values = dict(zip(js.name, js.position))
        want = RspReference(description, prefix).transforms(values)
        got = {}
        for msg, is_static in ((static, True), (tf, False)):
            for t in msg.transforms:
                got[(t.header.frame_id, t.child_frame_id)] = (matrix_of_tf(t.transform),
                                                             is_static)
        assert set(want) <= set(got), set(want) - set(got)
        assert set(got) - set(want) == {(prefix + 'base', prefix + 'robot'),
                                        (prefix + 'flange', prefix + 'tcp')}
        worst = 0.0
        for pair, (T, is_static) in want.items():
            assert got[pair][1] == is_static, pair
            worst = max(worst, float(np.abs(got[pair][0] - T).max()))
        assert worst < 1e-9, worst
    finally:
        lis.close()
        n.close()
