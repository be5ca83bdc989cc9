"""The one URDF reader of the package: links, joints (type, origin, axis, limits, mimic),
meshes, the tree they form and the queries on it (a serial chain, a rigid pose).

The robot loader, the published description (:mod:`act_interface.frames`), the simulation's
mimic fingers, ``actctl render`` and the MoveIt generator all read URDFs through
:func:`parse_urdf`, so a URDF means the same to each of them and is checked once, the same way.

Every problem is a :class:`UrdfError` naming the element and the fix: malformed XML, xacro
left-overs (``${prefix}``, ``$(arg ...)``, ``<xacro:...>``: run xacro first), a joint without
name, type, parent or child, numbers that are not numbers, two links or joints of one name, a
link with two parents, a cycle or several root links, unknown links, a ``<mimic>`` of no
joint.  Values are SI (m, rad), as the URDF has them.
"""

from __future__ import annotations

import math
import pathlib
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import NamedTuple, NoReturn

import numpy as np

from act_interface.errors import ActValueError, ConfigError
from act_interface.geometry import inv_transform, rpy_to_matrix, transform
from act_interface.units import PRISMATIC, REVOLUTE

__all__ = ['JOINT_TYPES', 'MOVABLE', 'Mimic', 'UrdfError', 'UrdfJoint', 'UrdfMesh', 'UrdfTree',
           'parse_urdf', 'read_urdf']

#: URDF joint types of an arm axis, by the ACT joint kind they become.
MOVABLE = {'revolute': REVOLUTE, 'continuous': REVOLUTE, 'prismatic': PRISMATIC}
JOINT_TYPES = ('revolute', 'continuous', 'prismatic', 'fixed', 'floating', 'planar')
_XACRO = re.compile(r'\$\{|\$\(')


class UrdfError(ActValueError):
    """A URDF that cannot be used.

    :ivar reason: what is wrong and the fix.  :ivar value: the offending text or name.
    :ivar key: the robot config key the problem belongs to (``urdf``, or ``frames.*`` for a
        link the config names).
    """

    def __init__(self, where: str, reason: str, value: object = None, key: str = 'urdf'):
        super().__init__(f'{where}: {reason}')
        self.reason, self.value, self.key = reason, value, key


class Mimic(NamedTuple):
    """``joint = multiplier * leader + offset`` (URDF ``<mimic>``)."""

    leader: str
    multiplier: float = 1.0
    offset: float = 0.0


@dataclass(frozen=True)
class UrdfJoint:
    """One URDF joint, SI (limits ``nan`` where the URDF gives none).

    :ivar xyz: ``<origin xyz>`` (m).  :ivar rpy: ``<origin rpy>`` (rad).
    :ivar origin: the child frame in the parent frame at joint value 0 (4x4, from xyz, rpy).
    :ivar axis: ``<axis xyz>``, a unit vector for a movable joint.
    :ivar lower, upper: position limits (rad or m; ``nan`` for a continuous joint).
    :ivar velocity: rad/s or m/s.  :ivar effort: N m or N.
    """

    name: str
    type: str
    parent: str
    child: str
    xyz: tuple[float, ...]
    rpy: tuple[float, ...]
    origin: np.ndarray
    axis: np.ndarray
    lower: float
    upper: float
    velocity: float
    effort: float
    mimic: Mimic | None

    @property
    def movable(self) -> bool:
        return self.type in MOVABLE

    @property
    def joint_kind(self) -> str | None:
        """The ACT joint kind (revolute / prismatic), ``None`` for a fixed joint."""
        return MOVABLE.get(self.type)


@dataclass(frozen=True)
class UrdfMesh:
    """A ``<mesh filename>`` of a link: ``part`` is ``visual`` or ``collision``, ``index`` its
    place among the link's elements of that part."""

    link: str
    part: str
    index: int
    filename: str


