"""Robot kinds and configs: the seven arms' YAML + URDF, loaded into frozen dataclasses.

- :mod:`~act_interface.robot.config`: the dataclasses (:class:`RobotConfig`, ...), SI.
- :mod:`~act_interface.robot.loader`: :func:`load_config` (validation, ACT units -> SI).
- :mod:`~act_interface.robot.kinds`: the per-kind table (kept target components, Cartesian
  operations, posture bits) and the struct_flag bit constants.
"""

from act_interface.robot.config import (
    CONFIG_DIR,
    GripperSpec,
    JointSpec,
    RobotConfig,
    available_configs,
)
from act_interface.robot.kinds import (
    ABOVE,
    ALL_BITS,
    BELOW,
    ELBOW_FREE,
    FLIP,
    LEFTY,
    NOFLIP,
    POSTURE_PAIRS,
    RIGHTY,
    KindSpec,
    kind_of,
    kind_with_axes,
)
from act_interface.robot.loader import load_config

__all__ = ['ABOVE', 'ALL_BITS', 'BELOW', 'CONFIG_DIR', 'ELBOW_FREE', 'FLIP', 'GripperSpec',
           'JointSpec', 'KindSpec', 'LEFTY', 'NOFLIP', 'POSTURE_PAIRS', 'RIGHTY', 'RobotConfig',
           'available_configs', 'kind_of', 'kind_with_axes', 'load_config']
