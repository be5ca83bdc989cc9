"""Alarms raised during motion, through the node: a soft limit crossed (0x4, 0x5) and a fault
of the control loop (0x402, injected here, test-side).

A soft limit is crossed legitimately: a slow motion is planned and queued inside the limits,
then setSoftLimitJoint / setSoftLimitCartesian tightens the limit just ahead of the moving arm
(accepted: the arm stands inside it), and the arm runs into it.  The fault is injected by
replacing the simulation's step of the node under test (in this process) with one that
raises once.  Each ends in the defined state: the arm halted, the running goal NG, the queued
motion never run, every motion refused until clearAlarms, then (soft limits, spec sec. 9)
only a way back inside.
"""

import numpy as np
import pytest
from ros_helpers import arm_fixture, carpos, limits, wait_until

from act_interface.codes import (
    ALARM_CARTESIAN_SOFT_LIMIT,
    ALARM_JOINT_SOFT_LIMIT,
    ALARM_SIMULATION_FAULT,
    ALARMED,
    FAULT,
    MOVING,
)
from act_interface_msgs.msg import ReturnId

pytestmark = pytest.mark.ros
OK, NG, STATUS_ERR, VALUE_ERR = ReturnId.OK, ReturnId.NG, ReturnId.STATUS_ERR, \
    ReturnId.VALUE_ERR

arm = arm_fixture('articulated_6axis', '/alarms', time_scale=5.0)


def _alarm_state(node_under_test, code):
    """Alarm ``code`` listed (a FAULT), the arm halted and nothing queued."""
    node_under_test.wait_state(lambda st: st & ALARMED, f'alarm 0x{code:x}')
    alarms = node_under_test.ok('getActiveAlarm').alarms
    assert [(al.code, al.type) for al in alarms] == [(code, FAULT)], alarms
    node_under_test.wait_state(lambda st: not st & MOVING, 'halted')
    # getState answers from the core at once; the cached snapshot is the last finished
    # cycle's (a cycle that raised left the one before): wait for a cycle after the alarm.
    wait_until(lambda: code in [al.code for al in node_under_test.node.core.snapshot().alarms],
               what='a control cycle after the alarm')
    status = node_under_test.node.core.snapshot()
    assert status.queue_length == 0 and not node_under_test.node.core.executor.queue_length


def _refused_while_alarmed(node_under_test):
    for name, kw in (('movePTPJointRel', {'joint_points': [1.0] + [0.0] * 5}),
                     ('moveLinearCartesianRel', {'car_point': carpos((0, 0, -1.0))}),
                     ('goHome', {}), ('openGripper', {})):
        assert node_under_test.code(name, **kw)[0] == STATUS_ERR, name


def test_a_joint_limit_crossed_during_motion_halts_and_aborts_the_queue(fresh_arm):
    q0 = fresh_arm.joints()
    fresh_arm.ok('setSpeedJoint', spd_ratio=2)
    step = [17.0, 0, 0, 0, 0, 0]
    goal = fresh_arm.client.send_motion('movePTPJointRel', joint_points=step)
    fresh_arm.ok('movePTPJointRel', joint_points=step)              # queued behind: must never run
    wait_until(lambda: fresh_arm.joints()[0] > q0[0] + 0.5, what='J1 under way')
    lim = [[lv.lower, lv.upper] for lv in fresh_arm.ok('getSoftLimitJoint').soft_limit]
    tight = [list(p) for p in lim]
    tight[0][1] = fresh_arm.joints()[0] + 4.0          # ahead of the moving arm, inside its path
    fresh_arm.ok('setSoftLimitJoint', soft_limit=limits(tight))
    _alarm_state(fresh_arm, ALARM_JOINT_SOFT_LIMIT)
    assert fresh_arm.client.result(goal, 60.0).result.return_id.id == NG
    fresh_arm.wait_idle()
    q_halt = fresh_arm.joints()
    # crossed (the alarm comes once measured 0.5 deg beyond: the arm halts there and may
    # settle back a few micro-degrees), halted, not finished
    assert tight[0][1] + 0.4 < q_halt[0] < q0[0] + 17.0
    _refused_while_alarmed(fresh_arm)
    assert fresh_arm.code('clearAlarms')[0] == OK
    # spec sec. 9: outside the limit, further out is refused, back in is accepted
    code, comment = fresh_arm.code('movePTPJointRel', joint_points=[1.0, 0, 0, 0, 0, 0])
    assert code == VALUE_ERR and 'J1' in comment, comment
    fresh_arm.ok('movePTPJointRel', joint_points=[-3.0, 0, 0, 0, 0, 0])
    fresh_arm.wait_idle()
    assert fresh_arm.joints()[0] == pytest.approx(q_halt[0] - 3.0, abs=0.05)
    assert not fresh_arm.ok('getActiveAlarm').alarms


