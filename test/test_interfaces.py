"""The interface package act_interface_msgs against the contract (spec sections 3 and 4).

The expected fields below are transcribed from the contract by hand, independently of the
.srv files, so a wrong or missing field in msg_defs/ fails here.
"""

import random

import pytest

from act_interface import errors
from act_interface.ros.operations import OPERATIONS, action_class, srv_class

rclpy_serialization = pytest.importorskip('rclpy.serialization')
from act_interface_msgs import msg as M  # noqa: E402

RID = {'return_id': 'act_interface_msgs/ReturnId'}
CPE = 'act_interface_msgs/CarPosWithElbow'
LIM = 'act_interface_msgs/LimitValue'
DSEQ = 'sequence<double>'

# idl name -> (request fields, response fields other than return_id)
CONTRACT = {
    'clearAlarms': ({}, {}),
    'getActiveAlarm': ({}, {'alarms': 'sequence<act_interface_msgs/Alarm>'}),
    'getFeedbackPosJoint': ({}, {'pos': DSEQ}),
    'getManipInfo': ({}, {'m_info': 'act_interface_msgs/ManipInfo'}),
    'getSoftLimitJoint': ({}, {'soft_limit': f'sequence<{LIM}>'}),
    'getState': ({}, {'state': 'uint32'}),
    'servoOFF': ({}, {}),
    'servoON': ({}, {}),
    'setSoftLimitJoint': ({'soft_limit': f'sequence<{LIM}>'}, {}),
    'closeGripper': ({}, {}),
    'getBaseOffset': ({}, {'offset': 'act_interface_msgs/HgMatrix'}),
    'getFeedbackPosCartesian': ({}, {'pos': CPE}),
    'getMaxSpeedCartesian': ({}, {'speed': 'act_interface_msgs/CartesianSpeed'}),
    'getMaxSpeedJoint': ({}, {'speed': DSEQ}),
    'getMinAccelTimeCartesian': ({}, {'acl_time': 'double'}),
    'getMinAccelTimeJoint': ({}, {'acl_time': 'double'}),
    'getSoftLimitCartesian': ({}, {'x_limit': LIM, 'y_limit': LIM, 'z_limit': LIM}),
    'moveGripper': ({'angle_ratio': 'uint32'}, {}),
    'moveLinearCartesianAbs': ({'car_point': CPE}, {}),
    'moveLinearCartesianRel': ({'car_point': CPE}, {}),
    'movePTPCartesianAbs': ({'car_point': CPE}, {}),
    'movePTPCartesianRel': ({'car_point': CPE}, {}),
    'movePTPJointAbs': ({'joint_points': DSEQ}, {}),
    'movePTPJointRel': ({'joint_points': DSEQ}, {}),
    'openGripper': ({}, {}),
    'pause': ({}, {}),
    'resume': ({}, {}),
    'stop': ({}, {}),
    'setAccelTimeCartesian': ({'acl_time': 'double'}, {}),
    'setAccelTimeJoint': ({'acl_time': 'double'}, {}),
    'setBaseOffset': ({'offset': 'act_interface_msgs/HgMatrix'}, {}),
    'setControlPointOffset': ({'offset': 'act_interface_msgs/HgMatrix'}, {}),
    'setMaxSpeedCartesian': ({'speed': 'act_interface_msgs/CartesianSpeed'}, {}),
    'setMaxSpeedJoint': ({'speed': DSEQ}, {}),
    'setMinAccelTimeCartesian': ({'acl_time': 'double'}, {}),
    'setMinAccelTimeJoint': ({'acl_time': 'double'}, {}),
    'setSoftLimitCartesian': ({'x_limit': LIM, 'y_limit': LIM, 'z_limit': LIM}, {}),
    'setSpeedCartesian': ({'spd_ratio': 'uint32'}, {}),
    'setSpeedJoint': ({'spd_ratio': 'uint32'}, {}),
    'moveCircularCartesianAbs': ({'car_point_r': CPE, 'car_point_t': CPE}, {}),
    'moveCircularCartesianRel': ({'car_point_r': CPE, 'car_point_t': CPE}, {}),
    'setHome': ({'joint_point': DSEQ}, {}),
    'getHome': ({}, {'joint_point': DSEQ}),
    'goHome': ({}, {}),
}

MOTIONS = {'moveLinearCartesianAbs', 'moveLinearCartesianRel', 'movePTPCartesianAbs',
           'movePTPCartesianRel', 'movePTPJointAbs', 'movePTPJointRel',
           'moveCircularCartesianAbs', 'moveCircularCartesianRel', 'goHome', 'moveGripper',
           'openGripper', 'closeGripper'}

TYPES = {
    M.ReturnId: {'id': 'int32', 'comment': 'string'},
    M.HgMatrix: {'data': 'double[12]'},
    M.CarPosWithElbow: {'car_pos': 'act_interface_msgs/HgMatrix', 'elbow': 'double',
                        'struct_flag': 'uint32'},
    M.CartesianSpeed: {'translation': 'double', 'rotation': 'double'},
    M.LimitValue: {'upper': 'double', 'lower': 'double'},
    M.Alarm: {'code': 'uint32', 'type': 'uint8', 'description': 'string'},
    M.ManipInfo: {'manufactur': 'string', 'type': 'string', 'axis_num': 'uint32',
                  'cmd_cycle': 'uint32', 'is_gripper': 'boolean'},
}


