"""Frame names of one arm (REP 103 / 199, ACT) and the ``frame_prefix`` rules.

Every TF frame id of an arm carries its prefix (``arm1/base_link``), so several arms share one
TF tree; the published description does not (robot_state_publisher's ``frame_prefix``).
The prefix defaults to the node's namespace without its leading ``/`` plus ``/`` (empty at
the root).  A prefix holds letters, digits, ``_`` and ``/`` only (the characters of ROS
names), and does not start with ``/``: tf2 refuses frame ids that do.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from act_interface.errors import ActValueError

__all__ = ['AUTO_PREFIX', 'FRAME_ROLES', 'FrameNameError', 'FrameNames', 'default_prefix',
           'frame_id_reasons', 'prefix_reasons']

#: The ``frame_prefix`` value that means "from the namespace".
AUTO_PREFIX = 'auto'

#: role -> (frame name without prefix, what it is).  REP 199's frames are links of the
#: published description (:mod:`~act_interface.frames.description` adds those a URDF lacks);
#: ``robot`` and ``tcp`` are ACT's, on tf_static (they move with the ACT offsets).
FRAME_ROLES = {
    'base_link': ('base_link', 'the URDF root link (REP 103 / 199: x forward, z up); its real '
                  'name is the URDF\'s'),
    'base': ('base', "REP 199 'base': the controller's Cartesian base frame, here the ACT arm "
             'base frame (identity to base_link on the shipped arms)'),
    'flange': ('flange', "REP 199 'flange': X+ out of the flange (REP 103 oriented), where an "
               'end effector attaches'),
    'tool0': ('tool0', "REP 199 'tool0': the all-zeros tool, Z+ out of the flange: the ACT "
              'flange frame'),
    'robot': ('robot', 'the ACT robot coordinate system: base after setBaseOffset'),
    'tcp': ('tcp', 'the ACT control point: the ACT flange (tool0) after setControlPointOffset; '
            'a child of flange, as REP 199 wants application tool frames'),
}

_NAME_CHARS = re.compile(r'[A-Za-z0-9_/]')


class FrameNameError(ActValueError):
    """A frame prefix or frame id is not usable.

    :ivar parameter: the node parameter that holds it.
    :ivar value: the offending value.
    """

    def __init__(self, parameter: str, value: str, reasons: list[str]):
        super().__init__(f'{parameter} {value!r}: ' + '; '.join(reasons))
        self.parameter = parameter
        self.value = value


def _char_reasons(what: str, value: str) -> list[str]:
    bad = sorted({c for c in value if not _NAME_CHARS.fullmatch(c)})
    if not bad:
        return []
    shown = ', '.join(repr(c) for c in bad)
    return [f'{what} has characters other than letters, digits, "_" and "/": {shown}']


def prefix_reasons(prefix: str) -> list[str]:
    """Why ``prefix`` cannot be a frame prefix (``[]`` when it can); each names the fix."""
    if prefix == '':
        return []
    reasons = _char_reasons('the prefix', prefix)
    if prefix.startswith('/'):
        reasons.append(f'it starts with "/" (tf2 refuses such frame ids): use '
                       f'{prefix.lstrip("/")!r}')
    if '//' in prefix:
        reasons.append('it holds "//" (an empty name segment)')
    if reasons:
        reasons.append("write e.g. 'arm1/' or 'left_', '' for none, or 'auto' for the namespace")
    return reasons


def frame_id_reasons(frame_id: str, what: str = 'the frame id') -> list[str]:
    """Why ``frame_id`` cannot name a frame (``[]`` when it can)."""
    reasons = _char_reasons(what, frame_id)
    if frame_id.startswith('/') or frame_id.endswith('/') or '//' in frame_id:
        reasons.append(f'{what} must not start or end with "/" nor hold "//"')
    return reasons


def default_prefix(namespace: str) -> str:
    """The prefix of a node namespace: ``/arm1`` -> ``arm1/``, ``/`` -> ``''``."""
    ns = namespace.strip('/')
    return f'{ns}/' if ns else ''


@dataclass(frozen=True)
class FrameNames:
    """The prefixed TF frame ids of one arm (``names.tcp`` -> ``'arm1/tcp'``).

    :param prefix: the frame prefix (checked: :class:`FrameNameError` when unusable).
    :param root: the URDF root link (TF's ``base_link`` role: ``base_link`` on every shipped
        model).
    """

    prefix: str = ''
    root: str = 'base_link'

    def __post_init__(self):
        reasons = prefix_reasons(self.prefix)
        if reasons:
            raise FrameNameError('frame_prefix', self.prefix, reasons)

    def link(self, urdf_link: str) -> str:
        """The TF frame id of a link of the published description."""
        return self.prefix + urdf_link

    @property
    def base_link(self) -> str:
        return self.prefix + self.root

    @property
    def base(self) -> str:
        return self.prefix + FRAME_ROLES['base'][0]

    @property
    def flange(self) -> str:
        return self.prefix + FRAME_ROLES['flange'][0]

    @property
    def tool0(self) -> str:
        return self.prefix + FRAME_ROLES['tool0'][0]

    @property
    def robot(self) -> str:
        return self.prefix + FRAME_ROLES['robot'][0]

    @property
    def tcp(self) -> str:
        return self.prefix + FRAME_ROLES['tcp'][0]
