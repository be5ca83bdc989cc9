"""Planning-time collision checking: is a configuration, or a whole path, free of self, floor
and cell collisions?  Used by the motion queue before a motion is accepted, with any backend.

:class:`CollisionWorld` (``world``) is a world of its own for planning, never the live
backend's: the arm's URDF in a PyBullet DIRECT client with the floor, the cell's fixed boxes
and the simulation's collision filter (it reuses the PyBullet model of ``act_interface.sim``,
so a pair is checked here exactly when the simulation would report it); ``clearance`` (coal
signed distances of the checked pairs and bounds of how fast they change), ``swept`` (stretches
of a path proved free, samples visited only near contact), ``path_sampling`` (the gap bound
between checked configurations), ``results`` (what a check answers).
"""

from act_interface.collision.path_sampling import MonotonePieces, SampledPath, densify
from act_interface.collision.results import Collision, PathCollision
from act_interface.collision.world import CollisionWorld

__all__ = ['Collision', 'CollisionWorld', 'MonotonePieces', 'PathCollision', 'SampledPath',
           'densify']
