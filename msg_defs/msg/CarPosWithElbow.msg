# ACT CarPosWithElbow: a control point pose with the 7-axis elbow swivel angle and a posture.
HgMatrix car_pos
float64 elbow        # swivel angle [deg] (rad with units:=si); used by 7-axis arms only
uint32 struct_flag   # posture bits, see the STRUCT_* constants; 0 = nearest to the current joints

uint32 STRUCT_NEAREST=0
uint32 STRUCT_RIGHTY=1
uint32 STRUCT_LEFTY=2
uint32 STRUCT_ELBOW_ABOVE=4
uint32 STRUCT_ELBOW_BELOW=8
uint32 STRUCT_WRIST_NO_FLIP=16
uint32 STRUCT_WRIST_FLIP=32
uint32 STRUCT_ELBOW_FREE=64
