"""Clearance of the arm: signed distances of its checked pairs, and how fast they can change.

The planning-time collision world (:mod:`~act_interface.collision.world`) decides contact
with Bullet, exactly as the live simulation does.  Bullet does not report the distance of a pair
that is apart (box-box pairs give none at all), so the distances that let a path be proved free
between two checked configurations come from here: coal (hpp-fcl) on the URDF's collision
shapes placed by Pinocchio, the floor as a half-space, the cell's boxes, all in one C++ call.

- **The same pairs** as the world's Bullet filter (the caller gives them, by link name);
  pairs that no arm joint moves relative to each other (a box against the base) keep their
  distance on every path and are left out (:attr:`Clearance.static_keys`).
- **Rates.** For each pair ``p`` and arm joint ``j`` a bound ``rates[p, j]`` such that when
  the joints move monotonically by ``|dq|`` no point of one link moves relative to the other by
  more than ``rates[p] @ |dq|``, so the pair's distance changes by at most that much.  For a
  revolute joint it bounds the distance from the joint's axis to any point of the link's
  shapes, in any configuration (the joint offsets down the chain, the finger travel, the
  shapes' far corners); a prismatic joint moves every point by ``|dq|``.  Joints above both
  links of a self pair move them together and do not count, nor does a first joint turning
  about the vertical for a pair with the floor (no point changes height).
- Bullet's shapes are the exact ones shrunk by its collision margin and rounded: a pair Bullet
  finds touching (closer than 0.1 mm) is at most that close here, up to coal's tolerance.
  Meshes are measured as Bullet shapes them: convex hulls grown by its 1 mm margin
  (:mod:`~act_interface.collision.hulls`).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from act_interface import errors
from act_interface.collision.hulls import convex_geometry
from act_interface.sim.contacts import disabled_pairs, rigid_groups

__all__ = ['DISTANCE_TOLERANCE_M', 'DISTANCE_TOLERANCE_REL', 'Clearance', 'PairSpec',
           'checked_pairs']

#: coal's distances are exact to its GJK tolerance (measured: 3e-6 m at 0.5 m): the distances
#: given out are lower bounds, this much (plus :data:`DISTANCE_TOLERANCE_REL` of the distance)
#: below coal's.
DISTANCE_TOLERANCE_M = 1e-5
DISTANCE_TOLERANCE_REL = 1e-5


@dataclass(frozen=True)
class PairSpec:
    """The pairs to measure, by URDF link name.

    :ivar self_pairs: ``(link_a, link_b)`` pairs of the arm.
    :ivar floor_links: links checked against the floor.
    :ivar boxes: ``(name, centre_m, size_m)`` of each box (already grown by any margin).
    :ivar floor_z_m: height of the floor (raised by any margin), m.
    """

    self_pairs: tuple[tuple[str, str], ...]
    floor_links: tuple[str, ...]
    boxes: tuple[tuple[str, tuple, tuple], ...]
    floor_z_m: float = 0.0


def checked_pairs(model, sim_filter: bool = True, disabled=()):
    """``(self pairs, floor links)`` by URDF link name that Bullet checks in a world whose arm
    ``model`` (:class:`~act_interface.sim.model.RobotModel`) went through
    :func:`~act_interface.sim.contacts.filter_collisions` (``sim_filter``, with the
    ``disabled`` name pairs) or not: the filter's own rule
    (:func:`~act_interface.sim.contacts.disabled_pairs`; the physics cannot be asked which
    pairs it keeps).  Self pairs come in Bullet's link order.
    """
    name, links = model.link_name, model.links
    if not sim_filter:
        return (tuple((name[a], name[b]) for a, b in itertools.combinations(links, 2)),
                tuple(name[k] for k in links))
    off = disabled_pairs(model, disabled)
    group = rigid_groups(model)
    pairs = tuple((name[a], name[b]) for a, b in itertools.combinations(links, 2)
                  if (a, b) not in off)
    return pairs, tuple(name[k] for k in links if group[k] != -1)


class Clearance:
    """Distances of the moving pairs of one arm (coal, Pinocchio), and their rate bounds.

    :param cfg: the robot configuration (URDF, joint names, gripper).
    :param spec: the pairs to measure.
    :param finger_reach: per finger joint (URDF name), the largest ``|value|`` it takes over
        the gripper's travel.
    :param mesh_hulls: meshes as convex hulls (:mod:`~act_interface.collision.hulls`);
        ``False``: their triangles (slow; a benchmark's baseline).
    :ivar keys: per measured pair ``(kind, link_a, link_b)`` (``'self'`` pairs sorted as the
        spec gives them; ``link_b`` is ``'floor'`` or the box name).
    :ivar rates: ``(pairs, axis_num)`` rate bounds (see the module docstring), m per rad | m.
    :ivar static_keys: keys of the pairs left out (no arm joint moves them apart).
    """

    def __init__(self, cfg, spec: PairSpec, finger_reach: dict[str, float] | None = None,
                 mesh_hulls: bool = True):
        urdf = str(cfg.urdf_path)
        self.model = m = pin.buildModelFromUrdf(urdf)
        self.geom = pin.buildGeomFromUrdf(m, urdf, pin.GeometryType.COLLISION)
        if mesh_hulls:
            self.geom = convex_geometry(self.geom)
        self._data = m.createData()
        objs = list(self.geom.geometryObjects)
        by_link: dict[str, list[int]] = {}
        for k, o in enumerate(objs):
            by_link.setdefault(m.frames[o.parentFrame].name, []).append(k)
        self._arm = [m.getJointId(n) for n in cfg.joint_names]
        if any(j >= m.njoints for j in self._arm):
            raise errors.ConfigError(str(getattr(cfg, 'source', cfg.name)), 'joints',
                                     cfg.joint_names, 'joints missing in the URDF (Pinocchio)')
        self._arm_q = np.array([m.joints[j].idx_q for j in self._arm])
        fingers = list(cfg.gripper.joints) if cfg.gripper else []
        self._finger_q = np.array([m.joints[m.getJointId(n)].idx_q for n in fingers], int)
        self._q = pin.neutral(m)
        floor = self.geom.addGeometryObject(pin.GeometryObject(
            'floor', 0, pin.SE3.Identity(),
            coal.Halfspace(np.array([0.0, 0.0, 1.0]), float(spec.floor_z_m))))
        others = {'floor': floor}
        for name, centre, size in spec.boxes:
            others[name] = self.geom.addGeometryObject(pin.GeometryObject(
                f'box:{name}', 0, pin.SE3(np.eye(3), np.asarray(centre, float)),
                coal.Box(*[float(v) for v in size])))
        wanted = [(('self', a, b), by_link.get(a, []), by_link.get(b, []))
                  for a, b in spec.self_pairs]
        wanted += [(('floor', a, 'floor'), by_link.get(a, []), [floor])
                   for a in spec.floor_links]
        wanted += [(('object', a, name), by_link.get(a, []), [others[name]])
                   for name, _, _ in spec.boxes for a in by_link]
        reach = {m.getJointId(n): float(v) for n, v in (finger_reach or {}).items()}
        arm_objects = len(objs)
        objs = list(self.geom.geometryObjects)   # anew: adding objects moved them
        radius = _Radii(m, objs, self._arm, reach)
        keys, rates, static = [], [], set()
        for key, ga, gb in wanted:
            for a, b in itertools.product(ga, gb):
                r = radius.pair(a, b if b < arm_objects else None, floor=b == floor)
                if not np.any(r > 0.0):
                    static.add(key)
                    continue
                self.geom.addCollisionPair(pin.CollisionPair(a, b))
                keys.append(key)
                rates.append(r)
        self.keys = keys
        self.rates = np.array(rates).reshape(len(keys), len(self._arm))
        self.static_keys = frozenset(static - set(keys))
        self._gdata = pin.GeometryData(self.geom)

    def __len__(self) -> int:
        return len(self.keys)

    def distances(self, q, finger_values=(), rows=None, exact: bool = False) -> np.ndarray:
        """Lower bounds of the signed distance of the measured pairs (m, negative:
        penetration) at arm joints ``q`` with the fingers at ``finger_values`` (URDF joint
        values): coal's, less its tolerance (``exact``: coal's own).

        :param rows: the pairs wanted (indices into :attr:`keys`), default all of them (one
            call for all; a few are cheaper one by one).
        """
        qf = self._q
        qf[self._arm_q] = q
        if len(self._finger_q):
            qf[self._finger_q] = finger_values
        m, data, geom, gdata = self.model, self._data, self.geom, self._gdata
        if rows is None:
            pin.computeDistances(m, data, geom, gdata, qf)
            d = np.fromiter((r.min_distance for r in gdata.distanceResults), float,
                            len(self.keys))
        else:
            pin.updateGeometryPlacements(m, data, geom, gdata, qf)
            d = np.array([pin.computeDistance(geom, gdata, k).min_distance
                          for k in rows.tolist()])
        if exact:
            return d
        return d - (DISTANCE_TOLERANCE_M + DISTANCE_TOLERANCE_REL * np.abs(d))


class _Radii:
    """Rate bounds of geometry objects (see the module docstring)."""

    def __init__(self, model, objs, arm_joints, finger_travel: dict[int, float]):
        self.m = model
        self.objs = objs
        self.arm = arm_joints
        self.travel = finger_travel
        data = model.createData()
        q0 = pin.neutral(model)
        pin.computeJointJacobians(model, data, q0)
        self.axis = {}      # joint -> (unit axis in its own frame, revolute?)
        for j in arm_joints:
            J = pin.getJointJacobian(model, data, j, pin.LOCAL)[:, model.joints[j].idx_v]
            rev = bool(np.linalg.norm(J[3:]) > 0.5)
            self.axis[j] = (J[3:] if rev else J[:3]) / np.linalg.norm(J[3:] if rev else J[:3]), rev

    def chain(self, joint: int) -> list[int]:
        """The joints from ``joint`` up to the root's child, ``joint`` first."""
        out = []
        while joint != 0:
            out.append(joint)
            joint = self.m.parents[joint]
        return out

    def vertical(self, j: int) -> bool:
        """Joint ``j`` turns about a vertical axis fixed in the base (a first joint): turning
        it changes no point's height, so no distance to the floor."""
        if self.m.parents[j] != 0 or not self.axis[j][1]:
            return False
        axis = self.m.jointPlacements[j].rotation @ self.axis[j][0]
        return abs(float(axis[2])) > 1.0 - 1e-9

    def pair(self, a: int, b: int | None, floor: bool = False) -> np.ndarray:
        """Rates of object ``a`` against object ``b`` (``None``: the static cell; ``floor``:
        the floor's half-space, whose distance a vertical first joint does not change)."""
        ca = self.chain(self.objs[a].parentJoint)
        cb = self.chain(self.objs[b].parentJoint) if b is not None else []
        common = set(ca) & set(cb)
        out = np.zeros(len(self.arm))
        for i, j in enumerate(self.arm):
            if j in common or (floor and self.vertical(j)):
                continue
            for obj, chain in ((a, ca), (b, cb)):
                if obj is not None and j in chain:
                    out[i] += self.radius(j, obj, chain) if self.axis[j][1] else 1.0
        return out

    def radius(self, j: int, obj: int, chain: list[int]) -> float:
        """Bound of the distance from joint ``j``'s axis to any point of ``obj``, any
        configuration: |offset to the next joint across the axis| + the other offsets (and
        finger travel) + the shape's farthest point from its joint's origin."""
        m, axis = self.m, self.axis[j][0]
        below = chain[:chain.index(j)][::-1]     # joints after j, towards obj
        far = _farthest_point(self.objs[obj])
        if not below:
            return _across(axis, self.objs[obj])
        first = m.jointPlacements[below[0]].translation
        r = float(np.linalg.norm(first - axis * (first @ axis)))
        for k in below[1:]:
            r += float(np.linalg.norm(m.jointPlacements[k].translation))
        r += sum(self.travel.get(k, 0.0) for k in below)
        return r + far


