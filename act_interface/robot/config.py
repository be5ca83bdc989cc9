"""Robot configurations: the frozen dataclasses a loaded ``config/<name>.yaml`` becomes (SI).

:func:`~act_interface.robot.loader.load_config` validates a YAML file and its URDF and builds
a :class:`RobotConfig`; the per-kind rules are in :mod:`act_interface.robot.kinds`.
"""

from __future__ import annotations

import dataclasses
import pathlib
from dataclasses import dataclass

import numpy as np

__all__ = ['CONFIG_DIR', 'CONFIG_NAMES', 'GripperSpec', 'JointSpec', 'RobotConfig',
           'available_configs']

CONFIG_NAMES = ('cartesian_1axis', 'cartesian_2axis', 'cartesian_3axis', 'scara_4axis',
                'articulated_5axis', 'articulated_6axis', 'articulated_7axis')


def _find_config_dir() -> pathlib.Path:
    src = pathlib.Path(__file__).resolve().parents[2] / 'config'   # the source tree's
    if src.is_dir():
        return src
    try:  # installed package: <share>/act_interface/config
        from ament_index_python.packages import get_package_share_directory
        return pathlib.Path(get_package_share_directory('act_interface')) / 'config'
    except Exception:  # noqa: BLE001 - no ament index: keep the source path for the message
        return src


CONFIG_DIR: pathlib.Path = _find_config_dir()


@dataclass(frozen=True)
class JointSpec:
    """One arm axis, SI units (rad or m)."""

    name: str
    kind: str
    soft_lower: float
    soft_upper: float
    hard_lower: float
    hard_upper: float
    max_speed: float
    min_accel_time: float
    max_jerk: float
    max_effort: float

    @property
    def max_accel(self) -> float:
        """Largest acceleration, ``max_speed / min_accel_time`` (rad/s^2 or m/s^2)."""
        return self.max_speed / self.min_accel_time


@dataclass(frozen=True)
class GripperSpec:
    """A 1-axis gripper: ``joints[0]`` is the axis, the others mirror it (same value)."""

    joints: tuple[str, ...]
    closed: float
    open: float
    max_speed: float
    max_force: float

    def position(self, ratio_pct: float) -> float:
        """Joint position (m) of an opening ratio (0 % closed .. 100 % open)."""
        return self.closed + (self.open - self.closed) * float(ratio_pct) / 100.0

    def ratio(self, position_m: float) -> float:
        """Opening ratio (%) of a joint position (m); not clamped."""
        return 100.0 * (float(position_m) - self.closed) / (self.open - self.closed)


@dataclass(frozen=True, eq=False)
class RobotConfig:
    """A validated robot configuration, SI units.  See docs/ARCHITECTURE.md."""

    name: str
    kind: str
    axis_num: int
    joints: tuple[JointSpec, ...]
    gripper: GripperSpec | None
    urdf_path: pathlib.Path
    base_link: str
    flange_link: str
    shoulder_link: str | None
    elbow_link: str | None
    wrist_link: str | None
    home: np.ndarray
    cmd_cycle_ms: int
    queue_depth: int
    manufacturer: str
    type_name: str
    max_speed_cartesian: tuple[float, float]
    min_accel_time_cartesian: float
    max_jerk_cartesian: tuple[float, float]
    cart_soft_limits: np.ndarray
    source: str
    #: the user's URDF (``urdf_path`` is the file the engines load: this one, or its
    #: normalised copy with meshes resolved and the tree cut at the base link)
    urdf_source: pathlib.Path | None = None
    #: pose of the base link in the user's URDF root at zero joint values (4x4)
    base_in_root: np.ndarray = dataclasses.field(default_factory=lambda: np.eye(4))
    #: self-collision pairs never checked (``(link, link)``, from the YAML's ``srdf``)
    disabled_collisions: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        for a in (self.home, self.cart_soft_limits, self.base_in_root):
            a.setflags(write=False)  # shared by every user of the config: read-only

    @property
    def joint_names(self) -> list[str]:
        return [j.name for j in self.joints]

    @property
    def joint_kinds(self) -> list[str]:
        return [j.kind for j in self.joints]

    @property
    def joint_soft_limits(self) -> np.ndarray:
        """(n, 2) default joint soft limits [lower, upper], SI (the YAML's
        ``joints[i].soft_limits``; the Cartesian box is :attr:`cart_soft_limits`)."""
        return np.array([[j.soft_lower, j.soft_upper] for j in self.joints])

    @property
    def hard_limits(self) -> np.ndarray:
        return np.array([[j.hard_lower, j.hard_upper] for j in self.joints])

    @property
    def max_speeds(self) -> np.ndarray:
        return np.array([j.max_speed for j in self.joints])

    @property
    def min_accel_times(self) -> np.ndarray:
        return np.array([j.min_accel_time for j in self.joints])

    @property
    def max_accels(self) -> np.ndarray:
        return np.array([j.max_accel for j in self.joints])

    @property
    def max_jerks(self) -> np.ndarray:
        return np.array([j.max_jerk for j in self.joints])

    @property
    def max_efforts(self) -> np.ndarray:
        return np.array([j.max_effort for j in self.joints])

    @property
    def min_accel_time(self) -> float:
        """The joint minimum accel time the ACT reports (one value): the largest of the axes."""
        return float(max(j.min_accel_time for j in self.joints))

    @property
    def cmd_cycle_s(self) -> float:
        """The command cycle in seconds (use this, not ``cmd_cycle_ms`` by hand)."""
        return self.cmd_cycle_ms / 1000.0

    @property
    def is_gripper(self) -> bool:
        return self.gripper is not None


def available_configs() -> list[str]:
    """The seven robot names, in order (1-axis Cartesian .. 7-axis articulated)."""
    return list(CONFIG_NAMES)
