"""The options of ``actctl call`` and the request fields they build.

Friendly options (``--xyz``/``--rpy``, ``--joints``, ``--value``, ...) become the message values
of one operation's request, field type by field type; a missing option or one the operation
does not take is a :class:`UsageError` (exit code 2) naming what is expected.
"""

from __future__ import annotations

__all__ = ['UsageError', 'add_call_options', 'build_request']


class UsageError(Exception):
    """Bad command-line arguments (exit code 2)."""


def _floats(values, what, n=None):
    try:
        out = [float(v) for v in values]
    except ValueError:
        raise UsageError(f'{what}: expected numbers, got {" ".join(values)}') from None
    if n is not None and len(out) != n:
        raise UsageError(f'{what}: expected {n} numbers, got {len(out)}')
    return out


def build_request(op, args) -> dict:
    """Request fields (message values) for ``op`` from the parsed ``call`` arguments."""
    from act_interface.ros.operations import srv_class
    fields = srv_class(op).Request.get_fields_and_field_types()
    out = {}
    used = set()  # the options a field took: any other option given is refused
    for name, t in fields.items():
        builder = _FIELD_BUILDERS.get(t)
        if builder is not None:
            out[name] = builder(op, name, args, used)
    for opt in _CALL_OPTIONS:
        if getattr(args, opt) is not None and opt not in used:
            raise UsageError(f'{op.idl} takes no --{opt.replace("_", "-")} '
                             f'(its fields: {", ".join(fields) or "none"})')
    return out


# The message types are imported inside the builders: `actctl list` / `info` / `plot` and the
# usage errors work before ROS is configured.

def _pose_field(op, name, args, used):
    """CarPosWithElbow from --xyz/--rpy or --hg (--via-* for a circle's via point)."""
    from act_interface.ros.client import carpos
    from act_interface_msgs.msg import CarPosWithElbow, HgMatrix
    prefix = 'via_' if name == 'car_point_r' else ''
    opt = prefix.replace('_', '-')
    xyz = getattr(args, f'{prefix}xyz')
    rpy = getattr(args, f'{prefix}rpy') or [0.0, 0.0, 0.0]
    full = getattr(args, f'{prefix}hg')
    if xyz is None and full is None:
        raise UsageError(f'{op.idl} needs --{opt}xyz X Y Z [--{opt}rpy R P Y] '
                         f'(or --{opt}hg 12 values)')
    used.update({f'{prefix}xyz', f'{prefix}rpy', f'{prefix}hg'})
    if full is not None:
        return CarPosWithElbow(car_pos=HgMatrix(data=_floats(full, '--hg', 12)),
                               elbow=args.elbow, struct_flag=args.flag)
    return carpos(_floats(xyz, '--xyz', 3), _floats(rpy, '--rpy', 3), args.elbow, args.flag)


def _joints_field(op, name, args, used):
    if args.joints is None:
        raise UsageError(f'{op.idl} needs --joints V1 V2 ... (one value per axis)')
    used.add('joints')
    return _floats(args.joints, '--joints')


def _hg_field(op, name, args, used):
    from act_interface.ros.client import hg
    from act_interface_msgs.msg import HgMatrix
    if args.hg is not None:
        value = HgMatrix(data=_floats(args.hg, '--hg', 12))
    elif args.xyz is not None:
        value = hg(_floats(args.xyz, '--xyz', 3), _floats(args.rpy or [0, 0, 0], '--rpy', 3))
    else:
        raise UsageError(f'{op.idl} needs --xyz X Y Z [--rpy R P Y] or --hg 12 values')
    used.update({'xyz', 'rpy', 'hg'})
    return value


def _joint_limits_field(op, name, args, used):
    from act_interface.ros.client import limits
    if not args.limits:
        raise UsageError(f'{op.idl} needs --limits LO HI [LO HI ...] (one pair per axis)')
    v = _floats(args.limits, '--limits')
    if len(v) % 2:
        raise UsageError('--limits takes pairs: LO HI for each axis')
    used.add('limits')
    return limits(zip(v[0::2], v[1::2]))


