# Two arms in one cell and one TF tree: a 6-axis arm and a SCARA facing each other, 1.2 m apart.
#   actctl up config/params/two_arms.yaml            (this machine: two act_node processes)
#   ros2 launch act_interface two_arms.launch.py     (a full ROS 2 install)
# Each "/NAMESPACE/act_interface" entry is one arm; "/**" holds what both share and comes
# first (an arm's own entry overrides it). Frames: left/base_link ... left/tcp and
# right/base_link ... right/tcp, both under world.
/**:
  ros__parameters:
    world_frame: world
    time_scale: 1.0
    tf_rate_hz: 50.0
/left/act_interface:
  ros__parameters:
    robot: articulated_6axis
    base_link_in_world: [0.0, 0.6, 0.0, 0.0, 0.0, -1.5707963267948966]  # x y z (m), roll pitch yaw (rad): facing -y
/right/act_interface:
  ros__parameters:
    robot: scara_4axis
    base_link_in_world: [0.0, -0.6, 0.0, 0.0, 0.0, 1.5707963267948966]   # facing +y, the left arm
