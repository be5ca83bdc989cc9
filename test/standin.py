"""A stand-in robot for the ros2_control backend's tests: the project's own simulation node in
another process and namespace, serving what a ros2_control arm serves.

``StandIn('articulated_6axis')`` starts ``act_node`` in ``/robot`` with
``trajectory_controller_prefix:=arm_controller`` and ``gripper_controller_prefix:=
gripper_controller``: ``/robot/arm_controller/follow_joint_trajectory`` (FollowJointTrajectory,
as ros2_controllers' joint_trajectory_controller), ``/robot/arm_controller/joint_trajectory``
(its topic), ``/robot/joint_states`` (as joint_state_broadcaster) and
``/robot/gripper_controller/gripper_cmd`` (GripperCommand).  Its servo is switched on (a
ros2_control arm's controllers are active once loaded).  :func:`act_params` are the ACT node's
parameters that point its ros2_control backend at it.
"""

from __future__ import annotations

import os
import pathlib
import signal
import subprocess
import sys

import rclpy
from ros_helpers import START_S, WAIT_S, wait_until

from act_interface.ros.client import ActClient

__all__ = ['StandIn', 'act_params']

REPO = pathlib.Path(__file__).resolve().parents[1]
ARM_PREFIX = 'arm_controller'
GRIPPER_PREFIX = 'gripper_controller'
#: the stand-in's max_catch_up_s (s): a trajectory controller samples its trajectory by the
#: clock, so its arm never runs late behind a stamped plan; a simulation that drops the time
#: of a stall runs the rest of its goal that late (measured: a goal run over 4 s late, J5
#: 1.31 deg off every ACT command of a 4 s window, under three CPU hogs)
CATCH_UP_S = 5.0


def act_params(namespace: str = '/robot', mode: str = 'stream', timeout_s: float = 2.0,
               gripper: bool = True, window_s: float = 8.0, lead_s: float | None = None,
               every: int = 25, arrival_s: float = 10.0) -> dict:
    """The ACT node's parameters for a ros2_control backend on the stand-in in ``namespace``.

    The stand-in plans each goal it accepts (its collision check, limits: tens of ms, more on
    a loaded machine), so its arm may lag the ACT command by a good part of a second: the
    tracking window is wide here (a real JTC accepts in well under a millisecond).  For the
    same reason every change of plan is announced ``lead_s`` ahead (``command_lead_s``): the
    stand-in takes a new trajectory from its own commanded state after planning and checking
    it, and refuses one it could only reach by exceeding a joint's limits; a real JTC takes it
    at its next update.  And it plans each one (~15 ms of wall clock): streamed every
    ``every`` cycles, not every cycle (a newer trajectory that comes before the last one took
    over replaces it before it ran).

    Both nodes run on the wall clock, each in its own process: on a loaded machine (two cores,
    other work) either loop stalls and drops the time it cannot catch up (``max_catch_up_s``),
    and the stand-in's arm then lags the ACT command by more than a second (measured: 1.1-1.3
    deg off every command of a 1 s window, at four busy processes on two cores).  The window
    (``window_s``), the lead and the time to arrive (``arrival_s``) are therefore wide: these
    tests are about the connection; the tracking rule has its own (test_backend.py).  The
    stand-in catches up stalls of up to :data:`CATCH_UP_S`, and the window is wider still:
    the ACT node in the test process beside the kit's clients drops time too (measured
    under four CPU hogs: 4 s of every 5 s), and its arm is then that far ahead of it.

    The lead (default) is 0.5 s in ``stream`` mode, 1 s in ``goal`` mode.  A goal comes once
    per motion and the stand-in plans it whole; one that comes after the hold it starts with
    has ended can only jump to its path, and is refused.  Measured: at four busy processes a
    goal received 0.46 s after its stamp and taken over 0.57 s after it; in a CI run (the
    ACT node in the test process beside the kit's clients) one received 1.36 s after it: the
    conformance kits in goal mode give 2 s.  (2 s for every goal-mode test raised tracking
    alarms of about 1 deg on J5 in 3 of 6 runs of the stall test, 1 s in none of 5.)
    """
    if lead_s is None:
        lead_s = 1.0 if mode == 'goal' else 0.5
    return dict(backend='ros2_control', command_mode=mode,
                controller_action=f'{namespace}/{ARM_PREFIX}/follow_joint_trajectory',
                controller_topic=f'{namespace}/{ARM_PREFIX}/joint_trajectory',
                joint_states_topic=f'{namespace}/joint_states',
                gripper_action=f'{namespace}/{GRIPPER_PREFIX}/gripper_cmd' if gripper else '',
                feedback_timeout_s=timeout_s, tracking_window_s=window_s,
                command_lead_s=lead_s, stream_every_cycles=every,
                arrival_timeout_s=arrival_s)


