"""actctl render: pictures of a bag's arm, drawn headless from the bag's own robot_description.

The bags are made here with the project's recorder: the 6-axis URDF on ``<ns>/robot_description``
(transient-local, as the node records it) and 300 joint_states at 100 Hz of a known motion
(seeded): still for 1 s, every arm joint moving (smoothly) for 0.8 s, still for 1.2 s.
"""

import os
import pathlib
import shutil
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from act_interface.errors import ActValueError
from act_interface.frames import FrameTree
from act_interface.recording import BagError, BagRecorder
from act_interface.robot import load_config
from act_interface.tools import cli
from act_interface.tools.render import (
    ArmScene,
    CameraSpec,
    RenderError,
    RenderOptions,
    animation_times,
    read_urdf,
    render,
    tip_link_of,
)
from act_interface.tools.render.draw import PATH_RGB
from act_interface.tools.render.output import gif_durations_ms
from act_interface.tools.render.pipeline import STRIP_GAP_PX

REPO = pathlib.Path(__file__).resolve().parents[1]
# The 6-axis model as the node publishes it (REP 199 frames, mimic finger), and as the
# config ships it (no tool0, no <mimic>).
RAW6 = (REPO / 'config' / 'urdf' / 'articulated_6axis.urdf').read_text()
URDF6 = FrameTree(load_config('articulated_6axis')).description
SAMPLES = sorted((REPO / 'bags' / 'samples').glob('*.mcap'))
ARM = ['J1', 'J2', 'J3', 'J4', 'J5', 'J6']
T0_NS = 1_700_000_000_000_000_000
RATE_HZ = 100
SIZE = (240, 180)
LABEL_ROWS = 40          # the time label lives above this row (font h/22 + padding)


def motion(n: int = 300, seed: int = 14) -> np.ndarray:
    """(n, 6) joint values: a seeded start pose, still until 1 s, a smooth move of every joint
    until 1.8 s, then still."""
    rng = np.random.default_rng(seed)
    start = rng.uniform(-0.4, 0.4, 6) + np.array([0.0, 0.2, 0.2, 0.0, 1.2, 0.0])
    delta = rng.uniform(0.5, 0.9, 6) * rng.choice([-1.0, 1.0], 6)
    t = np.arange(n) / RATE_HZ
    s = np.clip((t - 1.0) / 0.8, 0.0, 1.0)
    s = s * s * (3.0 - 2.0 * s)
    return start[None, :] + s[:, None] * delta[None, :]