class _Parser:
    """Reads the elements of one URDF; every failure names ``where`` (the file or 'URDF')."""

    def __init__(self, where: str):
        self.where = where

    def fail(self, value: object, reason: str, key: str = 'urdf') -> NoReturn:
        raise UrdfError(self.where, reason, value, key)

    def floats(self, el, attr: str, default: tuple, joint: str) -> tuple[float, ...]:
        if el is None or el.get(attr) is None:
            return tuple(default)
        text = el.get(attr)
        try:
            values = tuple(float(v) for v in text.split())
        except ValueError:
            self.fail(text, f'joint {joint}: {el.tag} {attr}={text!r} is not numbers')
        if len(values) != len(default) or not all(map(math.isfinite, values)):
            self.fail(text, f'joint {joint}: {el.tag} {attr} needs {len(default)} finite '
                      f'numbers')
        return values

    def limit(self, lim, attr: str, joint: str) -> float:
        if lim is None or lim.get(attr) is None:
            return math.nan
        return self.floats(lim, attr, (0.0,), joint)[0]

    def joint(self, el: ET.Element) -> UrdfJoint:
        name = el.get('name') or ''
        jtype = el.get('type') or ''
        if not name:
            self.fail(ET.tostring(el, encoding='unicode')[:80], 'a joint without a name')
        if jtype not in JOINT_TYPES:
            self.fail(name, f'joint {name} has type {jtype!r}; URDF types: '
                      + ', '.join(JOINT_TYPES))
        parent, child = el.find('parent'), el.find('child')
        if parent is None or child is None or not parent.get('link') or not child.get('link'):
            self.fail(name, f'joint {name} needs <parent link=...> and <child link=...>')
        origin = el.find('origin')
        xyz = self.floats(origin, 'xyz', (0.0, 0.0, 0.0), name)
        rpy = self.floats(origin, 'rpy', (0.0, 0.0, 0.0), name)
        axis = np.array(self.floats(el.find('axis'), 'xyz', (1.0, 0.0, 0.0), name))
        if jtype in MOVABLE:
            norm = float(np.linalg.norm(axis))
            if not norm > 1e-9:
                self.fail(name, f'joint {name}: axis {axis.tolist()} has no direction')
            axis = axis / norm
        lim = el.find('limit')
        lower, upper, velocity, effort = (self.limit(lim, k, name) for k in
                                          ('lower', 'upper', 'velocity', 'effort'))
        if jtype == 'continuous':
            lower, upper = math.nan, math.nan     # a continuous joint has no position limits
        mimic = None
        mimic_el = el.find('mimic')
        if mimic_el is not None:
            leader = mimic_el.get('joint')
            if not leader:
                self.fail(name, f'joint {name}: <mimic> needs joint="the joint it follows"')
            mimic = Mimic(leader,
                          self.floats(mimic_el, 'multiplier', (1.0,), name)[0],
                          self.floats(mimic_el, 'offset', (0.0,), name)[0])
        return UrdfJoint(name, jtype, parent.get('link', ''), child.get('link', ''), xyz, rpy,
                         transform(rpy_to_matrix(*rpy), xyz), axis, lower, upper, velocity,
                         effort, mimic)


