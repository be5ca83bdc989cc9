"""Parameter files (``ros__parameters`` YAML) of ACT arms: the arms they describe, checked.

A file holds node entries, each ``NODE: {ros__parameters: {...}}``, matched against a node's
fully qualified name as rcl matches them (measured on this rclpy, test_params_files.py):
``*`` stands for one name, ``**`` for any number of them, the leading ``/`` is optional, and
every matching entry applies in file order (a later one overrides an earlier one).  So ``/**``
applies to every node, ``/*`` to the nodes of the root namespace only, ``/arm1/act_interface``
(or ``/arm1/*``, ``/arm1/**``) to the arm in ``/arm1``.

The arms of a file are its entries with a concrete namespace (or no wildcard at all);
:func:`read_arms` checks every arm's parameters against the node's schema
(:func:`act_interface.ros.params.override_reasons`) and refuses an entry that applies to no
arm, so that ``actctl up`` refuses a bad file before it starts anything, with every reason.

Why not ``rclpy.parameter.parameter_dict_from_yaml_file``: it knows no wildcard but ``/**``
(``/arm1/*``, ``**`` and ``/*`` select nothing), it retypes every value through ``str()`` and
YAML again (a quoted ``"true"`` becomes a bool, which the node, reading the file with rcl,
keeps a string), and it raises at the first problem.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field

import yaml

from act_interface.errors import ActValueError
from act_interface.ros.params import override_reasons

__all__ = ['DEFAULT_NODE_NAME', 'Arm', 'ParamsFileError', 'entry_matches', 'read_arms']

DEFAULT_NODE_NAME = 'act_interface'
_WILDCARDS = ('*', '**')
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
    the parameters it gets (every matching entry merged in file order)."""

    namespace: str
    node_name: str
    parameters: dict = field(default_factory=dict)

    @property
    def fqn(self) -> str:
        return f'{self.namespace}/{self.node_name}'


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


def _tokens(key: str) -> list[str] | None:
    """``/arm1/act_interface`` -> ``['arm1', 'act_interface']``; None if not a node key."""
    parts = key.strip('/').split('/')
    if not key.strip('/') or any(not (_NAME.fullmatch(p) or p in _WILDCARDS) for p in parts):
        return None
    return parts


def _match(pattern: list[str], names: list[str]) -> bool:
    if not pattern:
        return not names
    head, rest = pattern[0], pattern[1:]
    if head == '**':
        return any(_match(rest, names[k:]) for k in range(len(names) + 1))
    return bool(names) and head in ('*', names[0]) and _match(rest, names[1:])


def entry_matches(key: str, fqn: str) -> bool:
    """Whether the params-file entry ``key`` applies to the node ``fqn`` (``/arm1/node``), as
    rcl decides: ``*`` one name, ``**`` any number of names."""
    pattern = _tokens(key)
    return pattern is not None and _match(pattern, fqn.strip('/').split('/'))


def _arm_of(tokens: list[str]) -> tuple[str, str] | None:
    """(namespace, node name) of an arm entry: a concrete namespace (or no wildcard at all);
    ``None`` for an entry shared by several nodes (``/**``, ``/*``, ``/*/act_interface``)."""
    *ns, name = tokens
    if any(p in _WILDCARDS for p in ns) or (name in _WILDCARDS and not ns):
        return None
    return ('/' + '/'.join(ns)) if ns else '', DEFAULT_NODE_NAME if name in _WILDCARDS else name


def _entries(data, reasons: list) -> list[tuple[str, dict]]:
    """``[(key, flat parameters)]`` of a loaded file, file order; problems into ``reasons``."""
    if not isinstance(data, dict) or not data:
        reasons.append('not a mapping of node names to {ros__parameters: ...}')
        return []
    out = []
    for key, entry in data.items():
        key = str(key)
        if not isinstance(entry, dict) or set(entry) != {'ros__parameters'} or \
                not isinstance(entry['ros__parameters'], dict):
            reasons.append(f'{key}: must hold exactly one key, ros__parameters, with a '
                           f'mapping of parameters')
        elif _tokens(key) is None:
            reasons.append(f'{key}: not a node name: write /NAMESPACE/NODE (e.g. '
                           f'/arm1/act_interface) or /** for every node')
        else:
            out.append((key, _flatten(entry['ros__parameters'])))
    return out


def read_arms(path: str, namespace: str = '') -> list[Arm]:
    """The arms of a params file, every parameter checked against the schema.

    :param namespace: the namespace of the one arm of a file without arm entries (only
        ``/**``), e.g. a per-kind file of ``config/params``.
    :raises ParamsFileError: unreadable, malformed, an entry no arm gets, or a parameter the
        node would refuse.
    """
    if not os.path.isfile(path):
        raise ParamsFileError(path, ['no such file'])
    try:
        with open(path) as f:
            data = yaml.safe_load(f)
    except yaml.YAMLError as exc:
        raise ParamsFileError(path, [f'not valid YAML: {exc}']) from None
    reasons = []
    entries = _entries(data, reasons)
    places = [_arm_of(_tokens(key)) for key, _ in entries]
    places = [p for p in places if p is not None]
    if not places:  # a file for one arm (also checked when its keys were refused)
        places = [('/' + namespace.strip('/') if namespace.strip('/') else '',
                   DEFAULT_NODE_NAME)]
    arms, seen = [], set()
    for ns, name in places:
        fqn = f'{ns}/{name}'
        if fqn in seen:
            reasons.append(f'{fqn} appears twice')
            continue
        seen.add(fqn)
        parameters = {}
        for key, values in entries:
            if entry_matches(key, fqn):
                parameters.update(values)
        arms.append(Arm(ns, name, parameters))
    for key, _ in entries:
        if not any(entry_matches(key, arm.fqn) for arm in arms):
            reasons.append(f'{key}: applies to none of the arms ('
                           + ', '.join(arm.fqn for arm in arms) + '): rcl gives /* and * to '
                           'the nodes of the root namespace only; write /** for every node')
    for arm in arms:
        reasons += override_reasons(arm.parameters, f'arm {arm.namespace or "/"}')
    if reasons:
        raise ParamsFileError(path, reasons)
    return arms
