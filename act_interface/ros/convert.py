"""Conversion between act_interface_msgs messages and the core's plain values.

Generic over the interface types: each field is converted by its type string
(``get_fields_and_field_types``), so the 44 services and 12 actions need no hand-written code.
"""

from __future__ import annotations

import math

from act_interface.core import CarPos, CartSpeed, Limit
from act_interface_msgs import msg as M

__all__ = ['carpos_msg', 'fill_response', 'message_to_text', 'request_to_args', 'return_id']

_TO_PLAIN = {
    'act_interface_msgs/HgMatrix': lambda m: [float(v) for v in m.data],
    'act_interface_msgs/CarPosWithElbow': lambda m: CarPos(
        [float(v) for v in m.car_pos.data], float(m.elbow), int(m.struct_flag)),
    'act_interface_msgs/LimitValue': lambda m: Limit(float(m.upper), float(m.lower)),
    'act_interface_msgs/CartesianSpeed': lambda m: CartSpeed(float(m.translation),
                                                             float(m.rotation)),
}


def _hg(values) -> M.HgMatrix:
    return M.HgMatrix(data=[float(v) for v in values])


def carpos_msg(carpos: CarPos) -> M.CarPosWithElbow:
    """The message of a core ``CarPos`` (pose, elbow, struct_flag)."""
    return M.CarPosWithElbow(car_pos=_hg(carpos.hg), elbow=float(carpos.elbow),
                             struct_flag=int(carpos.struct_flag))


_TO_MSG = {
    'act_interface_msgs/HgMatrix': _hg,
    'act_interface_msgs/CarPosWithElbow': carpos_msg,
    'act_interface_msgs/LimitValue': lambda v: M.LimitValue(upper=float(v.upper),
                                                            lower=float(v.lower)),
    'act_interface_msgs/CartesianSpeed': lambda v: M.CartesianSpeed(
        translation=float(v.translation), rotation=float(v.rotation)),
    'act_interface_msgs/Alarm': lambda a: M.Alarm(code=int(a.code), type=int(a.type),
                                                  description=str(a.description)),
    'act_interface_msgs/ManipInfo': lambda i: M.ManipInfo(
        manufactur=i.manufactur, type=i.type, axis_num=int(i.axis_num),
        cmd_cycle=int(i.cmd_cycle), is_gripper=bool(i.is_gripper)),
}


def _plain(type_str: str, value):
    if type_str.startswith('sequence<'):
        inner = type_str[len('sequence<'):-1]
        return [_plain(inner, v) for v in value]
    if type_str in _TO_PLAIN:
        return _TO_PLAIN[type_str](value)
    if type_str in ('double', 'float'):
        return float(value)
    if type_str.startswith(('uint', 'int')):
        return int(value)
    return value


def request_to_args(request) -> dict:
    """Keyword arguments for ``ActCore.call`` from a service request or action goal."""
    return {name: _plain(t, getattr(request, name))
            for name, t in request.get_fields_and_field_types().items()}


def _msg_value(type_str: str, value):
    if type_str.startswith('sequence<'):
        inner = type_str[len('sequence<'):-1]
        return [_msg_value(inner, v) for v in value]
    if type_str in _TO_MSG:
        return _TO_MSG[type_str](value)
    if type_str in ('double', 'float'):
        v = float(value)
        return v if math.isfinite(v) else 0.0
    if type_str.startswith(('uint', 'int')):
        return int(value)
    return value


def fill_response(response, values: dict) -> None:
    """Set the response's out-values from ``Answer.values`` (unknown keys are ignored)."""
    types = response.get_fields_and_field_types()
    for name, value in values.items():
        if name in types:
            setattr(response, name, _msg_value(types[name], value))


def return_id(code: int, comment: str) -> M.ReturnId:
    return M.ReturnId(id=int(code), comment=str(comment))


def message_to_text(msg, _depth: int = 0) -> str:
    """A readable one-line (YAML flow style) rendering of a message, for the command log."""
    if _depth > 8:
        return '...'
    if hasattr(msg, 'get_fields_and_field_types'):
        parts = [f'{name}: {message_to_text(getattr(msg, name), _depth + 1)}'
                 for name in msg.get_fields_and_field_types()]
        return '{' + ', '.join(parts) + '}'
    if isinstance(msg, str):
        return repr(msg)
    if isinstance(msg, float):
        return f'{msg:.9g}'
    if isinstance(msg, (list, tuple)) or hasattr(msg, 'tolist'):
        seq = msg.tolist() if hasattr(msg, 'tolist') else msg
        return '[' + ', '.join(message_to_text(v, _depth + 1) for v in seq) + ']'
    return str(msg)