def test_the_box_crossed_during_a_line_halts_and_aborts_the_queue(fresh_arm):
    p0, _ = fresh_arm.pose()
    fresh_arm.ok('setSpeedCartesian', spd_ratio=2)
    goal = fresh_arm.client.send_motion('moveLinearCartesianRel', car_point=carpos((-40.0, 0, 0)))
    fresh_arm.ok('moveLinearCartesianRel', car_point=carpos((-40.0, 0, 0)))
    wait_until(lambda: fresh_arm.pose()[0][0] < p0[0] - 0.5, what='the line under way')
    box = [[lv.lower, lv.upper] for lv in (lambda r: (r.x_limit, r.y_limit, r.z_limit))(
        fresh_arm.ok('getSoftLimitCartesian'))]
    tight = [list(b) for b in box]
    tight[0][0] = fresh_arm.pose()[0][0] - 8.0
    xl, yl, zl = limits(tight)
    fresh_arm.ok('setSoftLimitCartesian', x_limit=xl, y_limit=yl, z_limit=zl)
    _alarm_state(fresh_arm, ALARM_CARTESIAN_SOFT_LIMIT)
    assert fresh_arm.client.result(goal, 60.0).result.return_id.id == NG
    fresh_arm.wait_idle()
    p_halt, _ = fresh_arm.pose()
    assert p0[0] - 40.0 < p_halt[0] < tight[0][0] - 0.5
    _refused_while_alarmed(fresh_arm)
    assert fresh_arm.code('clearAlarms')[0] == OK
    code, comment = fresh_arm.code('moveLinearCartesianRel', car_point=carpos((-2.0, 0, 0)))
    assert code == VALUE_ERR, comment
    fresh_arm.ok('moveLinearCartesianRel', car_point=carpos((5.0, 0, 0)))
    fresh_arm.wait_idle()
    assert fresh_arm.pose()[0][0] == pytest.approx(p_halt[0] + 5.0, abs=0.05)


def test_a_fault_of_the_control_loop_raises_0x402_halts_and_clears(fresh_arm):
    sim = fresh_arm.node.core.sim
    real_step = sim.step
    faults = []

    def failing_step():
        if not faults:
            faults.append(1)
            raise RuntimeError('injected by the test')
        return real_step()

    q0 = fresh_arm.joints()
    fresh_arm.ok('setSpeedJoint', spd_ratio=2)
    goal = fresh_arm.client.send_motion('movePTPJointRel', joint_points=[17.0, 0, 0, 0, 0, 0])
    fresh_arm.ok('movePTPJointRel', joint_points=[17.0, 0, 0, 0, 0, 0])
    wait_until(lambda: fresh_arm.joints()[0] > q0[0] + 0.5, what='J1 under way')
    sim.step = failing_step
    try:
        _alarm_state(fresh_arm, ALARM_SIMULATION_FAULT)
        assert 'injected by the test' in fresh_arm.ok('getActiveAlarm').alarms[0].description
        assert fresh_arm.client.result(goal, 60.0).result.return_id.id == NG
        fresh_arm.wait_idle()
        assert fresh_arm.joints()[0] < q0[0] + 17.0
        _refused_while_alarmed(fresh_arm)
        assert fresh_arm.code('clearAlarms')[0] == OK       # the cause is gone (it raised once)
    finally:
        sim.step = real_step
    q = fresh_arm.joints()
    fresh_arm.ok('setSpeedJoint', spd_ratio=50)
    fresh_arm.ok('movePTPJointAbs', joint_points=q0.tolist())
    fresh_arm.wait_idle()
    np.testing.assert_allclose(fresh_arm.joints(), q0, atol=0.01)
    assert np.max(np.abs(q - q0)) > 0.5
