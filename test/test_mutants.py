"""Mutation tests of the conformance kit: a node that drops one effect fails the kit.

Each mutant (test/mutants.py) keeps the real node's answers (bad input and wrong states
refused as before, OK otherwise) and drops one effect (stop, pause, resume, goHome, setHome,
the gripper operations, the speed ratios, max speeds, accel times, soft limits, offsets) or
breaks one rule (a unit, an ignored-field rule, the relative-rotation rule).  The whole kit
runs against it; the checks that observe that effect must fail.  A kit that passed one of
them would be a kit that cannot tell a working node from a broken one.
"""

import pytest
from mutants import MUTANTS
from ros_helpers import NodeUnderTest

from act_interface.tools.conformance import Conformance, format_table

pytestmark = [pytest.mark.ros, pytest.mark.slow]


@pytest.mark.parametrize('mutant', MUTANTS, ids=[m.name for m in MUTANTS])
def test_the_kit_fails_a_node_that_drops_an_effect(mutant):
    n = NodeUnderTest(mutant.robot, f'/mut_{mutant.name}', time_scale=10.0)
    try:
        mutant.apply(n.node.core)
        results = Conformance(n.client, settle_timeout=20.0).run()
    finally:
        n.close()
    table = format_table(results)
    print(f'mutant {mutant.name} ({mutant.what}) on {mutant.robot}:\n{table}')
    failed = {r.id for r in results if r.passed is False}
    assert failed, f'the kit passed the mutant {mutant.name}:\n{table}'
    missed = [c for c in mutant.must_fail if c not in failed]
    assert not missed, f'mutant {mutant.name}: the checks {missed} passed:\n{table}'


def test_there_are_enough_mutants_of_every_listed_kind():
    names = {m.name for m in MUTANTS}
    wanted = {'stop', 'pause', 'resume', 'goHome', 'setHome', 'closeGripper', 'openGripper',
              'moveGripper', 'setSpeedJoint', 'setSpeedCartesian', 'setMaxSpeedJoint',
              'setMaxSpeedCartesian', 'setSoftLimitJoint', 'setSoftLimitCartesian',
              'setBaseOffset', 'cm', 'via'}
    assert wanted <= names and len(MUTANTS) >= 12