class StandIn:
    """The stand-in robot: an ``act_node`` process (simulation backend) and a client of it.

    :param robot: its robot config. :param namespace: its namespace. :param time_scale: as
        the ACT node's.  1 (the default): both on the wall clock.  Two nodes on simulated time
        keep their own clocks, which drift apart as either loop falls behind on a loaded
        machine; the trajectories stamped on the arm's clock then arrive early or late.
    :param log_path: where its output goes (read on failure).
    :param params: more ``name:=value`` parameters; :param remaps: ``from:=to`` remappings.
    """

    def __init__(self, robot: str, log_path, namespace: str = '/robot',
                 time_scale: float = 1.0, params=(), remaps=()):
        self.robot = robot
        self.namespace = namespace
        self.time_scale = time_scale
        self.log_path = pathlib.Path(log_path)
        self.params = list(params)
        self.remaps = list(remaps)
        self.proc = None
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx)
        self.client = None
        self.start()

    def start(self) -> None:
        """Start the process (again), wait until it answers, servo on.  A new client each
        time: the old one's endpoints still match the killed process's until its lease ends."""
        if self.client is not None:
            self.client.close()
        self.client = ActClient(self.namespace, node_name='standin_client', context=self.ctx)
        args = [sys.executable, '-m', 'act_interface.ros.main', '--ros-args',
                '-r', f'__ns:={self.namespace}', '-p', f'robot:={self.robot}',
                '-p', f'time_scale:={self.time_scale}',
                '-p', f'trajectory_controller_prefix:={ARM_PREFIX}',
                '-p', f'gripper_controller_prefix:={GRIPPER_PREFIX}',
                # a controller samples its trajectory by the clock: after a stall the stand-in
                # runs the missed cycles rather than run its arm that late behind the command
                '-p', f'max_catch_up_s:={CATCH_UP_S}']
        for p in self.params:
            args += ['-p', p]
        for r in self.remaps:
            args += ['-r', r]
        with open(self.log_path, 'a') as log:
            self.proc = subprocess.Popen(args, cwd=REPO, stdout=log, stderr=subprocess.STDOUT,
                                         start_new_session=True, env=os.environ.copy())
        if not self.client.wait_for_node(timeout=START_S):
            raise RuntimeError(f'the stand-in did not come up: {self.log()}')
        wait_until(lambda: self.client.call('servoON', timeout=WAIT_S).return_id.id == 0,
                   what='the stand-in accepts servoON')

    def call(self, name: str, **kw):
        kw.setdefault('timeout', WAIT_S)
        return self.client.call(name, **kw)

    def log(self) -> str:
        return self.log_path.read_text()[-4000:] if self.log_path.exists() else ''

    def kill(self) -> None:
        """kill -9: the arm's driver dies (no goodbye on the graph)."""
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait(timeout=WAIT_S)

    def stop(self) -> int:
        """SIGINT (an ordered shutdown); the exit code."""
        if self.proc is None or self.proc.poll() is not None:
            return self.proc.returncode if self.proc else 0
        self.proc.send_signal(signal.SIGINT)
        try:
            return self.proc.wait(timeout=WAIT_S)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            return self.proc.wait()

    def close(self) -> None:
        self.stop()
        self.client.close()
        rclpy.try_shutdown(context=self.ctx)
