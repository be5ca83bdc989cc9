"""Mesh collision shapes as the physics sees them: convex hulls, for distances at planning speed.

Pinocchio loads a URDF's collision meshes as triangle soups (coal BVH models); a distance
between two of them costs milliseconds, and the swept check measures dozens per motion.
PyBullet, which decides contact in the collision world and in the simulation, does not use the
triangles either: it takes the convex hull of an STL mesh and one convex hull per object
(``o`` / ``g``) of an OBJ mesh (a V-HACD decomposition stays a decomposition), each grown by its
collision margin of 1 mm.  :func:`convex_geometry` gives coal the convex hull of every mesh,
grown by the same margin (a swept-sphere radius of :data:`BULLET_MESH_MARGIN_M`): for an STL
mesh coal's distance is Bullet's; for an OBJ of several objects the one hull contains Bullet's
parts, so coal's distance is a lower bound of Bullet's, which is what the swept check needs.
One hull per link keeps the pair count of primitive models, and GJK on convex shapes is fast
(the measurements: docs/collision.md "Meshes").
"""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin

__all__ = ['BULLET_MESH_MARGIN_M', 'convex_geometry']

#: PyBullet's collision margin of a mesh's convex hull (its URDF importer's default), m.
BULLET_MESH_MARGIN_M = 1e-3


def _hull(points: np.ndarray) -> coal.ConvexBase:
    vec = coal.StdVec_Vec3s()
    for p in points:
        vec.append(p)
    hull = coal.Convex.convexHull(vec, False, None)
    hull.setSweptSphereRadius(BULLET_MESH_MARGIN_M)
    hull.computeLocalAABB()
    return hull


def convex_geometry(geom: pin.GeometryModel) -> pin.GeometryModel:
    """A copy of ``geom`` whose mesh objects are their convex hulls grown by
    :data:`BULLET_MESH_MARGIN_M` (the mesh scale applied, as Pinocchio loaded it); other
    shapes unchanged."""
    out = pin.GeometryModel()
    for obj in geom.geometryObjects:
        shape = obj.geometry
        if isinstance(shape, coal.BVHModelBase):
            shape.buildConvexRepresentation(False)
            points = np.array(shape.convex.points(), dtype=float).reshape(-1, 3)
            obj = pin.GeometryObject(obj.name, obj.parentJoint, obj.parentFrame, obj.placement,
                                     _hull(points))
        out.addGeometryObject(obj)
    return out
