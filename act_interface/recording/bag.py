"""Reading recorded bags (with recovery of crashed recordings), info, plot and replay.

Functions the ``actctl`` subcommands call (all take a path to one ``.mcap`` file, or to a bag
directory holding one):

- :func:`read_messages` — every message in file order, raw CDR (tolerant: a file cut short by
  ``kill -9`` yields every message of every complete chunk, then stops without error).
- :func:`info` — topics, types, counts, duration, start/end, compression, like
  ``ros2 bag info``; :func:`format_info` renders it as text.
- :func:`plot` — a PNG of joint positions and velocities over time and the control point's
  path in 3-D (matplotlib, Agg backend).
- :func:`repair` — rewrites a crashed recording as a complete bag (for tools that need the
  summary, such as ``ros2 bag``).
- :func:`replay` — publishes the recorded topics into the ROS graph with the original timing
  (rclpy, raw CDR publishing, publishers with the recorded QoS).

Messages are decoded (for :func:`plot` and :func:`decode_messages`) with ``rosbags`` from the
definitions stored in the bag itself, so reading needs no ROS message packages; only
:func:`replay` needs rclpy and the message packages.  Only :func:`replay` imports rclpy, and
only when called.
"""

from __future__ import annotations

import dataclasses
import io
import os
import struct
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from typing import Any

import yaml

from act_interface.errors import ActError, ActValueError

MCAP_MAGIC = b'\x89MCAP0\r\n'
# MCAP opcodes (specification: records)
OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK = 0x01, 0x02, 0x03, 0x04, \
    0x05, 0x06
OP_METADATA, OP_DATA_END = 0x0C, 0x0F


class BagError(ActError):
    """The file is not a readable bag (not MCAP, no such file, undecodable type...)."""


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


# ---------------------------------------------------------------------------------------------
# Tolerant record reader
# ---------------------------------------------------------------------------------------------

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
        schema = self._schemas.get(rec.schema_id)
        info = TopicInfo(
            name=rec.topic,
            type_name=schema.name if schema is not None else '',
            message_encoding=rec.message_encoding,
            qos_profiles=rec.metadata.get('offered_qos_profiles', ''),
            type_hash=rec.metadata.get('topic_type_hash', ''),
            definition=schema.data.decode('utf-8', 'replace') if schema is not None else '',
            schema_encoding=schema.encoding if schema is not None else '')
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
    wanted = None if topics is None else set(_normalise_topics(topics))
    p = _Parser(path)
    for m in p.messages():
        if wanted is None or m.topic in wanted:
            yield m
    if report is not None:
        report(p.result)


def _normalise_topics(topics: Iterable[str]) -> list[str]:
    if isinstance(topics, str):
        topics = [topics]
    return [t if t.startswith('/') else '/' + t for t in topics]


# ---------------------------------------------------------------------------------------------
# Decoding (rosbags, from the definitions in the bag)
# ---------------------------------------------------------------------------------------------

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


def topics_of(path) -> dict[str, TopicInfo]:
    """The topics of a bag (with counts): from the summary of a complete file, without
    decompressing anything; by a tolerant scan otherwise."""
    summary = _summary_info(resolve(path))
    return summary[0].topics if summary is not None else scan(path).topics


def decode_messages(path, topics: Iterable[str] | None = None) -> Iterator[tuple[BagMessage, Any]]:
    """Iterate over (raw message, decoded message) pairs (tolerant, file order)."""
    dec = Decoder(topics_of(path))
    for m in read_messages(path, topics):
        yield m, dec.decode(m)


# ---------------------------------------------------------------------------------------------
# info
# ---------------------------------------------------------------------------------------------

def _rosbag2_metadata(meta: list[tuple[str, dict]]) -> dict:
    out: dict = {}
    for name, data in meta:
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


