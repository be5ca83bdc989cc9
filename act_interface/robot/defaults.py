"""What a robot YAML may leave out: every value derived from the URDF's chain, by one rule each.

The rules (README "Your own arm" and docs/kinematics.md list them for users):

- **kind, axis_num**: the pattern of the chain's movable joints (revolute R, prismatic P):
  P / PP / PPP cartesian, RRPR scara, 5-7 R articulated (:data:`~act_interface.robot.kinds.
  AXES_OF_KIND`); any other pattern is no kind of the seven.
- **joint soft limits**: the URDF ``<limit lower upper>``; a continuous joint (no limits):
  :data:`CONTINUOUS_SOFT_LIMIT_DEG` either way.
- **max_speed**: the URDF ``velocity``; none or 0: :data:`DEFAULT_SPEED`.
- **min_accel_time**: :data:`DEFAULT_MIN_ACCEL_TIME_S` (max accel = max speed / it).
- **max_jerk**: ``4 max_speed / min_accel_time**2`` (a jerk-limited ramp to full acceleration
  in a quarter of the accel time), per joint and Cartesian.
- **max_effort**: the URDF ``effort``; none or 0: twice the largest gravity torque of the arm
  over its soft limits (Pinocchio, 256 seeded configurations), at least 1 N m / N.
- **home**: 0 per joint, or the middle of its soft limits when 0 lies outside them.
- **cmd_cycle_ms** :data:`DEFAULT_CYCLE_MS`, **queue_depth** :data:`DEFAULT_QUEUE_DEPTH`.
- **Cartesian max speed**: translation ``min(1000 mm/s, 0.5 x reach x slowest of J1-J3)``
  (prismatic axes: their speed), rotation the slowest wrist joint (joints after J3), at most
  360 deg/s (180 deg/s where there is none); min accel time that of the joints.
- **Cartesian box**: the bounding box of the tip over the soft limits (4096 seeded samples and
  every corner), grown by :data:`BOX_MARGIN_M` on each side, z not below the floor (0).
- **shoulder / elbow / wrist links** (5-7 axes, the posture and the 7-axis swivel): the child
  links of J2, J3, J4 (5-axis), J2, J3, J5 (6-axis), J2, J4, J6 (7-axis).
- **gripper** (only when named): closed = the finger's limit nearer 0, open = the other, speed
  and force the URDF velocity and effort (none: :data:`DEFAULT_GRIPPER_SPEED`,
  :data:`DEFAULT_GRIPPER_FORCE_N`); joints that mimic the axis are fingers too.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np

from act_interface.robot.kinds import AXES_OF_KIND, kind_of
from act_interface.robot.urdf import MOVABLE, UrdfJoint
from act_interface.units import PRISMATIC, RAD_PER_DEG, REVOLUTE

__all__ = ['BOX_MARGIN_M', 'CONTINUOUS_SOFT_LIMIT_DEG', 'DEFAULT_CYCLE_MS',
           'DEFAULT_GRIPPER_FORCE_N', 'DEFAULT_GRIPPER_SPEED', 'DEFAULT_MIN_ACCEL_TIME_S',
           'DEFAULT_QUEUE_DEPTH', 'DEFAULT_SPEED', 'MAX_CARTESIAN_SPEED', 'SEW_JOINTS',
           'cartesian_box', 'cartesian_speeds', 'chain_kinds', 'default_effort',
           'default_home', 'is_finite_positive', 'jerk', 'kinds_of_pattern', 'reach',
           'tip_positions']

#: soft limits of a continuous joint when the YAML gives none, deg (+- one turn, as UR arms).
CONTINUOUS_SOFT_LIMIT_DEG = 360.0
#: max speed when the URDF gives no velocity: rad/s (revolute), m/s (prismatic).
DEFAULT_SPEED = {REVOLUTE: 90.0 * RAD_PER_DEG, PRISMATIC: 0.25}
DEFAULT_MIN_ACCEL_TIME_S = 0.2
#: gripper speed and force when the URDF finger joint gives no velocity / effort: m/s, N.
DEFAULT_GRIPPER_SPEED = 0.05
DEFAULT_GRIPPER_FORCE_N = 20.0
DEFAULT_CYCLE_MS = 4
DEFAULT_QUEUE_DEPTH = 16
#: caps of the default Cartesian speeds: m/s, rad/s.
MAX_CARTESIAN_SPEED = (1.0, 360.0 * RAD_PER_DEG)
BOX_MARGIN_M = 0.15
#: ACT joint numbers (1-based) whose child links are the shoulder, elbow and wrist, per count.
SEW_JOINTS = {5: (2, 3, 4), 6: (2, 3, 5), 7: (2, 4, 6)}
_SAMPLES = 4096
_SEED = 21


def chain_kinds(joints: list[UrdfJoint]) -> list[str]:
    """The ACT joint kind of each movable joint of the chain, in order."""
    return [MOVABLE[j.type] for j in joints if j.movable]


def kinds_of_pattern(kinds: list[str]) -> list[str]:
    """The robot kinds whose joint pattern is ``kinds`` (one, or none)."""
    return [k for k, axes in AXES_OF_KIND.items()
            if len(kinds) in axes and kind_of(k, len(kinds)).joint_kinds == tuple(kinds)]


def jerk(speed: float, accel_time: float) -> float:
    """The default jerk limit of a speed and its accel time (units of ``speed`` per s^2)."""
    return 4.0 * speed / accel_time ** 2


def default_home(limits: np.ndarray) -> np.ndarray:
    """0 per joint, or the middle of its ``(n, 2)`` soft limits when 0 lies outside them."""
    lo, hi = limits[:, 0], limits[:, 1]
    return np.where((lo <= 0.0) & (0.0 <= hi), 0.0, 0.5 * (lo + hi))


def _motion(joint: UrdfJoint, q: np.ndarray) -> np.ndarray:
    """``(N, 4, 4)`` transforms of a movable joint at values ``q`` (N,), SI."""
    T = np.tile(np.eye(4), (len(q), 1, 1))
    if joint.joint_kind == PRISMATIC:
        T[:, :3, 3] = np.outer(q, joint.axis)
        return T
    x, y, z = joint.axis
    K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    s, c = np.sin(q)[:, None, None], np.cos(q)[:, None, None]
    T[:, :3, :3] = np.eye(3) + s * K + (1.0 - c) * (K @ K)
    return T


def tip_positions(joints: list[UrdfJoint], q: np.ndarray) -> np.ndarray:
    """``(N, 3)`` positions of the chain's tip in its base link at joint values ``q`` (N, n)."""
    T = np.tile(np.eye(4), (len(q), 1, 1))
    k = 0
    for j in joints:
        T = T @ j.origin
        if j.movable:
            T = T @ _motion(j, q[:, k])
            k += 1
    return T[:, :3, 3]


