"""The simulated arm on PyBullet: measured feedback, gripper, collisions, e-stop, the cell.

:class:`Simulation` is the facade; its parts: ``world`` (physics client, floor, solver,
clock), ``model`` (the URDF in the physics), ``drives`` (motors and brakes), ``gripper``,
``contacts``, ``boxes`` (objects of the cell), ``estop``, ``feedback``; ``scene`` parses the
node's ``objects`` parameter.

:class:`CollisionWorld` (``collision_world``) is a separate world for planning: its own client
with the arm, the floor and the cell's fixed boxes, the simulation's collision filter, and
path sampling with a bound on the gap between checked configurations (``path_sampling``).
"""

from act_interface.sim.collision_world import Collision, CollisionWorld, PathCollision
from act_interface.sim.contacts import Contact
from act_interface.sim.feedback import Feedback
from act_interface.sim.path_sampling import SampledPath, densify
from act_interface.sim.scene import BoxSpec, add_objects, parse_objects
from act_interface.sim.simulation import Simulation

__all__ = ['BoxSpec', 'Collision', 'CollisionWorld', 'Contact', 'Feedback', 'PathCollision',
           'SampledPath', 'Simulation', 'add_objects', 'densify', 'parse_objects']