def info(path) -> dict:
    """What ``ros2 bag info`` shows, as a dict.

    Keys: ``path``, ``size_bytes``, ``storage`` ('mcap'), ``profile``, ``library``,
    ``ros_distro``, ``complete`` (has summary and footer), ``truncated`` (cut short: only
    complete chunks are counted), ``problem`` (text, '' if none), ``messages``, ``chunks``,
    ``compression`` (e.g. 'zstd'), ``start_ns``, ``end_ns``, ``duration_s``, ``topics`` (a list
    of dicts: ``name``, ``type``, ``count``, ``serialization_format``, ``qos`` (parsed
    ``offered_qos_profiles``), ``type_hash``, ``start_ns``, ``end_ns``, ``rate_hz``).

    A complete file is read from its summary (statistics, chunk indexes) without
    decompressing; a crashed one is scanned record by record.

    :raises BagError: not a readable MCAP file.
    """
    from act_interface.recording.recorder import parse_qos_profiles  # noqa: PLC0415
    path = resolve(path)
    size = _file_size(path)
    summary = _summary_info(path)
    if summary is not None:
        res, counts, start, end = summary
    else:
        res = scan(path)
        counts = {n: t.count for n, t in res.topics.items()}
        firsts = [t.first_ns for t in res.topics.values() if t.first_ns is not None]
        lasts = [t.last_ns for t in res.topics.values() if t.last_ns is not None]
        start = min(firsts) if firsts else None
        end = max(lasts) if lasts else None
    meta = _rosbag2_metadata(res.metadata)
    topics = []
    for name, t in sorted(res.topics.items()):
        n = counts.get(name, 0)
        span = ((t.last_ns - t.first_ns) / 1e9) if (t.first_ns is not None and
                                                   t.last_ns is not None) else 0.0
        try:
            qos = parse_qos_profiles(t.qos_profiles)
        except (yaml.YAMLError, AttributeError, TypeError, ValueError):
            qos = []
        topics.append({
            'name': name, 'type': t.type_name, 'count': n,
            'serialization_format': t.message_encoding, 'qos': qos, 'type_hash': t.type_hash,
            'start_ns': t.first_ns, 'end_ns': t.last_ns,
            'rate_hz': (n - 1) / span if n > 1 and span > 0 else 0.0,
        })
    total = sum(counts.values())
    return {
        'path': path, 'size_bytes': size, 'storage': 'mcap', 'profile': res.profile,
        'library': res.library, 'ros_distro': meta.get('ros_distro', ''),
        'complete': res.complete, 'truncated': res.truncated, 'problem': res.problem,
        'messages': total, 'chunks': res.chunks,
        'compression': ', '.join(sorted(res.compressions)) or 'none',
        'start_ns': start, 'end_ns': end,
        'duration_s': (end - start) / 1e9 if start is not None and end is not None else 0.0,
        'topics': topics,
    }


def _file_size(path: str) -> int:
    try:
        return os.path.getsize(path)
    except OSError as exc:
        raise BagError(f'cannot open bag {path}: {exc.strerror}') from None


def _summary_info(path: str):
    """(ScanResult, counts, start, end) from the summary section, or None if unusable."""
    from mcap.reader import make_reader  # noqa: PLC0415
    try:
        with open(path, 'rb') as f:
            f.seek(-8, os.SEEK_END)
            if f.read(8) != MCAP_MAGIC:
                return None
            f.seek(0)
            reader = make_reader(f)
            header = reader.get_header()
            summary = reader.get_summary()
            if summary is None or summary.statistics is None:
                return None
            metadata = [(m.name, dict(m.metadata)) for m in reader.iter_metadata()]
    except Exception:  # noqa: BLE001 (any failure: fall back to the tolerant scan)
        return None
    res = ScanResult(path, profile=header.profile, library=header.library, complete=True)
    res.metadata = metadata
    res.chunks = summary.statistics.chunk_count
    res.compressions = {ci.compression or 'none' for ci in summary.chunk_indexes}
    counts: dict[str, int] = {}
    first_last = _channel_time_ranges(path, summary.chunk_indexes)
    for cid, ch in summary.channels.items():
        schema = summary.schemas.get(ch.schema_id)
        t = TopicInfo(
            name=ch.topic, type_name=schema.name if schema else '',
            message_encoding=ch.message_encoding,
            qos_profiles=ch.metadata.get('offered_qos_profiles', ''),
            type_hash=ch.metadata.get('topic_type_hash', ''),
            definition=schema.data.decode('utf-8', 'replace') if schema else '',
            schema_encoding=schema.encoding if schema else '')
        t.count = summary.statistics.channel_message_counts.get(cid, 0)
        if cid in first_last and t.count:
            t.first_ns, t.last_ns = first_last[cid]
        res.topics[ch.topic] = t
        counts[ch.topic] = counts.get(ch.topic, 0) + t.count
    st = summary.statistics
    start = st.message_start_time if st.message_count else None
    end = st.message_end_time if st.message_count else None
    return res, counts, start, end


