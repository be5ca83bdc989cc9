"""Message types by name: ROS type names, generated classes, ``ros2msg`` definitions, hashes.

Definitions and hashes are read from the ament share directories (``.msg`` / ``.srv`` /
``.action`` texts and the generated ``.json`` type descriptions), the way rosbag2 Jazzy's
``LocalMessageDefinitionSource`` finds them.  :func:`message_class` imports the generated
Python message package (``sensor_msgs.msg``...), which needs no rclpy.
"""

from __future__ import annotations

import importlib
import json
import os
import re
import sys

from act_interface.errors import ActValueError
from act_interface.recording.errors import RecorderError

__all__ = ['SEPARATOR', 'message_class', 'message_definition', 'share_directory', 'type_hash',
           'type_name_of']

SEPARATOR = '=' * 80              # rosbag2's delimiter between definitions in a full text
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


def _msg_file(type_name: str) -> tuple[str, str]:
    """(package, definition text) of one type, from its .msg or its part of a .srv/.action."""
    part = _PART_RE.match(type_name)
    if part is not None:      # a service request/response or an action goal/result/feedback
        package, kind, name, which = part.groups()
        path = os.path.join(share_directory(package), kind, f'{name}.{kind}')
        text = _read_definition(path, kind, type_name)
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
    return package, _read_definition(path, 'msg', type_name)


def _read_definition(path: str, kind: str, type_name: str) -> str:
    try:
        with open(path, encoding='utf-8') as f:
            return f.read()
    except OSError as exc:
        raise RecorderError(f'no .{kind} definition for {type_name} ({path}: '
                            f'{exc.strerror})') from None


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