class UrdfTree:
    """A URDF read and checked as a tree of links (:func:`parse_urdf`).

    :ivar robot_name: ``<robot name>``.  :ivar root: the root link.
    :ivar links: link names, in file order.  :ivar joints: ``name -> UrdfJoint``, file order.
    :ivar parent_joint: ``link -> the joint whose child it is``.
    :ivar meshes: every ``<mesh>`` of the links' visual and collision elements, file order.
    :ivar solid_links: the links with collision geometry.
    :ivar element: the parsed XML root (for the writers: the normalised copy, the description).
    :ivar path: the file, when read from one (else ``None``).
    """

    def __init__(self, element: ET.Element, where: str = 'URDF',
                 path: pathlib.Path | None = None):
        self.element, self.path = element, path
        self._parser = parser = _Parser(where)
        self.robot_name = element.get('name') or (path.stem if path is not None else '')
        self.links: list[str] = [e.get('name') or '' for e in element.findall('link')]
        if not self.links:
            parser.fail(None, 'no <link>: a URDF needs at least one link')
        known = set(self.links)
        if len(known) != len(self.links):
            dup = sorted({n for n in self.links if self.links.count(n) > 1})
            parser.fail(dup, 'links with the same name: every link needs its own name')
        self.joints: dict[str, UrdfJoint] = {}
        for e in element.findall('joint'):
            joint = parser.joint(e)
            if joint.name in self.joints:
                parser.fail(joint.name, f'two joints are named {joint.name!r}')
            self.joints[joint.name] = joint
        self.parent_joint: dict[str, UrdfJoint] = {}
        for joint in self.joints.values():
            for end in (joint.parent, joint.child):
                if end not in known:
                    parser.fail(joint.name, f'joint {joint.name} names link {end!r}, which the '
                                f'URDF does not define')
            if joint.child in self.parent_joint:
                parser.fail(joint.child, f'link {joint.child} is the child of two joints '
                            f'({self.parent_joint[joint.child].name}, {joint.name}): not a tree '
                            f'(a closed chain); the ACT interface drives serial chains')
            self.parent_joint[joint.child] = joint
            if joint.mimic is not None and joint.mimic.leader not in self.joints:
                parser.fail(joint.mimic.leader, f'joint {joint.name} mimics '
                            f'{joint.mimic.leader!r}, which is no joint of the URDF')
        roots = [n for n in self.links if n not in self.parent_joint]
        if len(roots) != 1:
            listed = ', '.join(roots) or 'none: the joints form a cycle'
            parser.fail(roots, f'{len(roots)} root links ({listed}); a URDF is one tree with '
                        f'one root: join them with a fixed joint')
        self.root = roots[0]
        self._check_connected()
        self.meshes: list[UrdfMesh] = []
        self.solid_links: set[str] = set()
        for link in element.findall('link'):
            name = link.get('name', '')
            if link.find('collision') is not None:
                self.solid_links.add(name)
            for part in ('visual', 'collision'):
                for index, el in enumerate(link.findall(part)):
                    mesh = el.find('geometry/mesh')
                    if mesh is not None:
                        self.meshes.append(UrdfMesh(name, part, index,
                                                    mesh.get('filename') or ''))

    def _check_connected(self) -> None:
        reached = self.below(self.root)
        if len(reached) != len(self.links):
            self._parser.fail(sorted(set(self.links) - reached),
                              'links not connected to the root (a cycle or a second tree)')

    # ------------------------------------------------------------------ the tree

    @property
    def children(self) -> dict[str, list[UrdfJoint]]:
        """``link -> the joints whose parent it is``."""
        out: dict[str, list[UrdfJoint]] = {}
        for joint in self.joints.values():
            out.setdefault(joint.parent, []).append(joint)
        return out

    @property
    def leaf_links(self) -> list[str]:
        """The links that are no joint's parent, in file order."""
        parents = {joint.parent for joint in self.joints.values()}
        return [n for n in self.links if n not in parents]

    @property
    def movable_joints(self) -> list[str]:
        """The names of the movable joints, in file order."""
        return [joint.name for joint in self.joints.values() if joint.movable]

    @property
    def mimics(self) -> dict[str, Mimic]:
        """``mimic joint -> its rule``."""
        return {j.name: j.mimic for j in self.joints.values() if j.mimic is not None}

    def parent_link(self, link: str) -> str | None:
        """The link above ``link`` (``None`` at the root)."""
        joint = self.parent_joint.get(link)
        return None if joint is None else joint.parent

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
            for joint in children.get(todo.pop(), ()):
                if joint.child not in out:
                    out.add(joint.child)
                    todo.append(joint.child)
        return out

    def check_link(self, link: str, key: str) -> None:
        """:class:`UrdfError` naming ``key`` when ``link`` is not a link of the URDF."""
        if link not in self.links:
            self._parser.fail(link, 'no such link; links: ' + ', '.join(self.links), key)

    def chain(self, base: str, tip: str, base_key: str = 'frames.base_link',
              tip_key: str = 'frames.flange_link') -> list[UrdfJoint]:
        """The joints from ``base`` down to ``tip`` (fixed ones included), in order.

        :raises UrdfError: unknown links, a tip not below the base (another branch, or
            above it), a floating or planar joint on the way.
        """
        self.check_link(base, base_key)
        self.check_link(tip, tip_key)
        up = self.ancestors(tip)
        if base not in up:
            common = next(a for a in self.ancestors(base) if a in up)
            where = ('the tip is above the base' if common == tip else
                     f'they are on different branches below {common!r}')
            self._parser.fail(tip, f'link {tip} does not hang below {base} ({where}); the '
                              f'chain runs from the base link down to the flange (tip) link',
                              tip_key)
        joints = [self.parent_joint[link] for link in up[:up.index(base)]][::-1]
        for joint in joints:
            if joint.type in ('floating', 'planar'):
                self._parser.fail(tip, f'joint {joint.name} between {base} and {tip} is '
                                  f'{joint.type}: not a serial chain of revolute and prismatic '
                                  f'joints', tip_key)
        return joints

    @staticmethod
    def transform(joints: list[UrdfJoint]) -> np.ndarray:
        """The pose of the last joint's child in the first joint's parent at zero values."""
        pose = np.eye(4)
        for joint in joints:
            pose = pose @ joint.origin
        return pose

    def _rigid_root(self, link: str) -> tuple[str, np.ndarray]:
        """(the top of ``link``'s rigid group, ``link``'s pose in it) up the fixed joints."""
        pose = np.eye(4)
        while link in self.parent_joint and self.parent_joint[link].type == 'fixed':
            joint = self.parent_joint[link]
            pose = joint.origin @ pose
            link = joint.parent
        return link, pose

    def fixed_pose(self, frame: str, link: str) -> np.ndarray | None:
        """The pose (4x4) of ``link`` in ``frame`` when fixed joints alone join them, else
        ``None`` (a movable joint between them)."""
        top_frame, frame_in_top = self._rigid_root(frame)
        top_link, link_in_top = self._rigid_root(link)
        if top_frame != top_link:
            return None
        return inv_transform(frame_in_top) @ link_in_top


