"""Recording: rosbag2-compatible MCAP written with exact CDR, read back with recovery.

Writing (this root): :class:`BagRecorder` (``writer``), :func:`exact_cdr` (``cdr``), type
names, definitions and hashes (``schema``), QoS (``qos``), the ``rosbag2`` metadata record
(``rosbag2``).  Reading: the :mod:`~act_interface.recording.bag` facade (``bag.read_messages``,
``bag.info``, ``bag.plot``, ``bag.repair``...; modules ``reader``, ``summary``, ``decode``,
``info``, ``plot``, ``repair``).  The reading functions are not re-exported here: ``info``,
``plot`` and ``repair`` share their modules' names.

No rclpy here; playing a bag onto ROS topics is the ROS layer's (``act_interface.ros.replay``).
"""

from act_interface.recording import bag
from act_interface.recording.cdr import exact_cdr
from act_interface.recording.errors import BagError, RecorderError
from act_interface.recording.qos import (
    QOS_PRESETS,
    QosSpec,
    parse_qos_profiles,
    qos_profiles_yaml,
)
from act_interface.recording.schema import (
    message_class,
    message_definition,
    share_directory,
    type_hash,
    type_name_of,
)
from act_interface.recording.writer import BagRecorder, RecorderStats

__all__ = ['QOS_PRESETS', 'BagError', 'BagRecorder', 'QosSpec', 'RecorderError', 'RecorderStats',
           'bag', 'exact_cdr', 'message_class', 'message_definition', 'parse_qos_profiles',
           'qos_profiles_yaml', 'share_directory', 'type_hash', 'type_name_of']
