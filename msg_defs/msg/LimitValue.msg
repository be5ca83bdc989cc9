# ACT LimitValue: a soft limit range [deg | mm] (rad | m with units:=si).
float64 upper
float64 lower