def _channel_time_ranges(path: str, chunk_indexes) -> dict[int, tuple[int, int]]:
    """Exact first/last log time per channel, from the message indexes of its first and last
    chunks (small uncompressed records; no chunk is decompressed)."""
    from mcap.data_stream import ReadDataStream  # noqa: PLC0415
    from mcap.records import MessageIndex  # noqa: PLC0415
    by_channel: dict[int, list] = {}
    for ci in chunk_indexes:
        for cid, off in ci.message_index_offsets.items():
            by_channel.setdefault(cid, []).append((ci.message_start_time, off))
    out = {}
    with open(path, 'rb') as f:
        def times(off):
            f.seek(off)
            opcode, length = struct.unpack('<BQ', f.read(9))
            idx = MessageIndex.read(ReadDataStream(io.BytesIO(f.read(length))))
            return [t for t, _ in idx.records]
        for cid, lst in by_channel.items():
            lst.sort()
            ts = times(lst[0][1]) + (times(lst[-1][1]) if len(lst) > 1 else [])
            if ts:
                out[cid] = (min(ts), max(ts))
    return out


def format_info(d: dict) -> str:
    """Render :func:`info` as text in the manner of ``ros2 bag info``."""
    def stamp(ns):
        if ns is None:
            return '-'
        t = time.localtime(ns / 1e9)
        frac = f'{ns % 10**9:09d}'
        return time.strftime('%b %d %Y %H:%M:%S', t) + f'.{frac} ({ns // 10**9}.{frac})'

    size = d['size_bytes']
    size_txt = f'{size / 2**20:.1f} MiB' if size >= 2**20 else f'{size / 1024:.1f} KiB'
    state = 'complete' if d['complete'] else (
        'RECOVERED, only complete chunks counted: ' + (d['problem'] or 'no footer'))
    lines = [
        f'Files:             {d["path"]}',
        f'Bag size:          {size_txt}',
        f'Storage id:        {d["storage"]} (profile {d["profile"] or "-"}, '
        f'ROS distro {d["ros_distro"] or "-"})',
        f'State:             {state}',
        f'Duration:          {d["duration_s"]:.3f}s',
        f'Start:             {stamp(d["start_ns"])}',
        f'End:               {stamp(d["end_ns"])}',
        f'Messages:          {d["messages"]}',
        f'Chunks:            {d["chunks"]} ({d["compression"]})',
    ]
    width = max((len(t['name']) for t in d['topics']), default=0)
    for i, t in enumerate(d['topics']):
        head = 'Topic information: ' if i == 0 else ' ' * 19
        q = t['qos'][0] if t['qos'] else {}
        qtxt = (f'{q.get("reliability", "?")}/{q.get("durability", "?")}/'
                f'{q.get("history", "?")}:{q.get("depth", "?")}') if q else '-'
        lines.append(f'{head}Topic: {t["name"]:<{width}} | Type: {t["type"]} | '
                     f'Count: {t["count"]} | Rate: {t["rate_hz"]:.1f} Hz | '
                     f'Serialization Format: {t["serialization_format"]} | QoS: {qtxt}')
    if not d['topics']:
        lines.append('Topic information: (none)')
    return '\n'.join(lines)


