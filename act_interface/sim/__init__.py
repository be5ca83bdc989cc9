"""The simulated arm on PyBullet: measured feedback, gripper, collisions, e-stop, the cell.

:class:`Simulation` is the facade; its parts: ``world`` (physics client, floor, solver,
clock), ``model`` (the URDF in the physics), ``drives`` (motors and brakes), ``gripper``,
``contacts``, ``boxes`` (objects of the cell), ``estop``, ``feedback``; ``scene`` parses the
node's ``objects`` parameter.

The planning-time collision world is not part of the simulation: :mod:`act_interface.collision`
(it loads the arm with this subpackage's ``model`` and ``contacts`` filter into a client of its
own).
"""

from act_interface.sim.contacts import Contact
from act_interface.sim.feedback import Feedback
from act_interface.sim.scene import BoxSpec, add_objects, parse_objects
from act_interface.sim.simulation import Simulation

__all__ = ['BoxSpec', 'Contact', 'Feedback', 'Simulation', 'add_objects', 'parse_objects']