def test_registry_matches_contract():
    assert len(OPERATIONS) == 44
    assert {op.idl for op in OPERATIONS} == set(CONTRACT)
    assert {op.idl for op in OPERATIONS if op.motion} == MOTIONS
    assert len({op.service for op in OPERATIONS}) == 44
    for op in OPERATIONS:
        # Type names keep the IDL spelling in PascalCase.
        assert op.type_name[0].isupper() and op.type_name[1:] == op.idl[1:]


@pytest.mark.parametrize('msg_type', list(TYPES), ids=lambda t: t.__name__)
def test_type_fields(msg_type):
    assert msg_type.get_fields_and_field_types() == TYPES[msg_type]


def test_constants():
    assert (M.ReturnId.OK, M.ReturnId.NG, M.ReturnId.STATUS_ERR, M.ReturnId.VALUE_ERR,
            M.ReturnId.NOT_SV_ON_ERR, M.ReturnId.FULL_MOTION_QUEUE_ERR,
            M.ReturnId.NOT_IMPLEMENTED) == (0, -1, -2, -3, -4, -5, -6)
    assert (errors.OK, errors.NG, errors.STATUS_ERR, errors.VALUE_ERR, errors.NOT_SV_ON_ERR,
            errors.FULL_MOTION_QUEUE_ERR, errors.NOT_IMPLEMENTED) == (0, -1, -2, -3, -4, -5, -6)
    assert (M.Alarm.FAULT, M.Alarm.WARNING, M.Alarm.UNKNOWN) == (0, 1, 2)
    assert (M.Alarm.EMERGENCY_STOP, M.Alarm.OVERLOAD, M.Alarm.OVERSPEED,
            M.Alarm.JOINT_SOFT_LIMIT, M.Alarm.CARTESIAN_SOFT_LIMIT) == (1, 2, 3, 4, 5)
    assert min(M.Alarm.TRACKING_ERROR, M.Alarm.COLLISION) >= 0x400
    assert (M.Status.SERVO_ON, M.Status.MOVING, M.Status.ALARM, M.Status.BUFFER_FULL,
            M.Status.PAUSED) == (0x01, 0x02, 0x04, 0x08, 0x10)


def _random_value(type_str, rng):
    """A non-default value for a field type string of get_fields_and_field_types()."""
    if type_str.startswith('sequence<'):
        inner = type_str[len('sequence<'):-1]
        return [_random_value(inner, rng) for _ in range(rng.randint(1, 7))]
    if type_str.endswith(']'):
        base, n = type_str[:-1].split('[')
        return [_random_value(base, rng) for _ in range(int(n))]
    if type_str == 'double':
        return rng.uniform(-1e4, 1e4)
    if type_str == 'uint32':
        return rng.randint(1, 2**32 - 1)
    if type_str == 'int32':
        return rng.randint(-2**31, 2**31 - 1)
    if type_str == 'uint8':
        return rng.randint(1, 255)
    if type_str == 'boolean':
        return True
    if type_str == 'string':
        return ''.join(rng.choice('abcxyz ÄÖü日本') for _ in range(rng.randint(1, 40)))
    pkg, name = type_str.split('/')
    cls = getattr(M, name)
    return _fill(cls(), rng)


def _fill(msg, rng):
    for field, type_str in msg.get_fields_and_field_types().items():
        setattr(msg, field, _random_value(type_str, rng))
    return msg


def _roundtrip(msg):
    data = rclpy_serialization.serialize_message(msg)
    back = rclpy_serialization.deserialize_message(data, type(msg))
    assert back == msg


@pytest.mark.parametrize('op', OPERATIONS, ids=lambda op: op.idl)
def test_service_type(op):
    cls = srv_class(op)
    req_expected, res_expected = CONTRACT[op.idl]
    assert cls.Request.get_fields_and_field_types() == req_expected
    assert cls.Response.get_fields_and_field_types() == {**RID, **res_expected}
    rng = random.Random(op.idl)
    for _ in range(3):
        _roundtrip(_fill(cls.Request(), rng))
        _roundtrip(_fill(cls.Response(), rng))


@pytest.mark.parametrize('op', [op for op in OPERATIONS if op.motion], ids=lambda op: op.idl)
def test_action_type(op):
    cls = action_class(op)
    req_expected, _ = CONTRACT[op.idl]
    assert cls.Goal.get_fields_and_field_types() == req_expected
    assert cls.Result.get_fields_and_field_types() == RID
    assert cls.Feedback.get_fields_and_field_types() == {
        'progress': 'double', 'joint_pos': DSEQ, 'car_pos': CPE}
    rng = random.Random(op.idl + 'action')
    for part in (cls.Goal, cls.Result, cls.Feedback):
        _roundtrip(_fill(part(), rng))


def test_status_and_command_log_roundtrip():
    rng = random.Random(7)
    for cls in (M.Status, M.CommandLog):
        for _ in range(3):
            msg = cls()
            for field, type_str in msg.get_fields_and_field_types().items():
                if type_str.startswith(('std_msgs/', 'builtin_interfaces/')):
                    continue
                if type_str == 'sequence<uint8>':
                    setattr(msg, field,
                            bytes(rng.randrange(256) for _ in range(rng.randint(0, 50))))
                    continue
                setattr(msg, field, _random_value(type_str, rng))
            _roundtrip(msg)
