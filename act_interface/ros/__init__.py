"""The ROS 2 layer (rclpy): the node, its parameters, message conversion, the client.

Import its modules directly (``act_interface.ros.node``): this package imports nothing at
load, so ``act_interface.ros.env`` can configure DDS before rclpy is imported.
"""
