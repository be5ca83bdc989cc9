"""FollowJointTrajectory goals in the ACT motion queue (a part of the core).

A goal is checked (:func:`~act_interface.core.trajectory_goal.prepare`), planned from the end
of the queue as a "sampled joint trajectory" motion
(:class:`~act_interface.motion.sampled_motion.SampledPlanner`) and queued like every ACT
motion, so the servo, alarm, queue, soft-limit, pause / resume / stop rules are the same;
each accepted goal gets a :class:`~act_interface.core.trajectory_monitor.TrajectoryRun` that
the control loop feeds every cycle (tolerances, feedback, outcome).
"""

from __future__ import annotations

import numpy as np

from act_interface import errors
from act_interface.core.trajectory_goal import (
    INVALID_GOAL,
    TrajectoryDefaults,
    TrajectoryGoal,
    TrajectoryGoalError,
    prepare,
)
from act_interface.core.trajectory_monitor import TrajectoryRun
from act_interface.units import PRISMATIC

__all__ = ['TRAJECTORY_OP', 'TrajectoryOps']

#: the operation name of these motions in the records and the act_calls log
TRAJECTORY_OP = 'FollowJointTrajectory'


class TrajectoryOps:
    """Trajectory goals of one arm.

    :param planner: the :class:`~act_interface.motion.MotionPlanner` (its ``sampled`` part).
    :param queue: the core's :class:`~act_interface.core.queue.MotionQueue`.
    :param executor: the core's motion executor (to end a settling hold).
    :ivar defaults: the tolerances and checks of goals that give none (node parameters).
    """

    def __init__(self, cfg, planner, queue, lock, executor, cycle_s: float):
        self.cfg = cfg
        self.planner = planner
        self.queue = queue
        self.executor = executor
        self._lock = lock
        self.cycle_s = cycle_s
        self.names = list(cfg.joint_names)
        self.kinds = list(cfg.joint_kinds)
        self.units = ['m' if k == PRISMATIC else 'rad' for k in self.kinds]
        self.gripper_joints = list(cfg.gripper.joints) if cfg.gripper is not None else []
        self.defaults = TrajectoryDefaults()
        self._runs: dict[int, TrajectoryRun] = {}

    # ------------------------------------------------------------------ the entry point
    def follow(self, goal: TrajectoryGoal) -> TrajectoryRun:
        """Check, plan and queue a goal; a refused one answers its code and moves nothing."""
        try:
            g = prepare(goal, self.names, self.kinds, self.gripper_joints, self.defaults)
        except TrajectoryGoalError as exc:
            return TrajectoryRun.refused(exc.error_code, exc.message)
        except Exception as exc:  # noqa: BLE001 - malformed values: refused, never raised
            return TrajectoryRun.refused(INVALID_GOAL, errors.to_return_id(exc)[1])

        def full(values, q0):
            out = q0.copy()
            out[g.joints] = values
            return out

        def plan(q0, _g0, s):
            zero = np.zeros_like(q0)
            return self.planner.plan_sampled(
                q0, g.times, [full(p, q0) for p in g.positions],
                [None if v is None else full(v, zero) for v in g.velocities],
                [None if a is None else full(a, zero) for a in g.accelerations], s,
                g.start_tolerance, g.stopped_velocity, g.limit_tolerance, g.goal_time_s,
                g.delay_s)

        runs = []

        def on_queued(mid, motion, rec):
            run = TrajectoryRun(mid, rec, g.path, g.goal, self.names, self.units, motion.path,
                                self.cycle_s)
            self._runs[mid] = run
            runs.append(run)

        try:
            self.queue.queue(TRAJECTORY_OP, plan, None, None, on_queued=on_queued)
        except TrajectoryGoalError as exc:
            return TrajectoryRun.refused(exc.error_code, exc.message)
        except Exception as exc:  # noqa: BLE001 - servo off, alarm, queue full, limits
            return TrajectoryRun.refused(INVALID_GOAL, errors.to_return_id(exc)[1])
        return runs[0]

    # ------------------------------------------------------------------ the control loop
    def on_setpoint(self, sp) -> None:
        """Every cycle's setpoint, under the core's lock, before the records end."""
        for mid, run in list(self._runs.items()):
            run.on_setpoint(sp)
            if mid in sp.aborted:
                run.aborted(run.record.abort_reason)
            if mid in sp.finished or mid in sp.aborted:
                del self._runs[mid]

    def on_feedback(self, q, qd) -> None:
        """The measured joints after every cycle: path and goal tolerances of the running
        trajectory (stop it on a path violation, end its settling hold once within the goal
        tolerance)."""
        if not self._runs:
            return
        with self._lock:
            for mid, run in list(self._runs.items()):
                if run.record.done.is_set():        # ended by servo off / alarm
                    run.result()
                    del self._runs[mid]
            active = self.executor.active_id
            run = self._runs.get(active)
            if run is None:
                return
            action = run.on_feedback(np.asarray(q), np.asarray(qd))
            if action == 'stop':
                self.queue.cancel(active, reason=run.stop_reason)
            elif action == 'settled':
                self.executor.end_settle(active)
