"""MCAP bag recorder that ROS 2 Jazzy's rosbag2 reads, with exact CDR and crash safety.

One :class:`BagRecorder` writes one ``.mcap`` file the way rosbag2's MCAP storage plugin
(Jazzy) writes it: profile ``ros2``; one schema per type with encoding ``ros2msg`` and the full
definition text (:func:`~act_interface.recording.schema.message_definition`); channels with
message encoding ``cdr`` and the ``offered_qos_profiles`` / ``topic_type_hash`` metadata; the
``rosbag2`` metadata record (:mod:`~act_interface.recording.rosbag2`), written at the start
and again, with the final counts, at :meth:`BagRecorder.close`; chunked, compressed (zstd or
lz4), with message indexes, chunk indexes, statistics and summary offsets (the ``mcap``
library's writer).  Messages are encoded with
:func:`~act_interface.recording.cdr.exact_cdr`.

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
:func:`act_interface.recording.read_messages` recovers them (the file has no summary then).

This module imports no rclpy: messages are rclpy message instances, only their classes'
introspection is used.
"""

from __future__ import annotations

import atexit
import collections
import dataclasses
import os
import threading
import time
from collections.abc import Callable
from typing import Any

from act_interface.errors import ActValueError
from act_interface.recording.cdr import exact_cdr
from act_interface.recording.direct_file import DirectFile
from act_interface.recording.errors import RecorderError
from act_interface.recording.qos import QOS_PRESETS, QosSpec, qos_profiles_yaml
from act_interface.recording.rosbag2 import bag_metadata, bag_metadata_yaml
from act_interface.recording.schema import message_definition, type_hash, type_name_of

__all__ = ['BagRecorder', 'RecorderStats']



@dataclasses.dataclass
class RecorderStats:
    """Counters of a :class:`BagRecorder` (a snapshot)."""

    accepted: int = 0        # write() calls queued (= written + pending + queued + errors)
    dropped: int = 0         # write() calls refused because the queue was full
    dropped_per_topic: dict = dataclasses.field(default_factory=dict)  # topic -> dropped
    encode_errors: int = 0   # messages the writer could not encode (see last_error)
    written: int = 0         # messages in closed chunks: on disk, safe from kill -9
    pending: int = 0         # messages in the open chunk
    queued: int = 0          # messages waiting for the writer thread
    max_queued: int = 0      # high-water mark of the queue
    chunks: int = 0          # chunks closed
    file_bytes: int = 0      # bytes handed to the operating system
    last_error: str = ''
    per_topic: dict = dataclasses.field(default_factory=dict)   # topic -> messages written


@dataclasses.dataclass
class _Topic:
    name: str
    type_name: str
    msg_class: type | None
    channel_id: int
    qos: QosSpec
    type_hash: str
    keep: bool = False       # a record (the call log): the queue's reserve is its alone
    sequence: int = 0
    count: int = 0
    dropped: int = 0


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
    :param max_queue: messages waiting for the writer; beyond it write() drops and counts,
        except for the topics added with ``keep=True``: they have as many again in reserve.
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
            self._file = DirectFile(self.path, fsync)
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
        # finalises the file; only a hard kill leaves it for read_messages to recover.
        atexit.register(self._close_at_exit)

    # -- topics -------------------------------------------------------------------------------

    def add_topic(self, topic: str, msg_class: type, qos: str | QosSpec = 'reliable',
                  keep: bool = False) -> None:
        """Register a topic before writing to it.

        :param topic: the fully qualified topic name (``/ns/joint_states``); a relative name
            gets a leading ``/``.
        :param msg_class: the rclpy message class (e.g. ``sensor_msgs.msg.JointState``).
        :param qos: the QoS its publisher offers: ``'reliable'``, ``'sensor'``, ``'latched'``
            or a :class:`QosSpec`.
        :param keep: a record rather than telemetry (the call log): when the writer falls
            behind, the queue's reserve (``max_queue`` more) holds its messages alone, so a
            flood of telemetry drops telemetry, never these.
        :raises ActValueError: unknown QoS preset, or the topic exists with another type.
        :raises RecorderError: closed, or the type's definition is not installed.
        """
        self._register(topic, type_name_of(msg_class), msg_class, qos, keep=keep)

    def add_topic_type(self, topic: str, type_name: str, qos: str | QosSpec = 'reliable',
                       definition: str | None = None, type_hash: str | None = None) -> None:
        """Register a topic by type name, for :meth:`write_cdr` (data already in CDR).

        :param definition: the full ``ros2msg`` text; default: read from the ament index.
        :param type_hash: the ``RIHS01_`` hash; default: from the ament index ('' if absent).
        """
        self._register(topic, type_name, None, qos, definition, type_hash)

    def _register(self, topic, type_name, msg_class, qos, definition=None, thash=None,
                  keep=False):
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
            table[topic] = _Topic(topic, type_name, msg_class, channel_id, qos, thash,
                                  keep=bool(keep))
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
        waiting = len(q)
        if waiting >= (2 * self.max_queue if t.keep else self.max_queue) \
                or self._fatal is not None:
            with self._drop_lock:         # rare path; += is not atomic across threads
                self._stats.dropped += 1
                t.dropped += 1
            return False
        q.append((t, payload, log_ns, log_ns if pub_ns is None else pub_ns))
        if waiting >= self._stats.max_queued:  # the true high-water mark (a racy max: fine)
            self._stats.max_queued = waiting + 1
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

    def _write_rosbag2_metadata(self) -> None:
        topics = sorted(self._topics.values(), key=lambda t: t.channel_id)
        meta = bag_metadata(topics, self._start_ns, self._end_ns, os.path.basename(self.path))
        with self._lock:
            self._writer.add_metadata('rosbag2', {'serialized_metadata': bag_metadata_yaml(meta)})

    def stats(self) -> RecorderStats:
        """A snapshot of the counters."""
        s = dataclasses.replace(self._stats)
        s.queued = len(self._queue)
        s.accepted = s.written + s.pending + s.queued + s.encode_errors
        s.per_topic = {t.name: t.count for t in self._topics.values()}
        s.dropped_per_topic = {t.name: t.dropped for t in self._topics.values() if t.dropped}
        return s

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def failure(self) -> str:
        """Why writing stopped (disk full...: ``'OSError: [Errno 28] ...'``), '' while it
        works; the file then holds every chunk closed before it."""
        exc = self._fatal
        return f'{type(exc).__name__}: {exc}' if exc is not None else ''

    def close(self, timeout_s: float = 30.0) -> RecorderStats:
        """Write what is queued, then the final metadata, summary and footer; idempotent.

        :returns: the final counters.
        :raises RecorderError: the writer thread failed (the file is then closed as far as
            possible and readable with :func:`act_interface.recording.read_messages`).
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

    def __enter__(self) -> BagRecorder:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