def _corners(obj) -> np.ndarray:
    """Corners of the shape's bounding box in its joint's frame (``(8, 3)``)."""
    s = obj.geometry
    if isinstance(s, coal.Box):
        h = np.asarray(s.halfSide, dtype=float)
    elif isinstance(s, coal.Cylinder):
        h = np.array([s.radius, s.radius, s.halfLength])
    elif isinstance(s, coal.Sphere):
        h = np.full(3, s.radius)
    elif isinstance(s, coal.Capsule):
        h = np.array([s.radius, s.radius, s.halfLength + s.radius])
    else:
        lo, hi = s.aabb_local.min_, s.aabb_local.max_
        c = np.array(list(itertools.product(*zip(lo, hi))))
        return c @ obj.placement.rotation.T + obj.placement.translation
    c = np.array(list(itertools.product(*[(-v, v) for v in h])))
    return c @ obj.placement.rotation.T + obj.placement.translation


def _farthest_point(obj) -> float:
    return float(np.linalg.norm(_corners(obj), axis=1).max())


def _across(axis: np.ndarray, obj) -> float:
    """Largest distance from the axis through the joint's origin to the shape's box."""
    c = _corners(obj)
    return float(np.linalg.norm(c - np.outer(c @ axis, axis), axis=1).max())
