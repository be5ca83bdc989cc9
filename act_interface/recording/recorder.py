"""MCAP bag recorder that ROS 2 Jazzy's rosbag2 reads, with exact CDR and crash safety.

One :class:`BagRecorder` writes one ``.mcap`` file the way rosbag2's MCAP storage plugin
(Jazzy) writes it: profile ``ros2``; one schema per type with encoding ``ros2msg`` and the full
definition text (the type's ``.msg`` followed by every nested type, each after a line of 80
``=`` and a ``MSG: pkg/Type`` header, in the order rosbag2 emits them); channels with message
encoding ``cdr`` and the ``offered_qos_profiles`` / ``topic_type_hash`` metadata; a ``rosbag2``
metadata record carrying ``serialized_metadata`` (bag metadata version 9, ``ros_distro:
jazzy``), written at the start and again, with the final counts, at :meth:`BagRecorder.close`;
chunked, compressed (zstd or lz4), with message indexes, chunk indexes, statistics and summary
offsets (the ``mcap`` library's writer).

Why not ``rclpy.serialization.serialize_message``: its buffer can be a few bytes longer than
the CDR data and its alignment padding is uninitialised memory, so the same message gives
different bytes from run to run and strict readers reject the record.  :func:`exact_cdr`
encodes a message from its rosidl type description (the ``SLOT_TYPES`` every generated rclpy
class carries): exactly the CDR stream (XCDR1, little endian), padding zeroed, so equal
messages give equal bytes.

Threads and timing: :meth:`BagRecorder.write` only appends a reference to a bounded queue (no
lock, no serialisation; about a microsecond), so it can be called from a 1 kHz control loop and
from service threads at once.  A writer thread encodes, builds chunks, compresses and writes.
When the queue is full a message is dropped and counted (:attr:`RecorderStats.dropped`),
never blocking the caller.  The caller must not modify a message after passing it to
``write()`` (publish a fresh message each cycle).

Crash safety: the writer closes a chunk at least every ``chunk_interval_s`` (default 0.25 s),
or sooner when it reaches ``chunk_size`` bytes, and hands every closed chunk (with its message
indexes) to the operating system at once (``os.write``; ``fsync=True``, the default, also
forces it to the disk).  After ``kill -9`` the file holds every message of every closed chunk;
:func:`act_interface.recording.bag.read_messages` recovers them (the file has no summary then).

This module imports no rclpy: messages are rclpy message instances, only their classes'
introspection is used.
"""

from __future__ import annotations

import atexit
import collections
import dataclasses
import json
import os
import re
import struct
import sys
import threading
import time
from typing import Any, Callable

import numpy as np
import yaml
from rosidl_parser import definition as idl

from act_interface.errors import ActError, ActValueError

ROS_DISTRO = 'jazzy'
BAG_METADATA_VERSION = 9          # rosbag2 Jazzy's BagMetadata version
SEPARATOR = '=' * 80              # rosbag2's delimiter between definitions in a full text
_INFINITE = {'sec': 9223372036, 'nsec': 854775807}   # RMW_DURATION_INFINITE, as DDS reports it


class RecorderError(ActError):
    """The recorder cannot do what was asked (closed, unknown topic, I/O failure)."""


# ---------------------------------------------------------------------------------------------
# Type names, definitions and hashes (from the ament index share directories)
# ---------------------------------------------------------------------------------------------

def type_name_of(msg_class: type) -> str:
    """The ROS type name of a generated rclpy message class, e.g. ``sensor_msgs/msg/JointState``.

    :raises ActValueError: the class is not a generated ROS message class.
    """
    parts = getattr(msg_class, '__module__', '').split('.')
    if len(parts) < 2 or parts[1] not in ('msg', 'srv', 'action') or \
            not hasattr(msg_class, 'SLOT_TYPES'):
        raise ActValueError(
            f'{msg_class!r} is not a generated ROS message class (expected e.g. '
            f'sensor_msgs.msg.JointState)')
    return f'{parts[0]}/{parts[1]}/{msg_class.__name__}'


def message_class(type_name: str) -> type:
    """The generated rclpy class of ``pkg/msg/Type`` (also ``pkg/srv/X_Request`` and other
    service / action parts).

    :raises ActValueError: malformed name, or the type is not installed (message names the
        package to build or source).
    """
    import importlib  # noqa: PLC0415
    parts = type_name.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ActValueError(f'type name {type_name!r} is not of the form pkg/msg/Type')
    pkg, kind, name = parts
    try:
        module = importlib.import_module(f'{pkg}.{kind}')
    except ImportError as exc:
        raise ActValueError(f'type {type_name}: Python package {pkg}.{kind} is not installed '
                            f'({exc}); source its workspace') from None
    m = _PART_RE.match(type_name) if kind != 'msg' else None
    try:
        if m is not None:
            return getattr(getattr(module, m.group(3)), m.group(4))
        return getattr(module, name)
    except AttributeError:
        raise ActValueError(f'type {type_name}: {pkg}.{kind} has no {name}') from None