def repair(path, out_path, compression: str = 'zstd') -> dict:
    """Rewrite a bag (typically one cut short by a crash) as a complete, finalised one.

    Every recoverable message is copied with its topic, type, definition, offered QoS, log and
    publish times, so that readers that need a summary (``ros2 bag``, rosbags, the mcap
    library's seeking reader) accept the result.

    :returns: :func:`info` of the new file.
    :raises BagError: ``out_path`` is ``path``, or the source is not MCAP.
    """
    from act_interface.recording.recorder import BagRecorder, QosSpec, parse_qos_profiles  # noqa: PLC0415
    if os.path.abspath(os.fspath(path)) == os.path.abspath(os.fspath(out_path)):
        raise BagError(f'repair writes a new file; {out_path} is the source itself')
    res = scan(path)
    with BagRecorder(out_path, compression=compression, max_queue=2**31) as rec:
        for name, t in res.topics.items():
            try:
                p = parse_qos_profiles(t.qos_profiles)[0]
            except (IndexError, yaml.YAMLError, AttributeError, TypeError, ValueError):
                p = {}
            qos = QosSpec(
                history='keep_all' if p.get('history') == 'keep_all' else 'keep_last',
                depth=p.get('depth') or 10,
                reliability='best_effort' if p.get('reliability') == 'best_effort'
                else 'reliable',
                durability='transient_local' if p.get('durability') == 'transient_local'
                else 'volatile')
            rec.add_topic_type(name, t.type_name, qos, definition=t.definition,
                               type_hash=t.type_hash)
        for m in read_messages(path):
            rec.write_cdr(m.topic, m.data, m.log_time_ns, m.publish_time_ns)
    return info(out_path)


# ---------------------------------------------------------------------------------------------
# plot
# ---------------------------------------------------------------------------------------------

JOINT_STATE_TYPE = 'sensor_msgs/msg/JointState'
POSE_TYPES = ('geometry_msgs/msg/PoseStamped', 'geometry_msgs/msg/Pose')


def _pick_topic(topics: dict[str, TopicInfo], types: tuple[str, ...],
                prefer: str | None) -> str | None:
    cands = [n for n, t in topics.items() if t.type_name in types and t.count]
    if prefer is not None:
        exact = [n for n in cands if n == prefer or n.endswith('/' + prefer.lstrip('/'))]
        if exact:
            return exact[0]
    return sorted(cands)[0] if cands else None


@dataclasses.dataclass
class PlotResult:
    """What :func:`plot` drew."""

    path: str
    joint_topic: str | None
    pose_topic: str | None
    joint_samples: int
    pose_samples: int
    joint_names: list[str]


