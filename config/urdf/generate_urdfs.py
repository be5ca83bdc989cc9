"""Write the seven robot URDFs of act_interface (run: ``python config/urdf/generate_urdfs.py``).

The URDFs are generated so that every link gets a mass and an inertia consistent with its
collision shape, and so that the geometry used by the analytic IK
(``act_interface/kinematics/analytic.py``) is written in one place per robot.  All shapes are
primitives (boxes, cylinders): no meshes, nothing outside the repo.  Dimensions follow real
robots of each class (see the YAML files).

Conventions (see docs/kinematics.md):
- ``base_link`` frame on the floor plane z = 0; collision shapes of the base start 2 mm above
  the floor so that the base does not touch the floor plane of the simulation.
- A ``flange_plate`` link (fixed joint ``flange_mount``) at the tool mount: the mounting plate,
  whose frame is the ACT flange frame, Z pointing out of the flange (``frames.flange_link`` of
  the YAMLs).  The REP 199 frames ``flange`` (X out) and ``tool0`` (Z out, = this frame) are not
  in these files: the node adds them to the description it publishes
  (``act_interface/frames/description.py``), as it adds them to any URDF that lacks them.
- A 1-axis parallel gripper hangs below the flange plate: ``gripper_body`` (fixed) and two prismatic
  fingers, ``gripper_finger_joint`` (the axis) and ``gripper_finger_mirror_joint`` (driven to the
  same value by the simulation; no ``<mimic>``, which PyBullet ignores).
- Gaps of 1-20 mm between the collision shapes of neighbouring links at the home poses.
"""

from __future__ import annotations

import math
import pathlib

HERE = pathlib.Path(__file__).resolve().parent
PI = math.pi
FLANGE_LINK = 'flange_plate'   # not 'flange': REP 199's flange has X out, this link Z


def _f(x: float) -> str:
    return repr(float(x)) if x != 0 else '0'


def _v(v) -> str:
    return ' '.join(_f(x) for x in v)


