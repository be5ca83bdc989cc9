# ACT Alarm.
# AlarmType
uint8 FAULT=0
uint8 WARNING=1
uint8 UNKNOWN=2
# Alarm codes of the spec
uint32 EMERGENCY_STOP=1
uint32 OVERLOAD=2
uint32 OVERSPEED=3
uint32 JOINT_SOFT_LIMIT=4
uint32 CARTESIAN_SOFT_LIMIT=5
# Project-specific codes (from 0x400)
uint32 TRACKING_ERROR=1024
uint32 COLLISION=1025
uint32 SIMULATION_FAULT=1026

uint32 code
uint8 type
string description
