"""Launch one ACT arm (a full ROS 2 install; on this machine: ``actctl up`` or ``act_node``).

    ros2 launch act_interface act.launch.py robot:=scara_4axis namespace:=arm1
    ros2 launch act_interface act.launch.py params_file:=config/params/articulated_7axis.yaml \\
        namespace:=arm2 record:=/tmp/arm2.mcap

Arguments (each '' by default = not given): ``robot`` (a config name or YAML path),
``namespace``, ``params_file`` (a ros__parameters file, config/params/), ``record`` (a bag
path).  ``robot`` and ``record`` override what the params file says.  The node keeps the
user's DDS discovery settings (README "Two computers").
"""

# ruff: noqa: I001 (this folder's name makes ruff take the ROS package `launch` for ours)
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

ARGUMENTS = (
    ('robot', 'robot config: a name in config/ or a YAML path ("" = the params file\'s, '
              'else articulated_6axis)'),
    ('namespace', 'the arm\'s namespace, e.g. arm1 ("" = the root)'),
    ('params_file', 'a ros__parameters YAML file, e.g. config/params/scara_4axis.yaml'),
    ('record', 'record an MCAP bag to this path ("" = off)'),
)


def act_node(context, *args, **kwargs):
    """The act_node of the arguments (an OpaqueFunction: an empty argument is left out)."""
    value = {name: LaunchConfiguration(name).perform(context) for name, _ in ARGUMENTS}
    parameters = [value['params_file']] if value['params_file'] else []
    overrides = {k: value[k] for k in ('robot', 'record') if value[k]}
    if overrides:
        parameters.append(overrides)
    return [Node(package='act_interface', executable='act_node', name='act_interface',
                 namespace=value['namespace'], parameters=parameters, output='screen')]


def generate_launch_description():
    return LaunchDescription(
        [DeclareLaunchArgument(name, default_value='', description=text)
         for name, text in ARGUMENTS] + [OpaqueFunction(function=act_node)])
