"""Rewriting a bag (typically one cut short by a crash) as a complete, finalised one."""

from __future__ import annotations

import os

from act_interface.recording.errors import BagError
from act_interface.recording.info import info
from act_interface.recording.qos import QosSpec, parse_qos_profiles
from act_interface.recording.reader import read_messages, scan
from act_interface.recording.writer import BagRecorder

__all__ = ['repair']


def repair(path, out_path, compression: str = 'zstd') -> dict:
    """Rewrite a bag (typically one cut short by a crash) as a complete, finalised one.

    Every recoverable message is copied with its topic, type, definition, offered QoS, log and
    publish times, so that readers that need a summary (``ros2 bag``, rosbags, the mcap
    library's seeking reader) accept the result.

    :returns: :func:`info` of the new file.
    :raises BagError: ``out_path`` is ``path``, or the source is not MCAP.
    """
    if os.path.abspath(os.fspath(path)) == os.path.abspath(os.fspath(out_path)):
        raise BagError(f'repair writes a new file; {out_path} is the source itself')
    res = scan(path)
    with BagRecorder(out_path, compression=compression, max_queue=2**31) as rec:
        for name, t in res.topics.items():
            profiles = parse_qos_profiles(t.qos_profiles, strict=False)
            qos = QosSpec.from_offered(profiles[0] if profiles else {})  # none: the default
            rec.add_topic_type(name, t.type_name, qos, definition=t.definition,
                               type_hash=t.type_hash)
        for m in read_messages(path):
            rec.write_cdr(m.topic, m.data, m.log_time_ns, m.publish_time_ns)
    return info(out_path)
