"""Console script ``act_node``: run one ACT arm node until SIGINT / SIGTERM.

Example: ``act_node --ros-args -r __ns:=/arm1 -p robot:=scara_4axis -p record:=run.mcap``

Shutdown order (the first SIGINT/SIGTERM): the control loop stops, every action goal in
flight is aborted and answered, the executor stops, the bag is finalised and the simulation
closed, and only then the ROS context goes; exit code 0. A second signal during that exits at
once (code 130); the bag stays readable (its chunks are complete on disk,
``docs/recording.md``).
"""

from __future__ import annotations

import gc
import os
import signal
import sys
import threading

__all__ = ['FORCED_EXIT', 'main']

FORCED_EXIT = 130


def main(argv=None) -> int:  # ~60 lines: the start and shutdown order read top to bottom
    from act_interface.ros import env as ros_env
    try:
        ros_env.configure()  # discovery (loopback unless the user chose) before rclpy starts
    except ros_env.NetworkDiscoveryError as exc:
        print(f'act_node: cannot start: {exc}', file=sys.stderr)
        return 2

    import rclpy
    from rclpy.exceptions import ParameterException
    from rclpy.signals import SignalHandlerOptions

    from act_interface.errors import ActError
    from act_interface.ros.node import ActNode

    # rclpy's own handlers would shut the context down while the control loop still publishes;
    # this process orders the shutdown itself.
    rclpy.init(args=sys.argv if argv is None else argv,
               signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()

    def on_signal(signum, _frame):
        if stop.is_set():
            os._exit(FORCED_EXIT)  # a second signal: at once
        stop.set()

    # Before the node is built: a signal during the start (the bag already open) must end in
    # the same ordered shutdown, not in the default handler's exit without finalising.
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    try:
        node = ActNode()
    except (ActError, ValueError, OSError, ParameterException) as exc:
        print(f'act_node: cannot start: {exc}', file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    node.get_logger().info(ros_env.describe_discovery(os.environ))
    spinner = node.spin(on_exit=stop.set)
    # What the start built (models, modules, messages) lives as long as the process: frozen,
    # a full garbage collection no longer walks it (17-35 ms here: a stall of the control
    # loop; after the freeze well under 0.1 ms).
    gc.freeze()
    try:
        while not stop.wait(0.5):  # the main thread stays in Python: signals arrive at once
            pass
    except KeyboardInterrupt:
        pass
    finally:
        node.end_goals(timeout_s=5.0)  # stops the control loop first
        spinner.stop(timeout=5.0)
        node.destroy_node()
        rclpy.try_shutdown()
        gc.unfreeze()  # collectable again at exit (nanobind would report frozen ones as leaks)
    return 0


if __name__ == '__main__':
    sys.exit(main())
