"""Time laws that change later: a change of plan announced ahead of the time it takes effect.

An arm behind a transport and a controller that plans each new trajectory (the ros2_control
backend) takes a new plan some time after it is sent.  If a motion starts, or a pause brakes,
the moment it is asked for, the arm learns of it too late and would have to jump to catch up
(or its controller refuses the trajectory).  With a *lead* the executor commits each change
that long ahead: a motion starts ``lead`` after its turn comes (holding at its start until
then), a pause, stop or resume takes effect ``lead`` after it is asked; what the arm is sent
already holds the change at its time.  :class:`DeferredLaw` is such a law: the law in force
until the change, the new one from then on.  With no lead (the simulation) nothing changes.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from act_interface.motion.motion import MotionLaw

__all__ = ['DeferredLaw', 'HoldLaw']


class HoldLaw:
    """``u`` held at rest (a motion waiting for its start, a pause holding).

    :param u: the path parameter held. :param duration: s (0: just the state).
    """

    def __init__(self, u: float, duration: float = 0.0):
        self.u = float(u)
        self.duration = float(duration)

    def at(self, t: float) -> tuple[float, float, float]:
        return self.u, 0.0, 0.0


class DeferredLaw:
    """``before`` from its time ``t0`` for ``delay_s``, then ``after`` from its time 0.

    The time law interface of the executor (``at(t) -> (u, du/dt, d2u/dt2)``, ``duration``);
    ``after`` starts where ``before`` is at ``t0 + delay_s`` (the caller plans it so).
    """

    def __init__(self, before: MotionLaw, t0: float, delay_s: float, after: MotionLaw) -> None:
        self.before = before
        self.t0 = float(t0)
        self.delay_s = float(delay_s)
        self.after = after
        self.duration = self.delay_s + float(after.duration)

    def at(self, t: float) -> tuple[float, float, float]:
        if t < self.delay_s:
            return self.before.at(self.t0 + max(t, 0.0))
        return self.after.at(t - self.delay_s)
