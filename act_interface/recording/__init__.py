"""Recording: rosbag2-compatible MCAP written with exact CDR, read back with recovery.

No rclpy here; playing a bag onto ROS topics is the ROS layer's (``act_interface.ros``).
"""

from act_interface.recording.recorder import (
                                              BagRecorder,
                                              QosSpec,
                                              RecorderError,
                                              RecorderStats,
                                              exact_cdr,
                                              message_class,
                                              message_definition,
                                              parse_qos_profiles,
                                              qos_profiles_yaml,
                                              type_hash,
                                              type_name_of,
)

__all__ = ['BagRecorder', 'QosSpec', 'RecorderError', 'RecorderStats', 'exact_cdr',
           'message_class', 'message_definition', 'parse_qos_profiles', 'qos_profiles_yaml',
           'type_hash', 'type_name_of']
