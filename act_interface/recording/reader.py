"""Tolerant reading of one MCAP bag: records in file order, stopping cleanly at damage.

A file cut short (``kill -9`` of the recorder, a full disk) yields every message of every
complete chunk and then ends; no exception.  :func:`read_messages` gives the raw messages,
:func:`scan` what the file holds (topics, metadata records, chunks, whether it is complete).
"""

from __future__ import annotations

import dataclasses
import io
import os
import struct
from collections.abc import Callable, Iterable, Iterator
from typing import Any

from act_interface.recording.errors import BagError

__all__ = ['MCAP_MAGIC', 'BagMessage', 'ScanResult', 'TopicInfo', 'normalise_topics',
           'read_messages', 'resolve', 'scan']

MCAP_MAGIC = b'\x89MCAP0\r\n'
# MCAP opcodes (specification: records)
OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK = 0x01, 0x02, 0x03, 0x04, \
    0x05, 0x06
OP_METADATA, OP_DATA_END = 0x0C, 0x0F


@dataclasses.dataclass(frozen=True)
class BagMessage:
    """One recorded message, raw."""

    topic: str
    type_name: str
    log_time_ns: int
    publish_time_ns: int
    sequence: int
    data: bytes          # exact CDR (with the 4-byte encapsulation header)


@dataclasses.dataclass
class TopicInfo:
    """One recorded topic (an MCAP channel)."""

    name: str
    type_name: str
    message_encoding: str
    qos_profiles: str            # the ``offered_qos_profiles`` YAML string ('' if absent)
    type_hash: str
    definition: str              # full ros2msg text from the schema
    schema_encoding: str
    count: int = 0
    first_ns: int | None = None
    last_ns: int | None = None

    @classmethod
    def of_channel(cls, channel, schema) -> TopicInfo:
        """The topic of an MCAP channel record and its schema record (None if unknown)."""
        return cls(
            name=channel.topic,
            type_name=schema.name if schema is not None else '',
            message_encoding=channel.message_encoding,
            qos_profiles=channel.metadata.get('offered_qos_profiles', ''),
            type_hash=channel.metadata.get('topic_type_hash', ''),
            definition=schema.data.decode('utf-8', 'replace') if schema is not None else '',
            schema_encoding=schema.encoding if schema is not None else '')


@dataclasses.dataclass
class ScanResult:
    """What a full tolerant pass over a file found."""

    path: str
    profile: str = ''
    library: str = ''
    topics: dict[str, TopicInfo] = dataclasses.field(default_factory=dict)
    metadata: list[tuple[str, dict]] = dataclasses.field(default_factory=list)
    chunks: int = 0
    compressions: set = dataclasses.field(default_factory=set)
    complete: bool = False       # footer and closing magic found
    truncated: bool = False      # the file ends inside a record (e.g. after kill -9)
    problem: str = ''            # why reading stopped early, for a person
    messages: int = 0


def resolve(path) -> str:
    """The ``.mcap`` file of ``path``: the file itself, or the one ``.mcap`` in a bag directory
    (what ``ros2 bag record`` makes: ``metadata.yaml`` + ``NAME_0.mcap``).

    :raises BagError: no such path, or a directory without exactly one ``.mcap`` file.
    """
    path = os.fspath(path)
    if os.path.isdir(path):
        files = sorted(f for f in os.listdir(path) if f.endswith('.mcap'))
        if len(files) != 1:
            raise BagError(f'bag directory {path} holds {len(files)} .mcap files '
                           f'({", ".join(files) or "none"}); give one file')
        return os.path.join(path, files[0])
    return path


