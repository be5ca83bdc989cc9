"""The third-party arms through ROS: ``act_node`` started as a program with the YAML that
``actctl robot-config`` wrote (a subprocess, as a user runs it), then the conformance kit over
real DDS with the planning-time collision check on (the node's default)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest
import rclpy
from arms import ARMS, generated_yaml
from ros_helpers import START_S, WAIT_S

from act_interface.ros.client import ActClient
from act_interface.tools.conformance import Conformance, format_table

pytestmark = [pytest.mark.ros, pytest.mark.slow]
REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.mark.parametrize('arm', ARMS)
def test_act_node_runs_the_generated_yaml_and_passes_the_kit(arm, tmp_path):
    yaml_path = generated_yaml(arm, tmp_path)
    ns = f'/tp_{arm}'
    proc = subprocess.Popen([sys.executable, '-m', 'act_interface.ros.main', '--ros-args',
                             '-r', f'__ns:={ns}', '-p', f'robot:={yaml_path}',
                             '-p', 'time_scale:=5.0'], cwd=REPO, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    client = ActClient(ns, node_name='tp_client', context=ctx)
    try:
        if not client.wait_for_node(timeout=START_S):
            proc.kill()
            pytest.fail(f'act_node did not come up:\n{proc.communicate()[0][-3000:]}')
        info = client.call('getManipInfo', timeout=WAIT_S).m_info
        assert info.axis_num == {'xarm6': 6, 'iiwa': 7, 'ur5': 6}[arm]
        assert not info.is_gripper
        results = Conformance(client).run()
    finally:
        client.close()
        rclpy.try_shutdown(context=ctx)
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
            try:
                proc.wait(timeout=WAIT_S)
            except subprocess.TimeoutExpired:
                proc.kill()
    table = format_table(results)
    print(table)
    failed = [r for r in results if r.passed is False]
    assert not failed, table
    assert sum(1 for r in results if r.passed) >= 20
    assert proc.returncode == 0