def share_directory(package: str) -> str:
    """The share directory of a ROS package (ament index, then the known prefixes).

    :raises RecorderError: the package is found nowhere; the message lists where it looked.
    """
    try:
        from ament_index_python.packages import get_package_share_directory
        return get_package_share_directory(package)
    except (LookupError, OSError, ValueError):
        pass  # not indexed (AMENT_PREFIX_PATH unset or incomplete): try the prefixes below
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    prefixes += [os.path.join(p, package)
                 for p in os.environ.get('COLCON_PREFIX_PATH', '').split(os.pathsep) if p]
    prefixes.append(sys.prefix)
    for prefix in prefixes:
        cand = os.path.join(prefix, 'share', package)
        if os.path.isdir(cand):
            return cand
    raise RecorderError(
        f'ROS package {package!r} not found (looked in the ament index and under '
        f'{", ".join(prefixes)}); source the workspace (scripts/env.sh)')


_PACKAGE_TYPE_RE = re.compile(r'^([a-zA-Z0-9_]+)/(?:msg/|srv/)?([a-zA-Z0-9_]+)$')
# Parts of services and actions: pkg/srv/X_Request -> part 0 of srv/X.srv, and so on.
_PART_RE = re.compile(r'^([a-zA-Z0-9_]+)/(srv|action)/([a-zA-Z0-9]+)_(Request|Response|Goal|'
                      r'Result|Feedback)$')
_PARTS = {'Request': 0, 'Response': 1, 'Goal': 0, 'Result': 1, 'Feedback': 2}
# rosbag2's own dependency scan of a .msg text (LocalMessageDefinitionSource): the first word
# of every line; primitives are skipped, names without a package get the current package.
_MSG_FIELD_TYPE_RE = re.compile(r'(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+')
_PRIMITIVES = frozenset((
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16', 'int32',
    'uint32', 'int64', 'uint64', 'string'))


def _msg_file(type_name: str) -> tuple[str, str]:
    part = _PART_RE.match(type_name)
    if part is not None:      # a service request/response or an action goal/result/feedback
        package, kind, name, which = part.groups()
        path = os.path.join(share_directory(package), kind, f'{name}.{kind}')
        try:
            with open(path, encoding='utf-8') as f:
                text = f.read()
        except OSError as exc:
            raise RecorderError(f'no .{kind} definition for {type_name} ({path}: '
                                f'{exc.strerror})') from None
        parts = re.split(r'^---[ \t]*\n?', text, flags=re.MULTILINE)
        index = _PARTS[which]
        if index >= len(parts) or (kind == 'srv' and which in ('Goal', 'Result', 'Feedback')) \
                or (kind == 'action' and which in ('Request', 'Response')):
            raise ActValueError(f'{type_name}: {path} has no {which} part')
        return package, parts[index]
    m = _PACKAGE_TYPE_RE.match(type_name)
    if m is None:
        raise ActValueError(f'type name {type_name!r} is not of the form pkg/msg/Type')
    package, name = m.group(1), m.group(2)
    path = os.path.join(share_directory(package), 'msg', name + '.msg')
    try:
        with open(path, encoding='utf-8') as f:
            return package, f.read()
    except OSError as exc:
        raise RecorderError(f'no .msg definition for {type_name} ({path}: {exc.strerror})') \
            from None


def message_definition(type_name: str) -> str:
    """The full ``ros2msg`` definition text of a message type, as rosbag2 Jazzy stores it.

    The type's ``.msg`` text, then for every nested type not yet written (depth first, sorted
    by name like rosbag2), a newline, a line of 80 ``=``, ``MSG: pkg/Type`` and its text.

    :param type_name: ``pkg/msg/Type`` (or ``pkg/Type``); also a part of a service or an
        action (``pkg/srv/X_Request``, ``pkg/action/X_Goal``...), read from the ``.srv`` /
        ``.action`` file.
    """
    seen: set[str] = set()

    def deps(text: str, package: str) -> list[str]:
        found = set()
        for m in _MSG_FIELD_TYPE_RE.finditer(text):
            t = m.group(1)
            if t in _PRIMITIVES:
                continue
            found.add(t if '/' in t else f'{package}/{t}')
        return sorted(found)

    def append(name: str, depth: int) -> str:
        if depth <= 0:
            raise RecorderError(f'nested definitions of {type_name} are too deep (a cycle?)')
        package, text = _msg_file(name)
        out = text
        for dep in deps(text, package):
            if dep not in seen:
                seen.add(dep)
                out += '\n' + SEPARATOR + '\n' + 'MSG: ' + dep + '\n' + append(dep, depth - 1)
        return out

    return append(type_name, 50)


