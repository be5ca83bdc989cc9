"""The ACT operations on plain values, free of ROS: dispatch, queue, safety, settings."""

from act_interface.core.actcore import ActCore
from act_interface.core.types import (
                                      AlarmInfo,
                                      Answer,
                                      CarPos,
                                      CartSpeed,
                                      Limit,
                                      ManipInfoData,
                                      MotionRecord,
                                      Snapshot,
)

__all__ = ['ActCore', 'AlarmInfo', 'Answer', 'CarPos', 'CartSpeed', 'Limit', 'ManipInfoData',
           'MotionRecord', 'Snapshot']