def parse_urdf(text: str, where: str = 'URDF', path: pathlib.Path | None = None,
               keep_comments: bool = False) -> UrdfTree:
    """Read and check a URDF text (the module docstring lists the checks).

    :param where: how error messages name the URDF (a file name; default ``URDF``).
    :param path: the file the text comes from, if any (:attr:`UrdfTree.path`).
    :param keep_comments: keep XML comments in :attr:`UrdfTree.element` (for a writer that
        publishes the file with them).
    :raises UrdfError: see the module docstring.
    """
    parser = (ET.XMLParser(target=ET.TreeBuilder(insert_comments=True)) if keep_comments
              else None)
    try:
        root = ET.fromstring(text, parser=parser)
    except ET.ParseError as exc:
        raise UrdfError(where, f'not well-formed XML ({exc}); is it a URDF?',
                        str(path or where)) from None
    if root.tag != 'robot':
        raise UrdfError(where, f'the root element is <{root.tag}>, a URDF has <robot>',
                        str(path or where))
    for el in root.iter():
        tag = el.tag if isinstance(el.tag, str) else ''
        if tag.startswith('{') and 'xacro' in tag.split('}', 1)[0]:
            raise UrdfError(where, f'xacro elements (<{tag.rsplit("}", 1)[-1]}>): run xacro '
                            f'on it first (xacro model.urdf.xacro > model.urdf)', tag)
        for attr, value in el.attrib.items():
            if _XACRO.search(value):
                raise UrdfError(where, f'<{tag} {attr}="{value}"> is a xacro left-over: run '
                                f'xacro on it first (xacro model.urdf.xacro > model.urdf), '
                                f'with its arguments', value)
    return UrdfTree(root, where, path)


def read_urdf(path: pathlib.Path, source: str) -> UrdfTree:
    """Read and check a URDF file for a robot config.

    :param source: the config file, for the error messages.
    :raises ConfigError: the file cannot be read, or its :class:`UrdfError` (key ``urdf``).
    """
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(source, 'urdf', str(path), f'cannot read the URDF: {exc}') from None
    try:
        return parse_urdf(text, path.name, path)
    except UrdfError as exc:
        raise ConfigError(source, exc.key, exc.value, f'{path.name}: {exc.reason}') from None
