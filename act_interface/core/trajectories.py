"""FollowJointTrajectory goals and joint_trajectory messages in the ACT motion queue (a part
of the core), with joint_trajectory_controller's (JTC's) replacement rules.

A goal is checked (:meth:`TrajectoryOps.check`: what JTC rejects at the goal response, and the
ACT state rules), then planned as a "sampled joint trajectory" motion
(:class:`~act_interface.motion.planners.sampled_motion.SampledPlanner`).  Where it goes:

- The trajectories at the end of the queue (no ACT motion after them) are **replaced**, as JTC
  replaces its trajectory: a running one from its commanded state a few cycles ahead
  (:meth:`~act_interface.motion.MotionExecutor.takeover`; the executor switches at that
  time, so the command stays continuous), waiting ones at once.  Their goals end aborted
  ("preempted"), or, replaced by a joint_trajectory message, go on with it (as in JTC).
- Otherwise it queues behind the ACT motions, in order, starting at rest where they end.

Each accepted trajectory gets a :class:`~act_interface.core.trajectory_monitor.TrajectoryRun`
that the control loop feeds every cycle (tolerances, feedback, outcome).
"""

from __future__ import annotations

import collections
import threading
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from act_interface import errors
from act_interface.core.trajectory_goal import (
    INVALID_GOAL,
    OLD_HEADER_TIMESTAMP,
    PreparedGoal,
    TrajectoryDefaults,
    TrajectoryGoal,
    TrajectoryGoalError,
    prepare,
)
from act_interface.core.trajectory_monitor import PREEMPTED_TEXT, TrajectoryRun
from act_interface.executor import MotionExecutor, Setpoint
from act_interface.geometry import FloatArray
from act_interface.motion import MotionPlanner, SampledChecks, TimedPoints, points_ahead
from act_interface.robot import RobotConfig
from act_interface.units import PRISMATIC

if TYPE_CHECKING:
    from act_interface.core.queue import MotionQueue

__all__ = ['TRAJECTORY_OP', 'TrajectoryOps']

#: the operation name of these motions in the records and the act_calls log
TRAJECTORY_OP = 'FollowJointTrajectory'
#: the shortest time ahead a running trajectory is replaced at, in command cycles; the time
#: is learned from how far the arm goes on while a replacement is planned
MIN_LEAD_CYCLES = 3
#: the longest (s of the arm's time)
MAX_LEAD_S = 1.0
#: a trajectory taken over inside its own time joins its path at the first point at least
#: this many command cycles ahead (the points before are skipped): the state it starts from,
#: read off the trajectory it replaces, differs from the new one by the plans' small
#: disagreement, which a join of one cycle turns into a large acceleration
MIN_JOIN_CYCLES = 5
#: how close (rad | m) a trajectory's first points must be to where the arm stands for a hold
REST_MATCH = 1e-4
#: cycles over which the least late reading of ``clock - executor time`` is taken
CLOCK_OFFSET_CYCLES = 64
#: a reading this far from the offset in force is the clock jumping (a simulator's /clock
#: reset, a ROS time source switched on), never a late loop: the offset is taken anew at once
CLOCK_JUMP_NS = 2_000_000_000


