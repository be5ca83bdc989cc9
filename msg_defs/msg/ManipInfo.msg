# ACT ManipInfo ("manufactur" keeps the IDL spelling).
string manufactur
string type
uint32 axis_num   # arm axes, gripper excluded
uint32 cmd_cycle  # command cycle [ms]
bool is_gripper