class Urdf:
    def __init__(self, name: str):
        self.name = name
        self.parts: list[str] = []

    # -- inertia of primitives (about their centre, in the shape frame) -------------------
    @staticmethod
    def _box_inertia(m, sx, sy, sz):
        return (m * (sy * sy + sz * sz) / 12, m * (sx * sx + sz * sz) / 12,
                m * (sx * sx + sy * sy) / 12)

    @staticmethod
    def _cyl_inertia(m, r, h):
        i = m * (3 * r * r + h * h) / 12
        return (i, i, m * r * r / 2)

    def link(self, name: str, mass: float, shapes: list[tuple], inertial_of: int = 0):
        """A link with visual = collision ``shapes``; the inertia is that of shape ``inertial_of``.

        :param shapes: tuples ``('box', (sx, sy, sz), xyz, rpy)`` or
            ``('cyl', (r, h), xyz, rpy)`` (cylinder along its local z).
        """
        kind, dims, xyz, rpy = shapes[inertial_of]
        if kind == 'box':
            ixx, iyy, izz = self._box_inertia(mass, *dims)
        else:
            ixx, iyy, izz = self._cyl_inertia(mass, *dims)
        # The principal axes of the shape are rotated by rpy; keep them with the inertial origin.
        out = [f'  <link name="{name}">',
               '    <inertial>',
               f'      <origin xyz="{_v(xyz)}" rpy="{_v(rpy)}"/>',
               f'      <mass value="{_f(mass)}"/>',
               f'      <inertia ixx="{ixx:.8g}" ixy="0" ixz="0" iyy="{iyy:.8g}" iyz="0" '
               f'izz="{izz:.8g}"/>',
               '    </inertial>']
        for kind, dims, xyz, rpy in shapes:
            if kind == 'box':
                geom = f'<box size="{_v(dims)}"/>'
            else:
                geom = f'<cylinder radius="{_f(dims[0])}" length="{_f(dims[1])}"/>'
            for tag in ('visual', 'collision'):
                out += [f'    <{tag}>',
                        f'      <origin xyz="{_v(xyz)}" rpy="{_v(rpy)}"/>',
                        f'      <geometry>{geom}</geometry>']
                if tag == 'visual':
                    out.append('      <material name="grey"/>')
                out.append(f'    </{tag}>')
        out.append('  </link>')
        self.parts.append('\n'.join(out))

    def joint(self, name, kind, parent, child, xyz=(0, 0, 0), rpy=(0, 0, 0), axis=None,
              lower=None, upper=None, effort=None, velocity=None):
        out = [f'  <joint name="{name}" type="{kind}">',
               f'    <parent link="{parent}"/>',
               f'    <child link="{child}"/>',
               f'    <origin xyz="{_v(xyz)}" rpy="{_v(rpy)}"/>']
        if kind != 'fixed':
            out.append(f'    <axis xyz="{_v(axis)}"/>')
            out.append(f'    <limit lower="{_f(lower)}" upper="{_f(upper)}" '
                       f'effort="{_f(effort)}" velocity="{_f(velocity)}"/>')
            out.append('    <dynamics damping="0.0" friction="0.0"/>')
        out.append('  </joint>')
        self.parts.append('\n'.join(out))

    def gripper(self, parent=FLANGE_LINK):
        """Flange plate already exists as ``parent``; add the gripper body and two fingers."""
        self.joint('gripper_mount', 'fixed', parent, 'gripper_body', xyz=(0, 0, 0.012))
        self.link('gripper_body', 0.3, [('box', (0.08, 0.03, 0.04), (0, 0, 0.02), (0, 0, 0))])
        for side, sgn in (('', 1.0), ('_mirror', -1.0)):
            link = f'gripper_finger{side}'
            self.joint(f'gripper_finger{side}_joint', 'prismatic', 'gripper_body', link,
                       xyz=(0, sgn * 0.001, 0.042), axis=(0, sgn, 0), lower=0.0, upper=0.02,
                       effort=40.0, velocity=0.05)
            # 2 mm below the body; inner faces 2 mm apart when closed (joint value 0).
            self.link(link, 0.05, [('box', (0.02, 0.01, 0.05), (0, sgn * 0.005, 0.027),
                                    (0, 0, 0))])

    def flange(self, parent, xyz, rpy):
        self.joint('flange_mount', 'fixed', parent, FLANGE_LINK, xyz=xyz, rpy=rpy)
        # Disc in the flange frame, on the outward (+z) side.
        self.link(FLANGE_LINK, 0.05, [('cyl', (0.03, 0.008), (0, 0, 0.004), (0, 0, 0))])

    def write(self, comment: str):
        text = ['<?xml version="1.0"?>',
                f'<!-- {comment} -->',
                '<!-- Generated by config/urdf/generate_urdfs.py; '
                'edit that file, not this one. -->',
                f'<robot name="{self.name}">',
                '  <material name="grey"><color rgba="0.7 0.7 0.72 1"/></material>',
                *self.parts, '</robot>', '']
        (HERE / f'{self.name}.urdf').write_text('\n'.join(text))


D = PI / 180.0
MARGIN_R = 2 * D      # hard (URDF) limits are the catalogue range plus this margin
MARGIN_P = 0.002


def rev(lo_deg, hi_deg):
    return lo_deg * D - MARGIN_R, hi_deg * D + MARGIN_R


def pri(lo_m, hi_m):
    return lo_m - MARGIN_P, hi_m + MARGIN_P


def cartesian_1axis():
    u = Urdf('cartesian_1axis')
    u.link('base_link', 15.0, [
        ('box', (1.1, 0.1, 0.06), (0.4, 0, 0.58), (0, 0, 0)),          # rail beam
        ('box', (0.06, 0.1, 0.548), (-0.12, 0, 0.276), (0, 0, 0)),      # posts
        ('box', (0.06, 0.1, 0.548), (0.92, 0, 0.276), (0, 0, 0))])
    u.joint('J1', 'prismatic', 'base_link', 'carriage', xyz=(0, 0, 0.5), axis=(1, 0, 0),
            lower=pri(0, 0.8)[0], upper=pri(0, 0.8)[1], effort=200, velocity=1.0)
    u.link('carriage', 1.5, [('box', (0.12, 0.1, 0.06), (0, 0, 0), (0, 0, 0))])
    u.flange('carriage', (0, 0, -0.035), (PI, 0, 0))
    u.gripper()
    u.write('1-axis Cartesian robot (linear slider), class of the IAI RCS3-SA8C / Yamaha GX')
    return u


