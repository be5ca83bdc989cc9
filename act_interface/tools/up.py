"""``actctl up PARAMS.yaml``: start every arm of a params file, each its own ``act_node``
process, and stop them all cleanly (this machine's ``ros2 launch``).

The file is checked first (:func:`act_interface.ros.params_file.read_arms`): a bad file starts
nothing.  Each arm runs ``act_node --ros-args -r __ns:=NS [-r __node:=NAME] --params-file
FILE`` in a session of its own (a Ctrl-C in the terminal reaches ``actctl`` alone, which then
sends each node one SIGINT: the node's ordered shutdown, its bag finalised) and dies with
``actctl`` if that is killed (``PR_SET_PDEATHSIG``).  When every arm answers ``getState`` it
prints ``ready``; it runs until Ctrl-C / SIGTERM, ``--duration``, or an arm exits (then the
others are stopped too and the exit code is 1).
"""

from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import sys
import threading
import time

from act_interface.ros.params_file import DEFAULT_NODE_NAME, read_arms

__all__ = ['arm_command', 'start_arms', 'stop_arms', 'up']

STOP_TIMEOUT_S = 20.0
_PR_SET_PDEATHSIG = 1


def arm_command(arm, params_file: str, record_dir: str | None = None) -> list[str]:
    """The ``act_node`` command line of one arm."""
    cmd = [sys.executable, '-m', 'act_interface.ros.main', '--ros-args',
           '-r', f'__ns:={arm.namespace or "/"}']
    if arm.node_name != DEFAULT_NODE_NAME:
        cmd += ['-r', f'__node:={arm.node_name}']
    cmd += ['--params-file', os.path.abspath(params_file)]
    if record_dir:
        stem = arm.namespace.strip('/').replace('/', '_') or arm.node_name
        cmd += ['-p', f'record:={os.path.join(os.path.abspath(record_dir), stem + ".mcap")}']
    return cmd


def _die_with_parent() -> None:
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)
    except (OSError, AttributeError):  # not Linux: the session of its own still holds
        pass


def start_arms(arms, params_file: str, record_dir: str | None = None) -> list:
    """Start one process per arm; ``[(arm, Popen), ...]``."""
    if record_dir:
        os.makedirs(record_dir, exist_ok=True)
    return [(arm, subprocess.Popen(arm_command(arm, params_file, record_dir),
                                   start_new_session=True, preexec_fn=_die_with_parent))
            for arm in arms]


def stop_arms(procs, timeout: float = STOP_TIMEOUT_S) -> dict:
    """SIGINT to every running arm, then wait (SIGKILL after ``timeout``); ``{ns: code}``."""
    for _, p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    codes = {}
    t_end = time.monotonic() + timeout
    for arm, p in procs:
        try:
            codes[arm.namespace or '/'] = p.wait(timeout=max(0.1, t_end - time.monotonic()))
        except subprocess.TimeoutExpired:
            p.kill()
            codes[arm.namespace or '/'] = p.wait()
    return codes


def _wait_ready(arms, timeout: float, stop: threading.Event, procs) -> bool:
    """True when every arm answers getState (False: timeout, stop, or an arm exited)."""
    import rclpy

    from act_interface.ros.client import ActClient
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    clients = [ActClient(a.namespace, node_name=f'actctl_up_{i}', context=ctx)
               for i, a in enumerate(arms)]
    try:
        t_end = time.monotonic() + timeout
        pending = list(clients)
        while pending and not stop.is_set() and time.monotonic() < t_end:
            if any(p.poll() is not None for _, p in procs):
                return False
            pending = [c for c in pending if not c.wait_for_node(timeout=0.5)]
        return not pending
    finally:
        for c in clients:
            c.close()
        rclpy.try_shutdown(context=ctx)


def up(params_file: str, namespace: str = '', record_dir: str | None = None,
       duration: float | None = None, ready_timeout: float = 60.0, out=print) -> int:
    """Run the arms of ``params_file`` until a signal, ``duration`` or an arm's exit.

    :returns: 0 (all stopped cleanly), 1 (an arm failed or exited on its own), 3 (an arm
        did not answer within ``ready_timeout``).
    :raises ParamsFileError: the file is bad (nothing is started).
    """
    arms = read_arms(params_file, namespace)
    from act_interface.ros import env as ros_env
    ros_env.configure()  # the arms inherit the discovery settings
    stop = threading.Event()
    previous = {s: signal.signal(s, lambda *_: stop.set()) for s in (signal.SIGINT,
                                                                      signal.SIGTERM)}
    procs = start_arms(arms, params_file, record_dir)
    rc = 0
    try:
        for arm, p in procs:
            robot = arm.parameters.get('robot', 'articulated_6axis')
            out(f'actctl up: {arm.namespace or "/"}/{arm.node_name} ({robot}) pid {p.pid}')
        if _wait_ready(arms, ready_timeout, stop, procs):
            out(f'actctl up: ready, {len(arms)} arm(s) answer; Ctrl-C stops them')
        elif not stop.is_set():
            rc = 3 if all(p.poll() is None for _, p in procs) else 1
            out('actctl up: ' + (f'not every arm answered within {ready_timeout:g} s'
                                 if rc == 3 else 'an arm exited before it was ready'))
        t_end = None if duration is None else time.monotonic() + duration
        while rc == 0 and not stop.is_set() and (t_end is None or time.monotonic() < t_end):
            if any(p.poll() is not None for _, p in procs):
                rc = 1
                break
            stop.wait(0.2)
    finally:
        exited = {arm.namespace or '/': p.returncode for arm, p in procs
                  if p.poll() is not None}
        codes = stop_arms(procs)
        for s, h in previous.items():
            signal.signal(s, h)
    for ns, code in codes.items():
        note = ' (exited on its own)' if ns in exited else ''
        out(f'actctl up: {ns} stopped, exit code {code}{note}')
    if rc == 0 and any(codes.values()):
        rc = 1
    return rc
