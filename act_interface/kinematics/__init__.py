"""Kinematics on Pinocchio: FK, Jacobians, task spaces, posture, the 7-axis swivel, IK per kind.

:class:`Kinematics` is the one entry point (model + task + posture + IK of one robot config).
"""

from act_interface.kinematics.ik import IkResult
from act_interface.kinematics.kinematics import Kinematics
from act_interface.kinematics.tasks import Task, task_for

__all__ = ['IkResult', 'Kinematics', 'Task', 'task_for']
