"""Executor: the planned motions run, one command cycle at a time.

:class:`MotionExecutor` is the bounded queue of :class:`~act_interface.motion.Motion` the core
steps once per cycle (pause, resume, stop and replacement on the motions' own paths); it imports
``motion/`` and nothing in ``motion/`` imports it, so planning never depends on running."""

from act_interface.executor.motion_executor import EndState, MotionExecutor, Setpoint, Takeover

__all__ = ['EndState', 'MotionExecutor', 'Setpoint', 'Takeover']