def _xy_gantry(u, z_beam, x_off):
    """Common X beam (on two posts) + X carriage with a cantilever Y beam + Y carriage."""
    zt = z_beam + 0.03
    u.link('base_link', 25.0, [
        ('box', (1.05, 0.1, 0.06), (0.3 + x_off / 2, -0.1, z_beam), (0, 0, 0)),
        ('box', (0.08, 0.08, zt - 0.002), (x_off - 0.16, -0.1, (zt + 0.002) / 2), (0, 0, 0)),
        ('box', (0.08, 0.08, zt - 0.002), (0.76, -0.1, (zt + 0.002) / 2), (0, 0, 0))])
    lo, hi = pri(0, 0.6)
    u.joint('J1', 'prismatic', 'base_link', 'x_carriage', xyz=(x_off, -0.1, z_beam - 0.07),
            axis=(1, 0, 0), lower=lo, upper=hi, effort=200, velocity=1.0)
    u.link('x_carriage', 3.0, [('box', (0.14, 0.12, 0.05), (0, 0, 0), (0, 0, 0)),
                               ('box', (0.1, 0.6, 0.05), (0, 0.25, -0.06), (0, 0, 0))],
           inertial_of=1)
    lo, hi = pri(0, 0.4)
    u.joint('J2', 'prismatic', 'x_carriage', 'y_carriage', xyz=(0, 0.1, -0.12),
            axis=(0, 1, 0), lower=lo, upper=hi, effort=200, velocity=1.0)
    u.link('y_carriage', 1.2, [('box', (0.1, 0.1, 0.05), (0, 0, 0), (0, 0, 0))])


def cartesian_2axis():
    u = Urdf('cartesian_2axis')
    _xy_gantry(u, z_beam=0.63, x_off=0.0)
    u.flange('y_carriage', (0, 0, -0.03), (PI, 0, 0))
    u.gripper()
    u.write('2-axis Cartesian robot (XY table), class of the Yamaha XY-X / IAI ICSA2')
    return u


def cartesian_3axis():
    u = Urdf('cartesian_3axis')
    _xy_gantry(u, z_beam=0.89, x_off=-0.09)
    lo, hi = pri(0, 0.25)
    u.joint('J3', 'prismatic', 'y_carriage', 'z_slider', xyz=(0.09, 0, -0.55), axis=(0, 0, 1),
            lower=lo, upper=hi, effort=150, velocity=0.8)
    u.link('z_slider', 1.5, [('box', (0.05, 0.05, 0.35), (0, 0, 0.185), (0, 0, 0))])
    u.flange('z_slider', (0, 0, 0), (PI, 0, 0))
    u.gripper()
    u.write('3-axis Cartesian robot (XYZ gantry), class of the Yamaha XYZ-X / IAI ICSA3')
    return u


SCARA = dict(a1=0.35, a2=0.25, z_flange=0.335)


def scara_4axis():
    u = Urdf('scara_4axis')
    u.link('base_link', 20.0, [('cyl', (0.1, 0.398), (0, 0, 0.201), (0, 0, 0))])
    lo, hi = rev(-130, 130)
    u.joint('J1', 'revolute', 'base_link', 'link1', xyz=(0, 0, 0.42), axis=(0, 0, 1),
            lower=lo, upper=hi, effort=100, velocity=5.3)
    u.link('link1', 6.0, [('box', (0.45, 0.1, 0.05), (0.175, 0, 0.025), (0, 0, 0))])
    lo, hi = rev(-145, 145)
    u.joint('J2', 'revolute', 'link1', 'link2', xyz=(SCARA['a1'], 0, 0.06), axis=(0, 0, 1),
            lower=lo, upper=hi, effort=50, velocity=7.9)
    u.link('link2', 3.5, [('box', (0.35, 0.08, 0.05), (0.125, 0, 0.025), (0, 0, 0))])
    lo, hi = pri(-0.2, 0.0)
    # J3 frame on the spline shaft: abs z = 0.35 + q3 (tool moves down for q3 < 0, as Epson).
    u.joint('J3', 'prismatic', 'link2', 'shaft', xyz=(SCARA['a2'], 0, -0.13), axis=(0, 0, 1),
            lower=lo, upper=hi, effort=150, velocity=1.2)
    u.link('shaft', 0.8, [('cyl', (0.012, 0.3), (0, 0, 0.15), (0, 0, 0))])
    lo, hi = rev(-360, 360)
    u.joint('J4', 'revolute', 'shaft', 'link4', xyz=(0, 0, 0), axis=(0, 0, 1),
            lower=lo, upper=hi, effort=10, velocity=30.0)
    u.link('link4', 0.2, [('cyl', (0.025, 0.01), (0, 0, -0.007), (0, 0, 0))])
    u.flange('link4', (0, 0, -0.015), (PI, 0, 0))
    u.gripper()
    u.write('4-axis SCARA (R, R, P, R), class of the Yamaha YK600XG / Epson T6 (600 mm reach)')
    return u


