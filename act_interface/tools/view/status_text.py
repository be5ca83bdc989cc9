"""The status panel's text: state bits, alarms with their text, queue, speed ratios, pose and
offsets, from the node's ``status`` topic and the facts the page asked (pure functions).
"""

from __future__ import annotations

import math

import numpy as np

from act_interface.codes import FAULT, STATE_BIT_NAMES, WARNING
from act_interface.geometry import matrix_to_rpy

__all__ = ['alarm_lines', 'pose_text', 'state_line', 'status_markdown']

_ALARM_TYPES = {FAULT: 'FAULT', WARNING: 'WARNING'}


def state_line(state: int) -> str:
    """``state 0x03: **SERVO_ON · MOVING**`` (the bits set; ``idle, servo off`` when none)."""
    bits = ' · '.join(name for bit, name in STATE_BIT_NAMES if state & bit)
    return f'state 0x{state:02x}: **{bits or "idle, servo off"}**'


def alarm_lines(alarms) -> list[str]:
    """One line per alarm: code, type, description."""
    return [f'ALARM 0x{a.code:x} {_ALARM_TYPES.get(a.type, "UNKNOWN")}: {a.description}'
            for a in alarms]


def pose_text(matrix_3x4, length_unit: str) -> str:
    """``xyz (x, y, z) mm, rpy (r, p, y) deg`` of a 3x4 [R | t] (ACT units)."""
    m = np.asarray(matrix_3x4, dtype=float).reshape(3, 4)
    rpy = [math.degrees(a) for a in matrix_to_rpy(m[:, :3])]
    return (f'xyz ({m[0, 3]:.1f}, {m[1, 3]:.1f}, {m[2, 3]:.1f}) {length_unit}, '
            f'rpy ({rpy[0]:.1f}, {rpy[1]:.1f}, {rpy[2]:.1f}) deg')


def status_markdown(namespace: str, status, facts, tcp_in_tool0_m: np.ndarray | None,
                    connected: bool) -> str:
    """The whole panel (Markdown).

    :param status: the newest ``act_interface_msgs/Status`` (``None``: none yet).
    :param facts: :class:`~act_interface.tools.view.caller.ArmFacts` (or ``None``: a bag).
    :param tcp_in_tool0_m: the control point offset from TF (4x4, m), when TF has it.
    :param connected: the node answers its services.
    """
    head = f'**{namespace or "/"}**' + (f' · {facts.manip}' if facts and facts.manip else '')
    if status is None:
        return head + '  \nno status received yet (is act_node running in this namespace, ' \
                      'same ROS_DOMAIN_ID?)'
    si = status.units == 'si'
    length, angle = ('m', 'rad') if si else ('mm', 'deg')
    lines = [head, state_line(status.state)]
    lines += alarm_lines(status.alarms) or ['alarms: none']
    lines.append(f'queue {status.queue_length} waiting / depth {status.queue_depth} · '
                 f'progress {100 * status.progress:.0f} %')
    lines.append(f'speed ratio joint {status.spd_ratio_joint} % · Cartesian '
                 f'{status.spd_ratio_cartesian} %')
    joints = ', '.join(f'{v:.2f}' for v in status.joint_pos)
    lines.append(f'joints [{joints}] ({length} | {angle}) · gripper {status.gripper_ratio:.0f} %')
    lines.append(f'tcp {pose_text(status.car_pos.car_pos.data, length)}')
    if facts is not None and facts.base_offset is not None:
        lines.append(f'base offset {pose_text(facts.base_offset, length)}')
    if tcp_in_tool0_m is not None:
        scale = 1.0 if si else 1000.0
        offset = np.hstack([tcp_in_tool0_m[:3, :3], tcp_in_tool0_m[:3, 3:] * scale])
        lines.append(f'control point offset {pose_text(offset, length)} (TF tool0 -> tcp)')
    if facts is not None and facts.box_lower_upper is not None:
        lo, hi = facts.box_lower_upper
        lines.append('soft-limit box ' + ', '.join(
            f'{axis} {a:.0f} .. {b:.0f}' for axis, a, b in zip('xyz', lo, hi)) + f' {length}')
    if not connected:
        lines.append('**the node does not answer its services** (controls have no effect)')
    return '  \n'.join(lines)
