"""The URDF as the robot loader reads it: links, joints, the tree they form, the serial chain
from a base link to a tip link.

Every problem is a :class:`~act_interface.errors.ConfigError` naming the URDF, the element and
the fix: malformed XML, xacro left-overs (``${prefix}``, ``$(arg ...)``, ``<xacro:...>``: run
xacro first), a link with two parents, a cycle, unknown links, a tip that does not hang below
the base (on another branch), a floating or planar joint in the chain.
"""

from __future__ import annotations

import math
import pathlib
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from act_interface.errors import ConfigError
from act_interface.geometry import rpy_to_matrix
from act_interface.units import PRISMATIC, REVOLUTE

__all__ = ['MOVABLE', 'UrdfJoint', 'UrdfTree', 'read_urdf']

#: URDF joint types of an arm axis, by the ACT joint kind they become.
MOVABLE = {'revolute': REVOLUTE, 'continuous': REVOLUTE, 'prismatic': PRISMATIC}
_TYPES = ('revolute', 'continuous', 'prismatic', 'fixed', 'floating', 'planar')
_XACRO = re.compile(r'\$\{|\$\(')


@dataclass(frozen=True)
class UrdfJoint:
    """One URDF joint, SI (limits ``nan`` where the URDF gives none).

    :ivar origin: the child frame in the parent frame at joint value 0 (4x4).
    :ivar mimic: ``(joint it follows, multiplier, offset)`` or ``None``.
    """

    name: str
    type: str
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray
    lower: float
    upper: float
    velocity: float
    effort: float
    mimic: tuple[str, float, float] | None

    @property
    def movable(self) -> bool:
        return self.type in MOVABLE

    @property
    def kind(self) -> str | None:
        """The ACT joint kind (revolute / prismatic), ``None`` for a fixed joint."""
        return MOVABLE.get(self.type)


