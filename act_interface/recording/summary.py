"""What the summary section of a complete bag says, read without decompressing any chunk.

:func:`summary_info` gives topics, counts and times from the statistics, chunk indexes and
message indexes; it returns None for a file without a usable summary (a crashed recording),
which callers then :func:`~act_interface.recording.reader.scan`.
"""

from __future__ import annotations

import io
import os
import struct

from act_interface.recording.reader import MCAP_MAGIC, ScanResult, TopicInfo, resolve, scan

__all__ = ['summary_info', 'topics_of']


def topics_of(path) -> dict[str, TopicInfo]:
    """The topics of a bag (with counts): from the summary of a complete file, without
    decompressing anything; by a tolerant scan otherwise."""
    summary = summary_info(resolve(path))
    return summary[0].topics if summary is not None else scan(path).topics


def summary_info(path: str):
    """(ScanResult, messages per topic, first log time ns, last log time ns) from the summary
    section of the ``.mcap`` file ``path``, or None if it has no usable summary."""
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
        t = TopicInfo.of_channel(ch, summary.schemas.get(ch.schema_id))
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
