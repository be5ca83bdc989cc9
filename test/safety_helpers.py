"""A real core's safety monitor, fed the states and contacts a test wants."""

from __future__ import annotations

import contextlib

from act_interface.core import ActCore
from act_interface.robot import load_config
from act_interface.sim import Simulation

__all__ = ['fresh_monitor']


@contextlib.contextmanager
def fresh_monitor(robot: str = 'articulated_6axis'):
    """``(core, sim, snap, monitor, raised)``: a core on its simulation after one cycle
    (``snap``), and a new SafetyMonitor of it whose alarms are appended to ``raised``."""
    cfg = load_config(robot)
    sim = Simulation(cfg)
    core = ActCore(cfg, sim, collision_check=False)
    try:
        snap = core.step()
        raised: list[int] = []
        monitor = type(core.safety)(core.robot_units, core.kin.spec,
                                    lambda code, kind, text: raised.append(code), core._lock)
        yield core, sim, snap, monitor, raised
    finally:
        sim.close()
