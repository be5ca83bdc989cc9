"""QoS of recorded topics, as rosbag2 Jazzy serialises it (version 9: policy names as strings).

:class:`QosSpec` is what a recorded topic's publisher offers; :func:`qos_profiles_yaml` writes
the ``offered_qos_profiles`` channel metadata and :func:`parse_qos_profiles` reads it back
(also the older integer codes).  :meth:`QosSpec.from_offered` is the one rule for turning a
recorded profile back into a profile to publish or record with (repair, replay).
"""

from __future__ import annotations

import dataclasses

import yaml

from act_interface.errors import ActValueError

__all__ = ['QOS_PRESETS', 'QosSpec', 'parse_qos_profiles', 'qos_profiles_yaml']

_INFINITE = {'sec': 9223372036, 'nsec': 854775807}   # RMW_DURATION_INFINITE, as DDS reports it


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

    @classmethod
    def from_offered(cls, profile: dict) -> QosSpec:
        """The spec of one :func:`parse_qos_profiles` entry ({}: the default); what it cannot
        hold falls back to the default (``keep_last``, ``reliable``, ``volatile``; a depth
        that is absent or not positive: 10, since discovered offers often say depth 0 /
        history unknown)."""
        p = profile
        depth = p.get('depth') or 0
        return cls(
            history='keep_all' if p.get('history') == 'keep_all' else 'keep_last',
            depth=depth if depth > 0 else 10,
            reliability='best_effort' if p.get('reliability') == 'best_effort' else 'reliable',
            durability='transient_local' if p.get('durability') == 'transient_local'
            else 'volatile')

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


def parse_qos_profiles(text: str, strict: bool = True) -> list[dict]:
    """Parse an ``offered_qos_profiles`` string (version 9 names or the older integer codes).

    :param strict: False: a text that is not a list of QoS maps gives [] instead of raising
        (reading any bag, which may come from another recorder).
    :returns: dicts with ``history``, ``depth``, ``reliability``, ``durability`` as names.
    """
    if strict:
        return _parse_qos_profiles(text)
    try:
        return _parse_qos_profiles(text)
    except (yaml.YAMLError, AttributeError, TypeError, ValueError):
        return []


def _parse_qos_profiles(text: str) -> list[dict]:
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