def type_hash(type_name: str) -> str:
    """The ``RIHS01_...`` type description hash of a type (from its generated ``.json``), or ''.
    """
    m = _PACKAGE_TYPE_RE.match(type_name)
    if m is None:
        return ''
    try:
        path = os.path.join(share_directory(m.group(1)), 'msg', m.group(2) + '.json')
        with open(path, encoding='utf-8') as f:
            hashes = json.load(f).get('type_hashes', [])
    except (OSError, ValueError, RecorderError):
        return ''
    full = f'{m.group(1)}/msg/{m.group(2)}'
    for h in hashes:
        if h.get('type_name') == full:
            return h.get('hash_string', '')
    return ''


# ---------------------------------------------------------------------------------------------
# QoS profiles, as rosbag2 Jazzy serialises them (version 9: policy names as strings)
# ---------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class QosSpec:
    """The offered QoS of a recorded topic (what its publisher offers)."""

    history: str = 'keep_last'          # 'keep_last' | 'keep_all'
    depth: int = 10
    reliability: str = 'reliable'       # 'reliable' | 'best_effort'
    durability: str = 'volatile'        # 'volatile' | 'transient_local'

    def __post_init__(self):
        for field, allowed in (('history', ('keep_last', 'keep_all')),
                               ('reliability', ('reliable', 'best_effort')),
                               ('durability', ('volatile', 'transient_local'))):
            if getattr(self, field) not in allowed:
                raise ActValueError(f'QoS {field} {getattr(self, field)!r} is not one of '
                                    f'{", ".join(allowed)}')
        if self.depth < 0:
            raise ActValueError(f'QoS depth {self.depth} must be >= 0')

    def as_rosbag2(self) -> dict:
        """The profile as one entry of rosbag2's ``offered_qos_profiles`` (version 9 keys)."""
        return {
            'history': self.history, 'depth': int(self.depth),
            'reliability': self.reliability, 'durability': self.durability,
            'deadline': dict(_INFINITE), 'lifespan': dict(_INFINITE),
            'liveliness': 'automatic', 'liveliness_lease_duration': dict(_INFINITE),
            'avoid_ros_namespace_conventions': False,
        }


QOS_PRESETS = {
    'reliable': QosSpec(),                                           # rclpy's default
    'sensor': QosSpec(depth=5, reliability='best_effort'),          # qos_profile_sensor_data
    'latched': QosSpec(depth=1, durability='transient_local'),
}


def qos_profiles_yaml(profiles: list[QosSpec]) -> str:
    """The ``offered_qos_profiles`` channel metadata string (a YAML sequence, as rosbag2 dumps).
    """
    return yaml.safe_dump([p.as_rosbag2() for p in profiles], sort_keys=False,
                          default_flow_style=False)


def parse_qos_profiles(text: str) -> list[dict]:
    """Parse an ``offered_qos_profiles`` string (version 9 names or the older integer codes).

    :returns: dicts with ``history``, ``depth``, ``reliability``, ``durability`` as names.
    """
    if not text.strip():
        return []
    data = yaml.safe_load(text) or []
    names = {
        'history': {0: 'system_default', 1: 'keep_last', 2: 'keep_all', 3: 'unknown'},
        'reliability': {0: 'system_default', 1: 'reliable', 2: 'best_effort', 3: 'unknown',
                        4: 'best_available'},
        'durability': {0: 'system_default', 1: 'transient_local', 2: 'volatile', 3: 'unknown',
                       4: 'best_available'},
    }
    out = []
    for entry in data:
        item = {'depth': int(entry.get('depth', 0))}
        for key, table in names.items():
            v = entry.get(key, 'system_default')
            item[key] = table.get(v, 'unknown') if isinstance(v, int) else str(v)
        out.append(item)
    return out


# ---------------------------------------------------------------------------------------------
# Exact CDR (XCDR1, little endian), from the rosidl type description of the message class
# ---------------------------------------------------------------------------------------------

