# act_node parameters for the 7-axis arm (KUKA LBR iiwa 14 class).
#   act_node --ros-args -r __ns:=/arm1 --params-file config/params/articulated_7axis.yaml
#   actctl up config/params/articulated_7axis.yaml --namespace /arm1
# "/**" applies to the node whatever its namespace; every name and value is checked at start
# (README "Running the node" lists them all). Values shown are the defaults except robot.
/**:
  ros__parameters:
    robot: articulated_7axis
    units: mm_deg              # every ACT field in mm and deg (si: m and rad)
    realtime: true
    time_scale: 1.0            # != 1: simulated time, published on /clock
    joint_state_rate_hz: 0.0   # 0 = every command cycle
    pose_rate_hz: 50.0
    status_rate_hz: 20.0
    frame_prefix: auto         # the namespace + "/" (arm1/base_link ... arm1/tcp)
    publish_tf: true
    tf_rate_hz: 50.0
    diagnostics_rate_hz: 1.0
