"""ACT values of one robot <-> SI: joints by their kind (deg | mm, or SI) and CarPos poses."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from act_interface.core.types import CarPos
from act_interface.core.validation import finite_reasons, hg_matrix_reasons
from act_interface.errors import ActValueError
from act_interface.geometry import FloatArray
from act_interface.robot import RobotConfig
from act_interface.units import Units

__all__ = ['RobotUnits']


class RobotUnits:
    """The ACT units of one robot's values.

    :ivar names: joint names for messages (``J1`` ...).
    :ivar scales: ACT units per SI unit, per joint.
    :ivar unit_names: ``deg`` / ``mm`` (or ``rad`` / ``m``) per joint.
    """

    def __init__(self, cfg: RobotConfig, units: Units) -> None:
        self.units = units
        kinds = cfg.joint_kinds
        self.joint_kinds = kinds
        self.scales = units.joint_scales(kinds)          # ACT per SI, per joint
        self.unit_names = units.joint_unit_names(kinds)
        self.names = [f'J{i + 1}' for i in range(cfg.axis_num)]

    def joints_to_si(self, values: Sequence[float] | FloatArray) -> FloatArray:
        return np.asarray(values, dtype=float) / self.scales

    def joints_from_si(self, values: Sequence[float] | FloatArray) -> list[float]:
        return [float(v) for v in np.asarray(values, dtype=float) * self.scales]

    def limits_to_act(self, limits_si: FloatArray) -> FloatArray:
        """(n, 2) joint limits in ACT units."""
        return np.asarray(limits_si) * self.scales[:, None]

    def carpos_to_si(self, carpos: CarPos, name: str, use_rotation: bool = True,
                     use_z: bool = True, use_elbow: bool = True) -> tuple[FloatArray, float]:
        """A validated CarPos as ``(4x4 in m, elbow in rad)``.

        Fields the target does not use are not validated and do not reach the result,
        whatever they hold (spec sec. 8): the rotation (``use_rotation`` False: identity),
        z (``use_z`` False: 0) and the elbow (``use_elbow`` False: 0).
        """
        hg = list(carpos.hg)
        if len(hg) == 12:
            if not use_rotation:
                hg[0:3], hg[4:7], hg[8:11] = [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]
            if not use_z:
                hg[11] = 0.0
        reasons = hg_matrix_reasons(f'{name}.car_pos', hg, check_rotation=use_rotation)
        if use_elbow:
            reasons += finite_reasons(f'{name}.elbow', [carpos.elbow])
        if reasons:
            raise ActValueError('; '.join(reasons))
        elbow = float(carpos.elbow) / self.units.angle if use_elbow else 0.0
        return self.units.hg_to_si(hg), elbow

    def carpos_from_si(self, T: FloatArray, elbow_rad: float, struct_flag: int) -> CarPos:
        return CarPos(self.units.hg_from_si(T), float(elbow_rad * self.units.angle),
                      int(struct_flag))