_CDR_HEADER = b'\x00\x01\x00\x00'    # encapsulation: CDR little endian, options 0
_ZEROS = [bytes(n) for n in range(9)]
_U32 = struct.Struct('<I')
# IDL basic type -> (struct format, size, numpy dtype)
_BASIC = {
    'boolean': ('?', 1, '?'), 'octet': ('B', 1, 'u1'), 'char': ('B', 1, 'u1'),
    'uint8': ('B', 1, 'u1'), 'int8': ('b', 1, 'i1'), 'uint16': ('H', 2, '<u2'),
    'int16': ('h', 2, '<i2'), 'uint32': ('I', 4, '<u4'), 'int32': ('i', 4, '<i4'),
    'uint64': ('Q', 8, '<u8'), 'int64': ('q', 8, '<i8'), 'float': ('f', 4, '<f4'),
    'double': ('d', 8, '<f8'),
}


def _align(buf: bytearray, n: int) -> None:
    r = (len(buf) - 4) % n          # alignment counts from the end of the encapsulation header
    if r:
        buf += _ZEROS[n - r]


def _basic_scalar_encoder(typename: str) -> Callable[[bytearray, Any], None]:
    fmt, size, _ = _BASIC[typename]
    pack = struct.Struct('<' + fmt).pack
    if typename == 'octet':         # rclpy: a bytes object of length 1
        def enc(buf, v):
            buf += v if isinstance(v, (bytes, bytearray)) else bytes((v,))
        return enc
    if typename == 'char':          # rclpy: a str of length 1
        def enc(buf, v):
            buf += pack(ord(v) if isinstance(v, str) else v)
        return enc
    if size == 1:
        def enc(buf, v):
            buf += pack(v)
        return enc

    def enc(buf, v):
        r = (len(buf) - 4) % size
        if r:
            buf += _ZEROS[size - r]
        buf += pack(v)
    return enc


def _basic_block_encoder(typename: str) -> Callable[[bytearray, Any], None]:
    """Encode n basic values back to back (no count), aligned once if n > 0."""
    _, size, dtype = _BASIC[typename]
    if typename == 'octet':
        def enc(buf, v):
            buf += b''.join(v) if isinstance(v, (list, tuple)) else bytes(v)
        return enc
    if typename == 'char':
        def enc(buf, v):
            buf += bytes(ord(c) if isinstance(c, str) else c for c in v)
        return enc
    if typename == 'boolean':
        def enc(buf, v):
            buf += bytes(1 if b else 0 for b in v)
        return enc

    if size == 1:
        def enc(buf, v):
            # rclpy keeps uint8[] as array('B'); bytes-like values are taken as they are
            buf += v if isinstance(v, (bytes, bytearray)) else \
                np.asarray(v, dtype=dtype).tobytes()
        return enc

    def enc(buf, v):
        if len(v):
            r = (len(buf) - 4) % size
            if r:
                buf += _ZEROS[size - r]
            buf += np.asarray(v, dtype=dtype).tobytes()
    return enc


def _string_encoder(buf: bytearray, v: str) -> None:
    data = v.encode('utf-8')
    r = (len(buf) - 4) % 4
    if r:
        buf += _ZEROS[4 - r]
    buf += _U32.pack(len(data) + 1)
    buf += data
    buf += b'\x00'


def _nested_encoder(buf: bytearray, v: Any) -> None:
    _encoder_for(type(v))(buf, v)


def _element_encoder(t) -> tuple[Callable[[bytearray, Any], None], Callable | None]:
    """(encoder of one element, encoder of a block of n elements or None) for a type."""
    if isinstance(t, idl.BasicType):
        if t.typename not in _BASIC:
            raise ActValueError(f'CDR of IDL type {t.typename!r} is not supported')
        return _basic_scalar_encoder(t.typename), _basic_block_encoder(t.typename)
    if isinstance(t, idl.AbstractWString):
        raise ActValueError('CDR of wstring fields is not supported')
    if isinstance(t, idl.AbstractString):
        return _string_encoder, None
    if isinstance(t, idl.NamespacedType):
        return _nested_encoder, None
    raise ActValueError(f'CDR of IDL type {t!r} is not supported')


def _field_encoder(t) -> Callable[[bytearray, Any], None]:
    if isinstance(t, idl.AbstractSequence):
        one, block = _element_encoder(t.value_type)

        def enc(buf, v):
            r = (len(buf) - 4) % 4
            if r:
                buf += _ZEROS[4 - r]
            buf += _U32.pack(len(v))
            if block is not None:
                block(buf, v)
            else:
                for item in v:
                    one(buf, item)
        return enc
    if isinstance(t, idl.Array):
        one, block = _element_encoder(t.value_type)
        if block is not None:
            return block

        def enc(buf, v):
            for item in v:
                one(buf, item)
        return enc
    return _element_encoder(t)[0]


