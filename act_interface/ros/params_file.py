"""Parameter files (``ros__parameters`` YAML) of ACT arms: the arms they describe, checked.

A file holds node entries, each ``NODE: {ros__parameters: {...}}``.  ``/**`` (or ``**``, ``/*``)
applies to every node; ``/NAMESPACE/NODE`` (``/arm1/act_interface``) is one arm, and
``/NAMESPACE/*`` or ``/NAMESPACE/**`` an arm named ``act_interface``.  An arm's own entry
overrides the shared one, as rcl does when the shared entry comes first.  :func:`read_arms`
checks every entry against the node's schema (:func:`act_interface.ros.params.override_reasons`)
so that ``actctl up`` refuses a bad file before it starts anything, with every reason at once.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field

import yaml

from act_interface.errors import ActValueError
from act_interface.ros.params import override_reasons

__all__ = ['DEFAULT_NODE_NAME', 'Arm', 'ParamsFileError', 'read_arms']

DEFAULT_NODE_NAME = 'act_interface'
_SHARED = ('/**', '**', '/*', '*')
_NAME = re.compile(r'[A-Za-z_][A-Za-z0-9_]*')


class ParamsFileError(ActValueError):
    """A params file that cannot start arms.

    :ivar path: the file.  :ivar reasons: every problem found.
    """

    def __init__(self, path: str, reasons: list[str]):
        super().__init__(f'{path}: ' + '; '.join(reasons))
        self.path = path
        self.reasons = reasons


@dataclass(frozen=True)
class Arm:
    """One arm of a params file: its namespace (``/arm1``; ``''`` at the root), node name and
    the parameters it gets (shared ones merged)."""

    namespace: str
    node_name: str
    parameters: dict = field(default_factory=dict)


def _flatten(d: dict, prefix: str = '') -> dict:
    """rcl's nested parameter names: ``{a: {b: 1}}`` -> ``{'a.b': 1}``."""
    out = {}
    for k, v in d.items():
        name = f'{prefix}{k}'
        if isinstance(v, dict):
            out.update(_flatten(v, name + '.'))
        else:
            out[name] = v
    return out


def _split_key(key: str) -> tuple[str, str] | None:
    """``/arm1/act_interface`` -> (``/arm1``, ``act_interface``); None if not a node key."""
    parts = key.strip('/').split('/')
    if not key.strip('/') or any(not p for p in parts):
        return None
    name = parts[-1]
    ns_parts = parts[:-1]
    if name in ('*', '**'):
        name = DEFAULT_NODE_NAME
    if not _NAME.fullmatch(name) or not all(_NAME.fullmatch(p) for p in ns_parts):
        return None
    return ('/' + '/'.join(ns_parts)) if ns_parts else '', name


def _entries(path: str, data, reasons: list) -> tuple[dict, dict]:
    """(shared parameters, {key: parameters}) of a loaded file; problems into ``reasons``."""
    shared, own = {}, {}
    if not isinstance(data, dict) or not data:
        reasons.append('not a mapping of node names to {ros__parameters: ...}')
        return shared, own
    for key, entry in data.items():
        key = str(key)
        if not isinstance(entry, dict) or set(entry) != {'ros__parameters'} or \
                not isinstance(entry['ros__parameters'], dict):
            reasons.append(f'{key}: must hold exactly one key, ros__parameters, with a '
                           f'mapping of parameters')
            continue
        values = _flatten(entry['ros__parameters'])
        if key in _SHARED:
            shared.update(values)
        elif _split_key(key) is None:
            reasons.append(f'{key}: not a node name: write /NAMESPACE/NODE (e.g. '
                           f'/arm1/act_interface) or /** for every node')
        else:
            own[key] = values
    return shared, own


def read_arms(path: str, namespace: str = '') -> list[Arm]:
    """The arms of a params file, every parameter checked against the schema.

    :param namespace: the namespace of the one arm of a file without arm entries (only
        ``/**``), e.g. a per-kind file of ``config/params``.
    :raises ParamsFileError: unreadable, malformed, or a parameter the node would refuse.
    """
    if not os.path.isfile(path):
        raise ParamsFileError(path, ['no such file'])
    try:
        with open(path) as f:
            data = yaml.safe_load(f)
    except yaml.YAMLError as exc:
        raise ParamsFileError(path, [f'not valid YAML: {exc}']) from None
    reasons = []
    shared, own = _entries(path, data, reasons)
    arms = []
    for key, values in own.items():
        ns, name = _split_key(key)
        arms.append(Arm(ns, name, {**shared, **values}))
    if not own:  # a file for one arm (also checked when its keys were refused)
        ns = '/' + namespace.strip('/') if namespace.strip('/') else ''
        arms.append(Arm(ns, DEFAULT_NODE_NAME, dict(shared)))
    for arm in arms:
        reasons += override_reasons(arm.parameters, f'arm {arm.namespace or "/"}')
    seen = set()
    for arm in arms:
        fqn = f'{arm.namespace}/{arm.node_name}'
        if fqn in seen:
            reasons.append(f'{fqn} appears twice')
        seen.add(fqn)
    if reasons:
        raise ParamsFileError(path, reasons)
    return arms
