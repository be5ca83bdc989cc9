"""The motion executor: a bounded queue of planned motions, stepped once per command cycle.

Whoever owns the clock (simulation, node, test) calls :meth:`MotionExecutor.step` once per
cycle and sends the returned :class:`Setpoint` to the robot.  Motions run in order, arm and
gripper motions in the same queue.  Every motion is a path ``u -> q`` plus a time law
``t -> u`` (see :mod:`act_interface.motion.motion`), so

- :meth:`~MotionExecutor.pause` brakes the *time law* to ``du/dt = 0`` (a 1-D jerk-limited
  Ruckig profile under the motion's own ``u`` limits) and holds: the tool stays on its line
  or arc while it slows; the rest of the motion and the queue are kept;
- :meth:`~MotionExecutor.resume` plans a new time law from where the motion stands to
  ``u = 1``: the same path to the same target;
- :meth:`~MotionExecutor.stop` brakes the same way, then drops the motion and the queue;
- :meth:`~MotionExecutor.halt` (servo off, alarm) stops at once: the command freezes where it
  is (brakes hold) and every motion is aborted;
- :meth:`~MotionExecutor.preempt` replaces the running motion by one planned from its state
  at a given time ahead (:meth:`~MotionExecutor.takeover`): at that time of its law the
  executor switches to the new motion, so the command stays continuous (a FollowJointTrajectory
  goal replacing the one that runs, as ros2_controllers' joint_trajectory_controller does).

Finished and aborted motions are reported by id in the setpoints, so the node can answer
its actions.  The per-cycle work is a Ruckig ``at_time``, a spline evaluation and, for
Cartesian motions, one Gauss-Newton correction (FK + Jacobian): no planning in the loop
except the 1-D brake / resume profiles when pause, resume or stop is called.
"""

from __future__ import annotations

import collections
import math

import numpy as np
import numpy.typing as npt

from act_interface.codes import BUFFER_FULL, MOVING, PAUSED
from act_interface.errors import ActValueError, QueueFullError, StatusError
from act_interface.executor.deferred import DeferredLaw, HoldLaw
from act_interface.executor.replacement import START_MATCH_TOL, Replacement
from act_interface.executor.segment import LawSegment
from act_interface.executor.values import EndState, Setpoint, Takeover
from act_interface.executor.values import PendingSwitch as _Switch
from act_interface.executor.values import RunningMotion as _Active
from act_interface.motion.motion import Motion
from act_interface.motion.planners.blend import CompositePath
from act_interface.robot import RobotConfig
from act_interface.units import MM_PER_M

__all__ = ['EndState', 'MotionExecutor', 'Setpoint', 'Takeover']

