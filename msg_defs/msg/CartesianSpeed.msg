# ACT CartesianSpeed.
float64 translation  # [mm/s] (m/s with units:=si)
float64 rotation     # [deg/s] (rad/s with units:=si)
