"""Launch every arm of a params file, by default two arms in one TF tree (full ROS 2 install;
on this machine ``actctl up config/params/two_arms.yaml`` does the same).

    ros2 launch act_interface two_arms.launch.py
    ros2 launch act_interface two_arms.launch.py params_file:=my_cell.yaml record_dir:=/tmp

One act_node per ``/NAMESPACE/NODE`` entry of the file (``config/params/two_arms.yaml``: a
6-axis arm in /left and a SCARA in /right under the frame ``world``), each with the whole file
as its parameters; ``record_dir`` records each arm to ``DIR/NAMESPACE.mcap``.  The file is
checked as ``actctl up`` checks it: a bad one launches nothing.
"""

# ruff: noqa: I001 (this folder's name makes ruff take the ROS package `launch` for ours)
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from act_interface.ros.params_file import read_arms


def _default_params_file() -> str:
    try:
        share = get_package_share_directory('act_interface')
    except Exception:  # noqa: BLE001 - not installed: the source tree's copy
        share = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    return os.path.join(share, 'config', 'params', 'two_arms.yaml')


def arm_nodes(context, *args, **kwargs):
    """One act_node per arm of the params file (an OpaqueFunction)."""
    path = LaunchConfiguration('params_file').perform(context)
    record_dir = LaunchConfiguration('record_dir').perform(context)
    nodes = []
    for arm in read_arms(path):
        parameters = [path]
        if record_dir:
            stem = arm.namespace.strip('/').replace('/', '_') or arm.node_name
            parameters.append({'record': os.path.join(record_dir, stem + '.mcap')})
        nodes.append(Node(package='act_interface', executable='act_node', name=arm.node_name,
                          namespace=arm.namespace, parameters=parameters, output='screen'))
    return nodes


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument('params_file', default_value=_default_params_file(),
                              description='a ros__parameters file with one entry per arm'),
        DeclareLaunchArgument('record_dir', default_value='',
                              description='record each arm to DIR/NAMESPACE.mcap ("" = off)'),
        OpaqueFunction(function=arm_nodes)])