class _Parser:
    """Sequential MCAP parser that stops cleanly at a truncated or damaged record."""

    def __init__(self, path):
        self.path = resolve(path)
        self.result = ScanResult(self.path)
        self._schemas: dict[int, Any] = {}
        self._channels: dict[int, TopicInfo] = {}

    def _stop(self, why: str, truncated: bool = True) -> None:
        self.result.truncated = self.result.truncated or truncated
        if not self.result.problem:
            self.result.problem = why

    def records(self) -> Iterator[tuple[int, bytes]]:
        """(opcode, body) of the top-level records of the data section, then of the summary."""
        try:
            f = open(self.path, 'rb')
        except OSError as exc:
            raise BagError(f'cannot open bag {self.path}: {exc.strerror}') from None
        with f:
            size = os.fstat(f.fileno()).st_size
            if f.read(8) != MCAP_MAGIC:
                raise BagError(f'{self.path} is not an MCAP file (bad magic)')
            pos = 8
            while True:
                head = f.read(9)
                if len(head) == 0:
                    self._stop('the file ends without a footer (recording was not closed)')
                    return
                if len(head) < 9:
                    self._stop(f'the file ends inside a record header at byte {pos}')
                    return
                opcode, length = struct.unpack('<BQ', head)
                if pos + 9 + length > size:
                    self._stop(f'the file ends inside a record (opcode 0x{opcode:02x}, '
                               f'{length} B at byte {pos}); what followed was lost')
                    return
                body = f.read(length)
                pos += 9 + length
                yield opcode, body
                if opcode == OP_FOOTER:
                    tail = f.read(8)
                    if tail == MCAP_MAGIC:
                        self.result.complete = True
                    else:
                        self._stop('the footer is not followed by the closing magic')
                    return

    def _record(self, opcode: int, body: bytes):
        from mcap import records as R  # noqa: PLC0415, N812
        from mcap.data_stream import ReadDataStream  # noqa: PLC0415
        s = ReadDataStream(io.BytesIO(body))
        kinds = {OP_HEADER: R.Header, OP_SCHEMA: R.Schema, OP_CHANNEL: R.Channel,
                 OP_CHUNK: R.Chunk, OP_METADATA: R.Metadata}
        if opcode == OP_MESSAGE:
            return R.Message.read(s, len(body))
        cls = kinds.get(opcode)
        return cls.read(s) if cls is not None else None

    def _on_schema(self, rec) -> None:
        self._schemas[rec.id] = rec

    def _on_channel(self, rec) -> None:
        if rec.id in self._channels:
            return
        info = TopicInfo.of_channel(rec, self._schemas.get(rec.schema_id))
        self._channels[rec.id] = info
        self.result.topics.setdefault(rec.topic, info)

    def _on_message(self, rec) -> BagMessage | None:
        info = self._channels.get(rec.channel_id)
        if info is None:
            self._stop(f'message on unknown channel {rec.channel_id}', truncated=False)
            return None
        info.count += 1
        if info.first_ns is None or rec.log_time < info.first_ns:
            info.first_ns = rec.log_time
        if info.last_ns is None or rec.log_time > info.last_ns:
            info.last_ns = rec.log_time
        self.result.messages += 1
        return BagMessage(info.name, info.type_name, rec.log_time, rec.publish_time,
                          rec.sequence, bytes(rec.data))

    def messages(self) -> Iterator[BagMessage]:
        """Every message of the data section in file order; fills :attr:`result` on the way."""
        from mcap.exceptions import McapError  # noqa: PLC0415
        from mcap.stream_reader import breakup_chunk  # noqa: PLC0415
        for opcode, body in self.records():
            if opcode == OP_DATA_END:
                # The summary follows; its schemas/channels repeat the data section's.
                continue
            if opcode not in (OP_HEADER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK,
                              OP_METADATA):
                continue
            try:
                rec = self._record(opcode, body)
                if opcode == OP_CHUNK:
                    inner = breakup_chunk(rec, validate_crc=True)
            except (McapError, ValueError, struct.error, UnicodeDecodeError, EOFError) as exc:
                self._stop(f'damaged record (opcode 0x{opcode:02x}): {exc}')
                return
            except Exception as exc:  # noqa: BLE001 (decompression errors have many types)
                self._stop(f'damaged record (opcode 0x{opcode:02x}): '
                           f'{type(exc).__name__}: {exc}')
                return
            if opcode == OP_HEADER:
                self.result.profile, self.result.library = rec.profile, rec.library
            elif opcode == OP_SCHEMA:
                self._on_schema(rec)
            elif opcode == OP_CHANNEL:
                self._on_channel(rec)
            elif opcode == OP_METADATA:
                self.result.metadata.append((rec.name, dict(rec.metadata)))
            elif opcode == OP_MESSAGE:
                m = self._on_message(rec)
                if m is not None:
                    yield m
            elif opcode == OP_CHUNK:
                self.result.chunks += 1
                self.result.compressions.add(rec.compression or 'none')
                for r in inner:
                    name = type(r).__name__
                    if name == 'Schema':
                        self._on_schema(r)
                    elif name == 'Channel':
                        self._on_channel(r)
                    elif name == 'Message':
                        m = self._on_message(r)
                        if m is not None:
                            yield m


def scan(path) -> ScanResult:
    """Read the whole file tolerantly and return what it holds (no messages kept)."""
    p = _Parser(path)
    for _ in p.messages():
        pass
    return p.result


def read_messages(path, topics: Iterable[str] | None = None,
                  report: Callable[[ScanResult], None] | None = None) -> Iterator[BagMessage]:
    """Iterate over the raw messages of a bag in file order (tolerant).

    A file cut short (``kill -9`` of the recorder, a full disk) yields every message of every
    complete chunk and then stops; no exception.

    :param topics: only these topics (names as recorded, e.g. ``/arm/joint_states``).
    :param report: called at the end with the :class:`ScanResult` (``truncated``, ``problem``).
    :raises BagError: the file cannot be opened or is not MCAP.
    """
    wanted = None if topics is None else set(normalise_topics(topics))
    p = _Parser(path)
    for m in p.messages():
        if wanted is None or m.topic in wanted:
            yield m
    if report is not None:
        report(p.result)


def normalise_topics(topics: Iterable[str]) -> list[str]:
    """Topic names as recorded: one name or several, each made absolute (``/`` prefixed)."""
    if isinstance(topics, str):
        topics = [topics]
    return [t if t.startswith('/') else '/' + t for t in topics]