def plot(path, out_png, joint_topic: str | None = 'joint_states',
         pose_topic: str | None = 'tcp_pose', title: str | None = None,
         dpi: int = 110) -> PlotResult:
    """Draw joint positions and velocities over time and the control point's 3-D path.

    Joint values are SI as on the topic (rad for revolute joints, m for prismatic ones); the
    path is drawn in mm (the pose topic is in m).

    :param joint_topic: which ``JointState`` topic (name or suffix; default the one named
        ``joint_states``, else the first).
    :param pose_topic: which ``PoseStamped`` topic (default ``tcp_pose``, else the first).
    :returns: a :class:`PlotResult`.
    :raises BagError: the bag has neither a JointState nor a pose topic with messages.
    """
    import matplotlib  # noqa: PLC0415
    import numpy as np  # noqa: PLC0415
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt  # noqa: PLC0415

    all_topics = topics_of(path)
    jt = _pick_topic(all_topics, (JOINT_STATE_TYPE,), joint_topic)
    pt = _pick_topic(all_topics, POSE_TYPES, pose_topic)
    if jt is None and pt is None:
        have = ', '.join(f'{n} ({t.type_name}, {t.count})' for n, t in all_topics.items())
        raise BagError(f'{path}: nothing to plot: no {JOINT_STATE_TYPE} or PoseStamped topic '
                       f'with messages (topics: {have or "none"})')
    dec = Decoder(all_topics)
    t0 = None
    jt_s, names, pos_rows, vel_rows = [], [], [], []
    pose_t, xyz = [], []
    for m in read_messages(path, [t for t in (jt, pt) if t]):
        t0 = m.log_time_ns if t0 is None else t0
        msg = dec.decode(m)
        if m.topic == jt:
            if not names:
                names = list(msg.name)
            n = len(names)
            p = np.full(n, np.nan)
            v = np.full(n, np.nan)
            k = min(n, len(msg.position))
            p[:k] = msg.position[:k]
            k = min(n, len(msg.velocity))
            v[:k] = msg.velocity[:k]
            jt_s.append(m.log_time_ns)
            pos_rows.append(p)
            vel_rows.append(v)
        else:
            pose = msg.pose if hasattr(msg, 'pose') else msg
            pose_t.append(m.log_time_ns)
            xyz.append((pose.position.x, pose.position.y, pose.position.z))
    t0 = min([x[0] for x in (jt_s, pose_t) if x], default=0)

    fig = plt.figure(figsize=(15, 8.5), dpi=dpi)
    gs = fig.add_gridspec(2, 2, width_ratios=(1.25, 1.0), hspace=0.25, wspace=0.08,
                          left=0.06, right=0.98, top=0.9, bottom=0.15)
    ax_p = fig.add_subplot(gs[0, 0])
    ax_v = fig.add_subplot(gs[1, 0], sharex=ax_p)
    ax_3 = fig.add_subplot(gs[:, 1], projection='3d')
    colors = plt.get_cmap('tab10')
    if jt_s:
        # at most ~20000 points per line: a 1 kHz recording of an hour stays drawable
        step = max(1, len(jt_s) // 20000)
        ts = (np.asarray(jt_s[::step]) - t0) / 1e9
        P = np.vstack(pos_rows[::step])
        V = np.vstack(vel_rows[::step])
        lines = []
        for i, name in enumerate(names):
            c = colors(i % 10)
            # gripper joints (metres, small) dashed, so they read apart from the arm's
            style = '--' if any(k in name.lower() for k in ('grip', 'finger')) else '-'
            lines += ax_p.plot(ts, P[:, i], style, color=c, lw=1.4, label=name)
            ax_v.plot(ts, V[:, i], style, color=c, lw=1.2)
        fig.legend(lines, names, loc='lower left', bbox_to_anchor=(0.06, 0.01),
                   ncol=min(len(names), 5), fontsize=9, frameon=False)
    else:
        for ax in (ax_p, ax_v):
            ax.text(0.5, 0.5, 'no joint_states in this bag', ha='center', va='center',
                    transform=ax.transAxes, color='0.4')
    ax_p.set_title(f'joint positions  ({jt or "-"})', fontsize=11, loc='left')
    ax_p.set_ylabel('position [rad | m]')
    ax_v.set_title('joint velocities', fontsize=11, loc='left')
    ax_v.set_ylabel('velocity [rad/s | m/s]')
    ax_v.set_xlabel('time since start of the bag [s]')
    for ax in (ax_p, ax_v):
        ax.grid(True, alpha=0.3)
        ax.axhline(0.0, color='0.6', lw=0.6)

    if xyz:
        X = np.asarray(xyz) * 1000.0
        tp = (np.asarray(pose_t) - t0) / 1e9
        ax_3.plot(X[:, 0], X[:, 1], X[:, 2], color='0.35', lw=1.0, alpha=0.7)
        sc = ax_3.scatter(X[:, 0], X[:, 1], X[:, 2], c=tp, cmap='viridis', s=6, depthshade=False)
        # a hollow ring, so an end marker on the same spot (a program back home) shows inside
        ax_3.scatter(*X[0], facecolors='none', edgecolors='tab:green', linewidths=2.2, s=140,
                     marker='o', label='start', depthshade=False)
        ax_3.scatter(*X[-1], color='tab:red', s=70, marker='X', label='end', depthshade=False)
        lo, hi = X.min(axis=0), X.max(axis=0)
        mid, half = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 1.0) * 1.1
        ax_3.set_xlim(mid[0] - half, mid[0] + half)
        ax_3.set_ylim(mid[1] - half, mid[1] + half)
        ax_3.set_zlim(mid[2] - half, mid[2] + half)
        ax_3.set_box_aspect((1, 1, 1))
        cb = fig.colorbar(sc, ax=ax_3, shrink=0.5, pad=0.02, location='bottom',
                          fraction=0.04, aspect=40)
        cb.set_label('time since start of the bag [s]')
        ax_3.legend(loc='upper right', fontsize=9)
    else:
        ax_3.text2D(0.5, 0.5, 'no control point pose in this bag', ha='center',
                    transform=ax_3.transAxes, color='0.4')
    ax_3.set_title(f'control point path  ({pt or "-"})', fontsize=11, y=1.0, pad=-4)
    ax_3.set_xlabel('x [mm]')
    ax_3.set_ylabel('y [mm]')
    ax_3.set_zlabel('z [mm]')
    d = info(path)
    state = '' if d['complete'] else '  [recovered from an unclosed recording]'
    fig.suptitle(title or f'{os.path.basename(os.fspath(path))}: {d["duration_s"]:.2f} s, '
                 f'{d["messages"]} messages{state}', fontsize=13)
    out_png = os.fspath(out_png)
    fig.savefig(out_png)
    plt.close(fig)
    return PlotResult(out_png, jt, pt, len(jt_s), len(pose_t), names)


