"""The conformance kit against the project's own node, for all seven robots."""

import pytest
from ros_helpers import NodeUnderTest

from act_interface.robot import available_configs
from act_interface.tools.conformance import Conformance, format_table

pytestmark = pytest.mark.ros


@pytest.mark.parametrize('robot', available_configs())
def test_node_passes_the_conformance_kit(robot):
    n = NodeUnderTest(robot, '/conf', time_scale=5.0)
    try:
        results = Conformance(n.client).run()
    finally:
        n.close()
    table = format_table(results)
    print(table)
    failed = [r for r in results if r.passed is False]
    assert not failed, table
    assert sum(1 for r in results if r.passed) >= 20
