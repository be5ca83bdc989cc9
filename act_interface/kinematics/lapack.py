"""Small dense linear solves (the 6 x 6 and 7 x 7 Newton steps of the IK).

``numpy.linalg.solve`` costs about 18 us on a 6 x 6 system here, nearly all of it per-call
overhead (its error-state context and gufunc dispatch); LAPACK's ``dgesv`` through SciPy
(already a dependency) costs about 4 us, and a Newton step of the numerical IK about 25.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack

__all__ = ['SingularMatrix', 'solve']


class SingularMatrix(ArithmeticError):
    """The system has no unique solution (an exactly singular matrix)."""


def solve(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``x`` with ``A x = b`` (A square, float64).

    :raises SingularMatrix: A is singular.
    """
    _, _, x, info = lapack.dgesv(A, b)
    if info != 0:
        raise SingularMatrix(f'dgesv: info {info}')
    return x
