"""actctl as a user runs it: subprocesses against a live node (also a subprocess)."""

import os
import subprocess
import sys

import pytest

from act_interface.tools.demo import start_node, stop_node

pytestmark = pytest.mark.ros
REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SAMPLE = os.path.join(REPO, 'bags', 'samples', 'demo_articulated_6axis.mcap')
SUBCOMMANDS = ('list', 'call', 'status', 'info', 'plot', 'replay', 'rerun')


def actctl(*args, timeout=120):
    return subprocess.run([sys.executable, '-m', 'act_interface.tools.cli', *args], cwd=REPO,
                          capture_output=True, text=True, timeout=timeout)


def test_help_for_every_subcommand():
    top = actctl('--help')
    assert top.returncode == 0
    for sub in SUBCOMMANDS:
        assert sub in top.stdout
        r = actctl(sub, '--help')
        assert r.returncode == 0 and 'usage: actctl ' + sub in r.stdout, sub


@pytest.mark.parametrize('args, words', [
    ((), 'required'),
    (('frobnicate',), 'invalid choice'),
    (('call',), 'operation'),
    (('call', 'movePTPJointAbz'), 'did you mean movePTPJointAbs'),
    (('call', 'movePTPJointAbs'), '--joints'),
    (('call', 'movePTPJointAbs', '--joints', 'a', 'b'), 'expected numbers'),
    (('call', 'setSpeedJoint', '--value', '12.5'), 'unsigned integer'),
    (('call', 'getState', '--joints', '1'), 'takes no --joints'),
    (('call', 'getState', '--wait'), '--wait is for motion operations'),
    (('call', 'moveLinearCartesianAbs', '--xyz', '1', '2'), 'expected 3 arguments'),
    (('plot', 'x.mcap'), '-o'),
    (('replay', 'x.mcap', '--rate', '0'), '--rate must be > 0'),
])
def test_bad_arguments_exit_2_with_a_clear_message(args, words):
    r = actctl(*args)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert words in r.stderr, r.stderr


def test_no_node_exits_3():
    r = actctl('call', 'getState', '--namespace', '/nobody_here', '--timeout', '1')
    assert r.returncode == 3 and 'not available' in r.stderr


def test_list_shows_44_operations():
    r = actctl('list')
    assert r.returncode == 0 and len(r.stdout.strip().splitlines()) == 44


def test_info_and_plot_of_the_sample_bag(tmp_path):
    r = actctl('info', SAMPLE)
    assert r.returncode == 0
    for topic in ('/demo/joint_states', '/demo/status', '/demo/tcp_pose', '/demo/act_calls'):
        assert topic in r.stdout
    out = tmp_path / 'plot.png'
    r = actctl('plot', SAMPLE, '-o', str(out))
    assert r.returncode == 0 and out.stat().st_size > 10000
    r = actctl('info', str(tmp_path / 'missing.mcap'))
    assert r.returncode != 0 and 'missing.mcap' in r.stderr


@pytest.fixture(scope='module')
def live_node():
    proc = start_node('articulated_6axis', '/cli', None, extra=['-p', 'time_scale:=4.0'])
    yield proc
    stop_node(proc)


def test_call_against_a_live_node(live_node):
    r = actctl('call', 'servoON', '-n', '/cli', '--timeout', '120')  # the node starting
    assert r.returncode == 0 and 'servoON: OK' in r.stdout, r.stdout + r.stderr
    r = actctl('call', 'setSpeedJoint', '--value', '50', '-n', '/cli')
    assert r.returncode == 0
    r = actctl('call', 'movePTPJointAbs', '--joints', '10', '0', '0', '0', '80', '0', '--wait',
               '-n', '/cli')
    assert r.returncode == 0, r.stdout + r.stderr
    assert '100.0 %' in r.stderr  # the progress bar reached the end
    r = actctl('call', 'getFeedbackPosJoint', '-n', '/cli')
    assert r.returncode == 0 and '10.0000' in r.stdout and '80.0000' in r.stdout
    r = actctl('call', 'get_state', '-n', '/cli')
    assert 'SERVO_ON' in r.stdout
    r = actctl('call', 'getFeedbackPosCartesian', '-n', '/cli')
    assert r.returncode == 0 and 'xyz (' in r.stdout and 'rpy (' in r.stdout
    r = actctl('call', 'movePTPJointAbs', '--joints', '1', '2', '-n', '/cli')
    assert r.returncode == 1 and 'VALUE_ERR' in r.stdout
    r = actctl('call', 'moveLinearCartesianRel', '--xyz', '0', '0', '-20', '--wait', '-n', '/cli')
    assert r.returncode == 1 and 'STATUS_ERR' in r.stdout and 'setSpeedCartesian' in r.stdout
    r = actctl('status', '--once', '-n', '/cli')
    assert r.returncode == 0 and 'SERVO_ON' in r.stdout and 'pose' in r.stdout


def test_replay_and_rerun_commands(live_node):
    r = actctl('replay', SAMPLE, '--rate', '8', '--topics', '/demo/status')
    assert r.returncode == 0, r.stderr
    r = actctl('rerun', SAMPLE, '-n', '/cli', '--rate', '8', timeout=300)
    assert r.returncode in (0, 1), r.stderr
    assert 'calls sent' in r.stdout


def test_conformance_command(live_node):
    r = actctl('conformance', '-n', '/cli', timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    assert '0 failed' in r.stdout and 'services present with their types' in r.stdout
    r = actctl('conformance', '-n', '/nobody')
    assert r.returncode == 3
