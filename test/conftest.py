"""Test harness of act_interface: DDS on loopback and one ROS domain per test run.

This runs before any test module is imported, so before rclpy is imported or initialised.
It refuses to run when the environment points DDS discovery at the network, and sets
ACT_INTERFACE_FORCE_LOOPBACK=1 so that every node a test starts (in-process or as a child
process) refuses network discovery too, with the same message.
"""

import os
import pathlib
import sys

import pytest

REPO = pathlib.Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from act_interface.ros import env as ros_env  # noqa: E402

try:
    DOMAIN_ID = ros_env.configure(claim_domain=True, force_loopback=True)
except ros_env.NetworkDiscoveryError as exc:  # fail loudly, before anything ROS starts
    raise pytest.UsageError(f'act_interface test harness: {exc}') from None

#: ``make test-unit`` sets this: no test of the run may start DDS.  The domain is one no DDS
#: participant can join (Fast DDS takes 0..232: "Calculated port number is too high"), here and
#: in every child process (a node, actctl), so a test that needs ROS without its ``ros`` mark
#: fails instead of starting DDS.  (An RMW that does not exist would not do: rcl exits the
#: process at ``import rclpy``.)
NO_DDS_VAR = 'ACT_INTERFACE_TEST_NO_DDS'
NO_DDS_DOMAIN = '250'
if os.environ.get(NO_DDS_VAR):
    os.environ['ROS_DOMAIN_ID'] = NO_DDS_DOMAIN


def pytest_report_header(config):
    return (f'ROS_AUTOMATIC_DISCOVERY_RANGE={os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"]} '
            f'ROS_DOMAIN_ID={os.environ["ROS_DOMAIN_ID"]}'
            + (f' (no DDS: {NO_DDS_VAR})' if os.environ.get(NO_DDS_VAR) else ''))


def pytest_collection_modifyitems(config, items):
    """Without DDS (``make test-unit``), a ``ros`` test selected anyway is skipped, saying why."""
    if not os.environ.get(NO_DDS_VAR):
        return
    for item in items:
        if item.get_closest_marker('ros') is not None:
            item.add_marker(pytest.mark.skip(reason=f'a ros test in a run without DDS '
                                                    f'({NO_DDS_VAR}): select -m "not ros"'))


@pytest.fixture(autouse=True)
def _discovery_stays_on_loopback():
    """Fail the test that changes discovery to the network, in or after the test."""
    ros_env.check_loopback()
    yield
    try:
        ros_env.check_loopback()
    except ros_env.NetworkDiscoveryError as exc:
        pytest.fail(f'the test changed DDS discovery: {exc}')


@pytest.fixture(scope='session')
def ros_domain_id():
    return DOMAIN_ID


@pytest.fixture
def fresh_arm(arm):
    """The module's ``arm`` (a ros_helpers.NodeUnderTest) reset to a known state for one test."""
    arm.reset()
    return arm

