"""Reading recorded bags: the functions the ``actctl`` subcommands and tools call.

Every path is one ``.mcap`` file, or a bag directory holding exactly one (:func:`resolve`).

- :func:`read_messages` — every message in file order, raw CDR (tolerant: a file cut short by
  ``kill -9`` yields every message of every complete chunk, then stops without error);
  :func:`scan` — what the file holds.
- :func:`decode_messages` — (raw, decoded) pairs, decoded with ``rosbags`` from the bag's own
  definitions (no ROS message packages needed).
- :func:`info` — topics, types, counts, duration, start/end, compression, like
  ``ros2 bag info``; :func:`format_info` renders it as text.
- :func:`plot` — a PNG of joint positions and velocities over time and the control point's
  path in 3-D.
- :func:`repair` — rewrites a crashed recording as a complete bag (for tools that need the
  summary, such as ``ros2 bag``).

Publishing a bag onto ROS topics is the ROS layer's: :func:`act_interface.ros.replay.replay`.
"""

from act_interface.recording.decode import Decoder, decode_messages
from act_interface.recording.errors import BagError
from act_interface.recording.info import format_info, info
from act_interface.recording.plot import JOINT_STATE_TYPE, POSE_TYPES, PlotResult, plot
from act_interface.recording.reader import (
    MCAP_MAGIC,
    BagMessage,
    ScanResult,
    TopicInfo,
    normalise_topics,
    read_messages,
    resolve,
    scan,
)
from act_interface.recording.repair import repair
from act_interface.recording.summary import topics_of

__all__ = ['JOINT_STATE_TYPE', 'MCAP_MAGIC', 'POSE_TYPES', 'BagError', 'BagMessage', 'Decoder',
           'PlotResult', 'ScanResult', 'TopicInfo', 'decode_messages', 'format_info', 'info',
           'normalise_topics', 'plot', 'read_messages', 'repair', 'resolve', 'scan', 'topics_of']