class MotionExecutor(Replacement):
    """Bounded motion queue with pause / resume / stop along the path.

    :param cfg: the robot config (``axis_num``, ``gripper``, ``queue_depth``).
    :param queue_depth: maximum number of motions (the running one included); default from
        the config.
    :param q_initial: commanded joints at start (SI); default zeros (call :meth:`reset`).
    :param gripper_initial: commanded gripper position (m); default the open position.
    """

    def __init__(self, cfg: RobotConfig, queue_depth: int | None = None,
                 q_initial: npt.ArrayLike | None = None,
                 gripper_initial: float | None = None) -> None:
        self.cfg = cfg
        self.n = cfg.axis_num
        self.queue_depth = int(cfg.queue_depth if queue_depth is None else queue_depth)
        if self.queue_depth < 1:
            raise ActValueError(f'queue depth must be >= 1 (got {self.queue_depth})')
        self._queue: collections.deque = collections.deque()
        self._active: _Active | None = None
        self._paused = False
        self._next_id = 1
        self._pending_aborted: list[int] = []
        self._blends: dict[int, Motion] = {}   # motion id -> its blend with the one before
        self.blends_started = 0                # how many blends have run (a figure)
        self._switch: _Switch | None = None    # a preemption waiting for its time
        self._not_before: dict[int, float] = {}  # motion id -> its earliest start (s)
        self.elapsed_s = 0.0                   # time stepped in total (s)
        #: the lead (s) of every change of plan: a motion starts this long after its turn, a
        #: pause / stop / resume takes effect this long after it is asked (0: at once; a
        #: remote arm's controller needs the change announced, executor/deferred.py)
        self.lead_s = 0.0
        self._zero = np.zeros(self.n)
        # the last gripper motion's force limit (kept over resets)
        self._gforce: float | None = None
        g0 = None
        if cfg.gripper is not None:
            g0 = cfg.gripper.open if gripper_initial is None else float(gripper_initial)
        self.reset(np.zeros(self.n) if q_initial is None else q_initial, g0)

    # ---------------------------------------------------------------- state

    def reset(self, q: npt.ArrayLike, gripper: float | None = None) -> None:
        """Set the commanded state (e.g. to the measured one at servo on); aborts everything."""
        self._abort_all()
        self._q = np.asarray(q, dtype=float).copy()
        self._qd = self._zero.copy()
        self._qdd = self._zero.copy()
        if gripper is not None:
            self._g: float | None = float(gripper)
        elif not hasattr(self, '_g'):
            self._g = None
        self._gd = 0.0
        self._tail_q = self._q.copy()
        self._tail_tcp: np.ndarray | None = None
        self._tail_g = self._g

    @property
    def moving(self) -> bool:
        """A motion is executing (not held by pause)."""
        return self._active is not None and not (self._active.after == 'hold'
                                                 and self._active.law is None)

    @property
    def paused(self) -> bool:
        return self._paused

    @property
    def queue_length(self) -> int:
        """Motions not yet finished, the running one included."""
        return len(self._queue) + (1 if self._active is not None else 0) + \
            (1 if self._switch is not None else 0)

    def motion_ids(self) -> list[int]:
        """The ids of the motions not yet ended, in order (the running one first)."""
        ids = [self._active.mid] if self._active is not None else []
        if self._switch is not None:
            ids.append(self._switch.mid)
        return ids + [mid for mid, _ in self._queue]

    @property
    def queue_full(self) -> bool:
        return self.queue_length >= self.queue_depth

    @property
    def progress(self) -> float:
        return self._active.u if self._active is not None else 0.0

    @property
    def active_id(self) -> int | None:
        return self._active.mid if self._active is not None else None

    def state_bits(self) -> int:
        """The executor's part of the getState bits (the one place they are computed): 0x02
        moving, 0x08 queue full, 0x10 paused (servo on 0x01 and alarm 0x04 belong to the
        caller).  Busy from the moment a motion is queued, not only once it has started: a
        client that queues and then polls must never see the arm idle before its motion."""
        busy = self.moving or (self.queue_length > 0 and not self._paused)
        return (MOVING if busy else 0) | (BUFFER_FULL if self.queue_full else 0) | \
            (PAUSED if self._paused else 0)

    @property
    def stopping(self) -> bool:
        return self._active is not None and self._active.after == 'abort'

    def command(self) -> tuple[np.ndarray, float | None]:
        """The last commanded joints and gripper position."""
        return self._q.copy(), self._g

    def segment(self) -> LawSegment | None:
        """The running segment read ahead (the setpoints of the next cycles as planned now;
        ``None`` while idle or held by a pause).  A backend that streams or sends whole
        trajectories reads it after each :meth:`step`."""
        a = self._active
        if a is None or a.law is None:
            return None
        return LawSegment(a.mid, a.motion, a.law, a.t, self._q, self._g)

    def end_state(self) -> EndState:
        """Where the last queued motion ends (joints, gripper, control-point pose in the robot
        frame), or the current commanded state when the queue is empty (relative moves).

        ``tcp`` is ``None`` when no motion states it (nothing queued since a reset, stop or
        halt): the caller computes it from the joints with its current frames.
        """
        return EndState(self._tail_q.copy(), self._tail_g,
                        None if self._tail_tcp is None else self._tail_tcp.copy())

    # ---------------------------------------------------------------- commands

    def blend_candidate(self) -> Motion | None:
        """The arm motion a motion queued now would start after, if it still runs on its
        planned time law (a blend with it can be planned), else ``None``."""
        if self._switch is not None:
            return None
        if self._queue:
            m = self._queue[-1][1]
        elif self._active is not None and self._active.after == 'finish' and \
                self._active.law is self._active.motion.law and \
                self._active.blend_prev is None:
            m = self._active.motion
        else:
            return None
        return m if m.kind not in ('gripper', 'blend') else None

    def enqueue(self, motion: Motion, blend: Motion | None = None,
                not_before: float | None = None) -> int:
        """Append a planned motion; returns its id.

        :param blend: its blend with the motion before it
            (:func:`~act_interface.motion.planners.blend.plan_blend` with that motion): run
            instead when that motion reaches the window on its planned time law, else the
            motion runs after it as usual.
        :param not_before: the executor time (:attr:`elapsed_s`) it starts at, at the
            earliest (a sampled trajectory timed on a clock: it holds at rest until then,
            and starts exactly then if the queue is idle).

        :raises QueueFullError: the queue holds ``queue_depth`` motions.
        :raises StatusError: the motion does not start where the queue ends.
        """
        if self.queue_full:
            raise QueueFullError(f'the motion queue is full ({self.queue_depth} motions); '
                                 'wait for a motion to finish')
        if motion.kind == 'gripper':
            if self._g is None:
                raise StatusError(f'{self.cfg.name} has no gripper')
            if (self._tail_g is not None and motion.gripper_start is not None
                    and abs(motion.gripper_start - self._tail_g) > START_MATCH_TOL):
                raise StatusError(
                    f'gripper motion starts at {motion.gripper_start * MM_PER_M:.4g} mm but the '
                    f'queue ends at {self._tail_g * MM_PER_M:.4g} mm (plan it from end_state)')
        else:
            d = float(np.max(np.abs(np.asarray(motion.q_start) - self._tail_q)))
            if d > START_MATCH_TOL:
                raise StatusError(f'{motion.kind} motion starts {d:.3g} (rad | m) away from '
                                  'where the queue ends (plan it from end_state)')
        mid = self._next_id
        self._next_id += 1
        self._queue.append((mid, motion))
        if blend is not None:
            self._blends[mid] = blend
        if not_before is not None:
            self._not_before[mid] = float(not_before)
        if motion.kind == 'gripper':
            self._tail_g = motion.gripper_end
        else:
            self._tail_q = np.asarray(motion.q_end, dtype=float).copy()
            self._tail_tcp = None if motion.tcp_end is None else np.array(motion.tcp_end)
        return mid

    def pause(self) -> bool:
        """Brake along the path and hold; ``False`` (ignored) when there is nothing to pause."""
        if self._paused or (self._active is None and not self._queue):
            return False
        self._paused = True
        a = self._active
        if a is not None and a.after == 'finish' and self._switch is None:
            self._brake(a, 'hold')   # (a preemption under way: the new motion brakes)
        return True

    def resume(self) -> bool:
        """Continue the held motion on the same path to the same target; ``False`` if not
        paused."""
        if not self._paused:
            return False
        self._paused = False
        a = self._active
        if a is not None and a.after == 'hold':
            # from rest where it holds, or from the current state if still braking
            lead = self.lead_s
            if lead <= 0.0:
                a.law, a.t = a.motion.resume_law(a.law, a.t, a.u), 0.0
            elif a.law is None:
                a.law, a.t = DeferredLaw(HoldLaw(a.u), 0.0, lead,
                                         a.motion.resume_law(None, 0.0, a.u)), 0.0
            else:
                a.law, a.t = DeferredLaw(a.law, a.t, lead,
                                         a.motion.resume_law(a.law, a.t + lead, a.u)), 0.0
            a.after = 'finish'
        return True

    def stop(self) -> bool:
        """Brake along the path, then drop the motion and the whole queue; clears pause.
        ``False`` (ignored) when idle."""
        if self._active is None and not self._queue:
            self._paused = False
            return False
        self._paused = False
        self._drop_waiting()
        a = self._active
        if a is not None:
            if a.after == 'hold' and a.law is None:
                self._pending_aborted.extend(a.ids())
                self._active = None
            elif a.after == 'finish':
                self._brake(a, 'abort')
            else:
                a.after = 'abort'
        self._set_tail_to_rest()
        return True

    def stop_current(self) -> list[int]:
        """Cancel the running motion (action cancel): brake along the path, then drop it.

        The motions queued after it were planned from its end, so they are dropped too
        (reported as aborted).  :returns: the ids that will be reported as aborted.
        """
        ids = ([self._switch.mid] if self._switch is not None else []) + \
            [mid for mid, _ in self._queue]
        if self._active is not None:
            ids[:0] = self._active.ids()
        self.stop()
        return ids

    def remove(self, motion_id: int) -> list[int]:
        """Drop a waiting motion and every motion queued after it (they were planned from its
        end).  :returns: the dropped ids (also reported as aborted by the next step)."""
        if self._switch is not None and self._switch.mid == motion_id:
            # the motion that was to replace the running one: that one stops on its path
            return self.stop_current()[1:]
        ids = [mid for mid, _ in self._queue]
        if motion_id not in ids:
            return []
        k = ids.index(motion_id)
        dropped = ids[k:]
        self._queue = collections.deque(list(self._queue)[:k])
        for mid in dropped:
            self._blends.pop(mid, None)
            self._not_before.pop(mid, None)
        self._pending_aborted.extend(dropped)
        # the queue now ends where the last kept motion (or the running one) ends
        self._tail_q, self._tail_g, self._tail_tcp = self.state_before(-1)
        return dropped

    def halt(self) -> list[int]:
        """Servo off / alarm: freeze the command where it is, abort everything at once.

        :returns: the ids of the aborted motions (also reported by the next step).
        """
        ids = self._abort_all()
        self._qd = self._zero.copy()
        self._qdd = self._zero.copy()
        self._gd = 0.0
        self._tail_q = self._q.copy()
        self._tail_tcp = None
        self._tail_g = self._g
        return ids

    # ---------------------------------------------------------------- the cycle

    def step(self, dt: float) -> Setpoint:
        """Advance by ``dt`` seconds and return this cycle's setpoint."""
        if not (dt >= 0.0 and math.isfinite(dt)):
            raise ActValueError(f'executor step: dt must be a finite time >= 0 s (got {dt})')
        finished: list[int] = []
        aborted = self._pending_aborted
        self._pending_aborted = []
        remaining = float(dt)
        self.elapsed_s += remaining
        while True:
            a = self._active
            if a is None:
                if self._paused or not self._queue:
                    break
                not_before = self._not_before.pop(self._queue[0][0], None)
                if not_before is not None:
                    if self.elapsed_s < not_before:      # its time has not come: hold
                        self._not_before[self._queue[0][0]] = not_before
                        break
                    remaining = min(remaining, self.elapsed_s - not_before)
                mid, motion = self._queue.popleft()
                self._blends.pop(mid, None)
                a = self._active = _Active(mid, motion)
                if self.lead_s > 0.0:   # announced: it holds at its start for the lead
                    a.law = DeferredLaw(HoldLaw(0.0), 0.0, self.lead_s, motion.law)
            if a.law is None:       # held by pause
                break
            sw = self._switch
            if sw is not None and sw.old == a.mid and a.t + remaining >= sw.t_switch:
                remaining = a.t + remaining - sw.t_switch
                aborted.append(a.mid)   # replaced: the new motion starts at its state
                self._switch = None
                b = self._active = _Active(sw.mid, sw.motion)
                if self._paused:        # paused meanwhile: the new motion brakes on its path
                    self._brake(b, 'hold')
                continue
            blend = self._blend_start(a, a.t + remaining)
            if blend is not None:
                a = blend
            else:
                a.t += remaining
            assert a.law is not None            # running (a blend starts on its own law)
            if a.t < a.law.duration:
                remaining = 0.0
                break
            remaining = a.t - a.law.duration
            a.t = a.law.duration
            self._evaluate(a)       # the exact end state of the law
            if a.after == 'finish':
                finished.extend(a.ids())
                self._active = None
                self._qd = self._zero.copy()
                self._qdd = self._zero.copy()
                self._gd = 0.0
                continue
            if a.after == 'hold':
                a.law = None
                self._qd = self._zero.copy()
                self._qdd = self._zero.copy()
                self._gd = 0.0
                break
            aborted.extend(a.ids())   # stop completed
            self._active = None
            self._qd = self._zero.copy()
            self._qdd = self._zero.copy()
            self._gd = 0.0
            break
        a = self._active
        if a is not None and a.law is not None:
            self._evaluate(a)
            window = a.motion.path
            if a.blend_prev is not None and isinstance(window, CompositePath) and \
                    a.u * a.motion.duration >= window.window - 1e-12:
                finished.append(a.blend_prev)   # the motion before has left its window
                a.blend_prev = None
        return Setpoint(self._q.copy(), self._qd.copy(), self._qdd.copy(), self._g, self._gd,
                        finished, aborted, self.active_id, self.progress, self._gforce)

    # ---------------------------------------------------------------- internals

    def _blend_start(self, a: _Active, t_new: float) -> _Active | None:
        """Open the next motion's blend window when ``a`` crosses its start during this step
        on its planned law (one isolated branch of :meth:`step`): the blend becomes the active
        execution, its clock ``t_new - t_leave``."""
        if not self._queue or a.after != 'finish' or a.law is not a.motion.law or \
                self._switch is not None:
            return None
        mid = self._queue[0][0]
        blend = self._blends.get(mid)
        # the motion before the window runs alone on its law, or as the rest of a blend whose
        # own window has closed (a blend's clock is that motion's)
        path = a.motion.path
        running = path.B if isinstance(path, CompositePath) and a.blend_prev is None \
            else a.motion
        if blend is None:
            return None
        window = blend.path
        if not isinstance(window, CompositePath) or window.A is not running or \
                t_new < window.t_leave:
            return None
        self._blends.pop(mid)
        if a.t > window.t_leave + 1e-9:
            return None         # planned too late (the window had opened): no blend
        self._queue.popleft()
        b = self._active = _Active(mid, blend)
        b.t = t_new - window.t_leave
        b.blend_prev = a.mid
        self.blends_started += 1
        return b

    def _evaluate(self, a: _Active):
        assert a.law is not None                # held motions are not evaluated
        u, ud, udd = a.law.at(a.t)
        a.u = u
        m = a.motion
        if m.kind == 'gripper':
            g, dg, _ = m.path.eval(u)
            self._g = g
            self._gforce = m.info.get('max_effort_n', self._gforce)
            self._gd = dg * ud
            self._qd = self._zero.copy()
            self._qdd = self._zero.copy()
            return
        q, dq, ddq = m.joints_at(u)
        self._q = q
        self._qd = dq * ud
        self._qdd = ddq * (ud * ud) + dq * udd

    def _brake(self, a: _Active, after: str):
        """Replace the running time law by a brake to du/dt = 0 (on the same path)."""
        if a.motion.duration <= 0.0:
            return              # a zero-length motion ends on the next step anyway
        assert a.law is not None                # only a running law brakes
        t_brake = a.t + self.lead_s         # the lead: the brake starts that much later
        law = (a.motion.brake_law(a.law, t_brake)
               if self.lead_s <= 0.0 or t_brake < a.law.duration else None)
        if law is None:
            # the motion's own deceleration stops it sooner: let it end at its target
            if after == 'abort':
                a.after = 'abort'
            return
        if self.lead_s > 0.0:
            law = DeferredLaw(a.law, a.t, self.lead_s, law)
        a.law, a.t, a.after = law, 0.0, after

    def _set_tail_to_rest(self):
        """After stop: the queue ends where the braking motion comes to rest."""
        a = self._active
        if a is None:
            self._tail_q = self._q.copy()
            self._tail_g = self._g
        else:
            u_end = a.law.at(a.law.duration)[0] if a.law is not None else a.u
            if a.motion.kind == 'gripper':
                self._tail_g = a.motion.path.eval(u_end)[0]
                self._tail_q = self._q.copy()
            else:
                self._tail_q = a.motion.joints_at(u_end)[0]
                self._tail_g = self._g
        self._tail_tcp = None

    def _abort_all(self) -> list[int]:
        ids = list(getattr(self, '_pending_aborted', []))
        active = getattr(self, '_active', None)
        if active is not None:
            ids.extend(active.ids())
            self._active = None
        if hasattr(self, '_blends'):
            self._blends.clear()
        self._not_before.clear()
        switch = getattr(self, '_switch', None)
        if switch is not None:
            ids.append(switch.mid)
            self._switch = None
        if hasattr(self, '_queue'):
            ids.extend(mid for mid, _ in self._queue)
            self._queue.clear()
        self._paused = False
        self._pending_aborted = ids
        return list(ids)
