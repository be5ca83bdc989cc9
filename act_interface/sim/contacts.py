"""Contacts of the arm: the pairs that touch by design are switched off in the physics, every
other touching pair (self, floor, a box) is reported.

Pairs switched off (``setCollisionFilterPair``), so they neither push each other nor get
reported: links of one rigid group (joined by fixed joints), groups joined by one movable
joint, any two links of the gripper, the pairs an SRDF disables (the config's
``disabled_collisions``), the base group against the floor.  Fingers touching a
box are a grasp, not a collision: they push it but are not reported.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import pybullet as pb

from act_interface.sim.boxes import Boxes
from act_interface.sim.model import RobotModel
from act_interface.sim.world import FLOOR, SOLVER_ITERATIONS, World
from act_interface.units import MM_PER_M

__all__ = ['CONTACT_SOLVER_ITERATIONS', 'CONTACT_TOLERANCE_M', 'Contact', 'ContactMonitor',
           'disabled_pairs', 'filter_collisions', 'rigid_groups']

#: contact points closer than this (m) count as touching.
CONTACT_TOLERANCE_M = 1e-4
#: solver iterations while the robot touches something: contact rows never reach the residual
#: threshold, so every step would run all :data:`~act_interface.sim.world.SOLVER_ITERATIONS`
#: (10x the cost for a held part).  200, not 100: a 50 g part squeezed by two 40 N
#: fingers is not converged at 100 (its left-over impulses kick it: it slides and tilts, the
#: fingers sink in, the demo's 30 mm part read 19-23 mm); from 150 on the jaws stop at 30.00 mm.
CONTACT_SOLVER_ITERATIONS = 200


@dataclass(frozen=True)
class Contact:
    """One touching pair found in the last step.

    :ivar kind: ``'self'`` (two links of the arm), ``'floor'`` or ``'object'`` (a box of
        :meth:`Simulation.add_box` touched by a link that is not a finger).
    :ivar link_a: the arm link (URDF name).
    :ivar link_b: the other arm link, ``'floor'`` or the box name.
    :ivar depth_m: penetration depth, m (>= 0).
    """

    kind: str
    link_a: str
    link_b: str
    depth_m: float

    def __str__(self) -> str:
        return f'{self.kind}: {self.link_a} - {self.link_b} ({self.depth_m * MM_PER_M:.2f} mm)'


def rigid_groups(model: RobotModel) -> dict[int, int]:
    """Map every link to the root of its rigid group (links joined by fixed joints)."""
    group = {}
    for link in model.links:
        root = link
        while root != -1 and model.joint_type[root] == pb.JOINT_FIXED:
            root = model.parent[root]
        group[link] = root
    return group


def disabled_pairs(model: RobotModel, disabled=()) -> set[tuple[int, int]]:
    """Link index pairs ``(a, b)``, ``a < b``, never checked: links of one rigid group, of
    groups joined by one joint, two links of the gripper, and the ``disabled`` name pairs
    (the config's ``disabled_collisions``, from an SRDF)."""
    group = rigid_groups(model)
    links = model.links
    # Links of the gripper: the fingers and the rigid group that carries them (the hand).
    gripper_links = set(model.fingers)
    for f in model.fingers:
        hand = group[model.parent[f]]
        gripper_links.update(k for k in links if group[k] == hand)
    named = {frozenset(p) for p in disabled}
    out = set()
    for a, b in itertools.combinations(links, 2):
        ga, gb = group[a], group[b]
        adjacent = (ga == gb or (gb != -1 and group[model.parent[gb]] == ga)
                    or (ga != -1 and group[model.parent[ga]] == gb))
        if (adjacent or (a in gripper_links and b in gripper_links)
                or frozenset((model.link_name[a], model.link_name[b])) in named):
            out.add((a, b))
    return out


def filter_collisions(model: RobotModel, floor: int, disabled=()) -> None:
    """Switch off the contacts that happen by design (and the ``disabled`` name pairs), keep
    every other pair."""
    pc, r = model.client, model.body
    for a, b in sorted(disabled_pairs(model, disabled)):
        pb.setCollisionFilterPair(r, r, a, b, 0, physicsClientId=pc)
    # The base (and everything rigidly fixed to it) stands on the floor.
    group = rigid_groups(model)
    for link in model.links:
        if group[link] == -1:
            pb.setCollisionFilterPair(r, floor, link, -1, 0, physicsClientId=pc)


class ContactMonitor:
    """The arm's contact points at the pose reached by the last step, as :class:`Contact`.

    Bullet finds a step's contacts at its start; :meth:`detect` runs the detection again at
    the pose reached, so reports are about the measured pose, not one cycle old.
    """

    def __init__(self, world: World, model: RobotModel, boxes: Boxes):
        self._world = world
        self._model = model
        self._boxes = boxes
        self._fingers = set(model.fingers)
        self._points = ()
        self._fresh = False  # the points belong to the current pose

    def invalidate(self) -> None:
        """The pose or the cell changed without a step (reset, a box added or removed)."""
        self._fresh = False

    def detect(self) -> None:
        """After a step: detect at the pose reached, and cap the solver for the next step by
        whether the robot touches anything."""
        self._detect()
        self._world.set_solver_iterations(
            CONTACT_SOLVER_ITERATIONS if self._points else SOLVER_ITERATIONS)

    def _detect(self) -> None:
        pc = self._world.client
        pb.performCollisionDetection(physicsClientId=pc)
        self._points = pb.getContactPoints(bodyA=self._model.body, physicsClientId=pc)
        self._fresh = True

    def contacts(self) -> list[Contact]:
        """Touching pairs (self, floor, object), the deepest contact per pair, deepest
        first."""
        if not self._fresh:
            self._detect()
        found: dict[tuple, Contact] = {}
        for point in self._points:
            dist = point[8]
            if dist > CONTACT_TOLERANCE_M:
                continue
            key_contact = self._classify(point[2], point[3], point[4])
            if key_contact is None:
                continue
            key, (kind, name_a, name_b) = key_contact
            depth = max(0.0, -dist)
            old = found.get(key)
            if old is None or depth > old.depth_m:
                found[key] = Contact(kind, name_a, name_b, depth)
        return sorted(found.values(), key=lambda c: -c.depth_m)

    def _classify(self, body_b: int, la: int, lb: int):
        """``(pair key, (kind, link_a, link_b))`` of a contact point, or None if it is not
        reported."""
        name = self._model.link_name
        if body_b == self._model.body:
            a, b = sorted((la, lb))
            return ('self', a, b), ('self', name[a], name[b])
        if body_b == self._world.floor:
            return ('floor', la), ('floor', name[la], FLOOR)
        box = self._boxes.by_body(body_b)
        if box is None or la in self._fingers:  # fingers touch objects by design (grasp)
            return None
        return ('object', la, box.name), ('object', name[la], box.name)
