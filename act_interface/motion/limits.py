"""Soft limits as objects: the joint limits and the Cartesian box (the one place of the checks).

Every soft-limit check of act_interface goes through :class:`JointLimits` or
:class:`CartesianBox`: the IK's candidate selection, the planner's target and path checks, the
core's request validation and its safety monitor (measured values, with a margin).  The
objects are unit-agnostic (SI inside the core, ACT units for request validation); only the
errors they build name a unit, given at construction (the ``scale`` per joint / ``length``).

Limit recovery (shared spec section 9): after alarm 0x4 / 0x5 the arm may stand outside a
limit.  A motion from such a start keeps the limits :meth:`JointLimits.recovering_from` /
:meth:`CartesianBox.recovering_from` give: each violated bound widened to the start value, so
every existing check accepts exactly the motions on which no sample is further outside than the
start (a way back in), and refuses the others with a message naming the configured limit.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from act_interface.errors import CartesianLimitError, JointLimitError
from act_interface.geometry import FloatArray
from act_interface.units import MM_PER_M

if TYPE_CHECKING:
    from act_interface.motion.path import ArcPath, LinePath

__all__ = ['AXES', 'RECOVERY_HINT', 'CartesianBox', 'JointLimits']

AXES = 'xyz'

#: the reason a recovering motion was refused (appended to the limit error)
RECOVERY_HINT = ('further outside than where the motion starts ({start}); the arm stands '
                 'outside its soft limit (after a limit alarm): only motions that stay no '
                 'further outside on that axis are accepted, move it back inside')


def _widened(array: np.ndarray, start, tol: float) -> np.ndarray | None:
    """``array`` ([lower, upper] rows) with each bound the start lies beyond moved to the
    start, or ``None`` when the start is inside (within ``tol``)."""
    start = np.asarray(start, dtype=float)
    below = start < array[:, 0] - tol
    above = start > array[:, 1] + tol
    if not (below.any() or above.any()):
        return None
    out = array.copy()
    out[below, 0] = start[below]
    out[above, 1] = start[above]
    return out


class JointLimits:
    """Lower and upper limit of each joint.

    :param lower_upper: (n, 2) array ``[lower, upper]`` per joint.
    :param names: joint names for errors (``J1`` ...).
    :param scales: per joint, error units per unit of the values (deg per rad, mm per m).
    :param units: per joint, the name of the error unit.
    :param configured: the soft limits as set, when ``lower_upper`` is widened for a
        recovering motion (:meth:`recovering_from`); the errors name these.
    """

    __slots__ = ('array', 'lower', 'upper', 'names', 'scales', 'units', 'configured')

    def __init__(self, lower_upper: npt.ArrayLike, names: Sequence[str] | None = None,
                 scales: npt.ArrayLike | None = None, units: Sequence[str] | None = None,
                 configured: npt.ArrayLike | None = None) -> None:
        self.array = np.asarray(lower_upper, dtype=float)
        self.lower = self.array[:, 0]
        self.upper = self.array[:, 1]
        n = len(self.array)
        self.names = list(names) if names is not None else [f'J{i + 1}' for i in range(n)]
        self.scales = np.ones(n) if scales is None else np.asarray(scales, dtype=float)
        self.units = list(units) if units is not None else [''] * n
        self.configured = None if configured is None else np.asarray(configured, dtype=float)

    def with_array(self, lower_upper: npt.ArrayLike,
                   configured: npt.ArrayLike | None = None) -> JointLimits:
        """The same joints and units with other limit values (``configured``: the limits as
        set when ``lower_upper`` is widened for a recovering motion)."""
        return JointLimits(lower_upper, self.names, self.scales, self.units, configured)

    def recovering_from(self, q_start: FloatArray, tol: float = 1e-9) -> JointLimits:
        """The limits a motion starting at ``q_start`` must keep: these, with each bound the
        start lies beyond widened to the start (itself when the start is inside)."""
        widened = _widened(self.array, q_start, tol)
        if widened is None:
            return self
        return self.with_array(widened, self.array if self.configured is None
                               else self.configured)

    # ---- checks
    def violation(self, q: FloatArray) -> FloatArray:
        """How far each joint is outside its range (0 inside); ``q`` may be (n,) or (k, n)."""
        return np.maximum(self.lower - q, 0.0) + np.maximum(q - self.upper, 0.0)

    def inside(self, q: FloatArray, margin: float | FloatArray = 0.0) -> bool:
        """Every joint inside its range widened by ``margin`` (scalar or per joint)."""
        return bool(np.all((q >= self.lower - margin) & (q <= self.upper + margin)))

    def first_outside(self, q: FloatArray, margin: float | FloatArray = 0.0) -> int | None:
        """The first joint outside its range widened by ``margin``, or ``None``."""
        m = np.broadcast_to(margin, self.lower.shape)
        for i, (qi, lo, hi) in enumerate(zip(q, self.lower, self.upper)):
            if qi < lo - m[i] or qi > hi + m[i]:
                return i
        return None

    def outside(self, q: FloatArray, tol: float = 0.0) -> list[int]:
        """Every joint outside its range by more than ``tol``."""
        return [i for i, (qi, lo, hi) in enumerate(zip(q, self.lower, self.upper))
                if qi < lo - tol or qi > hi + tol]

    def rows_outside(self, joints: npt.ArrayLike, tol: float = 1e-9) -> NDArray[np.bool_]:
        """The batch check every planner uses: for joints (k, n), one bool per row, True
        where any joint is outside its range by more than ``tol``."""
        joints = np.asarray(joints, dtype=float)
        return np.any((joints < self.lower - tol) | (joints > self.upper + tol), axis=-1)

    # ---- errors
    def error(self, q: FloatArray, i: int, where: str) -> JointLimitError:
        """The error for joint ``i`` of ``q`` (in the error units); for widened limits it names
        the configured limit and the start the motion may not pass."""
        s = self.scales[i]
        if self.configured is None:
            return JointLimitError(self.names[i], q[i] * s, self.lower[i] * s,
                                   self.upper[i] * s, self.units[i], where=where)
        lower, upper = self.configured[i]
        start = self.upper[i] if q[i] > self.upper[i] else self.lower[i]
        unit = self.units[i]
        return JointLimitError(
            self.names[i], q[i] * s, lower * s, upper * s, unit,
            where=where, recovery=RECOVERY_HINT.format(start=f'{start * s:.4g} {unit}'))

    def worst_error(self, q: FloatArray, where: str) -> JointLimitError:
        """The error for the joint furthest outside its range."""
        return self.error(q, int(np.argmax(self.violation(q))), where)

    def check(self, q: FloatArray, where: object, tol: float = 1e-9) -> None:
        """Raise :class:`JointLimitError` for the first joint outside by more than ``tol``."""
        if not ((q < self.lower - tol).any() or (q > self.upper + tol).any()):
            return
        raise self.error(q, self.outside(q, tol)[0], str(where))


class CartesianBox:
    """The Cartesian soft-limit box of the control point (robot frame).

    :param lower_upper: (3, 2) array ``[lower, upper]`` per axis x, y, z.
    :param length: error units per unit of the values (mm per m).
    :param unit: the name of the error unit.
    :param configured: the box as set, when ``lower_upper`` is widened for a recovering
        motion (:meth:`recovering_from`); the errors name it.
    """

    __slots__ = ('array', 'lower', 'upper', 'length', 'unit', 'configured')

    #: sample count of the search for the first exit along a path
    EXIT_SAMPLES = 2001

    def __init__(self, lower_upper: npt.ArrayLike, length: float = MM_PER_M, unit: str = 'mm',
                 configured: npt.ArrayLike | None = None) -> None:
        self.array = np.asarray(lower_upper, dtype=float)
        self.lower = self.array[:, 0]
        self.upper = self.array[:, 1]
        self.length = length
        self.unit = unit
        self.configured = None if configured is None else np.asarray(configured, dtype=float)

    def recovering_from(self, p_start: FloatArray, tol: float = 1e-9) -> CartesianBox:
        """The box a motion whose control point starts at ``p_start`` must keep: this one,
        with each face the start lies beyond moved to the start (itself when inside)."""
        widened = _widened(self.array, p_start, tol)
        if widened is None:
            return self
        return CartesianBox(widened, self.length, self.unit,
                            self.array if self.configured is None else self.configured)

    def inside(self, p: FloatArray, margin: float = 0.0) -> bool:
        """The point inside the box widened by ``margin``."""
        return bool(np.all((p >= self.lower - margin) & (p <= self.upper + margin)))

    def first_outside(self, p: FloatArray, margin: float = 0.0) -> int | None:
        """The first axis (0, 1, 2) on which ``p`` is outside the widened box, or ``None``."""
        for k in range(3):
            if p[k] < self.lower[k] - margin or p[k] > self.upper[k] + margin:
                return k
        return None

    def outside(self, p: FloatArray, tol: float = 0.0) -> list[int]:
        """Every axis on which ``p`` is outside the box by more than ``tol``."""
        return [k for k in range(3) if p[k] < self.lower[k] - tol or p[k] > self.upper[k] + tol]

    def rows_outside(self, points: npt.ArrayLike, tol: float = 1e-9) -> NDArray[np.bool_]:
        """The batch check: for points (k, 3), one bool per row, True where the point is
        outside the box by more than ``tol`` on any axis."""
        points = np.asarray(points, dtype=float)
        return np.any((points < self.lower - tol) | (points > self.upper + tol), axis=-1)

    def error(self, p: FloatArray, k: int, where: str) -> CartesianLimitError:
        """The error for axis ``k`` of ``p`` (in the error unit); for a widened box it names
        the configured box and the start the motion may not pass."""
        L = self.length
        if self.configured is None:
            return CartesianLimitError(AXES[k], p[k] * L, self.lower[k] * L,
                                       self.upper[k] * L, self.unit, where=where)
        lower, upper = self.configured[k]
        start = self.upper[k] if p[k] > self.upper[k] else self.lower[k]
        return CartesianLimitError(
            AXES[k], p[k] * L, lower * L, upper * L, self.unit, where=where,
            recovery=RECOVERY_HINT.format(start=f'{AXES[k]} = {start * L:.4g} {self.unit}'))

    def check_point(self, p: FloatArray, where: str, tol: float = 1e-9) -> None:
        """Raise :class:`CartesianLimitError` if ``p`` is outside by more than ``tol``."""
        k = self.first_outside(p, tol)
        if k is not None:
            raise self.error(p, k, where)

    def first_exit(self, path: LinePath | ArcPath, tol: float = 1e-9) -> tuple[float, int] | None:
        """Where a Cartesian path first leaves the box: ``(u, axis)``, or ``None``.

        The exact per-axis extrema of the path decide whether it leaves; the place is the
        first of :attr:`EXIT_SAMPLES` samples outside on that axis (``u = 1`` if none is).
        """
        lo, hi = path.position_extrema()
        for k in range(3):
            if lo[k] < self.lower[k] - tol or hi[k] > self.upper[k] + tol:
                us = np.linspace(0.0, 1.0, self.EXIT_SAMPLES)
                u = next((u for u in us if not (self.lower[k] - tol <= path.position(u)[k]
                                                <= self.upper[k] + tol)), 1.0)
                return u, k
        return None

    def check_path(self, path: LinePath | ArcPath, describe: Callable[[float, FloatArray], str],
                   tol: float = 1e-9) -> None:
        """Raise :class:`CartesianLimitError` at the first exit of ``path``.

        :param describe: ``describe(u, p) -> str``, the place for the message.
        """
        hit = self.first_exit(path, tol)
        if hit is not None:
            u, k = hit
            p = path.position(u)
            raise self.error(p, k, describe(u, p))
