"""``actctl robot-config``: the YAML it prints loads back to the configuration it describes,
every derived value written out; bad descriptions end with a ConfigError message naming the
key or link, exit code 1, no traceback."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
import yaml
from arms import CHAINS, URDFS, minimal_yaml

from act_interface.robot import CONFIG_DIR, load_config

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _actctl(*args, cwd=REPO):
    return subprocess.run([sys.executable, '-m', 'act_interface.tools.cli', 'robot-config',
                           *args], cwd=cwd, capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize('arm', ['ur5', 'iiwa'])
def test_the_printed_yaml_is_the_derived_configuration(arm, tmp_path):
    base, tip = CHAINS[arm]
    r = _actctl(str(URDFS[arm]), '--base', base, '--tip', tip, '--no-home-search')
    assert r.returncode == 0, r.stderr[-2000:]
    data = yaml.safe_load(r.stdout)
    assert {'name', 'kind', 'axis_num', 'urdf', 'frames', 'joints', 'home', 'cartesian',
            'cmd_cycle_ms', 'queue_depth'} <= set(data)        # every value written out
    written = tmp_path / 'written.yaml'
    written.write_text(r.stdout)
    got = load_config(str(written))
    want = load_config(str(minimal_yaml(arm, tmp_path)))
    assert (got.kind, got.axis_num, got.joint_names) == (want.kind, want.axis_num,
                                                         want.joint_names)
    np.testing.assert_allclose(got.joint_soft_limits, want.joint_soft_limits, atol=1e-5)
    np.testing.assert_allclose(got.max_speeds, want.max_speeds, rtol=1e-5)
    np.testing.assert_allclose(got.max_jerks, want.max_jerks, rtol=1e-5)
    np.testing.assert_allclose(got.max_efforts, want.max_efforts, rtol=1e-5)
    np.testing.assert_allclose(got.cart_soft_limits, want.cart_soft_limits,
                               atol=5e-4)
    assert got.urdf_path == want.urdf_path


def test_a_gripper_and_its_mimic_finger(tmp_path):
    text = (CONFIG_DIR / 'urdf' / 'articulated_6axis.urdf').read_text().replace(
        '<axis xyz="0 -1.0 0"/>', '<axis xyz="0 -1.0 0"/><mimic joint="gripper_finger_joint"/>',
        1)
    urdf = tmp_path / 'arm.urdf'
    urdf.write_text(text)
    r = _actctl(str(urdf), '--base', 'base_link', '--tip', 'flange_plate', '--gripper',
                'gripper_finger_joint', '-o', str(tmp_path / 'arm.yaml'))
    assert r.returncode == 0, r.stderr[-2000:]
    cfg = load_config(str(tmp_path / 'arm.yaml'))
    assert cfg.gripper.joints == ('gripper_finger_joint', 'gripper_finger_mirror_joint')
    assert 'chosen by actctl robot-config' in (tmp_path / 'arm.yaml').read_text()


def test_continuous_joints_are_flagged_for_editing(tmp_path):
    text = (CONFIG_DIR / 'urdf' / 'articulated_6axis.urdf').read_text().replace(
        '<joint name="J6" type="revolute">', '<joint name="J6" type="continuous">')
    urdf = tmp_path / 'arm.urdf'
    urdf.write_text(text)
    r = _actctl(str(urdf), '--base', 'base_link', '--tip', 'flange_plate', '--no-home-search')
    line = next(ln for ln in r.stdout.splitlines() if 'name: J6' in ln)
    assert 'soft_limits: [-360, 360]' in line and 'continuous joint' in line


@pytest.mark.parametrize('args, key', [
    (('--base', 'base_link', '--tip', 'nowhere'), 'frames.flange_link'),
    (('--base', 'base_link', '--tip', 'flange_plate', '--kind', 'scara'), 'kind'),
    (('--base', 'base_link', '--tip', 'flange_plate', '--gripper', 'J3'), 'gripper.joints[0]'),
])
def test_bad_input_is_a_message_not_a_traceback(args, key):
    r = _actctl(str(CONFIG_DIR / 'urdf' / 'articulated_6axis.urdf'), *args)
    assert r.returncode == 1 and 'Traceback' not in r.stderr, r.stderr[-2000:]
    assert f': {key}: ' in r.stderr


def test_a_urdf_that_is_not_xml(tmp_path):
    bad = tmp_path / 'bad.urdf'
    bad.write_text('<robot name="x"><link name="a"></robot>')
    r = _actctl(str(bad), '--base', 'a', '--tip', 'a')
    assert r.returncode == 1 and 'not well-formed XML' in r.stderr and 'Traceback' not in r.stderr
