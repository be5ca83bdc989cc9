"""Frame names of one arm (REP 103, ROS-Industrial, ACT) and the ``frame_prefix`` rules.

Every frame of an arm carries its prefix (``arm1/base_link``), so several arms share one TF
tree.  The prefix defaults to the node's namespace without its leading ``/`` plus ``/`` (empty
at the root).  A prefix holds letters, digits, ``_`` and ``/`` only (the characters of ROS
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

#: role -> (frame name without prefix, what it is).  ``base_link`` is the URDF's root link;
#: the others are added by the node (``robot`` and ``tcp`` move with the ACT offsets).
FRAME_ROLES = {
    'base_link': ('base_link', 'the URDF root link (REP 103: x forward, z up)'),
    'base': ('base', "ROS-Industrial 'base': the arm base frame of the ACT kinematics, fixed "
             'to base_link (identity)'),
    'flange': ('flange', "the URDF's flange link: the tool mount, z out of the flange"),
    'tool0': ('tool0', "ROS-Industrial 'tool0': z out of the flange, identity to flange "
              '(the flange link already points z out)'),
    'robot': ('robot', 'the ACT robot coordinate system: base after setBaseOffset'),
    'tcp': ('tcp', 'the ACT control point: tool0 after setControlPointOffset'),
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
    """The prefixed frame names of one arm (``names.tcp`` -> ``'arm1/tcp'``).

    :param prefix: the frame prefix (checked: :class:`FrameNameError` when unusable).
    :param base_link: the name of the URDF root link (``base_link`` in every shipped model).
    :param flange: the name of the URDF's flange link.
    """

    prefix: str = ''
    base_link_name: str = 'base_link'
    flange_name: str = 'flange'

    def __post_init__(self):
        reasons = prefix_reasons(self.prefix)
        if reasons:
            raise FrameNameError('frame_prefix', self.prefix, reasons)

    def link(self, urdf_link: str) -> str:
        """The frame of a URDF link."""
        return self.prefix + urdf_link

    @property
    def base_link(self) -> str:
        return self.prefix + self.base_link_name

    @property
    def base(self) -> str:
        return self.prefix + FRAME_ROLES['base'][0]

    @property
    def flange(self) -> str:
        return self.prefix + self.flange_name

    @property
    def tool0(self) -> str:
        return self.prefix + FRAME_ROLES['tool0'][0]

    @property
    def robot(self) -> str:
        return self.prefix + FRAME_ROLES['robot'][0]

    @property
    def tcp(self) -> str:
        return self.prefix + FRAME_ROLES['tcp'][0]