class UrdfTree:
    """A URDF read and checked as a tree of links.

    :ivar path: the file.  :ivar robot_name: ``<robot name>``.  :ivar root: the root link.
    :ivar links: link names, in file order.  :ivar joints: ``name -> UrdfJoint``.
    :ivar element: the parsed XML root (for the mesh resolver and the normalised copy).
    """

    def __init__(self, path: pathlib.Path, source: str, element: ET.Element):
        self.path, self.source, self.element = path, source, element
        self.robot_name = element.get('name') or path.stem
        self.links = [e.get('name') for e in element.findall('link')]
        self.joints: dict[str, UrdfJoint] = {}
        for e in element.findall('joint'):
            j = self._joint(e)
            if j.name in self.joints:
                self._fail(j.name, f'two joints are named {j.name!r}')
            self.joints[j.name] = j
        self.parent_joint: dict[str, UrdfJoint] = {}
        known = set(self.links)
        if len(known) != len(self.links):
            dup = sorted({n for n in self.links if self.links.count(n) > 1})
            self._fail(dup, 'links with the same name: every link needs its own name')
        for j in self.joints.values():
            for end in (j.parent, j.child):
                if end not in known:
                    self._fail(j.name, f'joint {j.name} names link {end!r}, which the URDF '
                               f'does not define')
            if j.child in self.parent_joint:
                self._fail(j.child, f'link {j.child} is the child of two joints '
                           f'({self.parent_joint[j.child].name}, {j.name}): not a tree (a '
                           f'closed chain); the ACT interface drives serial chains')
            self.parent_joint[j.child] = j
        roots = [n for n in self.links if n not in self.parent_joint]
        if len(roots) != 1:
            self._fail(roots, 'the links must form one tree with one root link' if roots else
                       'the joints form a cycle (no root link)')
        self.root = roots[0]
        self._check_acyclic()

    # ------------------------------------------------------------------ reading

    def _fail(self, value, reason: str):
        raise ConfigError(self.source, 'urdf', value, f'{self.path.name}: {reason}')

    def _joint(self, e: ET.Element) -> UrdfJoint:
        name = e.get('name') or ''
        jtype = e.get('type') or ''
        if not name:
            self._fail(ET.tostring(e, encoding='unicode')[:80], 'a joint without a name')
        if jtype not in _TYPES:
            self._fail(name, f'joint {name} has type {jtype!r}; URDF types: '
                       + ', '.join(_TYPES))
        parent, child = e.find('parent'), e.find('child')
        if parent is None or child is None or not parent.get('link') or not child.get('link'):
            self._fail(name, f'joint {name} needs <parent link=...> and <child link=...>')
        origin = e.find('origin')
        xyz = self._floats(origin, 'xyz', (0.0, 0.0, 0.0), name)
        rpy = self._floats(origin, 'rpy', (0.0, 0.0, 0.0), name)
        T = np.eye(4)
        T[:3, :3] = rpy_to_matrix(*rpy)
        T[:3, 3] = xyz
        axis = np.array(self._floats(e.find('axis'), 'xyz', (1.0, 0.0, 0.0), name))
        if jtype in MOVABLE:
            norm = float(np.linalg.norm(axis))
            if not norm > 1e-9:
                self._fail(name, f'joint {name}: axis {axis.tolist()} has no direction')
            axis = axis / norm
        lim = e.find('limit')
        lo, hi, vel, eff = (self._limit(lim, k, name) for k in
                            ('lower', 'upper', 'velocity', 'effort'))
        if jtype == 'continuous':
            lo, hi = math.nan, math.nan     # a continuous joint has no position limits
        m = e.find('mimic')
        mimic = None
        if m is not None:
            mult = self._floats(m, 'multiplier', (1.0,), name)[0]
            off = self._floats(m, 'offset', (0.0,), name)[0]
            mimic = (m.get('joint') or '', mult, off)
        return UrdfJoint(name, jtype, parent.get('link'), child.get('link'), T, axis,
                         lo, hi, vel, eff, mimic)

    def _floats(self, el, attr: str, default, joint: str) -> tuple[float, ...]:
        if el is None or el.get(attr) is None:
            return tuple(default)
        text = el.get(attr)
        try:
            vals = tuple(float(v) for v in text.split())
        except ValueError:
            self._fail(text, f'joint {joint}: {el.tag} {attr}={text!r} is not numbers')
        if len(vals) != len(default) or not all(map(math.isfinite, vals)):
            self._fail(text, f'joint {joint}: {el.tag} {attr} needs {len(default)} finite '
                       f'numbers')
        return vals

    def _limit(self, lim, attr: str, joint: str) -> float:
        if lim is None or lim.get(attr) is None:
            return math.nan
        return self._floats(lim, attr, (0.0,), joint)[0]

    def _check_acyclic(self) -> None:
        reached = {self.root}
        todo = [self.root]
        children = self.children
        while todo:
            for j in children.get(todo.pop(), ()):
                reached.add(j.child)
                todo.append(j.child)
        if len(reached) != len(self.links):
            self._fail(sorted(set(self.links) - reached),
                       'links not connected to the root (a cycle or a second tree)')

    # ------------------------------------------------------------------ the tree

    @property
    def children(self) -> dict[str, list[UrdfJoint]]:
        """``link -> the joints whose parent it is``."""
        out: dict[str, list[UrdfJoint]] = {}
        for j in self.joints.values():
            out.setdefault(j.parent, []).append(j)
        return out

    def ancestors(self, link: str) -> list[str]:
        """``link``, its parent, ... up to the root."""
        out = [link]
        while out[-1] in self.parent_joint:
            out.append(self.parent_joint[out[-1]].parent)
        return out

    def below(self, link: str) -> set[str]:
        """``link`` and every link hanging below it."""
        out, todo, children = {link}, [link], self.children
        while todo:
            for j in children.get(todo.pop(), ()):
                out.add(j.child)
                todo.append(j.child)
        return out

    def check_link(self, link: str, key: str) -> None:
        """ConfigError naming ``key`` when ``link`` is not a link of the URDF."""
        if link not in self.links:
            raise ConfigError(self.source, key, link,
                              f'no such link in {self.path.name}; links: '
                              + ', '.join(self.links))

    def chain(self, base: str, tip: str, base_key: str = 'frames.base_link',
              tip_key: str = 'frames.flange_link') -> list[UrdfJoint]:
        """The joints from ``base`` down to ``tip`` (fixed ones included), in order.

        :raises ConfigError: unknown links, a tip not below the base (another branch, or
            above it), a floating or planar joint on the way.
        """
        self.check_link(base, base_key)
        self.check_link(tip, tip_key)
        up = self.ancestors(tip)
        if base not in up:
            common = next(a for a in self.ancestors(base) if a in up)
            where = ('the tip is above the base' if common == tip else
                     f'they are on different branches below {common!r}')
            raise ConfigError(self.source, tip_key, tip,
                              f'link {tip} does not hang below {base} ({where}); the chain '
                              f'runs from the base link down to the flange (tip) link')
        joints = [self.parent_joint[link] for link in up[:up.index(base)]][::-1]
        for j in joints:
            if j.type in ('floating', 'planar'):
                raise ConfigError(self.source, tip_key, tip,
                                  f'joint {j.name} between {base} and {tip} is {j.type}: not '
                                  f'a serial chain of revolute and prismatic joints')
        return joints

    def transform(self, joints: list[UrdfJoint]) -> np.ndarray:
        """The pose of the last joint's child in the first joint's parent at zero values."""
        T = np.eye(4)
        for j in joints:
            T = T @ j.origin
        return T


def read_urdf(path: pathlib.Path, source: str) -> UrdfTree:
    """Read and check a URDF file (see the module docstring).

    :param source: the config file, for the error messages.
    """
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(source, 'urdf', str(path), f'cannot read the URDF: {exc}') from None
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ConfigError(source, 'urdf', str(path),
                          f'not well-formed XML ({exc}); is it a URDF?') from None
    if root.tag != 'robot':
        raise ConfigError(source, 'urdf', str(path),
                          f'the root element is <{root.tag}>, a URDF has <robot>')
    for el in root.iter():
        tag = el.tag if isinstance(el.tag, str) else ''
        if tag.startswith('{') and 'xacro' in tag.split('}', 1)[0]:
            raise ConfigError(source, 'urdf', tag, f'{path.name} holds xacro elements '
                              f'(<{tag.rsplit("}", 1)[-1]}>): run xacro on it first '
                              f'(xacro model.urdf.xacro > model.urdf)')
        for attr, value in el.attrib.items():
            if _XACRO.search(value):
                raise ConfigError(source, 'urdf', value,
                                  f'{path.name}: <{tag} {attr}="{value}"> is a xacro '
                                  f'left-over: run xacro on it first (xacro model.urdf.xacro '
                                  f'> model.urdf), with its arguments')
    return UrdfTree(path, source, root)
