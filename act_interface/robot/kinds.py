"""The per-kind table: what each robot kind does with a Cartesian target (spec section 6).

The one place for these rules; kinematics, planning and the core read them from here:

========================= ==================================== ==================== =========
kind                      kept components of a target          Cartesian operations posture
========================= ==================================== ==================== =========
Cartesian 1 axis          none                                 none (NG)            none
Cartesian 2 axes          x, y of the control point, arm frame circular             none
Cartesian 3 axes          position                             circular             none
SCARA                     position + yaw (robot frame)         linear, ptp, circ.   righty
5-axis                    position + direction of tool X       linear, ptp, circ.   all
6-axis                    full pose                            linear, ptp, circ.   all
7-axis                    full pose + elbow swivel             linear, ptp, circ.   all
========================= ==================================== ==================== =========

The 2-axis robot moves in its arm frame (J1 = X, J2 = Y): its targets ignore the base and tool
offsets, z and rotations (the start's are kept).  Components a kind does not keep are ignored
(rotation on Cartesian robots, roll about tool X on the 5-axis, roll and pitch on the SCARA),
and so are the fields it does not use, whatever they hold (spec sec. 8): the elbow on 1-6 axes,
z and rotations of 2-axis circles, rotations on 1-3 axes, struct_flag on Cartesian robots.  A
target's rotation loses its ignored components by swing-twist decomposition about the kept
axis (:meth:`KindSpec.target_rotation`, spec sec. 9).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from act_interface.errors import ActValueError
from act_interface.geometry import FloatArray, matrix_to_rpy, rot_z, swing_twist
from act_interface.units import PRISMATIC, REVOLUTE

if TYPE_CHECKING:
    from act_interface.robot.config import RobotConfig

__all__ = [
    'ABOVE', 'ALL_BITS', 'AXES_OF_KIND', 'BELOW', 'CARTESIAN_OPS', 'ELBOW_FREE', 'FLIP',
    'KEEP_NONE', 'KEEP_POSE', 'KEEP_POSITION', 'KEEP_XDIR', 'KEEP_XY', 'KEEP_YAW', 'KINDS',
    'KindSpec', 'LEFTY', 'NOFLIP', 'POSTURE_BITS', 'POSTURE_PAIRS', 'RIGHTY', 'kind_of',
    'kind_with_axes',
]

# struct_flag bits (spec section 6): one constant per bit, defined only here.
RIGHTY = 0x01
LEFTY = 0x02
ABOVE = 0x04
BELOW = 0x08
NOFLIP = 0x10
FLIP = 0x20
ELBOW_FREE = 0x40          # 7-axis: the elbow swivel is free (the nearest is kept)
ALL_BITS = RIGHTY | LEFTY | ABOVE | BELOW | NOFLIP | FLIP | ELBOW_FREE
POSTURE_BITS = RIGHTY | LEFTY | ABOVE | BELOW | NOFLIP | FLIP
#: the posture pairs: at most one bit of each may be set
POSTURE_PAIRS = ((RIGHTY, LEFTY, 'righty/lefty'), (ABOVE, BELOW, 'elbow above/below'),
                 (NOFLIP, FLIP, 'wrist no-flip/flip'))

# What a target keeps (the task space of the kind, kinematics.tasks).
KEEP_NONE = 'none'              # no Cartesian motion at all
KEEP_XY = 'xy'                  # x, y of the control point in the arm frame
KEEP_POSITION = 'position'
KEEP_YAW = 'position+yaw'       # position + yaw c = atan2(R[1,0], R[0,0]), robot frame
KEEP_XDIR = 'position+xdir'     # position + direction of the tool X axis R[:, 0]
KEEP_POSE = 'pose'              # full pose

_Z_AXIS = np.array([0.0, 0.0, 1.0])
#: a tool X axis within this (rad) of vertical has no yaw
_VERTICAL = 1e-9

#: the Cartesian operations of the ACT interface
CARTESIAN_OPS = ('linear', 'ptp', 'circular')
_ALL_OPS = frozenset(CARTESIAN_OPS)


@dataclass(frozen=True)
class KindSpec:
    """The rules of one robot kind and axis count.

    :ivar keeps: what a target keeps (``KEEP_*``).
    :ivar cartesian_ops: the Cartesian operations it has (the others answer NG).
    :ivar joint_kinds: revolute / prismatic per axis; :ivar joint_kinds_rule: that rule in words.
    :ivar arm_frame: targets are x, y in the arm frame (offsets, z and rotation ignored).
    :ivar swivel: the elbow swivel angle is part of a target (7-axis).
    :ivar posture_bits: the struct_flag bits that select a posture branch.
    """

    kind: str
    axis_num: int
    keeps: str
    cartesian_ops: frozenset
    joint_kinds: tuple
    joint_kinds_rule: str
    arm_frame: bool = False
    swivel: bool = False
    posture_bits: int = 0

    @property
    def keeps_rotation(self) -> bool:
        """Whether any rotation component of a target is kept (else rotations are ignored)."""
        return self.keeps in (KEEP_YAW, KEEP_XDIR, KEEP_POSE)

    @property
    def has_cartesian(self) -> bool:
        """Whether the robot has any Cartesian motion (and so a Cartesian soft-limit box)."""
        return bool(self.cartesian_ops)

    def supports(self, op: str) -> bool:
        """Whether the kind allows the Cartesian motion ``op`` ('linear', 'ptp', 'circular')."""
        if op not in _ALL_OPS:
            raise ActValueError(f"unknown Cartesian motion {op!r}; valid: 'linear', 'ptp', "
                                "'circular'")
        return op in self.cartesian_ops

    @property
    def uses_struct_flag(self) -> bool:
        """Whether a target's struct_flag means anything (not on Cartesian robots: ignored,
        whatever it holds)."""
        return self.kind != 'cartesian'

    def uses_elbow(self, struct_flag: int) -> bool:
        """Whether a target's elbow field is used (7-axis without bit 0x40; elsewhere it is
        ignored, whatever it holds)."""
        return self.swivel and not (int(struct_flag) & ELBOW_FREE)

    def target_rotation(self, R: npt.ArrayLike, R_ref: npt.ArrayLike,
                        relative: bool) -> FloatArray:
        """The rotation of a target without the components this kind ignores (spec sec. 9:
        by swing-twist about the kept axis, not by Euler angles, which lose the yaw at pitch
        +-90 deg and read a relative Ry(120 deg) as a yaw of 180 deg).

        :param R: the target's rotation (3x3, robot frame); for a relative target the relative
            rotation, composed in the robot frame about the control point (``R' R_ref``).
        :param R_ref: the reference (the end of the queue), 3x3.
        :returns: 3x3.  Relative: the SCARA keeps the twist of ``R`` about the robot Z axis,
            the 5-axis arm the swing of ``R`` about the reference's tool X (the twist about it
            is the roll about the tool's own X it ignores), Cartesian robots nothing, the 6-
            and 7-axis arms all of it; so an ignored component of a relative command changes
            nothing.  Absolute: the SCARA keeps the yaw ``c`` of ``R = Rz(c) Ry(b) Rx(a)``
            (spec sec. 6; at pitch +-90 deg, where the tool X is vertical and no Euler yaw
            exists, the twist of ``R`` about Z, ``matrix_to_rpy``'s yaw with roll 0), turning
            ``R_ref`` about Z to it (a rotation the arm reaches exactly); the others keep
            ``R`` (the 5-axis arm uses only its tool X, always defined).
        """
        R, R_ref = np.asarray(R, dtype=float), np.asarray(R_ref, dtype=float)
        if not self.keeps_rotation:
            return R_ref.copy()
        if self.keeps == KEEP_POSE:
            return R @ R_ref if relative else R.copy()
        if self.keeps == KEEP_XDIR:
            return swing_twist(R, R_ref[:, 0])[0] @ R_ref if relative else R.copy()
        if relative:
            return rot_z(swing_twist(R, _Z_AXIS)[1]) @ R_ref
        if math.hypot(R_ref[0, 0], R_ref[1, 0]) < _VERTICAL:
            return R.copy()          # the arm's own yaw is undefined: the IK says so
        heading_ref = math.atan2(R_ref[1, 0], R_ref[0, 0])
        return rot_z(matrix_to_rpy(R)[2] - heading_ref) @ R_ref

    def with_ignored(self, T: FloatArray, T_ref: FloatArray) -> FloatArray:
        """A copy of the target ``T`` whose ignored components are those of ``T_ref``: the
        rotation on Cartesian robots, and z on the 2-axis one (its arm frame)."""
        out = T.copy()
        if not self.keeps_rotation:
            out[:3, :3] = T_ref[:3, :3]
        if self.arm_frame:
            out[2, 3] = T_ref[2, 3]
        return out

    def elbow_target(self, struct_flag: int, elbow: float | None) -> float | None:
        """The swivel a target asks for: ``elbow`` on a 7-axis arm unless bit 0x40 frees it,
        else ``None`` (free, or no swivel on this kind)."""
        if not self.swivel or (struct_flag & ELBOW_FREE):
            return None
        return elbow

    def goal_flag(self, struct_flag: int, elbow: float | None) -> int:
        """The struct_flag an IK of a target gets: its posture bits, plus 0x40 when the
        swivel is free (7-axis without an elbow target)."""
        free = ELBOW_FREE if (self.swivel and elbow is None) else 0
        return (struct_flag & ~ELBOW_FREE) | free


_R, _P = REVOLUTE, PRISMATIC
_CARTESIAN_JOINTS = 'the axes of a Cartesian robot are prismatic'
_ARTICULATED_JOINTS = 'the axes of an articulated arm are revolute'
_TABLE = {
    ('cartesian', 1): KindSpec('cartesian', 1, KEEP_NONE, frozenset(), (_P,), _CARTESIAN_JOINTS),
    ('cartesian', 2): KindSpec('cartesian', 2, KEEP_XY, frozenset({'circular'}), (_P,) * 2,
                               _CARTESIAN_JOINTS, arm_frame=True),
    ('cartesian', 3): KindSpec('cartesian', 3, KEEP_POSITION, frozenset({'circular'}), (_P,) * 3,
                               _CARTESIAN_JOINTS),
    ('scara', 4): KindSpec('scara', 4, KEEP_YAW, _ALL_OPS, (_R, _R, _P, _R),
                           'a SCARA has joints revolute, revolute, prismatic, revolute',
                           posture_bits=RIGHTY | LEFTY),
    ('articulated', 5): KindSpec('articulated', 5, KEEP_XDIR, _ALL_OPS, (_R,) * 5,
                                 _ARTICULATED_JOINTS, posture_bits=POSTURE_BITS),
    ('articulated', 6): KindSpec('articulated', 6, KEEP_POSE, _ALL_OPS, (_R,) * 6,
                                 _ARTICULATED_JOINTS, posture_bits=POSTURE_BITS),
    ('articulated', 7): KindSpec('articulated', 7, KEEP_POSE, _ALL_OPS, (_R,) * 7,
                                 _ARTICULATED_JOINTS, swivel=True, posture_bits=POSTURE_BITS),
}

#: the axis counts of each kind, in the order of the table (the loader checks configs on them)
AXES_OF_KIND: dict[str, tuple[int, ...]] = {}
for _kind, _n in _TABLE:
    AXES_OF_KIND[_kind] = AXES_OF_KIND.get(_kind, ()) + (_n,)
KINDS = tuple(AXES_OF_KIND)


def kind_with_axes(axis_num: int) -> str | None:
    """The kind a robot of ``axis_num`` axes is (each axis count belongs to one kind: 1-3
    Cartesian, 4 SCARA, 5-7 articulated), ``None`` outside the table: what a client that
    knows only getManipInfo's axis count can tell."""
    for kind, axes in AXES_OF_KIND.items():
        if axis_num in axes:
            return kind
    return None


def kind_of(cfg_or_kind: RobotConfig | str, axis_num: int | None = None) -> KindSpec:
    """The rules of a robot: ``kind_of(cfg)`` or ``kind_of('scara', 4)``."""
    if isinstance(cfg_or_kind, str):
        kind = cfg_or_kind
        if axis_num is None:
            raise ActValueError(f'kind_of({kind!r}) needs the axis count too, e.g. '
                                f'kind_of({kind!r}, {AXES_OF_KIND.get(kind, (6,))[0]})')
    else:
        kind = cfg_or_kind.kind
        axis_num = cfg_or_kind.axis_num if axis_num is None else axis_num
    try:
        return _TABLE[(kind, int(axis_num))]
    except KeyError:
        raise ActValueError(f'no robot kind {kind!r} with {axis_num} axes; valid: '
                            + ', '.join(f'{k} {n}' for k, n in _TABLE)) from None
