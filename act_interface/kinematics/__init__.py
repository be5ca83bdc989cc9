"""Kinematics on Pinocchio: FK, Jacobians, posture, the 7-axis swivel, IK per robot kind."""

from act_interface.kinematics.solver import IkResult, Kinematics

__all__ = ['IkResult', 'Kinematics']
