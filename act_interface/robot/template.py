"""A robot YAML with every value written out and commented, from a loaded configuration:
what ``actctl robot-config`` prints for a user to edit (README "Your own arm").

The values are those :func:`~act_interface.robot.loader.load_config` derived; each line says
where it came from, so that a person can check it against the arm's data sheet.  Loading the
text again gives the same configuration (``test_robot_config_cli``).
"""

from __future__ import annotations

import json
import math

import numpy as np

from act_interface.robot import defaults as dflt
from act_interface.robot.config import RobotConfig
from act_interface.units import DEG_PER_RAD, MM_PER_M, PRISMATIC

__all__ = ['config_yaml']


def _num(value: float) -> str:
    """A value as a person writes it: up to 4 decimals, no trailing zeros."""
    text = f'{value:.4f}'.rstrip('0').rstrip('.')
    return '0' if text in ('-0', '') else text


def _act(value: float, kind: str) -> float:
    return value * (MM_PER_M if kind == PRISMATIC else DEG_PER_RAD)


def config_yaml(cfg: RobotConfig, urdf_text: str, notes: dict[str, str] | None = None,
                packages: dict[str, str] | None = None, srdf_text: str | None = None) -> str:
    """The YAML text of ``cfg`` (ACT units), commented.

    :param urdf_text: how the ``urdf:`` line names the URDF (a path as the user gave it).
    :param notes: extra comments by key (``'home'``: how it was chosen).
    :param packages: a ``packages:`` map to write (package name -> folder).
    :param srdf_text: how the ``srdf:`` line names the SRDF (none: no such line).
    """
    notes = notes or {}
    out = [f'# {cfg.name}: robot configuration for act_interface, written by actctl '
           f'robot-config from', f'#   {cfg.urdf_source or cfg.urdf_path}',
           '# Every value below was derived from the URDF (the rule is in each comment); edit',
           '# what your arm\'s data sheet says otherwise.  Only urdf and frames.base_link /',
           '# flange_link are required: a line you delete falls back to the same rule.',
           '# Units: deg and mm (joint values, limits), per second, s, N m or N.',
           f'name: {json.dumps(cfg.name)}',
           f'kind: {cfg.kind}              # from the joint pattern of the chain',
           f'axis_num: {cfg.axis_num}',
           f'manufacturer: {json.dumps(cfg.manufacturer)}',
           f'type: {json.dumps(cfg.type_name)}',
           f'urdf: {urdf_text}']
    if packages:
        out.append('packages:                # where package:// URIs of the URDF were found')
        out += [f'  {k}: {json.dumps(v)}' for k, v in packages.items()]
    out += ['frames:',
            f'  base_link: {cfg.base_link}',
            f'  flange_link: {cfg.flange_link}        # the tip of the chain (ACT flange)']
    for key in ('shoulder_link', 'elbow_link', 'wrist_link'):
        value = getattr(cfg, key)
        if value is not None:
            out.append(f'  {key}: {value}    # posture / swivel point: '
                       f'{_sew_rule(cfg.axis_num)}')
    out += [f'cmd_cycle_ms: {cfg.cmd_cycle_ms}          # control cycle (default '
            f'{dflt.DEFAULT_CYCLE_MS} ms)',
            f'queue_depth: {cfg.queue_depth}          # motions queued at most',
            'joints:   # ACT order J1..Jn = the chain from base_link to flange_link']
    for j in cfg.joints:
        unit = 'mm' if j.kind == PRISMATIC else 'deg'
        # rounded inwards: written limits stay inside the URDF's
        lo = math.ceil(_act(j.soft_lower, j.kind) * 1e4) / 1e4
        hi = math.floor(_act(j.soft_upper, j.kind) * 1e4) / 1e4
        if math.isinf(j.hard_lower):
            where = (f'continuous joint: no URDF limit, default +-'
                     f'{_num(dflt.CONTINUOUS_SOFT_LIMIT_DEG)} deg: SET YOUR ARM\'S RANGE')
        elif j.soft_lower == j.hard_lower and j.soft_upper == j.hard_upper:
            where = 'limits: the URDF\'s'
        else:
            where = 'limits inside the URDF\'s'
        out.append(f'  - {{name: {j.name}, kind: {j.kind}, unit: {unit}, '
                   f'soft_limits: [{_num(lo)}, {_num(hi)}], '
                   f'max_speed: {_num(_act(j.max_speed, j.kind))}, '
                   f'min_accel_time: {_num(j.min_accel_time)}, '
                   f'max_jerk: {_num(_act(j.max_jerk, j.kind))}, '
                   f'max_effort: {_num(j.max_effort)}}}   # {where}')
    out.append('  # max_speed and max_effort: the URDF velocity and effort; min_accel_time '
               f'{_num(dflt.DEFAULT_MIN_ACCEL_TIME_S)} s')
    out.append('  # (max accel = max_speed / min_accel_time); max_jerk = 4 max_speed / '
               'min_accel_time^2')
    home = ', '.join(_num(_act(v, j.kind)) for v, j in zip(cfg.home, cfg.joints))
    out.append(f'home: [{home}]   # {notes.get("home", "0, or mid-range where 0 is outside")}')
    (tx, rot), (jt, jr) = cfg.max_speed_cartesian, cfg.max_jerk_cartesian
    box = np.asarray(cfg.cart_soft_limits) * MM_PER_M
    out += ['cartesian:',
            f'  max_speed: {{translation_mm_s: {_num(tx * MM_PER_M)}, rotation_deg_s: '
            f'{_num(rot * DEG_PER_RAD)}}}   # 0.5 x reach x slowest of J1-J3 (at most 1000), '
            'slowest wrist joint',
            f'  min_accel_time: {_num(cfg.min_accel_time_cartesian)}',
            f'  max_jerk: {{translation_mm_s3: {_num(jt * MM_PER_M)}, rotation_deg_s3: '
            f'{_num(jr * DEG_PER_RAD)}}}',
            '  soft_limits: {' + ', '.join(f'{a}: [{box[k, 0]:.0f}, {box[k, 1]:.0f}]'
                                           for k, a in enumerate('xyz'))
            + f'}}   # reach of the flange + {_num(dflt.BOX_MARGIN_M * MM_PER_M)} mm, z >= 0 '
              '(floor)']
    g = cfg.gripper
    if g is None:
        out.append('# gripper: none (actctl robot-config --gripper JOINT names its finger joints)')
    else:
        out += ['gripper:',
                f'  joints: [{", ".join(g.joints)}]   # the axis first; joints that mimic it '
                'follow it',
                f'  closed_mm: {_num(g.closed * MM_PER_M)}   # the finger limit nearer 0',
                f'  open_mm: {_num(g.open * MM_PER_M)}',
                f'  max_speed_mm_s: {_num(g.max_speed * MM_PER_M)}   # URDF velocity',
                f'  max_force_n: {_num(g.max_force)}   # URDF effort']
    if srdf_text:
        out.append(f'srdf: {srdf_text}   # its {len(cfg.disabled_collisions)} '
                   '<disable_collisions> pairs are not checked')
    return '\n'.join(out) + '\n'


def _sew_rule(n: int) -> str:
    joints = dflt.SEW_JOINTS.get(n, ())
    return 'child links of ' + ', '.join(f'J{k}' for k in joints)