# ---------------------------------------------------------------------------------------------
# replay
# ---------------------------------------------------------------------------------------------

@dataclasses.dataclass
class ReplayResult:
    """What :func:`replay` did."""

    published: int
    per_topic: dict[str, int]
    skipped_topics: dict[str, str]     # topic -> why (type not installed...)
    loops: int
    wall_s: float
    bag_s: float
    max_lateness_s: float              # worst delay of a publish behind its scheduled time


def qos_from_profiles(text: str):
    """An rclpy ``QoSProfile`` from an ``offered_qos_profiles`` string (first profile)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: PLC0415

    from act_interface.recording.recorder import parse_qos_profiles  # noqa: PLC0415
    profiles = parse_qos_profiles(text) if text else []
    if not profiles:
        return QoSProfile(depth=10)
    p = profiles[0]
    history = HistoryPolicy.KEEP_ALL if p['history'] == 'keep_all' else HistoryPolicy.KEEP_LAST
    reliability = (ReliabilityPolicy.BEST_EFFORT if p['reliability'] == 'best_effort'
                   else ReliabilityPolicy.RELIABLE)
    durability = (DurabilityPolicy.TRANSIENT_LOCAL if p['durability'] == 'transient_local'
                  else DurabilityPolicy.VOLATILE)
    # Discovered offers often say depth 0 / history unknown: use a sensible depth then.
    depth = p['depth'] if p['depth'] > 0 else 10
    return QoSProfile(history=history, depth=depth, reliability=reliability,
                      durability=durability)


def replay(path, rate: float = 1.0, loop: bool = False, topics: Iterable[str] | None = None,
           progress: Callable[[int, int, float, float], None] | None = None,
           node=None, remap: dict[str, str] | None = None,
           wait_for_subscribers_s: float = 0.0, stop: threading.Event | None = None,
           max_loops: int | None = None) -> ReplayResult:
    """Publish the recorded topics into the ROS graph with the original timing.

    Messages are published as the recorded CDR bytes (rclpy ``Publisher.publish(bytes)``),
    in log-time order, each at ``start + (log_time - first_log_time) / rate``; publishers use
    the recorded QoS (``offered_qos_profiles``).  The bag is read into memory first.

    :param rate: playback speed factor (2.0 = twice as fast).
    :param loop: start again at the end (until ``stop`` is set, ``max_loops``, or Ctrl-C).
    :param topics: only these topics (names as recorded).
    :param progress: ``progress(index, total, bag_time_s, bag_duration_s)``, called about 20
        times per second and after the last message.
    :param node: an rclpy node to publish with; default: a private node (rclpy is initialised
        and shut down here if it was not initialised).
    :param remap: recorded topic -> topic to publish on.
    :param wait_for_subscribers_s: before starting, wait up to this long until every publisher
        has a subscriber (lets late-discovered subscribers see the first messages).
    :param stop: set it from another thread to end the replay early.
    :returns: a :class:`ReplayResult`.
    :raises ActValueError: ``rate`` is not positive.
    :raises BagError: nothing to replay.
    """
    if not rate > 0:
        raise ActValueError(f'replay rate {rate} must be > 0 (1.0 = recorded speed)')
    all_topics = topics_of(path)
    wanted = None if topics is None else set(_normalise_topics(topics))
    msgs = [m for m in read_messages(path, wanted)]
    msgs.sort(key=lambda m: m.log_time_ns)     # stable: file order within equal times
    if not msgs:
        raise BagError(f'{path}: no messages to replay' +
                       (f' on {", ".join(sorted(wanted))}' if wanted else ''))
    remap = dict(remap or {})

    import rclpy  # noqa: PLC0415

    from act_interface.recording.recorder import message_class  # noqa: PLC0415
    from act_interface.ros import env as ros_env  # noqa: PLC0415

    own_init = False
    own_node = None
    if node is None:
        if not rclpy.ok():
            ros_env.check_loopback()
            rclpy.init()
            own_init = True
        own_node = rclpy.create_node(f'act_bag_replay_{os.getpid()}')
        node = own_node
    publishers, skipped = {}, {}
    try:
        for name in sorted({m.topic for m in msgs}):
            t = all_topics[name]
            try:
                cls = message_class(t.type_name)
            except ActValueError as exc:
                skipped[name] = str(exc)
                continue
            publishers[name] = node.create_publisher(cls, remap.get(name, name),
                                                     qos_from_profiles(t.qos_profiles))
        msgs = [m for m in msgs if m.topic in publishers]
        if not msgs:
            raise BagError(f'{path}: no topic can be replayed: ' +
                           '; '.join(f'{k}: {v}' for k, v in skipped.items()))
        if wait_for_subscribers_s > 0:
            deadline = time.monotonic() + wait_for_subscribers_s
            while time.monotonic() < deadline and \
                    any(p.get_subscription_count() == 0 for p in publishers.values()):
                time.sleep(0.01)
            # The publisher sees the match before the subscriber side has finished it; a
            # best-effort sample sent in between is lost.  A short settle time avoids that.
            time.sleep(min(0.25, max(0.0, deadline - time.monotonic())))
        result = _play(msgs, publishers, rate, loop, progress, stop, max_loops, skipped)
        _linger(publishers)
        return result
    finally:
        for p in publishers.values():
            node.destroy_publisher(p)
        if own_node is not None:
            own_node.destroy_node()
        if own_init:
            rclpy.shutdown()


def _linger(publishers, timeout_s: float = 1.0) -> None:
    """Let the last samples leave before the publishers go (a publisher destroyed right after
    ``publish`` can take its last sample with it): wait for the acknowledgements of reliable
    publishers, and a moment for best-effort ones."""
    from rclpy.duration import Duration  # noqa: PLC0415
    from rclpy.qos import ReliabilityPolicy  # noqa: PLC0415
    for p in publishers.values():
        if p.qos_profile.reliability == ReliabilityPolicy.RELIABLE:
            try:
                p.wait_for_all_acked(Duration(seconds=timeout_s))
            except Exception:  # noqa: BLE001 (not supported by every RMW: fall back to sleep)
                pass
    time.sleep(0.1)


def _play(msgs, publishers, rate, loop, progress, stop, max_loops, skipped) -> ReplayResult:
    first = msgs[0].log_time_ns
    bag_s = (msgs[-1].log_time_ns - first) / 1e9
    total = len(msgs)
    per_topic = {n: 0 for n in publishers}
    published = loops = 0
    worst = 0.0
    wall0 = time.monotonic()
    last_report = 0.0
    while True:
        start = time.monotonic()
        for i, m in enumerate(msgs):
            due = start + (m.log_time_ns - first) / 1e9 / rate
            while True:
                if stop is not None and stop.is_set():
                    break
                now = time.monotonic()
                wait = due - now
                if wait <= 0:
                    break
                # Sleep most of the wait, then spin the last half millisecond for accuracy.
                time.sleep(min(wait - 0.0005, 0.05) if wait > 0.001 else 0)
            if stop is not None and stop.is_set():
                break
            publishers[m.topic].publish(m.data)
            worst = max(worst, time.monotonic() - due)
            published += 1
            per_topic[m.topic] += 1
            if progress is not None:
                now = time.monotonic()
                if now - last_report >= 0.05 or i == total - 1:
                    last_report = now
                    progress(i + 1, total, (m.log_time_ns - first) / 1e9, bag_s)
        loops += 1
        if stop is not None and stop.is_set():
            break
        if not loop or (max_loops is not None and loops >= max_loops):
            break
    return ReplayResult(published, per_topic, skipped, loops, time.monotonic() - wall0, bag_s,
                        worst)
