"""The physics world of one simulated arm: its own PyBullet client, the floor, the solver and
the simulated clock.

Every PyBullet call of the subpackage passes the client id of its world, so several arms in
one process never share a world.
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np
import pybullet as pb

from act_interface import errors

__all__ = ['CONTACT_SLOP_M', 'FLOOR', 'SOLVER_ITERATIONS', 'OwnsWorld', 'World', 'pose_matrix']

#: name of the floor in contact reports (no box may take it).
FLOOR = 'floor'
#: iterations of Bullet's constraint solver per step in free motion (it converges and exits
#: early; the contact cap is :data:`act_interface.sim.contacts.CONTACT_SOLVER_ITERATIONS`).
SOLVER_ITERATIONS = 500
#: penetration Bullet leaves uncorrected at a resting contact, m (its default 1e-5).
CONTACT_SLOP_M = 1e-6


class World:
    """A connected physics client with gravity, the floor and one step per command cycle.

    :param dt: physics step = command cycle, s.
    :param gui: open the PyBullet GUI (one per process) instead of a DIRECT client.
    :param realtime: :meth:`step` sleeps so that simulated time keeps wall-clock pace.
    """

    def __init__(self, dt: float, gui: bool = False, realtime: bool = False):
        self.dt = dt
        self.gui = gui
        self.realtime = realtime
        if gui and sys.platform.startswith('linux') and not os.environ.get('DISPLAY'):
            # PyBullet's GUI would call exit() on "cannot connect to X server": refuse first.
            raise errors.ActError('the PyBullet GUI needs an X display (DISPLAY is not set); '
                                  'run with gui:=false for the DIRECT (headless) simulation')
        self.client = pb.connect(pb.GUI if gui else pb.DIRECT)
        if self.client < 0:
            raise errors.ActError('PyBullet could not open a '
                                  + ('GUI (only one per process; is there a display?)'
                                     if gui else 'DIRECT physics client'))
        self.connected = True
        self.floor = -1
        self.steps = 0
        self._solver_iterations = SOLVER_ITERATIONS
        self._t_wall0 = None

    def build(self) -> None:
        """Empty the world, set gravity, the time step and the solver, add the floor."""
        pc = self.client
        pb.resetSimulation(physicsClientId=pc)
        pb.setGravity(0.0, 0.0, -9.81, physicsClientId=pc)
        pb.setTimeStep(self.dt, physicsClientId=pc)
        # One physics step per command cycle (no substeps).  PyBullet's default solver (50
        # iterations, early exit at residual 1e-7) does not converge on the motor rows of a
        # stretched arm and left 0.01 deg at standstill (5-axis); converging (it usually
        # exits early) keeps every config below 1e-5 deg, at ~2x the step cost (bench_sim).
        pb.setPhysicsEngineParameter(numSubSteps=0, deterministicOverlappingPairs=1,
                                     numSolverIterations=SOLVER_ITERATIONS,
                                     solverResidualThreshold=1e-12,
                                     contactSlop=CONTACT_SLOP_M, physicsClientId=pc)
        self._solver_iterations = SOLVER_ITERATIONS
        if self.gui:
            pb.configureDebugVisualizer(pb.COV_ENABLE_GUI, 0, physicsClientId=pc)
        # Floor: an infinite static plane through z = 0, normal +z.
        plane = pb.createCollisionShape(pb.GEOM_PLANE, planeNormal=[0, 0, 1], physicsClientId=pc)
        vis = -1
        if self.gui:
            vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=[2, 2, 0.0005],
                                       rgbaColor=[0.8, 0.8, 0.8, 1], physicsClientId=pc)
        self.floor = pb.createMultiBody(0.0, plane, vis, [0, 0, 0], physicsClientId=pc)

    def place_camera(self) -> None:
        """Point the GUI camera at the arm (no-op without GUI)."""
        if self.gui:
            pb.resetDebugVisualizerCamera(1.6, 45.0, -25.0, [0.0, 0.0, 0.35],
                                          physicsClientId=self.client)

    def set_solver_iterations(self, iterations: int) -> None:
        """Cap of the constraint solver's iterations (set only when it changes)."""
        if iterations != self._solver_iterations:
            self._solver_iterations = iterations
            pb.setPhysicsEngineParameter(numSolverIterations=iterations,
                                         physicsClientId=self.client)

    # ------------------------------------------------------------------ clock

    @property
    def time(self) -> float:
        """Simulated time since the last :meth:`restart_clock`, s."""
        return self.steps * self.dt

    def restart_clock(self) -> None:
        self.steps = 0
        self._t_wall0 = None

    def step(self) -> None:
        """One physics step (with ``realtime``: sleeps first to keep wall-clock pace)."""
        if self.realtime:
            self._keep_pace()
        pb.stepSimulation(physicsClientId=self.client)
        self.steps += 1

    def _keep_pace(self) -> None:
        now = time.perf_counter()
        if self._t_wall0 is None:
            self._t_wall0 = now - self.steps * self.dt
        wait = self._t_wall0 + (self.steps + 1) * self.dt - now
        if wait > 0.0:
            time.sleep(wait)
        elif wait < -10.0 * self.dt:
            # Far behind (a debugger, a slow machine): keep pace from now, no burst.
            self._t_wall0 = now - (self.steps + 1) * self.dt

    def close(self) -> None:
        """Disconnect the physics client (idempotent)."""
        if self.connected:
            self.connected = False
            try:
                pb.disconnect(physicsClientId=self.client)
            except pb.error:
                pass


class OwnsWorld:
    """Closing for a class that owns a :class:`World` in ``self._world`` (a context manager;
    closed on garbage collection too)."""

    def close(self) -> None:
        """Disconnect the owned physics client (idempotent)."""
        w = getattr(self, '_world', None)
        if w is not None:
            w.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:  # interpreter shutdown: pybullet may be gone already
            pass


def pose_matrix(position, quaternion) -> np.ndarray:
    """4x4 pose from a PyBullet position and ``(x, y, z, w)`` quaternion."""
    T = np.eye(4)
    T[:3, :3] = np.array(pb.getMatrixFromQuaternion(quaternion)).reshape(3, 3)
    T[:3, 3] = position
    return T