_ENCODERS: dict[type, Callable[[bytearray, Any], None]] = {}
_ENCODERS_LOCK = threading.Lock()


def _encoder_for(cls: type) -> Callable[[bytearray, Any], None]:
    enc = _ENCODERS.get(cls)
    if enc is not None:
        return enc
    slot_types = getattr(cls, 'SLOT_TYPES', None)
    if slot_types is None:
        raise ActValueError(f'{cls!r} is not a generated ROS message class')
    names = list(cls.get_fields_and_field_types().keys())
    ops = [(name, _field_encoder(t)) for name, t in zip(names, slot_types)]
    if not ops:
        def enc(buf, msg):          # an empty struct still carries one uint8 in CDR
            buf += b'\x00'
    else:
        getters = [(op, name) for name, op in ops]

        def enc(buf, msg):
            for op, name in getters:
                op(buf, getattr(msg, name))
    with _ENCODERS_LOCK:
        _ENCODERS[cls] = enc
    return enc


def exact_cdr(msg: Any) -> bytes:
    """Serialise an rclpy message to exactly its CDR bytes (XCDR1 little endian).

    The result starts with the 4-byte encapsulation header ``00 01 00 00``, has zeroed
    alignment padding and no trailing bytes; ``rclpy.serialization.deserialize_message`` and
    any strict CDR reader consume it completely.

    :raises ActValueError: the message has a field type this encoder does not handle
        (wstring, long double).
    """
    buf = bytearray(_CDR_HEADER)
    _encoder_for(type(msg))(buf, msg)
    return bytes(buf)


# ---------------------------------------------------------------------------------------------
# The recorder
# ---------------------------------------------------------------------------------------------

@dataclasses.dataclass
class RecorderStats:
    """Counters of a :class:`BagRecorder` (a snapshot)."""

    accepted: int = 0        # write() calls queued (= written + pending + queued + errors)
    dropped: int = 0         # write() calls refused because the queue was full
    encode_errors: int = 0   # messages the writer could not encode (see last_error)
    written: int = 0         # messages in closed chunks: on disk, safe from kill -9
    pending: int = 0         # messages in the open chunk
    queued: int = 0          # messages waiting for the writer thread
    max_queued: int = 0      # high-water mark of the queue
    chunks: int = 0          # chunks closed
    file_bytes: int = 0      # bytes handed to the operating system
    last_error: str = ''
    per_topic: dict = dataclasses.field(default_factory=dict)   # topic -> messages written


class _DirectFile:
    """A write-only file whose writes go straight to the OS (no user-space buffer).

    The mcap writer buffers each record group itself and writes it whole, so at every chunk
    end the chunk and its message indexes are in the kernel: a killed process loses nothing
    the writer had finished.
    """

    def __init__(self, path: str, fsync: bool):
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        self._pos = 0
        self._fsync = fsync

    def write(self, data) -> int:
        view = memoryview(data)
        while view:
            n = os.write(self._fd, view)
            view = view[n:]
            self._pos += n
        return len(data)

    def tell(self) -> int:
        return self._pos

    def flush(self) -> None:
        if self._fsync:
            os.fsync(self._fd)

    def close(self) -> None:
        if self._fd >= 0:
            fd, self._fd = self._fd, -1
            try:
                os.fsync(fd)
            finally:
                os.close(fd)


@dataclasses.dataclass
class _Topic:
    name: str
    type_name: str
    msg_class: type | None
    channel_id: int
    qos: QosSpec
    type_hash: str
    sequence: int = 0
    count: int = 0


