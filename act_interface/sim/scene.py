"""Objects in the simulated cell, from the node parameter ``objects``.

Format: boxes separated by ``;``, each ``NAME X Y Z SX SY SZ MASS`` with the centre and the
edge lengths in mm in the arm's base frame and the mass in kg (0 = fixed: a table, an
obstacle; > 0 = a free part the gripper can pick), e.g.
``table 400 0 280 300 500 40 0; part 360 -150 315 30 30 30 0.05``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from act_interface.errors import ActValueError
from act_interface.units import MM_PER_M

__all__ = ['BoxSpec', 'add_objects', 'parse_objects']


@dataclass(frozen=True)
class BoxSpec:
    name: str
    center_mm: tuple[float, float, float]
    size_mm: tuple[float, float, float]
    mass_kg: float


def parse_objects(text: str) -> list[BoxSpec]:
    """Parse the ``objects`` parameter; raises ActValueError naming the bad entry."""
    out = []
    for i, entry in enumerate(p.strip() for p in text.split(';')):
        if not entry:
            continue
        parts = entry.split()
        if len(parts) != 8:
            raise ActValueError(f'objects[{i}] {entry!r}: expected NAME X Y Z SX SY SZ MASS '
                                f'(mm, kg), got {len(parts)} fields')
        try:
            vals = [float(v) for v in parts[1:]]
        except ValueError:
            raise ActValueError(f'objects[{i}] {entry!r}: X Y Z SX SY SZ MASS must be numbers') \
                from None
        if not all(math.isfinite(v) for v in vals) or min(vals[3:6]) <= 0 or vals[6] < 0:
            raise ActValueError(f'objects[{i}] {entry!r}: sizes must be > 0 and the mass >= 0, '
                                f'all finite')
        out.append(BoxSpec(parts[0], tuple(vals[0:3]), tuple(vals[3:6]), vals[6]))
    return out


def add_objects(sim, specs: list[BoxSpec]) -> None:
    """Place the boxes in the simulation."""
    for b in specs:
        sim.add_box([v / MM_PER_M for v in b.size_mm], [v / MM_PER_M for v in b.center_mm],
                    mass_kg=b.mass_kg, name=b.name)