ART5 = dict(d1=0.30, a2=0.25, a3=0.16, d5=0.072)


def articulated_5axis():
    g = ART5
    u = Urdf('articulated_5axis')
    u.link('base_link', 8.0, [('cyl', (0.08, 0.178), (0, 0, 0.091), (0, 0, 0))])
    lo, hi = rev(-150, 150)
    u.joint('J1', 'revolute', 'base_link', 'link1', xyz=(0, 0, 0.19), axis=(0, 0, 1),
            lower=lo, upper=hi, effort=40, velocity=3.2)
    u.link('link1', 3.0, [('box', (0.1, 0.1, 0.07), (0, 0, 0.035), (0, 0, 0))])
    lo, hi = rev(-60, 120)
    u.joint('J2', 'revolute', 'link1', 'link2', xyz=(0, 0, g['d1'] - 0.19), axis=(0, 1, 0),
            lower=lo, upper=hi, effort=40, velocity=1.6)
    u.link('link2', 2.0, [('box', (0.06, 0.05, 0.17), (0, 0, 0.125), (0, 0, 0))])
    lo, hi = rev(-110, 120)
    u.joint('J3', 'revolute', 'link2', 'link3', xyz=(0, 0, g['a2']), axis=(0, 1, 0),
            lower=lo, upper=hi, effort=20, velocity=2.4)
    u.link('link3', 1.2, [('box', (0.05, 0.045, 0.1), (0, 0, 0.08), (0, 0, 0))])
    lo, hi = rev(-120, 120)
    u.joint('J4', 'revolute', 'link3', 'link4', xyz=(0, 0, g['a3']), axis=(0, 1, 0),
            lower=lo, upper=hi, effort=8, velocity=3.2)
    u.link('link4', 0.4, [('box', (0.04, 0.04, 0.03), (0, 0, 0.025), (0, 0, 0))])
    lo, hi = rev(-200, 200)
    u.joint('J5', 'revolute', 'link4', 'link5', xyz=(0, 0, 0.05), axis=(0, 0, 1),
            lower=lo, upper=hi, effort=4, velocity=3.7)
    u.link('link5', 0.1, [('cyl', (0.02, 0.01), (0, 0, 0.007), (0, 0, 0))])
    u.flange('link5', (0, 0, g['d5'] - 0.05), (0, 0, 0))
    u.gripper()
    u.write('5-axis articulated arm, class of the Mitsubishi RV-2AJ '
            '(J5 = roll about the approach axis)')
    return u


ART6 = dict(d1=0.29, a2=0.27, a3=0.07, d4=0.302, d6=0.072)