def _samples(limits: np.ndarray) -> np.ndarray:
    n = len(limits)
    rng = np.random.default_rng(_SEED)
    lo, hi = limits[:, 0], limits[:, 1]
    random = lo + rng.random((_SAMPLES, n)) * (hi - lo)
    corners = np.array(np.meshgrid(*limits, indexing='ij')).reshape(n, -1).T
    return np.vstack([random, corners, default_home(limits)[None]])


def cartesian_box(joints: list[UrdfJoint], limits: np.ndarray) -> np.ndarray:
    """``(3, 2)`` default Cartesian box of the tip (m, base frame), see the module docstring."""
    p = tip_positions(joints, _samples(limits))
    box = np.stack([p.min(axis=0) - BOX_MARGIN_M, p.max(axis=0) + BOX_MARGIN_M], axis=1)
    box[2, 0] = max(box[2, 0], 0.0)
    if box[2, 1] <= box[2, 0]:       # a tip that cannot rise above the floor: a thin slab
        box[2, 1] = box[2, 0] + BOX_MARGIN_M
    return box


def reach(joints: list[UrdfJoint], limits: np.ndarray) -> float:
    """Largest distance of the tip from the first joint's origin over the samples, m."""
    p = tip_positions(joints, _samples(limits))
    first = next((k for k, j in enumerate(joints) if j.movable), 0)
    origin = np.eye(4)
    for j in joints[:first + 1]:
        origin = origin @ j.origin
    return float(np.linalg.norm(p - origin[:3, 3], axis=1).max())


def cartesian_speeds(joints: list[UrdfJoint], limits: np.ndarray, kinds: list[str],
                     speeds: np.ndarray) -> tuple[float, float]:
    """Default Cartesian ``(translation m/s, rotation rad/s)`` (the module docstring)."""
    arm = range(min(3, len(kinds)))
    trans = [speeds[i] if kinds[i] == PRISMATIC else 0.5 * reach(joints, limits) * speeds[i]
             for i in arm]
    wrist = [speeds[i] for i in range(3, len(kinds)) if kinds[i] == REVOLUTE]
    rot = min(wrist) if wrist else 180.0 * RAD_PER_DEG
    return min(min(trans), MAX_CARTESIAN_SPEED[0]), min(rot, MAX_CARTESIAN_SPEED[1])


def default_effort(urdf_path: str | pathlib.Path, joint_names: list[str],
                   limits: np.ndarray) -> np.ndarray:
    """Twice the largest gravity torque (force) of each arm joint over 256 seeded
    configurations within ``limits`` (Pinocchio on the URDF), at least 1 N m / N."""
    import pinocchio as pin  # only for a URDF without efforts

    model = pin.buildModelFromUrdf(str(urdf_path))
    data = model.createData()
    idx = [model.joints[model.getJointId(n)].idx_q for n in joint_names]
    vdx = [model.joints[model.getJointId(n)].idx_v for n in joint_names]
    rng = np.random.default_rng(_SEED)
    lo, hi = limits[:, 0], limits[:, 1]
    worst = np.zeros(len(joint_names))
    for _ in range(256):
        q = pin.neutral(model)
        q[idx] = lo + rng.random(len(lo)) * (hi - lo)
        tau = pin.computeGeneralizedGravity(model, data, q)
        worst = np.maximum(worst, np.abs(tau[vdx]))
    return np.maximum(2.0 * worst, 1.0)


def is_finite_positive(value: float) -> bool:
    return math.isfinite(value) and value > 0.0
