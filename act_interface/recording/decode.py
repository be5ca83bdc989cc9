"""Decoding recorded CDR with ``rosbags``, from the definitions stored in the bag itself.

Reading a bag therefore needs no ROS message packages (and no rclpy).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from typing import Any

from act_interface.recording.errors import BagError
from act_interface.recording.reader import BagMessage, TopicInfo, read_messages
from act_interface.recording.summary import topics_of

__all__ = ['Decoder', 'decode_messages']


class Decoder:
    """Decode CDR messages of a bag with ``rosbags``, using the bag's own definitions."""

    def __init__(self, topics: dict[str, TopicInfo]):
        from rosbags.typesys import Stores, get_types_from_msg, get_typestore  # noqa: PLC0415
        self._store = get_typestore(Stores.EMPTY)
        types: dict = {}
        for t in topics.values():
            if t.schema_encoding != 'ros2msg' or not t.definition:
                continue
            try:
                types.update(get_types_from_msg(t.definition, t.type_name))
            except Exception as exc:  # noqa: BLE001 (rosbags raises several types)
                raise BagError(f'cannot parse the definition of {t.type_name} stored for '
                               f'{t.name}: {exc}') from None
        self._store.register(types)

    def decode(self, m: BagMessage):
        """The message as a rosbags dataclass (fields as in the .msg; arrays as numpy)."""
        return self._store.deserialize_cdr(m.data, m.type_name)


def decode_messages(path, topics: Iterable[str] | None = None) -> Iterator[tuple[BagMessage, Any]]:
    """Iterate over (raw message, decoded message) pairs (tolerant, file order)."""
    dec = Decoder(topics_of(path))
    for m in read_messages(path, topics):
        yield m, dec.decode(m)
