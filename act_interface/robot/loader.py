"""Load a robot configuration: one YAML file per robot (``config/<name>.yaml``) plus its URDF.

The YAML holds what the ACT interface needs, in ACT units (deg, mm) so that a person can read
it; :func:`load_config` validates everything, converts to SI and returns a frozen
:class:`~act_interface.robot.config.RobotConfig`.  Every problem raises
:class:`~act_interface.errors.ConfigError` naming the key (``joints[2].soft_limits``) and the
offending value.  The steps run in the order of the file: top level, URDF, frames, cycle,
joints, home, Cartesian limits, gripper.

Hard limits come from the URDF (``<limit lower upper>``); the YAML's soft limits must lie
inside them.
"""

from __future__ import annotations

import math
import pathlib
import xml.etree.ElementTree as ET
from numbers import Real

import numpy as np
import yaml

from act_interface.errors import ConfigError
from act_interface.robot.config import (
    CONFIG_DIR,
    CONFIG_NAMES,
    GripperSpec,
    JointSpec,
    RobotConfig,
)
from act_interface.robot.kinds import AXES_OF_KIND, KINDS, kind_of
from act_interface.units import M_PER_MM, PRISMATIC, RAD_PER_DEG, REVOLUTE

__all__ = ['load_config']


class _Reader:
    """Typed access to a YAML mapping; every failure names the dotted key and the value."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, key: str, value, reason: str):
        raise ConfigError(self.source, key, value, reason)

    def mapping(self, data, key: str, required: tuple[str, ...], optional: tuple[str, ...] = ()):
        if not isinstance(data, dict):
            self.fail(key, data, 'must be a mapping')
        for k in required:
            if k not in data:
                self.fail(f'{key}.{k}' if key else k, None,
                          'missing key; required keys here: ' + ', '.join(required))
        allowed = set(required) | set(optional)
        for k in data:
            if k not in allowed:
                self.fail(f'{key}.{k}' if key else str(k), data[k],
                          'unknown key; valid keys here: ' + ', '.join(sorted(allowed)))
        return data

    def number(self, value, key: str, positive: bool = False, nonneg: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, Real):
            self.fail(key, value, 'must be a number')
        v = float(value)
        if not math.isfinite(v):
            self.fail(key, value, 'must be finite')
        if positive and v <= 0:
            self.fail(key, value, 'must be > 0')
        if nonneg and v < 0:
            self.fail(key, value, 'must be >= 0')
        return v

    def integer(self, value, key: str, minimum: int = 1) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(key, value, 'must be an integer')
        if value < minimum:
            self.fail(key, value, f'must be >= {minimum}')
        return int(value)

    def string(self, value, key: str, allow_none: bool = False) -> str | None:
        if value is None and allow_none:
            return None
        if not isinstance(value, str) or not value:
            self.fail(key, value, 'must be a non-empty string' + (' or null' if allow_none else ''))
        return value

    def pair(self, value, key: str) -> tuple[float, float]:
        if not isinstance(value, (list, tuple)) or len(value) != 2:
            self.fail(key, value, 'must be a list [lower, upper]')
        lo = self.number(value[0], f'{key}[0]')
        hi = self.number(value[1], f'{key}[1]')
        if lo >= hi:
            self.fail(key, value, f'lower {lo:g} must be below upper {hi:g}')
        return lo, hi


def _urdf_info(path: pathlib.Path, r: _Reader):
    """Joints (type, lower, upper) and link names of a URDF."""
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        r.fail('urdf', str(path), f'cannot read the URDF: {exc}')
    links = {e.get('name') for e in root.findall('link')}
    joints = {}
    for e in root.findall('joint'):
        lim = e.find('limit')
        lo = float(lim.get('lower', 'nan')) if lim is not None else math.nan
        hi = float(lim.get('upper', 'nan')) if lim is not None else math.nan
        joints[e.get('name')] = (e.get('type'), lo, hi)
    return joints, links


_TOP_REQUIRED = ('name', 'kind', 'axis_num', 'manufacturer', 'type', 'urdf', 'frames',
                 'cmd_cycle_ms', 'queue_depth', 'joints', 'home', 'cartesian')
_TOP_OPTIONAL = ('gripper',)
_JOINT_KEYS = ('name', 'kind', 'unit', 'soft_limits', 'max_speed', 'min_accel_time', 'max_jerk',
               'max_effort')
_FRAME_KEYS = ('base_link', 'flange_link', 'shoulder_link', 'elbow_link', 'wrist_link')
_CART_KEYS = ('max_speed', 'min_accel_time', 'max_jerk', 'soft_limits')
_GRIP_KEYS = ('joints', 'closed_mm', 'open_mm', 'max_speed_mm_s', 'max_force_n')
_UNIT_OF_KIND = {REVOLUTE: 'deg', PRISMATIC: 'mm'}
#: SI per YAML unit of a joint kind (rad per deg, m per mm)
_SI_PER_UNIT = {REVOLUTE: RAD_PER_DEG, PRISMATIC: M_PER_MM}


def _resolve(name_or_path: str) -> pathlib.Path:
    p = pathlib.Path(name_or_path)
    if p.suffix in ('.yaml', '.yml') or p.is_file():
        return p.resolve()
    if name_or_path not in CONFIG_NAMES and not (CONFIG_DIR / f'{name_or_path}.yaml').is_file():
        raise ConfigError(name_or_path, 'name', name_or_path,
                          'no such robot config; available: ' + ', '.join(CONFIG_NAMES))
    return (CONFIG_DIR / f'{name_or_path}.yaml').resolve()


def _read_yaml(path: pathlib.Path, src: str):
    try:
        text = path.read_text()
    except OSError as exc:
        raise ConfigError(src, '(file)', src, f'cannot read: {exc}') from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(src, '(file)', src, f'invalid YAML: {exc}') from None


def _robot_kind(data, r: _Reader) -> tuple[str, int]:
    kind = r.string(data['kind'], 'kind')
    if kind not in KINDS:
        r.fail('kind', kind, 'must be one of ' + ', '.join(KINDS))
    axis_num = r.integer(data['axis_num'], 'axis_num')
    if axis_num not in AXES_OF_KIND[kind]:
        r.fail('axis_num', axis_num, f'a {kind} robot has '
               + ' or '.join(str(a) for a in AXES_OF_KIND[kind]) + ' axes')
    return kind, axis_num


def _urdf(data, path: pathlib.Path, r: _Reader):
    urdf_rel = r.string(data['urdf'], 'urdf')
    urdf_path = (path.parent / urdf_rel).resolve()
    if not urdf_path.is_file():
        r.fail('urdf', urdf_rel, f'URDF file not found at {urdf_path}')
    return (urdf_path, *_urdf_info(urdf_path, r))


def _frames(data, spec, urdf_links, r: _Reader) -> dict:
    frames = r.mapping(data['frames'], 'frames', _FRAME_KEYS[:2], _FRAME_KEYS[2:])
    fr = {}
    for k in _FRAME_KEYS:
        v = r.string(frames.get(k), f'frames.{k}', allow_none=k not in _FRAME_KEYS[:2])
        if v is not None and v not in urdf_links:
            r.fail(f'frames.{k}', v,
                   'no such link in the URDF; links: ' + ', '.join(sorted(urdf_links)))
        fr[k] = v
    if spec.swivel and None in (fr['shoulder_link'], fr['elbow_link'], fr['wrist_link']):
        r.fail('frames', frames, 'a 7-axis arm needs shoulder_link, elbow_link and wrist_link '
               '(for the elbow swivel angle)')
    return fr


def _joint(jd, i: int, spec, urdf_joints, r: _Reader) -> JointSpec:
    key = f'joints[{i}]'
    r.mapping(jd, key, _JOINT_KEYS)
    jname = r.string(jd['name'], f'{key}.name')
    jkind = r.string(jd['kind'], f'{key}.kind')
    if jkind not in (REVOLUTE, PRISMATIC):
        r.fail(f'{key}.kind', jkind, f'must be {REVOLUTE} or {PRISMATIC}')
    if jkind != spec.joint_kinds[i]:
        r.fail(f'{key}.kind', jkind, spec.joint_kinds_rule)
    unit = jd['unit']
    if unit != _UNIT_OF_KIND[jkind]:
        r.fail(f'{key}.unit', unit, f'a {jkind} joint is given in {_UNIT_OF_KIND[jkind]}')
    if jname not in urdf_joints:
        r.fail(f'{key}.name', jname, 'no such joint in the URDF; joints: '
               + ', '.join(urdf_joints))
    utype, hlo, hhi = urdf_joints[jname]
    if utype != jkind:
        r.fail(f'{key}.kind', jkind, f'the URDF joint {jname} is {utype}')
    scale = _SI_PER_UNIT[jkind]
    lo, hi = r.pair(jd['soft_limits'], f'{key}.soft_limits')
    lo, hi = lo * scale, hi * scale
    if lo < hlo - 1e-12 or hi > hhi + 1e-12:
        r.fail(f'{key}.soft_limits', jd['soft_limits'],
               f'must lie inside the URDF limits {hlo / scale:.6g} .. {hhi / scale:.6g} {unit}')
    return JointSpec(
        name=jname, kind=jkind, soft_lower=lo, soft_upper=hi, hard_lower=hlo, hard_upper=hhi,
        max_speed=r.number(jd['max_speed'], f'{key}.max_speed', positive=True) * scale,
        min_accel_time=r.number(jd['min_accel_time'], f'{key}.min_accel_time', positive=True),
        max_jerk=r.number(jd['max_jerk'], f'{key}.max_jerk', positive=True) * scale,
        max_effort=r.number(jd['max_effort'], f'{key}.max_effort', positive=True))


def _joints(data, spec, urdf_joints, r: _Reader) -> list[JointSpec]:
    jl = data['joints']
    if not isinstance(jl, list):
        r.fail('joints', jl, 'must be a list of joint mappings')
    if len(jl) != spec.axis_num:
        r.fail('joints', f'{len(jl)} joints',
               f'axis_num is {spec.axis_num}: need that many joints')
    joints = [_joint(jd, i, spec, urdf_joints, r) for i, jd in enumerate(jl)]
    names = [j.name for j in joints]
    if len(set(names)) != len(names):
        r.fail('joints', names, 'joint names must be distinct')
    return joints


def _home(data, joints: list[JointSpec], r: _Reader) -> np.ndarray:
    home_raw = data['home']
    if not isinstance(home_raw, list) or len(home_raw) != len(joints):
        r.fail('home', home_raw, f'must be a list of {len(joints)} joint values')
    home = np.array([r.number(v, f'home[{i}]') * _SI_PER_UNIT[j.kind]
                     for i, (v, j) in enumerate(zip(home_raw, joints))])
    for i, (jv, j) in enumerate(zip(home, joints)):
        if not j.soft_lower <= jv <= j.soft_upper:
            r.fail(f'home[{i}]', home_raw[i], f'outside the soft limits of {j.name}')
    return home


def _cartesian(data, r: _Reader) -> dict:
    """The Cartesian speed, jerk, accel time and soft-limit box (SI), as RobotConfig fields."""
    cart = r.mapping(data['cartesian'], 'cartesian', _CART_KEYS)
    ms = r.mapping(cart['max_speed'], 'cartesian.max_speed',
                   ('translation_mm_s', 'rotation_deg_s'))
    mj = r.mapping(cart['max_jerk'], 'cartesian.max_jerk',
                   ('translation_mm_s3', 'rotation_deg_s3'))
    max_speed = (r.number(ms['translation_mm_s'], 'cartesian.max_speed.translation_mm_s',
                          positive=True) * M_PER_MM,
                 r.number(ms['rotation_deg_s'], 'cartesian.max_speed.rotation_deg_s',
                          positive=True) * RAD_PER_DEG)
    max_jerk = (r.number(mj['translation_mm_s3'], 'cartesian.max_jerk.translation_mm_s3',
                         positive=True) * M_PER_MM,
                r.number(mj['rotation_deg_s3'], 'cartesian.max_jerk.rotation_deg_s3',
                         positive=True) * RAD_PER_DEG)
    min_acc = r.number(cart['min_accel_time'], 'cartesian.min_accel_time', positive=True)
    sl = r.mapping(cart['soft_limits'], 'cartesian.soft_limits', ('x', 'y', 'z'))
    box = np.array([r.pair(sl[a], f'cartesian.soft_limits.{a}') for a in 'xyz']) * M_PER_MM
    return dict(max_speed_cartesian=max_speed, min_accel_time_cartesian=min_acc,
                max_jerk_cartesian=max_jerk, cartesian_soft_limits=box)


def _gripper(data, arm_names: list[str], urdf_joints, r: _Reader) -> GripperSpec | None:
    if data.get('gripper') is None:
        return None
    g = r.mapping(data['gripper'], 'gripper', _GRIP_KEYS)
    gj = g['joints']
    if not isinstance(gj, list) or not gj:
        r.fail('gripper.joints', gj, 'must be a non-empty list of URDF joint names')
    for i, n in enumerate(gj):
        r.string(n, f'gripper.joints[{i}]')
        if n not in urdf_joints:
            r.fail(f'gripper.joints[{i}]', n, 'no such joint in the URDF')
        if urdf_joints[n][0] != PRISMATIC:
            r.fail(f'gripper.joints[{i}]', n, 'a gripper finger joint must be prismatic')
        if n in arm_names:
            r.fail(f'gripper.joints[{i}]', n, 'is an arm joint')
    closed = r.number(g['closed_mm'], 'gripper.closed_mm') * M_PER_MM
    opened = r.number(g['open_mm'], 'gripper.open_mm') * M_PER_MM
    if closed == opened:
        r.fail('gripper.open_mm', g['open_mm'], 'must differ from closed_mm')
    _, hlo, hhi = urdf_joints[gj[0]]
    for k, v in (('closed_mm', closed), ('open_mm', opened)):
        if not hlo - 1e-12 <= v <= hhi + 1e-12:
            r.fail(f'gripper.{k}', g[k], f'outside the URDF limits of {gj[0]} '
                   f'{hlo / M_PER_MM:.6g} .. {hhi / M_PER_MM:.6g} mm')
    return GripperSpec(
        joints=tuple(gj), closed=closed, open=opened,
        max_speed=r.number(g['max_speed_mm_s'], 'gripper.max_speed_mm_s',
                           positive=True) * M_PER_MM,
        max_force=r.number(g['max_force_n'], 'gripper.max_force_n', positive=True))


def load_config(name_or_path: str) -> RobotConfig:
    """Load and validate a robot configuration.

    :param name_or_path: one of :func:`~act_interface.robot.config.available_configs` or a
        path to a YAML file.
    :raises ConfigError: naming the bad key and value.
    """
    path = _resolve(str(name_or_path))
    src = str(path)
    r = _Reader(src)
    data = _read_yaml(path, src)
    r.mapping(data, '', _TOP_REQUIRED, _TOP_OPTIONAL)
    name = r.string(data['name'], 'name')
    kind, axis_num = _robot_kind(data, r)
    manufacturer = r.string(data['manufacturer'], 'manufacturer')
    type_name = r.string(data['type'], 'type')
    urdf_path, urdf_joints, urdf_links = _urdf(data, path, r)
    spec = kind_of(kind, axis_num)
    fr = _frames(data, spec, urdf_links, r)
    cmd_cycle_ms = r.integer(data['cmd_cycle_ms'], 'cmd_cycle_ms')
    queue_depth = r.integer(data['queue_depth'], 'queue_depth')
    joints = _joints(data, spec, urdf_joints, r)
    home = _home(data, joints, r)
    cartesian = _cartesian(data, r)
    gripper = _gripper(data, [j.name for j in joints], urdf_joints, r)
    return RobotConfig(
        name=name, kind=kind, axis_num=axis_num, joints=tuple(joints), gripper=gripper,
        urdf_path=urdf_path, base_link=fr['base_link'], flange_link=fr['flange_link'],
        shoulder_link=fr['shoulder_link'], elbow_link=fr['elbow_link'], wrist_link=fr['wrist_link'],
        home=home, cmd_cycle_ms=cmd_cycle_ms, queue_depth=queue_depth, manufacturer=manufacturer,
        type_name=type_name, source=src, **cartesian)
