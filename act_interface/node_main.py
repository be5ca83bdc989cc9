"""Console script ``act_node``: run one ACT arm node until SIGINT / SIGTERM.

Example: ``act_node --ros-args -r __ns:=/arm1 -p robot:=scara_4axis -p record:=run.mcap``
"""

from __future__ import annotations

import sys


def main(argv=None) -> int:
    from act_interface import ros_env
    ros_env.configure()  # DDS on loopback before rclpy starts

    import rclpy
    from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor

    from act_interface.errors import ActError
    from act_interface.node import ActNode

    rclpy.init(args=sys.argv if argv is None else argv)
    try:
        node = ActNode()
    except (ActError, ValueError, OSError) as exc:
        print(f'act_node: cannot start: {exc}', file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    executor = MultiThreadedExecutor(num_threads=8 + node.cfg.queue_depth)
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
