"""The simulated arm on PyBullet: measured feedback, gripper, collisions, e-stop, the cell."""

from act_interface.sim.scene import BoxSpec, add_objects, parse_objects
from act_interface.sim.simulation import Contact, Feedback, Simulation

__all__ = ['BoxSpec', 'Contact', 'Feedback', 'Simulation', 'add_objects', 'parse_objects']
