"""Pure validation of ACT request values: each function returns every failing reason.

Like the joint_trajectory_controller's ``validate_trajectory_msg``, these functions do not
raise; they return a list of human-readable reasons (empty = valid), so tests can assert on
each reason and the core can answer with all of them at once (``errors.ActValueError``).
Values are in ACT units (the caller's :class:`~act_interface.units.Units`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from act_interface.geometry import FloatArray, orthonormal_error
from act_interface.motion import JointLimits

ORTHONORMAL_TOL = 1e-6
RATIO_MAX = 100

__all__ = ['finite_reasons', 'hg_matrix_reasons', 'joint_vector_reasons', 'limit_reasons',
           'positive_reasons', 'ratio_reasons']


def finite_reasons(name: str, values: Any) -> list[str]:
    """Reasons for NaN or infinite entries of ``values``."""
    out = []
    for i, v in enumerate(np.atleast_1d(np.asarray(values, dtype=float))):
        if not math.isfinite(v):
            out.append(f'{name}[{i}] is {v} (every value must be a finite number)')
    return out


def joint_vector_reasons(name: str, values: Any, joint_names: Sequence[str],
                         unit_names: Sequence[str], limits: FloatArray | None = None,
                         relative_to: FloatArray | None = None) -> list[str]:
    """Check a joint vector: length, finiteness and, when ``limits`` is given, soft limits.

    :param values: the joint values in ACT units.
    :param joint_names: one name per arm axis (``J1`` ...); its length is the expected length.
    :param unit_names: unit name per axis (``deg`` / ``mm``) for the messages.
    :param limits: ``(n, 2)`` lower/upper soft limits in ACT units, or ``None``.
    :param relative_to: for a relative command, the reference the values add to.
    """
    n = len(joint_names)
    vals = list(values)
    if len(vals) != n:
        return [f'{name} has {len(vals)} values; this robot has {n} axes '
                f'({", ".join(joint_names)}), one value each']
    out = finite_reasons(name, vals)
    if out or limits is None:
        return out
    target = np.asarray(vals, dtype=float)
    if relative_to is not None:
        target = target + np.asarray(relative_to, dtype=float)
    lim = JointLimits(limits)
    for i in lim.outside(target, tol=1e-9):
        v, lo, hi = target[i], lim.lower[i], lim.upper[i]
        side = 'above' if v > hi else 'below'
        bound = hi if v > hi else lo
        out.append(f'joint {joint_names[i]} target {v:.6g} {unit_names[i]} is {side} its soft '
                   f'limit {bound:.6g} {unit_names[i]} (allowed {lo:.6g} .. {hi:.6g})')
    return out


def hg_matrix_reasons(name: str, data: Any, check_rotation: bool = True) -> list[str]:
    """Check an HgMatrix: 12 finite values and an orthonormal, right-handed rotation part."""
    vals = list(data)
    if len(vals) != 12:
        return [f'{name} has {len(vals)} values; an HgMatrix has 12 (3 rows of r r r t)']
    out = finite_reasons(name, vals)
    if out or not check_rotation:
        return out
    R = np.asarray(vals, dtype=float).reshape(3, 4)[:, :3]
    err = orthonormal_error(R)
    if err > ORTHONORMAL_TOL:
        out.append(f'{name}: the rotation part is not orthonormal (deviation {err:.3g} > '
                   f'{ORTHONORMAL_TOL:g}); give a proper rotation matrix (R^T R = I, det R = +1)')
    return out


def ratio_reasons(name: str, ratio: Any) -> list[str]:
    """A speed or gripper ratio in integer percent 0..100."""
    if ratio < 0 or ratio > RATIO_MAX:
        return [f'{name} = {ratio} % is outside 0 .. {RATIO_MAX} %']
    return []


def positive_reasons(name: str, value: Any, unit: str, lower: float | None = None,
                     upper: float | None = None) -> list[str]:
    """A positive finite scalar, optionally within ``[lower, upper]``."""
    out = finite_reasons(name, [value])
    if out:
        return out
    if value <= 0:
        return [f'{name} = {value:g} {unit} must be greater than 0']
    if lower is not None and value < lower - 1e-12:
        out.append(f'{name} = {value:g} {unit} is below the minimum {lower:g} {unit}')
    if upper is not None and value > upper + 1e-12:
        out.append(f'{name} = {value:g} {unit} is above the maximum {upper:g} {unit}')
    return out


def limit_reasons(name: str, lower: Any, upper: Any, hard_lower: float | None = None,
                  hard_upper: float | None = None, unit: str = '') -> list[str]:
    """A soft limit pair: finite, lower < upper, inside the hard range when given."""
    out = finite_reasons(name, [lower, upper])
    if out:
        return out
    if not lower < upper:
        out.append(f'{name}: lower {lower:.6g} {unit} must be below upper {upper:.6g} {unit}')
    if hard_lower is not None and lower < hard_lower - 1e-9:
        out.append(f'{name}: lower {lower:.6g} {unit} is below the mechanical limit '
                   f'{hard_lower:.6g} {unit}')
    if hard_upper is not None and upper > hard_upper + 1e-9:
        out.append(f'{name}: upper {upper:.6g} {unit} is above the mechanical limit '
                   f'{hard_upper:.6g} {unit}')
    return out
