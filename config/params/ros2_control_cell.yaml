# act_node on a real arm through ros2_control (docs/hardware.md): the ACT interface in /act,
# the arm's driver (e.g. ur_robot_driver) in the root namespace with its controllers loaded.
#   act_node --ros-args -r __ns:=/act --params-file config/params/ros2_control_cell.yaml
#   actctl up config/params/ros2_control_cell.yaml --namespace /act
# "/**" applies to the node whatever its namespace; every name and value is checked at start.
/**:
  ros__parameters:
    # A robot config whose URDF joints carry the names the arm's controllers use (UR:
    # shoulder_pan_joint ... wrist_3_joint): docs/hardware.md "A robot config for your arm".
    robot: articulated_6axis
    backend: ros2_control
    # stream: every command cycle the next 10 setpoints on controller_topic (as MoveIt Servo);
    # goal: each motion, pause brake and resume as one FollowJointTrajectory goal.
    command_mode: stream
    controller_action: /scaled_joint_trajectory_controller/follow_joint_trajectory
    controller_topic: /scaled_joint_trajectory_controller/joint_trajectory
    joint_states_topic: /joint_states        # joint_state_broadcaster's
    gripper_action: ''                       # e.g. /gripper_controller/gripper_cmd
    feedback_timeout_s: 0.1                  # joint_states older than this: alarm 0x404
    # A real arm settles within its encoder resolution and servo error, not within the
    # simulation's 1e-5 rad: a motion has ended once every joint is this close to its end.
    arrival_tolerance_rad: 0.0005
    arrival_tolerance_m: 0.00005
    arrival_timeout_s: 2.0
    realtime: true                           # required with ros2_control
    time_scale: 1.0                          # the arm runs in wall-clock time
    collision_check: true                    # self / floor at planning time; add "objects"
    publish_tf: true                         # act/base_link ... act/tcp beside the driver's TF
