"""What every ``actctl`` subcommand shares: its exit codes and starting ROS on loopback.

Its own module so that the subcommand modules (``cli``, ``trajectory_cmd``, ...) import it
rather than each other.
"""

from __future__ import annotations

__all__ = ['EXIT_NG', 'EXIT_NO_NODE', 'EXIT_OK', 'EXIT_USAGE', 'start_ros']

#: 0 success, 1 the node answered an error / a check failed, 2 bad arguments, 3 no node answered.
EXIT_OK, EXIT_NG, EXIT_USAGE, EXIT_NO_NODE = 0, 1, 2, 3


def start_ros():
    """Settle DDS discovery (:func:`act_interface.ros.env.configure`), then ``rclpy.init()``;
    returns the ``rclpy`` module (imported here, after the settings)."""
    from act_interface.ros import env as ros_env
    ros_env.configure()
    import rclpy
    rclpy.init()
    return rclpy