class TrajectoryOps:
    """Trajectory goals of one arm.

    :param planner: the :class:`~act_interface.motion.MotionPlanner` (its ``sampled`` part).
    :param queue: the core's :class:`~act_interface.core.queue.MotionQueue`.
    :param executor: the core's motion executor (takeover, settling hold).
    :param check_can_move: ``(ratio_field) -> None``, raises when the state refuses
        motions (servo off, alarm, full queue); under the lock.
    :ivar defaults: the tolerances and checks of goals that give none (node parameters).
    :ivar now_ns: ``() -> int``: the node's clock (ns) at the last control cycle; the time of
        ``header.stamp`` (set by the node; 0 without one: stamps are then ignored).
    """

    def __init__(self, cfg: RobotConfig, planner: MotionPlanner, queue: MotionQueue,
                 lock: threading.RLock, executor: MotionExecutor, cycle_s: float,
                 check_can_move: Callable[[str | None], None] | None = None
                 ) -> None:
        self.cfg = cfg
        self.planner = planner
        self.queue = queue
        self.executor = executor
        self._lock = lock
        self.cycle_s = cycle_s
        self._check_can_move = check_can_move
        self.names = list(cfg.joint_names)
        self.kinds = list(cfg.joint_kinds)
        self.units = ['m' if k == PRISMATIC else 'rad' for k in self.kinds]
        self.gripper_joints = list(cfg.gripper.joints) if cfg.gripper is not None else []
        self.defaults = TrajectoryDefaults()
        self.now_ns = lambda: 0
        self.lead_s = MIN_LEAD_CYCLES * cycle_s
        # (q, qd, qdd) of the last setpoint
        self.last_command: tuple[FloatArray, FloatArray, FloatArray] | None = None
        self._runs: dict[int, TrajectoryRun] = {}
        # the node's clock minus the executor's time (ns): one value while the arm is
        # commanded to move (see on_feedback), whichever thread asks in which part of a cycle
        self._clock_offset: int | None = None
        self._offsets: collections.deque = collections.deque(maxlen=CLOCK_OFFSET_CYCLES)
        self._elapsed_before: float | None = None

    # ------------------------------------------------------------------ the entry points
    def check(self, goal: TrajectoryGoal) -> PreparedGoal:
        """What JTC checks before it accepts a goal (and what this node cannot run whatever
        the arm's state), then the ACT state rules (servo on, no alarm).

        :raises TrajectoryGoalError: rejected, with the code and the reason.
        """
        try:
            g = prepare(goal, self.names, self.kinds, self.gripper_joints, self.defaults,
                        self.now_ns())
        except TrajectoryGoalError:
            raise
        except Exception as exc:  # noqa: BLE001 - malformed values: refused, never raised
            raise TrajectoryGoalError(INVALID_GOAL, errors.to_return_id(exc)[1]) from exc
        if self._check_can_move is not None:
            with self._lock:
                try:
                    self._check_can_move(None)
                except errors.QueueFullError:
                    pass                      # a goal may replace what fills the queue
                except errors.ActError as exc:
                    raise TrajectoryGoalError(INVALID_GOAL,
                                              errors.to_return_id(exc)[1]) from exc
        return g

    def follow(self, goal: TrajectoryGoal | PreparedGoal, source: str = 'goal',
               superseded: TrajectoryRun | None = None) -> TrajectoryRun:
        """Plan and place a checked goal (:meth:`check`; a plain goal is checked first).  A goal
        that cannot run (its points off the start, a limit, a collision) ends at once with its
        code and reason: what it was to replace stops on its path all the same (JTC: an
        accepted goal preempts the one before, whatever becomes of it).

        :param source: ``'goal'`` (an action goal) or ``'topic'`` (a joint_trajectory message).
        :param superseded: ``() -> bool``: a newer message came meanwhile (JTC takes the
            newest message at its update, those before it never run): then, when its turn to
            be planned comes, this one is dropped (``run.superseded``), nothing changes.
        """
        try:
            g = goal if isinstance(goal, PreparedGoal) else self.check(goal)
        except TrajectoryGoalError as exc:
            return TrajectoryRun.refused(exc.error_code, exc.message)
        attempt = {'lead_s': self.lead_s, 'replaced': [], 'inherit': None, 'goal': g,
                   'superseded': superseded}
        runs = []

        def prepare_start():
            return self._replacement(attempt, source)

        def plan(start, settings):
            return self._plan(g, start, settings, attempt, source)

        def on_queued(mid, motion, rec):
            runs.append(self._queued(g, mid, motion, rec, attempt, source))

        try:
            self.queue.replace(TRAJECTORY_OP, prepare_start, plan, on_queued)
        except _Superseded:
            run = TrajectoryRun.refused(INVALID_GOAL, 'superseded by a newer message')
            run.superseded = True
            return run
        except Exception as exc:  # noqa: BLE001 - servo off, alarm, queue full, limits
            code = exc.error_code if isinstance(exc, TrajectoryGoalError) else INVALID_GOAL
            message = self._collision_text(exc) if isinstance(exc, errors.CollisionError) \
                else errors.to_return_id(exc)[1]
            self._abandon(attempt, message)
            return TrajectoryRun.refused(code, message)
        return runs[0]

    # ------------------------------------------------------------------ placing a trajectory
    def _tail(self) -> list[int]:
        """The trajectories at the end of the queue (no other motion after them), in order."""
        tail: list[int] = []
        for mid in reversed(self.executor.motion_ids()):
            if mid not in self._runs:
                break
            tail.insert(0, mid)
        return tail

    def _replacement(self, attempt: dict, source: str):
        """Under the lock: where the new trajectory starts and how it is placed."""
        if attempt['superseded'] is not None and attempt['superseded']():
            raise _Superseded()
        ex = self.executor
        if 'elapsed_at' in attempt:     # the arm went on past the takeover: look further ahead
            went_on = ex.elapsed_s - attempt['elapsed_at']
            attempt['lead_s'] = min(max(2.0 * attempt['lead_s'], 2.0 * went_on
                                        + 2.0 * self.cycle_s), MAX_LEAD_S)
        attempt['elapsed_at'] = ex.elapsed_s
        now = self._now_of_executor()
        tail = self._tail()
        attempt['inherit'] = None
        if source == 'topic':           # the goal whose trajectory it replaces goes on with it
            goals = [self._runs[m] for m in tail if self._runs[m].carries_goal
                     and self._runs[m].error_code is None]
            attempt['inherit'] = goals[-1] if goals else None
        if tail and tail[0] == ex.active_id:
            tk = ex.takeover(attempt['lead_s'])
            if tk is not None:
                attempt['replaced'] = tail
                attempt['start_ns'] = now + int(tk.ahead_s * 1e9)
                return ((tk.q, tk.qd, tk.qdd), ex.end_state().gripper,
                        lambda motion: ex.preempt(tk, motion), False)
            tail = tail[1:]             # it ends (or stops) first: the new one queues after it
        attempt['replaced'] = tail
        if attempt['inherit'] is not None and attempt['inherit'].motion_id not in tail:
            attempt['inherit'] = None
        # from rest where the queue ends (without the waiting trajectories it replaces), at
        # a set time of the executor: its points are then timed exactly on the node's clock
        first = tail[0] if tail else None
        st = ex.state_before(first) if first is not None else ex.end_state()
        behind = sum(self._runs[m].duration_s for m in tail)
        wait_s = max(attempt['lead_s'], ex.time_to_idle() - behind)
        rest_ns = _initial_rest_ends_ns(attempt['goal'], st.q)
        if rest_ns is not None:     # it holds there first: take it as late as that allows
            wait_s = max(wait_s, (rest_ns - now) * 1e-9)
        start_at = ex.elapsed_s + wait_s
        due = ex.starts_at(first) if first is not None else None
        if due is not None and due < start_at:
            # the trajectory it replaces starts before then: replace it at its start (or,
            # planned too late for that, take it over once it runs: plan again)
            start_at = max(due, ex.elapsed_s)
            wait_s = start_at - ex.elapsed_s
        attempt['start_ns'] = now + int(round(wait_s * 1e9))

        def commit(motion):
            ahead_of_it = [m for m in ex.motion_ids() if m not in tail]
            if not ahead_of_it and ex.elapsed_s > start_at:
                return None         # planning took longer than the lead: plan again
            if first is not None and ex.active_id == first:
                return None         # what it replaces started meanwhile: take it over
            if first is not None:
                ex.remove(first)
            return ex.enqueue(motion, not_before=start_at)
        return st.q, st.gripper, commit, first is None

    def _plan(self, g: PreparedGoal, start, settings, attempt: dict, source: str):
        """The motion from ``start`` through the points still ahead at its takeover."""
        q0 = np.asarray(start[0] if isinstance(start, tuple) else start, dtype=float)
        tau_s = (attempt['start_ns'] - g.stamp_ns) * 1e-9 if g.stamp_ns else 0.0
        ahead = points_ahead(g.times, tau_s, min_first_s=MIN_JOIN_CYCLES * self.cycle_s)
        if ahead is None or ahead[0][-1] <= 1e-6:
            raise TrajectoryGoalError(OLD_HEADER_TIMESTAMP, 'the trajectory ends before its turn '
                                      'comes (header.stamp + the last time_from_start)')
        rel, first = ahead

        def full(values, base):
            out = base.copy()
            out[g.joints] = values
            return out
        zero = np.zeros_like(q0)
        # a point at the takeover stands for the state there; taking over from a moving arm,
        # it was the state when the client planned (the arm has moved on since): no start
        # tolerance then, the limit checks of the segment to the next point keep it sane
        moving = isinstance(start, tuple) and bool(np.any(np.abs(start[1]) > 1e-9))
        start_tolerance = np.full_like(q0, np.inf) if moving else g.start_tolerance
        inherit = attempt['inherit']
        settle = g.goal_time_s if source == 'goal' else \
            inherit.settle_s if inherit is not None else 0.0
        try:
            points = TimedPoints(
                rel, [full(p, q0) for p in g.positions[first:]],
                [None if v is None else full(v, zero) for v in g.velocities[first:]],
                [None if a is None else full(a, zero) for a in g.accelerations[first:]])
            checks = SampledChecks(start_tolerance, g.limit_tolerance, settle)
            return self.planner.sampled.plan(start, points, settings, checks, tau_s)
        except errors.ActError as exc:
            if tau_s > 0.0:     # taken inside its own time: how late it came says why
                exc.message += f' ({_lateness_text(g, tau_s)})'
            raise

    def _queued(self, g: PreparedGoal, mid: int, motion, rec, attempt: dict,
                source: str) -> TrajectoryRun:
        """Under the lock, right after the motion is placed: its run; the runs it replaced
        end (preempted) or hand their goal over."""
        inherit = attempt['inherit']
        path, goal = (inherit.path, inherit.goal) if inherit is not None else \
            (g.path, g.goal if source == 'goal' else None)
        run = TrajectoryRun(mid, rec, path, goal, self.names, self.units, motion.path,
                            self.cycle_s, time_offset_s=motion.info['time_offset_s'],
                            source=source, settle_s=motion.info['settle_s'])
        run.duration_s = motion.duration
        run.notes = list(g.notes)
        for old_mid in attempt['replaced']:
            old = self._runs.get(old_mid)
            if old is None:
                continue
            assert old.record is not None           # an accepted run has its record
            if old is inherit:
                old.hand_over(run)
                old.record.abort_reason = 'replaced by a joint_trajectory message'
            else:
                old.preempted()
                old.record.abort_reason = PREEMPTED_TEXT
        self._runs[mid] = run
        if attempt.get('start_ns') is not None:
            went_on = self.executor.elapsed_s - attempt['elapsed_at']
            self.lead_s = min(max(1.5 * went_on + 2.0 * self.cycle_s,
                                  MIN_LEAD_CYCLES * self.cycle_s), MAX_LEAD_S)
        return run

    def _collision_text(self, exc) -> str:
        """The planning-time collision in SI (the ACT message gives the joints in ACT units)."""
        joints = ', '.join(f'{n} {v:.4g} {u}' for n, v, u in zip(self.names, exc.q, self.units))
        return (f'the trajectory would collide at {exc.fraction * 100.0:.1f} % of its path '
                f'({joints}): {exc.kind} contact of {exc.link_a} and {exc.link_b}, '
                f'{exc.distance_m:.4g} m apart; nothing was queued (planning-time collision '
                'check: self, floor and the cell\'s fixed objects; node parameter '
                'collision_check)')

    def _abandon(self, attempt: dict, message: str) -> None:
        """A replacement that could not be planned: what it replaces stops all the same."""
        with self._lock:
            replaced = [m for m in attempt['replaced'] if m in self._runs]
            for m in replaced:
                run = self._runs[m]
                if run is attempt['inherit']:
                    run.fail('a joint_trajectory message replaced this trajectory with one '
                             f'that cannot run: {message}')
                else:
                    run.preempted()
        if replaced:
            self.queue.cancel(replaced[0], reason=PREEMPTED_TEXT)

    def _now_of_executor(self) -> int:
        """The node's clock (ns) at the executor's present time (under the lock)."""
        if self._clock_offset is None:
            return self.now_ns()
        return int(round(self.executor.elapsed_s * 1e9)) + self._clock_offset

    def _track_clock(self) -> None:
        """After each cycle: the offset between the node's clock and the executor's time.

        The executor advances one command cycle per control cycle, the clock by however long
        the loop took, so ``clock - executor time`` read each cycle jitters by the loop's
        lateness (ms).  Two trajectories placed through two such readings would be on two
        time bases: a replacement at speed would take over a few ms off the path it
        continues (what JTC, sampling every trajectory in ROS time, never does).  So the
        offset is the smallest reading of the last :data:`CLOCK_OFFSET_CYCLES` (the least
        late cycle), and it is held while the arm is commanded to move or a trajectory
        placed with it is still to move (a replacement then continues the running trajectory
        exactly); it is taken anew while nothing is to move (the loop may have dropped time
        meanwhile: then any time base agrees)."""
        elapsed = self.executor.elapsed_s
        if self._elapsed_before is None or \
                abs(elapsed - self._elapsed_before - self.cycle_s) > 1e-9:
            self._offsets.clear()   # the executor did not step (servo off): a new relation
        self._elapsed_before = elapsed
        reading = int(self.now_ns()) - int(round(elapsed * 1e9))
        if self._clock_offset is not None and abs(reading - self._clock_offset) > CLOCK_JUMP_NS:
            # the clock jumped: the old readings (and a held offset) describe another clock;
            # stamps from now on are on the new one
            self._offsets.clear()
            self._clock_offset = None
        self._offsets.append(reading)
        if self._clock_offset is None or self._nothing_to_keep_in_time():
            self._clock_offset = min(self._offsets)

    def _nothing_to_keep_in_time(self) -> bool:
        """The arm is commanded to stand and nothing queued moves it: no placed trajectory
        depends on the clock offset (one that holds first and then moves does: the offset it
        was placed with is kept until it has run)."""
        command = self.last_command
        if command is None or not self.executor.moving:
            return True
        if np.any(command[1]) or np.any(command[2]):
            return False
        end = self.executor.end_state().q
        return bool(np.max(np.abs(np.asarray(end) - np.asarray(command[0]))) <= REST_MATCH)

    # ------------------------------------------------------------------ query_state
    def active_run(self) -> TrajectoryRun | None:
        """The run of the trajectory the arm follows now, if one."""
        active = self.executor.active_id
        return None if active is None else self._runs.get(active)

    def query(self, time_ns: int
              ) -> tuple[FloatArray, FloatArray, FloatArray] | str:
        """The reference of the running trajectory at ``time_ns`` of the node's clock (JTC's
        ``query_state``): ``(q, qd, qdd)``, or the reason it has none there."""
        with self._lock:
            run = self.active_run()
            if run is None or run.successor is not None:
                return 'no trajectory is running'
            t_now = run.time_offset_s + run.progress * run.reference_s
            now = self._now_of_executor()
        t_s = t_now + (int(time_ns) - now) * 1e-9
        state = run.sample(t_s)
        if state is not None:
            return state
        if t_s < run.time_offset_s:
            return 'the requested time is before the running trajectory started'
        return 'the requested time is at or after the end of the running trajectory'

    # ------------------------------------------------------------------ the control loop
    def on_setpoint(self, sp: Setpoint) -> None:
        """Every cycle's setpoint, under the core's lock, before the records end."""
        self.last_command = (sp.q, sp.qd, sp.qdd)
        for mid, run in list(self._runs.items()):
            run.on_setpoint(sp)
            if mid in sp.aborted:
                assert run.record is not None       # an accepted run has its record
                run.aborted(run.record.abort_reason)
            if mid in sp.finished or mid in sp.aborted:
                del self._runs[mid]

    def on_feedback(self, q: FloatArray, qd: FloatArray) -> None:
        """The measured joints after every cycle: path and goal tolerances of the running
        trajectory (stop it on a path violation, end its settling hold once within the goal
        tolerance)."""
        self._track_clock()
        if not self._runs:
            return
        with self._lock:
            run: TrajectoryRun | None
            for mid, run in list(self._runs.items()):
                assert run.record is not None       # an accepted run has its record
                if run.record.done.is_set():        # ended by servo off / alarm
                    run.result()
                    del self._runs[mid]
            active = self.executor.active_id
            run = None if active is None else self._runs.get(active)
            if active is None or run is None:
                return
            action = run.on_feedback(np.asarray(q), np.asarray(qd))
            if action == 'stop':
                self.queue.cancel(active, reason=run.stop_reason)
            elif action == 'settled':
                self.executor.end_settle(active)