def articulated_6axis():
    g = ART6
    u = Urdf('articulated_6axis')
    u.link('base_link', 10.0, [('cyl', (0.09, 0.158), (0, 0, 0.081), (0, 0, 0))])
    lo, hi = rev(-165, 165)
    u.joint('J1', 'revolute', 'base_link', 'link1', xyz=(0, 0, 0.17), axis=(0, 0, 1),
            lower=lo, upper=hi, effort=80, velocity=4.4)
    u.link('link1', 4.0, [('box', (0.12, 0.12, 0.08), (0, 0, 0.04), (0, 0, 0))])
    lo, hi = rev(-110, 110)
    u.joint('J2', 'revolute', 'link1', 'link2', xyz=(0, 0, g['d1'] - 0.17), axis=(0, 1, 0),
            lower=lo, upper=hi, effort=80, velocity=4.4)
    u.link('link2', 3.0, [('box', (0.07, 0.06, 0.19), (0, 0, 0.135), (0, 0, 0))])
    lo, hi = rev(-110, 70)
    u.joint('J3', 'revolute', 'link2', 'link3', xyz=(0, 0, g['a2']), axis=(0, 1, 0),
            lower=lo, upper=hi, effort=40, velocity=4.4)
    u.link('link3', 2.0, [('box', (0.09, 0.07, 0.08), (0.0, 0, 0.07), (0, 0, 0))])
    lo, hi = rev(-160, 160)
    u.joint('J4', 'revolute', 'link3', 'link4', xyz=(0.1, 0, g['a3']), axis=(1, 0, 0),
            lower=lo, upper=hi, effort=15, velocity=5.6)
    u.link('link4', 1.2, [('cyl', (0.03, 0.15), (0.095, 0, 0), (0, PI / 2, 0))])
    lo, hi = rev(-120, 120)
    u.joint('J5', 'revolute', 'link4', 'link5', xyz=(g['d4'] - 0.1, 0, 0), axis=(0, 1, 0),
            lower=lo, upper=hi, effort=15, velocity=5.6)
    u.link('link5', 0.5, [('box', (0.05, 0.04, 0.05), (0.025, 0, 0), (0, 0, 0))])
    lo, hi = rev(-400, 400)
    u.joint('J6', 'revolute', 'link5', 'link6', xyz=(g['d6'] - 0.01, 0, 0), axis=(1, 0, 0),
            lower=lo, upper=hi, effort=10, velocity=7.3)
    u.link('link6', 0.1, [('cyl', (0.02, 0.006), (0.004, 0, 0), (0, PI / 2, 0))])
    # tool0 as ABB: Z out of the flange (= +X of the arm at zero), X down.
    u.flange('link6', (0.01, 0, 0), (0, PI / 2, 0))
    u.gripper()
    u.write('6-axis articulated arm with a spherical wrist, dimensions of the ABB IRB 120')
    return u


ART7 = dict(d_bs=0.36, d_se=0.42, d_ew=0.40, d_wf=0.126)


def articulated_7axis():
    g = ART7
    u = Urdf('articulated_7axis')
    u.link('base_link', 12.0, [('cyl', (0.1, 0.146), (0, 0, 0.075), (0, 0, 0))])
    lims = [(-170, 170), (-120, 120), (-170, 170), (-120, 120), (-170, 170), (-120, 120),
            (-175, 175)]
    effort = [320, 320, 176, 176, 110, 40, 40]
    vel = [1.5, 1.5, 1.75, 1.31, 2.27, 2.36, 2.36]
    # (xyz of the joint in the parent frame, axis); J4 turns about -y as on the real iiwa.
    js = [((0, 0, 0.1575), (0, 0, 1)), ((0, 0, g['d_bs'] - 0.1575), (0, 1, 0)),
          ((0, 0, 0.2045), (0, 0, 1)), ((0, 0, g['d_se'] - 0.2045), (0, -1, 0)),
          ((0, 0, 0.1845), (0, 0, 1)), ((0, 0, g['d_ew'] - 0.1845), (0, 1, 0)),
          ((0, 0, 0.081), (0, 0, 1))]
    shapes = [('cyl', (0.07, 0.17), (0, 0, 0.1), 3.5), ('cyl', (0.07, 0.15), (0, 0, 0.11), 3.5),
              ('cyl', (0.065, 0.18), (0, 0, 0.105), 3.0), ('cyl', (0.065, 0.14), (0, 0, 0.11), 2.8),
              ('cyl', (0.06, 0.17), (0, 0, 0.1), 2.2), ('cyl', (0.055, 0.05), (0, 0, 0.0), 2.0),
              ('cyl', (0.04, 0.03), (0, 0, 0.022), 0.4)]
    parent = 'base_link'
    for i in range(7):
        lo, hi = rev(*lims[i])
        child = f'link{i + 1}'
        u.joint(f'J{i + 1}', 'revolute', parent, child, xyz=js[i][0], axis=js[i][1],
                lower=lo, upper=hi, effort=effort[i], velocity=vel[i])
        kind, dims, xyz, m = shapes[i]
        u.link(child, m, [(kind, dims, xyz, (0, 0, 0))])
        parent = child
    u.flange('link7', (0, 0, g['d_wf'] - 0.081), (0, 0, 0))
    u.gripper()
    u.write('7-axis articulated arm (S-R-S), dimensions of the KUKA LBR iiwa 14 R820; '
            'primitive shapes written by the project')
    return u


ALL = [cartesian_1axis, cartesian_2axis, cartesian_3axis, scara_4axis, articulated_5axis,
       articulated_6axis, articulated_7axis]

if __name__ == '__main__':
    for fn in ALL:
        fn()
        print('wrote', HERE / f'{fn.__name__}.urdf')