def make_bag(path, arms=('/arm',), n=300, description=URDF6, names=None, joints_in=None,
             messages=True):
    """A bag of ``arms`` (namespaces): robot_description in each, joint_states in each of
    ``joints_in`` (default: the same)."""
    q = motion(n)
    names = names or [*ARM, 'gripper_finger_joint']
    rec = BagRecorder(os.fspath(path))
    for ns in arms:
        rec.add_topic(f'{ns}/robot_description', String, qos='latched')
        rec.write(f'{ns}/robot_description', String(data=description), T0_NS - 1_000_000)
    for ns in joints_in if joints_in is not None else arms:
        rec.add_topic(f'{ns}/joint_states', JointState, qos='sensor')
        for i in range(n if messages else 0):
            values = [*q[i], 0.01][:len(names)]
            rec.write(f'{ns}/joint_states', JointState(name=names, position=values),
                      T0_NS + i * 1_000_000_000 // RATE_HZ)
    rec.close()
    return os.fspath(path)


@pytest.fixture(scope='module')
def bag(tmp_path_factory):
    return make_bag(tmp_path_factory.mktemp('render') / 'arm.mcap')


@pytest.fixture(scope='module')
def gif(bag, tmp_path_factory):
    out = tmp_path_factory.mktemp('gif') / 'run.gif'
    res = render(bag, RenderOptions(out, fps=10, size_px=SIZE))
    return out, res


@pytest.fixture(scope='module')
def png(bag, tmp_path_factory):
    out = tmp_path_factory.mktemp('png') / 'strip.png'
    res = render(bag, RenderOptions(out, frames=4, size_px=SIZE))
    return out, res


def gif_frames(path) -> list[np.ndarray]:
    im = Image.open(path)
    frames = []
    for k in range(im.n_frames):
        im.seek(k)
        frames.append(np.asarray(im.convert('RGB')).astype(int))
    return frames


def path_pixels(rgb: np.ndarray, tol: int = 40) -> int:
    return int((np.abs(rgb - np.array(PATH_RGB)).max(axis=-1) <= tol).sum())


def actctl(*args, timeout=120):
    return subprocess.run([sys.executable, '-m', 'act_interface.tools.cli', *map(str, args)],
                          cwd=REPO, capture_output=True, text=True, timeout=timeout)


def no_leftovers(folder) -> bool:
    return not [p for p in os.listdir(folder) if '.partial' in p]


# -- the pictures ------------------------------------------------------------------------------

def test_gif_has_one_frame_per_tenth_of_a_second_of_the_run(gif):
    out, res = gif
    im = Image.open(out)
    # the run lasts 2.99 s (first to last message): frames at 0, 0.1, ... 2.9 s
    assert im.n_frames == res.frames == 30
    assert im.size == SIZE and res.size_px == SIZE
    total_ms = 0
    for k in range(im.n_frames):
        im.seek(k)
        total_ms += im.info['duration']
    assert total_ms == 3000              # real time: 30 frames of 1/10 s
    assert res.namespace == '/arm' and res.tip_link == 'tool0' and res.ignored_joints == []


def test_gif_changes_where_the_arm_moves_and_not_where_it_stands_still(gif):
    frames = [f[LABEL_ROWS:] for f in gif_frames(gif[0])]
    for k in range(1, 10):               # 0 .. 0.9 s: still
        assert np.array_equal(frames[k], frames[0]), k
    for k in range(11, 19):              # 1.1 .. 1.8 s: moving
        assert not np.array_equal(frames[k], frames[k - 1]), k
    for k in range(20, 30):              # 2.0 .. 2.9 s: still again
        assert np.array_equal(frames[k], frames[19]), k


def test_gif_time_label_changes_every_frame(gif):
    frames = [f[:LABEL_ROWS] for f in gif_frames(gif[0])]
    for k in range(1, len(frames)):
        assert not np.array_equal(frames[k], frames[k - 1]), k


def test_gif_draws_the_path_so_far(gif):
    frames = gif_frames(gif[0])
    counts = [path_pixels(f) for f in frames]
    assert counts[0] == 0                # nothing travelled yet
    assert counts[15] > 20 and counts[29] > counts[15]
    assert counts[29] == counts[25]      # still at the end: the path is complete


def test_png_is_a_strip_of_key_frames_each_with_the_whole_path(png):
    out, res = png
    im = Image.open(out)
    w, h = SIZE
    assert im.size == (4 * w + 3 * STRIP_GAP_PX, h) == res.size_px and res.frames == 4
    rgb = np.asarray(im.convert('RGB')).astype(int)
    panels = [rgb[LABEL_ROWS:, i * (w + STRIP_GAP_PX):i * (w + STRIP_GAP_PX) + w] for i in range(4)]
    # key frames at 0, 1.0, 1.99, 2.99 s (evenly spaced): two before the move, two after
    assert np.array_equal(panels[0], panels[1])
    assert not np.array_equal(panels[1], panels[2])
    assert np.array_equal(panels[2], panels[3])
    for p in panels:
        assert path_pixels(p) > 40


def test_forward_kinematics_and_projection_agree_with_the_rendered_arm(png):
    parsed = read_urdf(URDF6)
    assert tip_link_of(parsed) == 'tool0' and tip_link_of(parsed, 'link3') == 'link3'
    camera = png[1].camera
    with ArmScene(URDF6, parsed, 'tool0') as scene:
        # home pose of the IRB 120 class arm, wrist down: the flange at 302 mm / 558 mm
        scene.set_joints({'J5': np.pi / 2})
        assert np.allclose(scene.tip_position(), [0.302, 0.0, 0.558], atol=1e-6)
        rgb = scene.image(camera.view, camera.projection, camera.size_px)
        px, front = camera.project(scene.tip_position())
    x, y = np.round(px[0]).astype(int)
    assert front[0] and 0 <= x < SIZE[0] and 0 <= y < SIZE[1]
    around = rgb[y - 3:y + 4, x - 3:x + 4].astype(int)
    assert (np.abs(around - 255).max(axis=-1) > 30).any()   # the arm, not the white background


def test_missing_joints_stay_at_zero_and_mimic_joints_follow(tmp_path):
    parsed = read_urdf(RAW6)
    with ArmScene(RAW6, parsed, 'flange_plate') as scene:
        scene.set_joints({'J1': 0.3, 'gripper_finger_joint': 0.015})
        v = scene.joint_values()
    assert v['J1'] == pytest.approx(0.3) and v['J6'] == 0.0
    assert v['gripper_finger_mirror_joint'] == 0.0      # no <mimic> in this URDF
    mimic = RAW6.replace(
        '<joint name="gripper_finger_mirror_joint" type="prismatic">',
        '<joint name="gripper_finger_mirror_joint" type="prismatic">'
        '<mimic joint="gripper_finger_joint" multiplier="1" offset="0"/>')
    parsed = read_urdf(mimic)
    assert parsed.mimics['gripper_finger_mirror_joint'].leader == 'gripper_finger_joint'
    with ArmScene(mimic, parsed, 'flange_plate') as scene:
        scene.set_joints({'gripper_finger_joint': 0.015})
        assert scene.joint_values()['gripper_finger_mirror_joint'] == pytest.approx(0.015)
        scene.set_joints({'gripper_finger_joint': 0.015, 'gripper_finger_mirror_joint': 0.004})
        assert scene.joint_values()['gripper_finger_mirror_joint'] == pytest.approx(0.004)


def test_frames_over_the_cap_spread_over_the_whole_run(bag, tmp_path):
    times, frame_s = animation_times(2.99, 15.0, 1.0, 600)
    assert len(times) == 45 and frame_s == pytest.approx(1 / 15)
    assert sum(gif_durations_ms(15, 1 / 15)) == 1000    # 70, 60, 70... ms: real time
    times, frame_s = animation_times(2.99, 15.0, 1.0, 5)
    assert list(times) == pytest.approx([0, 0.7475, 1.495, 2.2425, 2.99])
    assert frame_s == pytest.approx(2.99 / 4)
    res = render(bag, RenderOptions(tmp_path / 'cap.gif', max_frames=5, size_px=SIZE))
    assert res.frames == Image.open(tmp_path / 'cap.gif').n_frames == 5


def test_speed_and_camera_options(bag, tmp_path):
    res = render(bag, RenderOptions(tmp_path / 'fast.gif', fps=10, speed=2.0, size_px=SIZE,
                                    camera=CameraSpec(distance_m=2.5, yaw_deg=120,
                                                      pitch_deg=-40, target_m=(0, 0, 0.3))))
    assert res.frames == 15                      # 2.99 s at 2x: a frame every 0.2 s of the bag
    c = res.camera
    assert (c.distance_m, c.yaw_deg, c.pitch_deg, c.target_m) == (2.5, 120, -40, (0, 0, 0.3))


def test_mp4_when_an_encoder_is_installed(bag, tmp_path):
    from act_interface.tools.render.output import find_ffmpeg
    try:
        find_ffmpeg()
    except RenderError as exc:
        pytest.skip(f'no MP4 encoder on this machine ({exc.problem})')
    res = render(bag, RenderOptions(tmp_path / 'run.mp4', fps=10, size_px=(241, 181)))
    data = (tmp_path / 'run.mp4').read_bytes()
    assert res.frames == 30 and data[4:8] == b'ftyp' and len(data) > 1000


def test_mp4_without_an_encoder_is_refused_at_once(bag, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, 'imageio_ffmpeg', None)     # import fails
    monkeypatch.setattr(shutil, 'which', lambda *a, **k: None)
    with pytest.raises(RenderError, match='pip install imageio-ffmpeg'):
        render(bag, RenderOptions(tmp_path / 'run.mp4'))
    assert os.listdir(tmp_path) == []


# -- choosing the arm --------------------------------------------------------------------------

def test_the_namespace_is_chosen_or_the_bag_refused_when_ambiguous(tmp_path):
    two = make_bag(tmp_path / 'two.mcap', arms=('/arm1', '/arm2'), n=50)
    with pytest.raises(RenderError, match=r'several arms.*/arm1, /arm2.*--namespace'):
        render(two, RenderOptions(tmp_path / 'x.png', frames=1, size_px=SIZE))
    res = render(two, RenderOptions(tmp_path / 'a2.png', frames=1, size_px=SIZE,
                                    namespace='arm2'))
    assert res.namespace == '/arm2'
    with pytest.raises(RenderError, match=r'namespace /nope has no arm.*/arm1, /arm2'):
        render(two, RenderOptions(tmp_path / 'x.png', namespace='/nope'))
    split = make_bag(tmp_path / 'split.mcap', arms=('/a',), joints_in=('/b',), n=10)
    with pytest.raises(RenderError, match='no sensor_msgs/msg/JointState joint_states topic in '
                                          'the same namespace'):
        render(split, RenderOptions(tmp_path / 'x.png'))
    root = make_bag(tmp_path / 'root.mcap', arms=('',), n=20)
    assert render(root, RenderOptions(tmp_path / 'r.png', frames=1)).namespace == '/'
    assert no_leftovers(tmp_path) and not (tmp_path / 'x.png').exists()


# -- bad input ---------------------------------------------------------------------------------

def old_format_bag(path, n=30) -> str:
    """A bag as the node recorded before it published its robot model: joint_states only."""
    q = motion(n)
    rec = BagRecorder(os.fspath(path))
    rec.add_topic('/demo/joint_states', JointState, qos='sensor')
    for i in range(n):
        rec.write('/demo/joint_states', JointState(name=[*ARM], position=list(q[i])),
                  T0_NS + i * 1_000_000_000 // RATE_HZ)
    rec.close()
    return os.fspath(path)


def test_a_bag_without_robot_description_is_refused_clearly(tmp_path):
    old = old_format_bag(tmp_path / 'old.mcap')
    out = tmp_path / 'out'
    out.mkdir()
    r = actctl('render', old, '-o', out / 'out.gif')
    assert r.returncode == 1, (r.stdout, r.stderr)
    assert 'old.mcap has no robot_description topic' in r.stderr
    assert 'record with a node that publishes robot_description' in r.stderr
    assert os.listdir(out) == []


@pytest.mark.parametrize('sample', SAMPLES, ids=lambda p: p.name)
def test_the_sample_bags_draw_from_their_own_model(sample, tmp_path):
    out = tmp_path / 'keys.png'
    r = actctl('render', sample, '-o', out, '--frames', '2', '--size', '160x120')
    assert r.returncode == 0, (r.stdout, r.stderr)
    assert Image.open(out).size == (2 * 160 + 3, 120)   # two frames and a 3 px rule


def test_actctl_render_writes_a_gif(bag, tmp_path):
    r = actctl('render', bag, '-o', tmp_path / 'cli.gif', '--fps', '5', '--size', '160x120')
    assert r.returncode == 0, r.stderr
    assert 'wrote' in r.stdout and 'pybullet' not in r.stdout + r.stderr
    im = Image.open(tmp_path / 'cli.gif')
    assert im.size == (160, 120) and im.n_frames == 15
    assert 'usage: actctl render' in actctl('render', '--help').stdout


def test_actctl_refuses_a_bad_option_with_exit_2(bag, tmp_path):
    r = actctl('render', bag, '-o', tmp_path / 'out.jpg')
    assert r.returncode == 2 and "unknown extension '.jpg'" in r.stderr
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize('args, words', [
    (('--camera-distance', '-1'), '--camera-distance -1.0 m must be > 0'),
    (('--camera-distance', 'inf'), 'not a finite number'),
    (('--camera-pitch', '95'), 'outside -89 .. 89 deg'),
    (('--camera-yaw', 'nan'), '--camera-yaw nan is not a finite number'),
    (('--camera-target', '0', '0', 'nan'), '--camera-target nan is not a finite number'),
    (('--size', '10x10'), 'width 10 px is outside 32 .. 4096 px'),
    (('--size', 'big'), 'expected WIDTHxHEIGHT'),
    (('--fps', '0'), '--fps 0.0 is outside'),
    (('--fps', '120'), '--fps 120.0 is outside'),
    (('--speed', '-2'), '--speed -2.0 must be > 0'),
    (('--frames', '0'), '--frames 0 is outside 1 .. 24'),
    (('--max-frames', '0'), '--max-frames 0 must be >= 1'),
])
def test_bad_camera_and_frame_values_exit_2(bag, tmp_path, capsys, args, words):
    with pytest.raises(SystemExit) as e:
        cli.main(['render', bag, '-o', os.fspath(tmp_path / 'out.gif'), *args])
    assert e.value.code == 2
    assert words in capsys.readouterr().err
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize('kind', ['missing', 'not_mcap', 'no_joint_messages', 'meshes',
                                  'foreign_names', 'bad_xml'])
def test_bags_that_cannot_be_drawn_exit_1_with_the_reason(kind, tmp_path, capsys):
    out = tmp_path / 'keep.gif'
    out.write_bytes(b'an older picture')
    bag = tmp_path / 'in.mcap'
    words = {
        'missing': 'cannot open bag',
        'not_mcap': 'is not an MCAP file',
        'no_joint_messages': '/arm/joint_states holds no message: no motion to draw',
        'meshes': 'names mesh files (package://arm/base.stl): render draws primitive shapes',
        'foreign_names': "no joint_states name (a, b) is a movable joint of the URDF",
        'bad_xml': 'the robot_description is not a valid URDF: not well-formed XML',
    }[kind]
    if kind == 'not_mcap':
        bag.write_text('hello')
    elif kind == 'no_joint_messages':
        make_bag(bag, messages=False)
    elif kind == 'meshes':
        make_bag(bag, n=5, description=RAW6.replace(
            '<cylinder radius="0.09" length="0.158"/>',
            '<mesh filename="package://arm/base.stl"/>'))
    elif kind == 'foreign_names':
        make_bag(bag, n=5, names=['a', 'b'])
    elif kind == 'bad_xml':
        make_bag(bag, n=5, description='<robot name="x"><link name="a"></robot>')
    assert cli.main(['render', os.fspath(bag), '-o', os.fspath(out)]) == 1
    assert words in capsys.readouterr().err
    assert out.read_bytes() == b'an older picture' and no_leftovers(tmp_path)


def test_a_failure_while_drawing_leaves_nothing_half_written(bag, tmp_path, monkeypatch):
    real = ArmScene.image
    calls = []

    def failing(self, *a, **k):
        calls.append(1)
        if len(calls) > 5:
            raise OSError('the renderer stopped')
        return real(self, *a, **k)

    monkeypatch.setattr(ArmScene, 'image', failing)
    with pytest.raises(OSError, match='renderer stopped'):
        render(bag, RenderOptions(tmp_path / 'run.gif', size_px=SIZE))
    assert os.listdir(tmp_path) == []


def test_options_are_checked_before_anything_is_read(tmp_path):
    with pytest.raises(ActValueError, match='unknown extension'):
        RenderOptions('x.webp')
    with pytest.raises(ActValueError, match='-89 .. 89'):
        CameraSpec(pitch_deg=-90)
    with pytest.raises(BagError):
        render('/no/such/bag.mcap', RenderOptions(tmp_path / 'never.png'))
    with pytest.raises(RenderError, match='output folder .* does not exist'):
        render('/no/such/bag.mcap', RenderOptions(tmp_path / 'nowhere' / 'x.png'))
    assert os.listdir(tmp_path) == []


def test_make_pictures_draws_bags_with_a_model_and_skips_the_others(tmp_path, capsys):
    from act_interface.tools.render import pictures
    two = make_bag(tmp_path / 'two.mcap', arms=('/arm1', '/arm2'), n=30)
    old = old_format_bag(tmp_path / 'old.mcap')
    out = tmp_path / 'out'
    out.mkdir()
    assert pictures.main([old, two, '--out-dir', os.fspath(out)]) == 0
    text = capsys.readouterr().out
    assert f'skipped {old}: no robot model in it' in text
    assert sorted(os.listdir(out)) == ['two_arm1.gif', 'two_arm1.png', 'two_arm2.gif',
                                       'two_arm2.png']
    bad = tmp_path / 'bad.mcap'
    bad.write_text('not a bag')
    assert pictures.main([os.fspath(bad), '--out-dir', os.fspath(out)]) == 1
    assert 'FAILED' in capsys.readouterr().err
