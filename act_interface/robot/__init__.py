"""Robot kinds and configs: the seven arms' YAML + URDF, loaded into frozen dataclasses."""

from act_interface.robot.config import (
                                        CONFIG_DIR,
                                        GripperSpec,
                                        JointSpec,
                                        RobotConfig,
                                        available_configs,
                                        load_config,
)

__all__ = ['CONFIG_DIR', 'GripperSpec', 'JointSpec', 'RobotConfig', 'available_configs',
           'load_config']
