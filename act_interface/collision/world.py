"""A collision world for planning: is a configuration, or a whole path, free of collisions?

:class:`CollisionWorld` has its own PyBullet DIRECT client, never the live simulation's: the
arm's URDF (``cfg.urdf_path``), the floor at z = 0 and the fixed boxes of the cell.  It uses the
live simulation's own parts (:mod:`~act_interface.sim.world`, :mod:`~act_interface.sim.model`,
:mod:`~act_interface.sim.boxes`) and its collision filter
(:func:`~act_interface.sim.contacts.filter_collisions`), so a pair is checked here exactly when
the simulation would report it: links of one rigid group, groups joined by one joint, any two
links of the gripper and the base group against the floor are never checked.

- **Touching** means closer than the simulation's contact tolerance
  (:data:`~act_interface.sim.contacts.CONTACT_TOLERANCE_M`, 0.1 mm): with ``margin_m = 0`` a
  configuration is free here exactly when the simulation reports no contact there.
- **Margin** ``margin_m`` is a clearance to the cell: the floor is raised and every box grown
  by it on each face, so a link closer than the margin to the floor or a box face collides
  (near a box's edges and corners, up to sqrt(3) x the margin: conservative).  Self collision
  is checked at touching, as in the simulation (Bullet reports separated pairs unreliably, and
  the filter that selects the pairs lives in the physics).
- **Fingers** stand at the gripper position given (default: open).  Unlike the live simulation,
  where fingers touching a box are a grasp, a finger touching a box here is a collision: at
  planning time every box is an obstacle.
- **Boxes** are :class:`~act_interface.sim.scene.BoxSpec` (or the node's ``objects`` text).
  Fixed boxes (mass 0: tables, fixtures) are obstacles.  Free parts (mass > 0) are left out
  unless ``include_parts``: the gripper approaches, closes on and carries them, so their spec
  pose is only where they start.  A part held in the gripper is not modelled.

Paths: :meth:`CollisionWorld.sample` and :meth:`CollisionWorld.check_motion` sample a path
with the bound of :mod:`~act_interface.collision.path_sampling` (between consecutive checked
configurations: 1 deg per revolute joint, 2 mm per prismatic joint, 2 mm for every link origin,
by the forward kinematics of this world's model).

One world is one PyBullet client and its state: use one per thread.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb

from act_interface import errors
from act_interface.collision import path_sampling, swept
from act_interface.collision.clearance import Clearance, PairSpec, checked_pairs
from act_interface.collision.results import Collision, PathCollision, StartContacts
from act_interface.sim.boxes import Boxes
from act_interface.sim.contacts import CONTACT_TOLERANCE_M, filter_collisions
from act_interface.sim.drives import check_joints
from act_interface.sim.model import load_robot
from act_interface.sim.scene import BoxSpec, parse_objects
from act_interface.sim.world import FLOOR, OwnsWorld, World
from act_interface.units import M_PER_MM

__all__ = ['MAX_MARGIN_M', 'Collision', 'CollisionWorld', 'PathCollision']

#: largest ``margin_m`` accepted, m.
MAX_MARGIN_M = 0.1
# Bullet's contact breaking threshold here: contact points up to this distance are kept
# (fewer points to read than its default 20 mm; only touching pairs are used).
_BREAKING_THRESHOLD_M = CONTACT_TOLERANCE_M + 2e-3
# Error of the link positions Bullet reports (single precision inside: measured 3e-8 m against
# Pinocchio); the sampling aims below the bound by twice this.
_BULLET_FK_ERROR_M = 1e-6


class CollisionWorld(OwnsWorld):
    """Self, floor and box collisions of one arm, in a PyBullet client of its own.

    :param cfg: the robot configuration (URDF, joints, gripper).
    :param objects: the cell's boxes: :class:`~act_interface.sim.scene.BoxSpec` items, or the
        node's ``objects`` text (see :mod:`~act_interface.sim.scene`).
    :param margin_m: clearance to the floor and the boxes, m, 0 .. :data:`MAX_MARGIN_M`.
    :param include_parts: also place free parts (mass > 0) as obstacles at their spec pose.
    :param sim_filter: apply the live simulation's collision filter (default).  ``False``
        measures every pair of links, adjacent ones included (for a collision matrix such as
        MoveIt's); then :meth:`check` reports pairs the simulation never would.
    :param mesh_hulls: measure meshes as their convex hulls (default; what Bullet decides
        contact on).  ``False`` measures the triangles (the benchmark's baseline: slow).
    :raises errors.ActValueError: a bad margin or object spec.
    :raises errors.ConfigError: the URDF does not match the config.
    """

    def __init__(self, cfg, objects=(), margin_m: float = 0.0, include_parts: bool = False,
                 sim_filter: bool = True, mesh_hulls: bool = True):
        self.cfg = cfg
        self.n = int(cfg.axis_num)
        margin = float(margin_m)
        if not (math.isfinite(margin) and 0.0 <= margin <= MAX_MARGIN_M):
            raise errors.ActValueError(f'margin_m {margin_m} must be within 0 .. '
                                       f'{MAX_MARGIN_M} m')
        self.margin_m = margin
        self._mesh_hulls = bool(mesh_hulls)
        specs = _box_specs(objects)
        self.skipped_parts = tuple(s.name for s in specs if s.mass_kg > 0 and not include_parts)
        self._world = World(cfg.cmd_cycle_s)
        try:
            self._build([s for s in specs if s.name not in self.skipped_parts], sim_filter)
        except BaseException:
            self.close()
            raise

    def _build(self, specs: list[BoxSpec], sim_filter: bool) -> None:
        w = self._world
        w.build()
        self._pc = w.client
        # Before the first collision detection: Bullet keeps each pair's threshold from then.
        pb.setPhysicsEngineParameter(contactBreakingThreshold=_BREAKING_THRESHOLD_M,
                                     physicsClientId=self._pc)
        if self.margin_m:  # the clearance to the floor: raise it
            pb.resetBasePositionAndOrientation(w.floor, [0.0, 0.0, self.margin_m],
                                               [0.0, 0.0, 0.0, 1.0], physicsClientId=self._pc)
        self._model = model = load_robot(self._pc, self.cfg)
        if sim_filter:
            filter_collisions(model, w.floor, self.cfg.disabled_collisions)
        self._boxes = Boxes(self._pc)
        grow = 2.0 * self.margin_m  # the clearance to a box: grow it on each face
        for s in specs:
            self._boxes.add([v * M_PER_MM + grow for v in s.size_mm],
                            [v * M_PER_MM for v in s.center_mm], mass_kg=0.0, name=s.name)
        self.object_names = tuple(s.name for s in specs)
        self._joints = list(model.arm_joints) + list(model.fingers)
        self._links = list(range(model.num_links))  # link origins for the sampling bound
        self._gripper = None
        self._fingers = None  # Bullet values of the fingers at self._gripper
        self._with_points: set[int] = set()  # links with contact points at the last detection
        # each link's collision filter group and mask as Bullet loaded it (dynamic, static)
        self._filter_group = {k: (1, -1) if pb.getDynamicsInfo(model.body, k,
                                                               physicsClientId=self._pc)[0] > 0
                              else (2, -3) for k in self._links}
        self._set(np.zeros(self.n), None)
        self_pairs, floor_links = checked_pairs(model, sim_filter,
                                                self.cfg.disabled_collisions)
        boxes = tuple((s.name, tuple(v * M_PER_MM for v in s.center_mm),
                       tuple(v * M_PER_MM + grow for v in s.size_mm)) for s in specs)
        self.clearance = Clearance(self.cfg, PairSpec(self_pairs, floor_links, boxes,
                                                      self.margin_m), self._finger_reach(),
                                   mesh_hulls=self._mesh_hulls)
        self._moving = frozenset(k[1:] for k in self.clearance.keys)
        self._pair_rows: dict[tuple, list[int]] = {}     # pair -> its rows in the clearance
        for row, key in enumerate(self.clearance.keys):
            self._pair_rows.setdefault(key, []).append(row)
        index = model.link_index
        self._row_links = [{index[k[1]]} | ({index[k[2]]} if k[0] == 'self' else set())
                           for k in self.clearance.keys]
        for links in self._row_links:
            links.discard(-1)
        # pairs that never move apart: touching here, they touch in every configuration
        static = {k[1:] for k in self.clearance.static_keys}
        self._static_touch = any((c.link_a, c.link_b) in static for c in self.pairs(self.cfg.home))
        self._bounds: dict[tuple, path_sampling.SamplingBound] = {}
        self.last_walk = swept.WalkStats()

    # ------------------------------------------------------------------ one configuration

    @property
    def client(self) -> int:
        """This world's PyBullet client id."""
        return self._pc

    @property
    def link_names(self) -> list[str]:
        return self._model.link_names

    def check(self, q, gripper: float | None = None) -> Collision | None:
        """The worst colliding pair at ``q`` (smallest distance), or None if free.

        :param q: joint values (rad | m), ``axis_num`` values.
        :param gripper: gripper axis position, m (default open; clamped to its travel).
        :raises errors.ActValueError: wrong length, NaN or infinity.
        """
        self._set(_config(q, self.n, self.cfg.name, 'check'), gripper)
        found = self._touching()
        return self._collision(_worst(found), found) if found else None

    def pairs(self, q, gripper: float | None = None) -> list[Collision]:
        """Every colliding pair at ``q``, the worst first."""
        self._set(_config(q, self.n, self.cfg.name, 'pairs'), gripper)
        return self._sorted_pairs(self._touching())

    def clearance_at(self, q, gripper: float | None = None) -> float:
        """The smallest distance of every checked moving pair at ``q`` (coal, a lower bound;
        negative: penetration), m; ``inf`` when no pair moves."""
        q = _config(q, self.n, self.cfg.name, 'clearance_at')
        fingers = [v[0] for v in self._finger_values(
            None if gripper is None else _gripper_value(gripper))]
        d = self.clearance.distances(q, np.array(fingers))
        return float(d.min()) if d.size else math.inf

    def link_origins(self, q, gripper: float | None = None) -> np.ndarray:
        """``(L, 3)`` positions of the origins of every link but the base (world = base
        frame), m: the forward kinematics of the sampling bound."""
        self._set(_config(q, self.n, self.cfg.name, 'link_origins'), gripper)
        return self._origins()

    # ------------------------------------------------------------------ paths

    def check_path(self, q_samples, gripper: float | None = None,
                   u=None) -> PathCollision | None:
        """The first colliding configuration of ``q_samples`` (``(k, n)``, in path order), or
        None.  The samples are checked as given (see :meth:`check_motion` for a path).

        :param u: the path parameter of each sample (for ``fraction``); default
            ``index / (k - 1)``.
        """
        q_all = _samples(q_samples, self.n)
        k = len(q_all)
        u_all = np.linspace(0.0, 1.0, k) if k > 1 else np.zeros(k)
        if u is not None:
            u_all = np.asarray(u, dtype=float).reshape(-1)
            if u_all.size != k or not np.all(np.isfinite(u_all)):
                raise errors.ActValueError(f'u must be {k} finite values, one per sample')
        for i, q in enumerate(q_all):
            self._set(q, gripper)
            found = self._touching()
            if found:
                return PathCollision(i, float(u_all[i]), q.copy(),
                                     self._collision(_worst(found), found))
        return None

    def sample(self, path, gripper: float | None = None,
               max_step_rad: float = path_sampling.DEFAULT_MAX_STEP_RAD,
               max_step_m: float = path_sampling.DEFAULT_MAX_STEP_M,
               max_link_step_m: float = path_sampling.DEFAULT_MAX_LINK_STEP_M,
               min_intervals: int = path_sampling.DEFAULT_MIN_INTERVALS
               ) -> path_sampling.SampledPath:
        """Configurations of ``path`` that meet the sampling bound
        (:func:`~act_interface.collision.path_sampling.densify`, link origins by this world's FK).

        :param path: a function ``u -> q`` on 0..1, or ``(m, n)`` waypoints.
        """
        fk = lambda q: self.link_origins(q, gripper)
        return path_sampling.densify(path, fk, self.cfg.joint_kinds, max_step_rad, max_step_m,
                                     max_link_step_m, min_intervals, _BULLET_FK_ERROR_M)

    def check_motion(self, path, gripper: float | None = None,
                     max_step_rad: float = path_sampling.DEFAULT_MAX_STEP_RAD,
                     max_step_m: float = path_sampling.DEFAULT_MAX_STEP_M,
                     max_link_step_m: float = path_sampling.DEFAULT_MAX_LINK_STEP_M,
                     min_intervals: int = path_sampling.DEFAULT_MIN_INTERVALS, *,
                     leave_start_contacts: bool = False, dense: bool = False
                     ) -> PathCollision | None:
        """The first colliding configuration among the samples :meth:`sample` takes of
        ``path`` (``fraction`` = its ``u``), or None if every one is free.

        The swept check (default, :func:`~act_interface.collision.swept.walk`) proves stretches of
        the path free with at least 1 mm clearance (coal distances, a bound of how fast they
        change) and checks with Bullet only the samples where the arm comes closer; its answer
        is that of the dense check, which checks every sample (``dense=True``, one pose each:
        the reference it is tested against).  :attr:`last_walk` tells what it measured.

        :param path: a function ``u -> q``, a :class:`~act_interface.collision.path_sampling.
            MonotonePieces` or ``(m, n)`` waypoints.
        :param leave_start_contacts: a pair touching at the start does not count while the arm
            moves out of it; it counts again once it has come free (a new pair always counts).
        """
        bound = self._bound(max_step_rad, max_step_m, max_link_step_m)
        rule = StartContacts(leave_start_contacts, self._moving)
        if dense:
            return self._check_dense(path, gripper, rule, bound, min_intervals)
        jp = path_sampling.parametrise(path, self.n, int(min_intervals))
        fingers = np.array([v[0] for v in self._finger_values(
            None if gripper is None else _gripper_value(gripper))])

        def index_of(u):     # the sample's index in sample() (counted when asked for)
            return lambda: int(np.searchsorted(self.sample(
                path, gripper, max_step_rad, max_step_m, max_link_step_m, min_intervals).u, u))

        def visit(node, near, step):
            if near or (rule.start is None and self._static_touch):
                self._set(node.q, gripper)
                c = rule.hit(self._genuine(self._touching(self._near_links(node.d)), node.d))
            else:                # every moving pair keeps the clearance: nothing touches
                c = rule.hit(None if rule.start is not None else [])
            if c is None:
                return None
            return PathCollision(0 if node.u == 0.0 else index_of(node.u), node.u,
                                 node.q.copy(), c)

        self.last_walk = swept.WalkStats()
        return swept.walk(jp, bound, self.clearance.rates,
                          lambda q, rows: self.clearance.distances(q, fingers, rows),
                          lambda q: self.link_origins(q, gripper), visit, self.last_walk)

    def _check_dense(self, path, gripper, rule, bound, min_intervals) -> PathCollision | None:
        """Every sample checked (one pose each for its forward kinematics and contacts)."""
        seen: dict[bytes, dict] = {}
        fingers = None

        def fk_and_check(q):  # q: a finite row of n values (densify checks them)
            nonlocal fingers
            self._set(q, gripper)
            if fingers is None:
                fingers = np.array([v[0] for v in self._fingers])
            d = self.clearance.distances(q, fingers)
            seen[q.tobytes()] = self._touching(self._near_links(d)), d
            return self._origins()

        sampled = path_sampling.densify_with(path, fk_and_check, bound, min_intervals)
        for i, q in enumerate(sampled.q):
            found, d = seen[q.tobytes()]
            c = rule.hit(self._genuine(found, d))
            if c is not None:
                return PathCollision(i, float(sampled.u[i]), q.copy(), c)
        return None

    # ------------------------------------------------------------------ internals

    def _set(self, q: np.ndarray, gripper) -> None:
        """Pose the arm at ``q`` and the fingers at ``gripper`` (None: open)."""
        if gripper is not None:
            gripper = _gripper_value(gripper)
        if gripper != self._gripper or self._fingers is None:
            self._fingers = self._finger_values(gripper)
            self._gripper = gripper
        pb.resetJointStatesMultiDof(self._model.body, self._joints,
                                    [[v] for v in q.tolist()] + self._fingers,
                                    physicsClientId=self._pc)

    def _finger_values(self, gripper) -> list[list[float]]:
        """Finger joint values of a gripper position (None: open), as Bullet takes them."""
        spec = self.cfg.gripper
        if spec is None:
            if gripper is not None:
                raise errors.ActValueError(f'{self.cfg.name} has no gripper '
                                           f'(gripper={gripper})')
            return []
        lo, hi = sorted((spec.closed, spec.open))
        g = spec.open if gripper is None else min(max(gripper, lo), hi)
        m = self._model
        return [[v] for v in (m.finger_mult * g + m.finger_offset).tolist()]

    def _touching(self, fresh=None) -> dict[tuple, float]:
        """``{pair key: distance}`` of every touching pair (floor and boxes: the distance to
        the real ones, the margin added back).

        :param fresh: links (besides those with contact points now) whose pairs are detected
            afresh, so that their answer depends on this configuration alone (path checks).
            Bullet keeps contact points and refreshes them with the new poses; after a jump
            along their normal they can report a contact that is not there (-593 mm for a box
            510 mm away), and its distance algorithms start from the last answer (0.01 mm
            apart).  Re-adding a link's collider (its group and mask again) resets them.
            :meth:`check` and :meth:`pairs` keep them, as the live simulation does.
        """
        pc, body = self._pc, self._model.body
        if fresh is not None:
            for link in self._with_points | fresh:
                pb.setCollisionFilterGroupMask(body, link, *self._filter_group[link],
                                               physicsClientId=pc)
        pb.performCollisionDetection(physicsClientId=pc)
        found: dict[tuple, float] = {}
        points = pb.getContactPoints(bodyA=body, physicsClientId=pc)
        self._with_points = {point[3] for point in points} | {point[4] for point in points
                                                         if point[2] == body}
        self._with_points.discard(-1)
        for point in points:
            d = point[8]
            if d >= CONTACT_TOLERANCE_M:
                continue
            other, la, lb = point[2], point[3], point[4]
            if other == body:
                key = ('self', min(la, lb), max(la, lb))
            else:
                d += self.margin_m
                key = ('floor', la, -1) if other == self._world.floor else ('object', la, other)
            if d < found.get(key, math.inf):
                found[key] = d
        return found

    def _near_links(self, d: np.ndarray) -> set[int]:
        """The moving links of the pairs closer than the clearance in ``d``."""
        rows = np.flatnonzero(d < swept.CLEARANCE_M)
        return set().union(*(self._row_links[r] for r in rows)) if rows.size else set()

    def _bound(self, max_step_rad, max_step_m, max_link_step_m) -> path_sampling.SamplingBound:
        key = (max_step_rad, max_step_m, max_link_step_m)
        if key not in self._bounds:
            self._bounds[key] = path_sampling.sampling_bound(
                self.cfg.joint_kinds, max_step_rad, max_step_m, max_link_step_m,
                _BULLET_FK_ERROR_M)
        return self._bounds[key]

    def _sorted_pairs(self, found: dict) -> list[Collision]:
        """The touching pairs of :meth:`_touching`, the worst first."""
        return [self._collision(k, found) for k in sorted(found, key=lambda k: (found[k], k))]

    def _genuine(self, found: dict, d: np.ndarray | None) -> list[Collision]:
        """:meth:`_sorted_pairs` without the pairs the clearance ``d`` (here) puts at least
        :data:`~act_interface.collision.swept.CLEARANCE_M` apart: Bullet's shapes lie inside the
        exact ones, so such a report is a stale contact point (Bullet keeps them across a jump
        along their normal, e.g. -593 mm between a link and a box 510 mm away)."""
        pairs = self._sorted_pairs(found)
        if not pairs:
            return pairs
        where = self._pair_rows
        return [c for c in pairs if (c.kind, c.link_a, c.link_b) not in where
                or d[where[(c.kind, c.link_a, c.link_b)]].min() < swept.CLEARANCE_M]

    def _finger_reach(self) -> dict[str, float]:
        """Per finger joint, the largest |value| it takes over the gripper's travel."""
        spec, m = self.cfg.gripper, self._model
        if spec is None:
            return {}
        ends = np.outer(m.finger_mult, [spec.open, spec.closed]) + m.finger_offset[:, None]
        return dict(zip(spec.joints, np.abs(ends).max(axis=1).tolist()))

    def _collision(self, key: tuple, found: dict) -> Collision:
        kind, a, b = key
        name = self._model.link_name
        d = float(found[key])
        if kind == 'self':
            return Collision(kind, name[a], name[b], d)
        if kind == 'floor':
            return Collision(kind, name[a], FLOOR, d)
        return Collision(kind, name[a], self._boxes.by_body(b).name, d)

    def _origins(self) -> np.ndarray:
        states = pb.getLinkStates(self._model.body, self._links, computeForwardKinematics=1,
                                  physicsClientId=self._pc)
        return np.array([s[4] for s in states])

    # ------------------------------------------------------------------ end



def _worst(found: dict) -> tuple:
    """The key of the smallest distance (ties: the smallest key, so results are stable)."""
    return min(found, key=lambda k: (found[k], k))


def _box_specs(objects) -> list[BoxSpec]:
    """The cell's boxes from BoxSpec items or the node's ``objects`` text."""
    if isinstance(objects, str):
        return parse_objects(objects)
    try:
        items = list(objects)
    except TypeError:
        raise errors.ActValueError(f'objects must be BoxSpec items or the objects text, not '
                                   f'{type(objects).__name__}') from None
    for i, s in enumerate(items):
        if not isinstance(s, BoxSpec):
            raise errors.ActValueError(f'objects[{i}] is a {type(s).__name__}, not a BoxSpec '
                                       f'(act_interface.sim.BoxSpec or parse_objects text)')
        try:
            size, centre = np.array(s.size_mm, float), np.array(s.center_mm, float)
            mass = float(s.mass_kg)
        except (TypeError, ValueError):
            raise errors.ActValueError(f'objects[{i}] {s.name!r}: centre, size and mass must '
                                       f'be numbers') from None
        if (size.shape != (3,) or centre.shape != (3,) or not np.all(np.isfinite(size))
                or not np.all(size > 0) or not np.all(np.isfinite(centre))
                or not (math.isfinite(mass) and mass >= 0.0)):
            raise errors.ActValueError(f'objects[{i}] {s.name!r}: 3 finite centre values, 3 '
                                       f'sizes > 0 and a mass >= 0 are needed')
    return items


def _config(q, n: int, robot: str, what: str) -> np.ndarray:
    """``q`` as ``n`` finite joint values (the simulation's check), else ActValueError."""
    try:
        return check_joints(q, n, robot, what)
    except (TypeError, ValueError):
        raise errors.ActValueError(f'{what}: joint values must be {n} numbers (got {q!r})') \
            from None


def _samples(q_samples, n: int) -> np.ndarray:
    try:
        q = np.asarray(q_samples, dtype=float)
    except (TypeError, ValueError):
        raise errors.ActValueError('q_samples must be (k, n) numbers') from None
    if q.ndim != 2 or q.shape[1] != n or q.shape[0] < 1:
        raise errors.ActValueError(f'q_samples must have shape (k >= 1, {n}), got {q.shape}')
    if not np.all(np.isfinite(q)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(q), axis=1))[0])
        raise errors.ActValueError(f'q_samples[{bad}] is not finite: {q[bad].tolist()}')
    return q


def _gripper_value(value) -> float:
    """A gripper position as a finite float, else ActValueError."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise errors.ActValueError(f'gripper position must be a number (got {value!r})') \
            from None
    if not math.isfinite(v):
        raise errors.ActValueError(f'gripper position must be finite (got {value})')
    return v
