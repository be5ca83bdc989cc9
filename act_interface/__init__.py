"""act_interface: the ACT interface (JARA Manipulator Common Interface) on ROS 2 Jazzy."""

__version__ = '0.1.0'
