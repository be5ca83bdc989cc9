"""The ``rosbag2`` metadata record: the bag metadata YAML rosbag2 Jazzy keeps in an MCAP file.

rosbag2 writes one record named ``rosbag2`` with one key ``serialized_metadata`` when it opens
the file and again when it closes it; its reader decodes every such record (the last wins).
Without it the Jazzy reader assumes metadata version 8 and mis-reads the QoS strings.
"""

from __future__ import annotations

import yaml

__all__ = ['BAG_METADATA_VERSION', 'ROS_DISTRO', 'bag_metadata', 'bag_metadata_yaml',
           'read_bag_metadata']

ROS_DISTRO = 'jazzy'
BAG_METADATA_VERSION = 9          # rosbag2 Jazzy's BagMetadata version


def bag_metadata(topics, start_ns: int | None, end_ns: int | None, file_name: str) -> dict:
    """rosbag2's ``BagMetadata`` of a one-file bag.

    :param topics: the recorded topics in channel order, each with ``name``, ``type_name``,
        ``qos`` (a :class:`~act_interface.recording.qos.QosSpec`), ``type_hash``, ``count``.
    :param start_ns: the first log time (None: no message yet).
    :param end_ns: the last log time.
    """
    start = start_ns or 0
    duration = (end_ns - start_ns) if start_ns is not None else 0
    total = sum(t.count for t in topics)
    return {
        'version': BAG_METADATA_VERSION,
        'storage_identifier': 'mcap',
        'duration': {'nanoseconds': duration},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': total,
        'topics_with_message_count': [
            {'topic_metadata': {
                'name': t.name, 'type': t.type_name, 'serialization_format': 'cdr',
                'offered_qos_profiles': [t.qos.as_rosbag2()],
                'type_description_hash': t.type_hash},
             'message_count': t.count} for t in topics],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [file_name],
        'files': [{'path': file_name, 'starting_time': {'nanoseconds_since_epoch': start},
                   'duration': {'nanoseconds': duration}, 'message_count': total}],
        'custom_data': {'recorder': 'act_interface'},
        'ros_distro': ROS_DISTRO,
    }


def bag_metadata_yaml(metadata: dict) -> str:
    """The ``serialized_metadata`` text of the ``rosbag2`` record."""
    return yaml.safe_dump(metadata, sort_keys=False, default_flow_style=False)


def read_bag_metadata(records: list[tuple[str, dict]]) -> dict:
    """The bag metadata of a file's metadata records (name, data): the last readable
    ``rosbag2`` record wins, as in rosbag2's reader; {} if there is none."""
    out: dict = {}
    for name, data in records:
        if name != 'rosbag2':
            continue
        text = data.get('serialized_metadata', '')
        if text:
            try:
                out = yaml.safe_load(text) or {}
            except yaml.YAMLError:
                pass
        if 'ROS_DISTRO' in data:
            out['ros_distro'] = data['ROS_DISTRO']
    return out
