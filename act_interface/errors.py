"""Exceptions of the ACT core and their mapping to ``ReturnId`` codes (the one place).

Every error the core raises is an :class:`ActError`.  Subclasses carry the data a caller
needs (which joint, which value, which limit) and a message that names the valid
alternatives, so the node can answer with a comment a person can act on.
"""

from __future__ import annotations

import math

__all__ = ['CODE_NAMES', 'FULL_MOTION_QUEUE_ERR', 'NG', 'NOT_IMPLEMENTED', 'NOT_SV_ON_ERR', 'OK',
           'STATUS_ERR', 'VALUE_ERR', 'ActError', 'ActValueError', 'CartesianLimitError',
           'CollisionError', 'ConfigError', 'JointLimitError', 'NotServoOnError',
           'NotSupportedError',
           'QueueFullError', 'SingularityError', 'StatusError', 'TrajectoryError',
           'UnreachableError', 'to_return_id']

# ReturnId codes (the values of act_interface_msgs/msg/ReturnId; the tests check they agree).
OK = 0
NG = -1
STATUS_ERR = -2
VALUE_ERR = -3
NOT_SV_ON_ERR = -4
FULL_MOTION_QUEUE_ERR = -5
NOT_IMPLEMENTED = -6

CODE_NAMES = {
    OK: 'OK', NG: 'NG', STATUS_ERR: 'STATUS_ERR', VALUE_ERR: 'VALUE_ERR',
    NOT_SV_ON_ERR: 'NOT_SV_ON_ERR', FULL_MOTION_QUEUE_ERR: 'FULL_MOTION_QUEUE_ERR',
    NOT_IMPLEMENTED: 'NOT_IMPLEMENTED',
}


class ActError(Exception):
    """Root of every error of the ACT core.

    :ivar code: the ``ReturnId`` code this error answers with.
    """

    code = NG

    def __init__(self, message: str):
        super().__init__(message)
        self.message = message


class ConfigError(ActError):
    """A robot configuration file is invalid.

    :ivar key: dotted path of the offending key (``joints[2].max_speed``).
    :ivar value: the offending value (``None`` when the key is missing).
    """

    def __init__(self, source: str, key: str, value, reason: str):
        super().__init__(f'{source}: {key}: {reason} (got {value!r})')
        self.source = source
        self.key = key
        self.value = value


class NotSupportedError(ActError):
    """The operation does not exist for this robot kind (the spec answers NG)."""

    code = NG


class ActValueError(ActError):
    """An argument is malformed or out of range."""

    code = VALUE_ERR


class JointLimitError(ActValueError):
    """A joint value is outside its (soft) limit.

    Values are in ACT units of that joint (deg or mm) so the message reads naturally.
    """

    def __init__(self, joint: str, value: float, lower: float, upper: float, unit: str,
                 where: str = 'target', recovery: str = ''):
        side = 'above its soft limit' if value > upper else 'below its soft limit'
        bound = upper if value > upper else lower
        super().__init__(
            f'joint {joint} {where} {value:.4g} {unit} is {side} {bound:.4g} {unit} '
            f'(allowed {lower:.4g} .. {upper:.4g} {unit})' + (f', {recovery}' if recovery else ''))
        self.joint = joint
        self.value = value
        self.lower = lower
        self.upper = upper
        self.unit = unit


class CartesianLimitError(ActValueError):
    """The control point leaves the Cartesian soft limit box (values in mm)."""

    def __init__(self, axis: str, value: float, lower: float, upper: float, unit: str = 'mm',
                 where: str = 'target', recovery: str = ''):
        super().__init__(
            f'{where}: control point {axis} = {value:.4g} {unit} is outside the Cartesian soft '
            f'limit {lower:.4g} .. {upper:.4g} {unit} '
            + (f'and {recovery}' if recovery else '(see setSoftLimitCartesian)'))
        self.axis = axis
        self.value = value
        self.lower = lower
        self.upper = upper


class UnreachableError(ActValueError):
    """No joint configuration reaches the pose (in the requested posture branch).

    :ivar position_miss_m: distance by which the best solution misses the position.
    :ivar rotation_miss_rad: angle by which it misses the kept orientation.
    :ivar where: fraction of the path (0..1) where it failed, ``None`` for a single pose.
    """

    def __init__(self, message: str, position_miss_m: float = math.nan,
                 rotation_miss_rad: float = math.nan, where: float | None = None):
        super().__init__(message)
        self.position_miss_m = position_miss_m
        self.rotation_miss_rad = rotation_miss_rad
        self.where = where


class SingularityError(ActValueError):
    """The path passes through (or too near) a kinematic singularity."""


class CollisionError(ActValueError):
    """A planned motion collides (self, floor or a fixed object of the cell).

    :ivar kind: ``'self'``, ``'floor'`` or ``'object'``. :ivar link_a: the arm link.
    :ivar link_b: the other link, ``'floor'`` or the object's name.
    :ivar distance_m: signed distance there (negative: penetration).
    :ivar fraction: where on the path (0..1). :ivar q: the joints there (SI).
    """

    def __init__(self, message: str, kind: str, link_a: str, link_b: str, distance_m: float,
                 fraction: float, q):
        super().__init__(message)
        self.kind = kind
        self.link_a = link_a
        self.link_b = link_b
        self.distance_m = distance_m
        self.fraction = fraction
        self.q = q


class StatusError(ActError):
    """The robot's state does not allow the operation (alarm, speed ratio 0, ...)."""

    code = STATUS_ERR


class NotServoOnError(ActError):
    """A motion was requested while the servos are off."""

    code = NOT_SV_ON_ERR


class QueueFullError(ActError):
    """The motion queue is full."""

    code = FULL_MOTION_QUEUE_ERR


class TrajectoryError(ActError):
    """The trajectory generator (Ruckig) failed for the given limits."""

    code = VALUE_ERR


def to_return_id(exc: BaseException) -> tuple[int, str]:
    """Map any exception to a ``(code, comment)`` pair.

    :param exc: an :class:`ActError` (its own code) or anything else (an internal error:
        NG with the exception named, so that nothing a caller sends can crash the node).
    :returns: the ``ReturnId`` code and the comment.
    """
    if isinstance(exc, ActError):
        return exc.code, exc.message
    return NG, f'internal error: {type(exc).__name__}: {exc}'
