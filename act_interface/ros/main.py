"""Console script ``act_node``: run one ACT arm node until SIGINT / SIGTERM.

Example: ``act_node --ros-args -r __ns:=/arm1 -p robot:=scara_4axis -p record:=run.mcap``

Shutdown order (the first SIGINT/SIGTERM): the control loop stops, every action goal in
flight is aborted and answered, the executor stops, the bag is finalised and the simulation
closed, and only then the ROS context goes; exit code 0. A second signal during that exits at
once (code 130); the bag stays readable (its chunks are complete on disk,
``docs/recording.md``).
"""

from __future__ import annotations

import os
import signal
import sys
import threading

__all__ = ['FORCED_EXIT', 'main']

FORCED_EXIT = 130


def main(argv=None) -> int:
    from act_interface.ros import env as ros_env
    ros_env.configure()  # DDS on loopback before rclpy starts

    import rclpy
    from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    from act_interface.errors import ActError
    from act_interface.ros.node import ActNode

    # rclpy's own handlers would shut the context down while the control loop still publishes;
    # this process orders the shutdown itself.
    rclpy.init(args=sys.argv if argv is None else argv,
               signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = ActNode()
    except (ActError, ValueError, OSError) as exc:
        print(f'act_node: cannot start: {exc}', file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    stop = threading.Event()

    def on_signal(signum, _frame):
        if stop.is_set():
            os._exit(FORCED_EXIT)  # a second signal: at once
        stop.set()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    executor = MultiThreadedExecutor(num_threads=8 + node.cfg.queue_depth)
    executor.add_node(node)

    def spin():
        try:
            executor.spin()
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        finally:
            stop.set()

    spinner = threading.Thread(target=spin, name='act_executor', daemon=True)
    spinner.start()
    try:
        while not stop.wait(0.5):  # the main thread stays in Python: signals arrive at once
            pass
    except KeyboardInterrupt:
        pass
    finally:
        node.end_goals(timeout_s=5.0)  # stops the control loop first
        executor.shutdown(timeout_sec=5.0)
        spinner.join(timeout=5.0)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
