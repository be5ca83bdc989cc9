# The node's status topic: the getState bits, alarms, queue and pose, in ACT units.
# State bits (getState)
uint32 SERVO_ON=1
uint32 MOVING=2
uint32 ALARM=4
uint32 BUFFER_FULL=8
uint32 PAUSED=16

std_msgs/Header header
uint32 state
Alarm[] alarms
uint32 queue_length       # motions waiting, the running one excluded
uint32 queue_depth        # capacity of the motion queue
float64 progress          # 0..1 of the running motion (0 when idle)
float64[] joint_pos       # measured J1..Jn in ACT units (gripper excluded)
float64 gripper_ratio     # measured gripper opening [%]
CarPosWithElbow car_pos   # measured control point pose in ACT units
uint32 spd_ratio_joint    # [%]
uint32 spd_ratio_cartesian  # [%]
string units              # "mm_deg" or "si": the units of every ACT field above