class BagRecorder:
    """Write one rosbag2-compatible ``.mcap`` file; thread-safe, never blocks the caller.

    >>> rec = BagRecorder('/tmp/run.mcap')
    >>> rec.add_topic('/arm/joint_states', JointState, qos='sensor')
    >>> rec.write('/arm/joint_states', msg, log_time_ns)    # from any thread, ~1 us
    >>> rec.close()                                         # summary + footer

    :param path: the ``.mcap`` file to create (its directory must exist).
    :param compression: ``'zstd'`` (default), ``'lz4'`` or ``'none'``.
    :param chunk_size: close a chunk when its uncompressed records reach this many bytes.
    :param chunk_interval_s: close a chunk (with messages) at least this often; bounds what a
        ``kill -9`` loses.
    :param max_queue: messages waiting for the writer; beyond it write() drops and counts.
    :param fsync: also ``fsync`` at every chunk end (default), so a closed chunk survives a
        power cut, not only ``kill -9``; done in the writer thread, never in the caller's.
    :param poll_s: how often the writer thread looks at the queue (fewer wake-ups than one
        per message: it competes less with the control loop for the CPU and the GIL).
    :raises ActValueError: a parameter is out of range.
    :raises RecorderError: the file cannot be created.
    """

    def __init__(self, path, compression: str = 'zstd', chunk_size: int = 1024 * 1024,
                 chunk_interval_s: float = 0.25, max_queue: int = 10000, fsync: bool = True,
                 poll_s: float = 0.02):
        from mcap.writer import CompressionType, Writer  # noqa: PLC0415 (keep import cheap)

        kinds = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
                 'none': CompressionType.NONE}
        if compression not in kinds:
            raise ActValueError(f'compression {compression!r} is not one of zstd, lz4, none')
        if chunk_size < 1024:
            raise ActValueError(f'chunk_size {chunk_size} B is below 1024 B')
        if not 0.001 <= chunk_interval_s <= 60.0:
            raise ActValueError(f'chunk_interval_s {chunk_interval_s} s is outside 0.001 .. 60 s')
        if max_queue < 1:
            raise ActValueError(f'max_queue {max_queue} must be >= 1')
        self.path = os.fspath(path)
        self.compression = compression
        self.chunk_size = int(chunk_size)
        self.chunk_interval_s = float(chunk_interval_s)
        self.max_queue = int(max_queue)
        self._poll_s = float(poll_s)
        try:
            self._file = _DirectFile(self.path, fsync)
        except OSError as exc:
            raise RecorderError(f'cannot create bag {self.path}: {exc.strerror}') from None
        # Chunks are closed by this class (size and time), never by the library on its own,
        # so the count of messages on disk is exact.
        self._writer = Writer(self._file, chunk_size=2 ** 62, compression=kinds[compression])
        from mcap import __version__ as mcap_version  # noqa: PLC0415
        self._writer.start(profile='ros2',
                           library=f'act_interface recorder (mcap-python {mcap_version})')
        self._lock = threading.Lock()          # guards the mcap writer and the topic table
        self._topics: dict[str, _Topic] = {}
        self._schemas: dict[str, int] = {}
        self._queue: collections.deque = collections.deque()
        self._stats = RecorderStats()
        self._drop_lock = threading.Lock()
        self._chunk_bytes = 0
        self._chunk_t0 = time.monotonic()
        self._start_ns: int | None = None
        self._end_ns: int | None = None
        self._closed = False
        self._stop = threading.Event()
        self._fatal: BaseException | None = None
        self._on_chunk: list[Callable[[RecorderStats], None]] = []
        self._write_rosbag2_metadata()
        self._thread = threading.Thread(target=self._run, name='bag-recorder', daemon=True)
        self._thread.start()
        # A normal interpreter exit (end of main, unhandled exception, sys.exit) still
        # finalises the file; only a hard kill leaves it for bag.read_messages to recover.
        atexit.register(self._close_at_exit)

    # -- topics -------------------------------------------------------------------------------

    def add_topic(self, topic: str, msg_class: type, qos: str | QosSpec = 'reliable') -> None:
        """Register a topic before writing to it.

        :param topic: the fully qualified topic name (``/ns/joint_states``); a relative name
            gets a leading ``/``.
        :param msg_class: the rclpy message class (e.g. ``sensor_msgs.msg.JointState``).
        :param qos: the QoS its publisher offers: ``'reliable'``, ``'sensor'``, ``'latched'``
            or a :class:`QosSpec`.
        :raises ActValueError: unknown QoS preset, or the topic exists with another type.
        :raises RecorderError: closed, or the type's definition is not installed.
        """
        self._register(topic, type_name_of(msg_class), msg_class, qos)

    def add_topic_type(self, topic: str, type_name: str, qos: str | QosSpec = 'reliable',
                       definition: str | None = None, type_hash: str | None = None) -> None:
        """Register a topic by type name, for :meth:`write_cdr` (data already in CDR).

        :param definition: the full ``ros2msg`` text; default: read from the ament index.
        :param type_hash: the ``RIHS01_`` hash; default: from the ament index ('' if absent).
        """
        self._register(topic, type_name, None, qos, definition, type_hash)

    def _register(self, topic, type_name, msg_class, qos, definition=None, thash=None):
        if not topic.startswith('/'):
            topic = '/' + topic
        if isinstance(qos, str):
            if qos not in QOS_PRESETS:
                raise ActValueError(f'QoS preset {qos!r} is not one of {", ".join(QOS_PRESETS)}')
            qos = QOS_PRESETS[qos]
        with self._lock:
            if self._closed:
                raise RecorderError(f'bag {self.path} is closed')
            old = self._topics.get(topic)
            if old is not None:
                if old.type_name != type_name:
                    raise ActValueError(f'topic {topic} is already recorded as {old.type_name}, '
                                        f'not {type_name}')
                return
        # Reading .msg files is slow-ish: outside the lock.
        text = definition if definition is not None else message_definition(type_name)
        if thash is None:
            thash = type_hash(type_name)
        with self._lock:
            if topic in self._topics:
                return
            schema_id = self._schemas.get(type_name)
            if schema_id is None:
                schema_id = self._writer.register_schema(type_name, 'ros2msg',
                                                         text.encode('utf-8'))
                self._schemas[type_name] = schema_id
            channel_id = self._writer.register_channel(
                topic, 'cdr', schema_id,
                {'offered_qos_profiles': qos_profiles_yaml([qos]), 'topic_type_hash': thash})
            # Copy-on-write so write() reads the table without a lock.
            table = dict(self._topics)
            table[topic] = _Topic(topic, type_name, msg_class, channel_id, qos, thash)
            self._topics = table

    @property
    def topics(self) -> dict[str, str]:
        """topic -> type name of the registered topics."""
        return {t.name: t.type_name for t in self._topics.values()}

    # -- writing ------------------------------------------------------------------------------

    def _lookup(self, topic: str) -> _Topic:
        t = self._topics.get(topic)
        if t is None:
            t = self._topics.get('/' + topic)
            if t is None:
                raise RecorderError(f'topic {topic!r} is not registered (registered: '
                                    f'{", ".join(sorted(self._topics)) or "none"}); '
                                    f'call add_topic() first')
        return t

    def write(self, topic: str, msg: Any, log_time_ns: int | None = None,
              publish_time_ns: int | None = None) -> bool:
        """Queue one message; never blocks.

        :param topic: a registered topic.
        :param msg: an instance of the topic's message class; not to be modified afterwards.
        :param log_time_ns: receive time, ns since the Unix epoch (default: now).
        :param publish_time_ns: send time (default: ``log_time_ns``).
        :returns: True if queued; False if dropped (counted in ``stats().dropped``) because
            the writer is behind or has failed (disk full...: ``stats().last_error``; the
            control loop goes on, :meth:`close` raises).
        :raises RecorderError: the recorder is closed, or the topic is unknown.
        :raises ActValueError: ``msg`` is not of the topic's type.
        """
        if self._closed:
            raise RecorderError(f'bag {self.path} is closed')
        t = self._lookup(topic)
        if t.msg_class is None or type(msg) is not t.msg_class:
            raise ActValueError(f'topic {t.name} records {t.type_name}, got '
                                f'{type(msg).__module__}.{type(msg).__name__}')
        if log_time_ns is None:
            log_time_ns = time.time_ns()
        return self._enqueue(t, msg, log_time_ns, publish_time_ns)

    def write_cdr(self, topic: str, data: bytes, log_time_ns: int | None = None,
                  publish_time_ns: int | None = None) -> bool:
        """Queue one message given as exact CDR bytes (see :func:`exact_cdr`)."""
        if self._closed:
            raise RecorderError(f'bag {self.path} is closed')
        t = self._lookup(topic)
        if not isinstance(data, (bytes, bytearray, memoryview)):
            raise ActValueError(f'write_cdr on {t.name}: data must be bytes, got {type(data)}')
        if log_time_ns is None:
            log_time_ns = time.time_ns()
        return self._enqueue(t, bytes(data), log_time_ns, publish_time_ns)

    def _enqueue(self, t, payload, log_ns, pub_ns) -> bool:
        q = self._queue
        if len(q) >= self.max_queue or self._fatal is not None:
            with self._drop_lock:         # rare path; += is not atomic across threads
                self._stats.dropped += 1
            return False
        q.append((t, payload, log_ns, log_ns if pub_ns is None else pub_ns))
        return True

    # -- writer thread ------------------------------------------------------------------------

    def on_chunk(self, callback: Callable[[RecorderStats], None]) -> None:
        """Call ``callback(stats)`` from the writer thread after every chunk reached the OS."""
        self._on_chunk.append(callback)

    def _run(self) -> None:
        q = self._queue
        try:
            while True:
                stopping = self._stop.is_set()
                if len(q) > self._stats.max_queued:
                    self._stats.max_queued = len(q)
                n = 0
                while q:
                    item = q.popleft()
                    self._add(item)
                    n += 1
                    if n % 16 == 0:
                        # Release the GIL now and then: a control thread waiting for it
                        # would otherwise wait for the interpreter's 5 ms switch interval.
                        time.sleep(0)
                    if self._chunk_bytes >= self.chunk_size:
                        self._close_chunk()
                if self._stats.pending and (
                        stopping or time.monotonic() - self._chunk_t0 >= self.chunk_interval_s):
                    self._close_chunk()
                if stopping and not q:
                    return
                self._stop.wait(self._poll_s)
        except BaseException as exc:  # noqa: BLE001 (reported at close and by write())
            self._fatal = exc
            self._stats.last_error = f'{type(exc).__name__}: {exc}'

    def _add(self, item) -> None:
        t, payload, log_ns, pub_ns = item
        if isinstance(payload, bytes):
            data = payload
        else:
            try:
                data = exact_cdr(payload)
            except Exception as exc:  # noqa: BLE001 (one bad message must not stop the bag)
                self._stats.encode_errors += 1
                self._stats.last_error = f'{t.name}: {type(exc).__name__}: {exc}'
                return
        with self._lock:
            self._writer.add_message(channel_id=t.channel_id, log_time=log_ns, data=data,
                                     publish_time=pub_ns, sequence=t.sequence)
        t.sequence += 1
        t.count += 1
        self._chunk_bytes += len(data) + 31       # Message record overhead in the chunk
        self._stats.pending += 1
        if self._start_ns is None or log_ns < self._start_ns:
            self._start_ns = log_ns
        if self._end_ns is None or log_ns > self._end_ns:
            self._end_ns = log_ns

    def _close_chunk(self) -> None:
        with self._lock:
            self._writer.flush()      # finalises the chunk + message indexes, writes them out
        s = self._stats
        s.written += s.pending
        s.pending = 0
        s.chunks += 1
        s.file_bytes = self._file.tell()
        self._chunk_bytes = 0
        self._chunk_t0 = time.monotonic()
        if self._on_chunk:
            snap = self.stats()
            for cb in self._on_chunk:
                cb(snap)

    # -- metadata, stats, close ---------------------------------------------------------------

    def _bag_metadata(self) -> dict:
        start = self._start_ns or 0
        duration = (self._end_ns - self._start_ns) if self._start_ns is not None else 0
        topics = sorted(self._topics.values(), key=lambda t: t.channel_id)
        total = sum(t.count for t in topics)
        fname = os.path.basename(self.path)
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
            'relative_file_paths': [fname],
            'files': [{'path': fname, 'starting_time': {'nanoseconds_since_epoch': start},
                       'duration': {'nanoseconds': duration}, 'message_count': total}],
            'custom_data': {'recorder': 'act_interface'},
            'ros_distro': ROS_DISTRO,
        }

    def _write_rosbag2_metadata(self) -> None:
        text = yaml.safe_dump(self._bag_metadata(), sort_keys=False, default_flow_style=False)
        with self._lock:
            self._writer.add_metadata('rosbag2', {'serialized_metadata': text})

    def stats(self) -> RecorderStats:
        """A snapshot of the counters."""
        s = dataclasses.replace(self._stats)
        s.queued = len(self._queue)
        s.accepted = s.written + s.pending + s.queued + s.encode_errors
        s.per_topic = {t.name: t.count for t in self._topics.values()}
        return s

    @property
    def closed(self) -> bool:
        return self._closed

    def close(self, timeout_s: float = 30.0) -> RecorderStats:
        """Write what is queued, then the final metadata, summary and footer; idempotent.

        :returns: the final counters.
        :raises RecorderError: the writer thread failed (the file is then closed as far as
            possible and readable with :func:`act_interface.recording.bag.read_messages`).
        """
        if self._closed:
            return self.stats()
        self._closed = True
        atexit.unregister(self._close_at_exit)
        self._stop.set()
        self._thread.join(timeout_s)
        if self._thread.is_alive():
            raise RecorderError(f'bag {self.path}: writer thread did not finish in {timeout_s} s')
        try:
            if self._fatal is None:
                self._write_rosbag2_metadata()
                with self._lock:
                    self._writer.finish()
        except OSError as exc:
            self._fatal = exc
            self._stats.last_error = f'{type(exc).__name__}: {exc}'
        finally:
            try:
                self._file.close()
            except OSError as exc:
                if self._fatal is None:
                    self._fatal = exc
                    self._stats.last_error = f'{type(exc).__name__}: {exc}'
        self._stats.file_bytes = os.path.getsize(self.path)
        if self._fatal is not None:
            raise RecorderError(f'bag {self.path}: writing failed: {self._stats.last_error}')
        return self.stats()

    def _close_at_exit(self) -> None:
        try:
            self.close(timeout_s=10.0)
        except RecorderError:
            pass        # reported by stats(); nothing else can be done at exit

    def __enter__(self) -> 'BagRecorder':
        return self

    def __exit__(self, *exc) -> None:
        self.close()
