"""What ``ros2 bag info`` shows about one bag, as a dict (:func:`info`) and as text
(:func:`format_info`)."""

from __future__ import annotations

import os
import time

from act_interface.recording.errors import BagError
from act_interface.recording.qos import parse_qos_profiles
from act_interface.recording.reader import resolve, scan
from act_interface.recording.rosbag2 import read_bag_metadata
from act_interface.recording.summary import summary_info

__all__ = ['format_info', 'info']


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
    path = resolve(path)
    size = _file_size(path)
    summary = summary_info(path)
    if summary is not None:
        res, counts, start, end = summary
    else:
        res = scan(path)
        counts = {n: t.count for n, t in res.topics.items()}
        firsts = [t.first_ns for t in res.topics.values() if t.first_ns is not None]
        lasts = [t.last_ns for t in res.topics.values() if t.last_ns is not None]
        start = min(firsts) if firsts else None
        end = max(lasts) if lasts else None
    meta = read_bag_metadata(res.metadata)
    topics = []
    for name, t in sorted(res.topics.items()):
        n = counts.get(name, 0)
        span = ((t.last_ns - t.first_ns) / 1e9) if (t.first_ns is not None and
                                                   t.last_ns is not None) else 0.0
        qos = parse_qos_profiles(t.qos_profiles, strict=False)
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
