"""Planning-time collision checks on meshed third-party arms: coal measures the meshes as
PyBullet shapes them (convex hulls grown by its 1 mm margin), so the swept check gives the
dense check's answer, and every pair Bullet finds touching is that close by coal too."""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pybullet as pb
import pytest
from arms import ARMS, URDFS, generated_yaml

from act_interface.collision import CollisionWorld
from act_interface.collision.hulls import BULLET_MESH_MARGIN_M, convex_geometry
from act_interface.robot import load_config
from act_interface.sim.contacts import CONTACT_TOLERANCE_M

UR5_WRIST3 = URDFS['ur5'].parents[1] / 'meshes' / 'ur5' / 'collision' / 'wrist3.stl'
XARM_LINK2 = (URDFS['xarm6'].parent / 'xarm_description' / 'meshes' / 'xarm6' / 'collision'
              / 'link2_vhacd.obj')


@pytest.fixture(scope='module', params=ARMS)
def world(request, tmp_path_factory):
    cfg = load_config(str(generated_yaml(request.param, tmp_path_factory.mktemp('w'))))
    with CollisionWorld(cfg) as w:
        yield w


def _probe_distances(mesh, n=200, seed=0):
    """(Bullet's, coal's) distance of a 5 mm sphere to the mesh at random points near it."""
    loader = coal.MeshLoader()
    bvh = loader.load(str(mesh), np.ones(3))
    geom = pin.GeometryModel()
    geom.addGeometryObject(pin.GeometryObject('m', 0, pin.SE3.Identity(), bvh))
    hull = convex_geometry(geom).geometryObjects[0].geometry
    pc = pb.connect(pb.DIRECT)
    try:
        body = pb.createMultiBody(0, pb.createCollisionShape(pb.GEOM_MESH, fileName=str(mesh),
                                                             physicsClientId=pc),
                                  physicsClientId=pc)
        probe = pb.createMultiBody(0, pb.createCollisionShape(pb.GEOM_SPHERE, radius=0.005,
                                                              physicsClientId=pc),
                                   basePosition=[1, 1, 1], physicsClientId=pc)
        pts = np.array(hull.points())
        lo, hi = pts.min(axis=0) - 0.03, pts.max(axis=0) + 0.03
        rng = np.random.default_rng(seed)
        out = []
        for _ in range(n):
            p = lo + rng.random(3) * (hi - lo)
            pb.resetBasePositionAndOrientation(probe, p.tolist(), [0, 0, 0, 1],
                                               physicsClientId=pc)
            close = pb.getClosestPoints(body, probe, 0.2, physicsClientId=pc)
            if not close:
                continue
            res = coal.DistanceResult()
            coal.distance(hull, coal.Transform3s(), coal.Sphere(0.005),
                          coal.Transform3s(np.eye(3), p), coal.DistanceRequest(), res)
            out.append((min(c[8] for c in close), res.min_distance))
        return np.array(out)
    finally:
        pb.disconnect(pc)


def test_an_stl_hull_is_bullets_shape():
    d = _probe_distances(UR5_WRIST3)
    assert len(d) > 100
    np.testing.assert_allclose(d[:, 0], d[:, 1], atol=2e-5)     # coal's GJK tolerance


def test_an_obj_of_several_parts_is_measured_no_farther_than_bullet():
    # Bullet: one hull per V-HACD part; coal: the one hull around them (a lower bound)
    d = _probe_distances(XARM_LINK2)
    assert np.all(d[:, 1] <= d[:, 0] + 2e-5)
    assert np.any(d[:, 1] < d[:, 0] - 5e-3)      # the parts' concavities: really a bound
    assert BULLET_MESH_MARGIN_M == 1e-3


def test_every_pair_bullet_finds_touching_is_that_close_by_coal(world):
    cfg = world.cfg
    lim = cfg.joint_soft_limits
    rng = np.random.default_rng(3)
    rows = {}
    for k, key in enumerate(world.clearance.keys):
        rows.setdefault(key, []).append(k)
    seen = 0
    for _ in range(300):
        q = lim[:, 0] + rng.random(cfg.axis_num) * (lim[:, 1] - lim[:, 0])
        d = world.clearance.distances(q, np.zeros(0))
        for c in world.pairs(q):
            key = (c.kind, c.link_a, c.link_b)
            if key in rows:
                seen += 1
                assert d[rows[key]].min() < CONTACT_TOLERANCE_M + 1e-4, (key, q)
    assert seen > 20        # the random poses did collide


@pytest.mark.slow   # the dense check visits every sample: about 20 s per arm here
def test_the_swept_check_gives_the_dense_checks_answer(world):
    cfg = world.cfg
    lim = cfg.joint_soft_limits
    rng = np.random.default_rng(11)
    hits = 0
    for _ in range(10):
        q1 = lim[:, 0] + rng.random(cfg.axis_num) * (lim[:, 1] - lim[:, 0])
        path = np.array([cfg.home, q1])
        dense = world.check_motion(path, leave_start_contacts=True, dense=True)
        swept = world.check_motion(path, leave_start_contacts=True)
        assert (dense is None) == (swept is None)
        if dense is not None:
            hits += 1
            assert swept.index == dense.index
            assert (swept.collision.link_a, swept.collision.link_b) == \
                (dense.collision.link_a, dense.collision.link_b)
    assert hits >= 1
