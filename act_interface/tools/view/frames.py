"""Where the page puts an arm's root link, ``robot`` and ``tcp``: from TF when TF has them,
else from what the node answers, whichever way the node names its frames.

The node publishes ``tcp_pose`` in ``<prefix>robot``, so its frame id tells the arm's frame
prefix.  The URDF's root link is found in TF under its own name when the URDF is published
prefixed (``arm1/base_link``), or under ``<prefix><name>`` when it is not (REP 199 style: the
prefix only on TF ids).  Without TF (``publish_tf:=false`` and no robot_state_publisher) the
robot frame comes from getBaseOffset (``robot`` in ``base``, ``base`` = the root link).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from act_interface.tools.view.tf_tree import TfTree

__all__ = ['ArmFrames', 'frame_prefix', 'resolve_frames']


def frame_prefix(tcp_frame: str | None) -> str | None:
    """``demo/robot`` -> ``demo/``; ``robot`` -> ``''``; ``None`` when it is not known."""
    if not tcp_frame or not tcp_frame.endswith('robot'):
        return None
    return tcp_frame.lstrip('/')[:-len('robot')]


@dataclasses.dataclass
class ArmFrames:
    """An arm's frames as drawn (4x4, m); ``None``: not known yet."""

    root_in_world: np.ndarray
    robot_in_root: np.ndarray | None
    tcp_in_robot: np.ndarray | None
    tcp_in_tool0: np.ndarray | None


def _tf_name(link: str, prefix: str) -> str:
    return link if not prefix or link.startswith(prefix) else prefix + link


def resolve_frames(tf: TfTree, root_link: str, prefix: str | None,
                   tcp_in_robot: np.ndarray | None, base_offset_3x4_m: np.ndarray | None,
                   tip_in_root: np.ndarray | None) -> ArmFrames:
    """The frames of one arm.

    :param root_link: the URDF's root link, as the URDF names it.
    :param prefix: the arm's frame prefix (:func:`frame_prefix`), ``None`` when unknown.
    :param tcp_in_robot: from ``tcp_pose`` (``None``: not received).
    :param base_offset_3x4_m: getBaseOffset's ``robot`` in ``base``, metres (or ``None``).
    :param tip_in_root: the URDF tip link's pose (fallback for ``tcp``).
    """
    pre = prefix or ''
    root_tf = _tf_name(root_link, pre)
    placed = tf.in_root(root_tf)
    root_in_world = placed[1] if placed is not None else np.eye(4)
    robot_in_root = tf.lookup(root_tf, pre + 'robot') if prefix is not None else None
    if robot_in_root is None and base_offset_3x4_m is not None:
        robot_in_root = np.vstack([base_offset_3x4_m, [0.0, 0.0, 0.0, 1.0]])
    if robot_in_root is None and prefix is None:
        robot_in_root = np.eye(4)     # no node answer yet: the robot frame at the base
    if tcp_in_robot is None and tip_in_root is not None and robot_in_root is not None:
        tcp_in_robot = np.linalg.inv(robot_in_root) @ tip_in_root
    tcp_in_tool0 = tf.lookup(pre + 'tool0', pre + 'tcp') if prefix is not None else None
    return ArmFrames(root_in_world, robot_in_root, tcp_in_robot, tcp_in_tool0)
