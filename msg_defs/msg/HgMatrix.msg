# ACT HgMatrix: the top three rows of a 4x4 homogeneous transform [R | t], row-major:
#   r00 r01 r02 x   r10 r11 r12 y   r20 r21 r22 z
# x, y, z in mm (or m with the node parameter units:=si). Columns of R are the
# frame's axes expressed in the reference frame.
float64[12] data