class _Superseded(Exception):
    """A newer joint_trajectory message came before this one's turn to be planned."""


def _lateness_text(goal: PreparedGoal, tau_s: float) -> str:
    """When a stamped trajectory was taken over, and when it came, after its time 0."""
    text = f'taken over {tau_s:.3f} s after its header.stamp'
    if goal.received_ns:
        text += f'; received {(goal.received_ns - goal.stamp_ns) * 1e-9:+.3f} s after it'
    return text


def _initial_rest_ends_ns(goal: PreparedGoal | None, q_start) -> int | None:
    """When a stamped trajectory starting from rest at ``q_start`` first holds there (its
    first points at ``q_start``, at rest: a motion announced ahead), the node time (ns) of
    the last of them before it moves; ``None`` otherwise.  Taken over anywhere up to then, it
    is the same motion: so it is taken then, leaving its planning all the time the hold
    gives (JTC takes it at once and holds; the arm does the same here)."""
    if goal is None or not goal.stamp_ns:
        return None
    q_goal = np.asarray(q_start, dtype=float)[goal.joints]
    last = None
    for k in range(len(goal.times) - 1):        # the last point is never the takeover
        still = float(np.max(np.abs(goal.positions[k] - q_goal))) <= REST_MATCH
        for values in (goal.velocities[k], goal.accelerations[k]):
            still = still and (values is None or not np.any(values))
        if not still:
            break
        last = k
    return None if last is None else goal.stamp_ns + int(round(goal.times[last] * 1e9))