def _axis_limit_field(op, name, args, used):
    """One axis of the Cartesian box: the field x_limit takes --x-limit, and so on."""
    from act_interface_msgs.msg import LimitValue
    axis = name[0]
    pair = getattr(args, f'{axis}_limit')
    if pair is None:
        raise UsageError(f'{op.idl} needs --x-limit LO HI --y-limit LO HI --z-limit LO HI')
    lo, hi = _floats(pair, f'--{axis}-limit', 2)
    used.add(f'{axis}_limit')
    return LimitValue(lower=lo, upper=hi)


def _cartesian_speed_field(op, name, args, used):
    from act_interface_msgs.msg import CartesianSpeed
    if args.translation is None or args.rotation is None:
        raise UsageError(f'{op.idl} needs --translation MM_S --rotation DEG_S')
    used.update({'translation', 'rotation'})
    return CartesianSpeed(translation=args.translation, rotation=args.rotation)


def _ratio_field(op, name, args, used):
    """An unsigned integer (the speed and gripper ratios, %) from --value."""
    if args.value is None:
        raise UsageError(f'{op.idl} needs --value N (integer %)')
    if args.value != int(args.value) or args.value < 0 or args.value >= 2 ** 32:
        raise UsageError(f'{name} is an unsigned integer (0 .. 100 %), not {args.value:g}')
    used.add('value')
    return int(args.value)


def _seconds_field(op, name, args, used):
    if args.value is None:
        raise UsageError(f'{op.idl} needs --value SECONDS')
    used.add('value')
    return float(args.value)


_FIELD_BUILDERS = {
    'act_interface_msgs/CarPosWithElbow': _pose_field,
    'sequence<double>': _joints_field,
    'act_interface_msgs/HgMatrix': _hg_field,
    'sequence<act_interface_msgs/LimitValue>': _joint_limits_field,
    'act_interface_msgs/LimitValue': _axis_limit_field,
    'act_interface_msgs/CartesianSpeed': _cartesian_speed_field,
    'uint32': _ratio_field,
    'double': _seconds_field,
}
# The value options of `call`, each of which some field type takes.
_CALL_OPTIONS = ('xyz', 'rpy', 'hg', 'via_xyz', 'via_rpy', 'via_hg', 'joints', 'limits',
                 'x_limit', 'y_limit', 'z_limit', 'translation', 'rotation', 'value')


def add_call_options(p) -> None:
    """The value options of ``actctl call`` (and --namespace, --wait, --timeout) on ``p``."""
    p.add_argument('--namespace', '-n', default='', help='the arm\'s namespace, e.g. /arm1')
    p.add_argument('--xyz', nargs=3, metavar=('X', 'Y', 'Z'), help='position (target)')
    p.add_argument('--rpy', nargs=3, metavar=('R', 'P', 'Y'),
                   help='roll pitch yaw in degrees: R = Rz(Y) Ry(P) Rx(R)')
    p.add_argument('--hg', nargs=12, metavar='V', help='a full HgMatrix, row-major')
    p.add_argument('--via-xyz', nargs=3, metavar=('X', 'Y', 'Z'), help='circular: via point')
    p.add_argument('--via-rpy', nargs=3, metavar=('R', 'P', 'Y'))
    p.add_argument('--via-hg', nargs=12, metavar='V')
    p.add_argument('--elbow', type=float, default=0.0, help='7-axis elbow swivel angle')
    p.add_argument('--flag', type=lambda s: int(s, 0), default=0, help='struct_flag (e.g. 0x40)')
    p.add_argument('--joints', nargs='+', metavar='V', help='joint values / speeds, J1..Jn')
    p.add_argument('--limits', nargs='+', metavar='V', help='joint soft limits: LO HI per axis')
    p.add_argument('--x-limit', nargs=2, metavar=('LO', 'HI'))
    p.add_argument('--y-limit', nargs=2, metavar=('LO', 'HI'))
    p.add_argument('--z-limit', nargs=2, metavar=('LO', 'HI'))
    p.add_argument('--translation', type=float, help='Cartesian speed, mm/s')
    p.add_argument('--rotation', type=float, help='Cartesian speed, deg/s')
    p.add_argument('--value', type=float, help='a scalar: ratio %% or time in s')
    p.add_argument('--wait', action='store_true',
                   help='motions: send as an action and wait for the end, with a progress bar')
    p.add_argument('--timeout', type=float, default=10.0, help='seconds (with --wait: 120)')
