"""DDS discovery decided before rclpy starts (act_interface/ros/env.py).

The product honours a user's discovery settings; under the harness (this suite), CI, the
benchmarks and make, loopback is forced.  Network settings are only ever handed to the pure
deciding function here, as dictionaries: nothing in this file starts DDS with them.
"""

import os

import pytest

from act_interface.ros import env as ros_env

FORCED = {ros_env.FORCE_LOOPBACK_VAR: '1'}
RANGE, PEERS = 'ROS_AUTOMATIC_DISCOVERY_RANGE', 'ROS_STATIC_PEERS'


def test_the_harness_forces_loopback():
    assert os.environ[ros_env.FORCE_LOOPBACK_VAR] == '1'
    assert os.environ[RANGE] == 'LOCALHOST'


@pytest.mark.parametrize('environ, plan', [
    ({}, {RANGE: 'LOCALHOST'}),                                  # nothing set: loopback
    ({'ROS_DOMAIN_ID': '7'}, {RANGE: 'LOCALHOST'}),
    ({RANGE: 'LOCALHOST'}, {}),                                  # the user's own loopback
    ({RANGE: 'SUBNET'}, {}),                                     # honoured as set
    ({RANGE: 'SYSTEM_DEFAULT'}, {}),
    ({RANGE: 'OFF', PEERS: '192.168.10.2'}, {}),
    ({PEERS: '192.168.10.2;cell-pc.local'}, {}),
    ({'ROS_LOCALHOST_ONLY': '0'}, {}),
    ({'ROS_LOCALHOST_ONLY': '1'}, {}),
    ({ros_env.FORCE_LOOPBACK_VAR: '0', RANGE: 'SUBNET'}, {}),   # 0 = not forced
])
def test_the_product_honours_explicit_settings_and_defaults_to_loopback(environ, plan):
    assert ros_env.discovery_plan(environ) == plan


def test_an_unknown_range_is_refused_with_the_values_ros_knows():
    with pytest.raises(ros_env.NetworkDiscoveryError) as exc:
        ros_env.discovery_plan({RANGE: 'subnet'})
    assert 'OFF, LOCALHOST, SUBNET, SYSTEM_DEFAULT' in str(exc.value)


@pytest.mark.parametrize('environ, words', [
    ({RANGE: 'SUBNET'}, 'keeps DDS on loopback'),
    ({RANGE: 'SYSTEM_DEFAULT'}, 'keeps DDS on loopback'),
    ({PEERS: '10.0.0.2'}, 'static peers off this machine are not allowed'),
    ({RANGE: 'LOCALHOST', PEERS: '10.0.0.2'}, 'static peers'),
    ({'ROS_LOCALHOST_ONLY': '0'}, 'ROS_LOCALHOST_ONLY=0'),
])
def test_forced_loopback_refuses_network_settings_with_the_current_message(environ, words):
    with pytest.raises(ros_env.NetworkDiscoveryError) as exc:
        ros_env.discovery_plan({**FORCED, **environ})
    assert words in str(exc.value)
    # The same message as check_loopback, the harness's own check.
    with pytest.raises(ros_env.NetworkDiscoveryError) as same:
        ros_env.check_loopback(environ)
    assert str(exc.value) == str(same.value)


def test_forced_loopback_plan():
    assert ros_env.discovery_plan(FORCED) == {RANGE: 'LOCALHOST'}
    assert ros_env.discovery_plan({**FORCED, RANGE: 'LOCALHOST'}) == {RANGE: 'LOCALHOST'}


def test_describe_discovery():
    assert 'forced by ACT_INTERFACE_FORCE_LOOPBACK' in ros_env.describe_discovery(
        {**FORCED, RANGE: 'LOCALHOST'})
    text = ros_env.describe_discovery({RANGE: 'SUBNET', PEERS: '10.0.0.2', 'ROS_DOMAIN_ID': '5'})
    assert 'SUBNET' in text and '10.0.0.2' in text and 'domain 5' in text
    assert 'from the environment' in text
    assert 'the default' in ros_env.describe_discovery({RANGE: 'LOCALHOST'})


def test_configure_keeps_a_users_domain_unless_forced(monkeypatch):
    """On a fake environment (a plain dict): loopback applied, the user's domain kept."""
    fake = {'ROS_DOMAIN_ID': '42'}
    monkeypatch.setattr(os, 'environ', fake)
    assert ros_env.configure(claim_domain=True) == 42
    assert fake[RANGE] == 'LOCALHOST'
    fake = {'ROS_DOMAIN_ID': '42'}
    monkeypatch.setattr(os, 'environ', fake)
    dom = ros_env.configure(claim_domain=True, force_loopback=True)
    assert 1 <= dom <= 100 and fake[ros_env.FORCE_LOOPBACK_VAR] == '1'


def test_a_node_under_the_harness_with_network_discovery_fails_fast(monkeypatch, capsys):
    """act_node's main refuses before rclpy starts (rclpy.init is a trap here: never reached)."""
    import rclpy

    from act_interface.ros import main as node_main

    def trap(*_a, **_k):
        raise AssertionError('rclpy.init reached with network discovery requested')
    monkeypatch.setattr(rclpy, 'init', trap)
    monkeypatch.setenv(RANGE, 'SUBNET')
    assert node_main.main(['act_node']) == 2
    err = capsys.readouterr().err
    assert 'act_node: cannot start' in err and 'keeps DDS on loopback' in err
