"""docs/coverage.md: the 44 operations x 7 robot kinds, from what the conformance kit ran.

Each run of the kit (test_conformance.py, one per robot, through the real node) records the
ReturnId codes every operation answered (services and action goals) and the operations whose
effect a passing check observed.  This module says what every cell must hold (the codes the
operation can return on that kind, an observed effect, an action goal run to its end for the
motions) and why a cell may hold less (:data:`EXPLAINED`), renders the matrix, and lists the
holes: what a cell should hold, did not, and has no explanation.

``ACT_WRITE_COVERAGE=1 python -m pytest test/test_conformance.py`` rewrites docs/coverage.md.
"""

from __future__ import annotations

from act_interface.errors import (
    FULL_MOTION_QUEUE_ERR,
    NG,
    NOT_SV_ON_ERR,
    OK,
    STATUS_ERR,
    VALUE_ERR,
)
from act_interface.ros.operations import OPERATIONS

__all__ = ['EXPLAINED', 'KINDS', 'expected', 'holes', 'render']

#: the robots of the matrix, in its column order, with their axis counts
KINDS = (('cartesian_1axis', 1), ('cartesian_2axis', 2), ('cartesian_3axis', 3),
         ('scara_4axis', 4), ('articulated_5axis', 5), ('articulated_6axis', 6),
         ('articulated_7axis', 7))
SHORT = {OK: 'OK', NG: 'NG', VALUE_ERR: 'VE', NOT_SV_ON_ERR: 'NS', STATUS_ERR: 'SE',
         FULL_MOTION_QUEUE_ERR: 'FQ'}
_ORDER = (OK, NG, VALUE_ERR, NOT_SV_ON_ERR, STATUS_ERR, FULL_MOTION_QUEUE_ERR)
_MOTION_REFUSALS = {OK, VALUE_ERR, NOT_SV_ON_ERR, STATUS_ERR, FULL_MOTION_QUEUE_ERR}
_LINES = ('moveLinearCartesianAbs', 'moveLinearCartesianRel', 'movePTPCartesianAbs',
          'movePTPCartesianRel')
_CIRCLES = ('moveCircularCartesianAbs', 'moveCircularCartesianRel')
_CART_SETTINGS = ('setSpeedCartesian', 'setMaxSpeedCartesian', 'setAccelTimeCartesian',
                  'setMinAccelTimeCartesian', 'getMaxSpeedCartesian', 'getMinAccelTimeCartesian',
                  'setSoftLimitCartesian', 'getSoftLimitCartesian')

#: (operation, axis counts) -> why the cell holds less than :func:`expected` asks
EXPLAINED: dict[tuple[str, tuple[int, ...]], str] = {
    **{(op, (1, 2, 3)): 'NG on Cartesian robots (spec sec. 6): no motion, nothing to measure'
       for op in _LINES},
    **{(op, (1,)): 'NG on the 1-axis robot (spec sec. 6): no motion, nothing to measure'
       for op in _CIRCLES},
    **{(op, (1,)): 'the 1-axis robot has no Cartesian motion: the setting gates nothing '
                   '(read back exactly: its getter; the refusals are checked)'
       for op in _CART_SETTINGS},
    ('openGripper', (1, 2, 3, 4, 5, 6, 7)): 'no argument: VALUE_ERR cannot occur',
    ('closeGripper', (1, 2, 3, 4, 5, 6, 7)): 'no argument: VALUE_ERR cannot occur',
    ('resume', (1, 2, 3, 4, 5, 6, 7)): 'NOT_SV_ON_ERR / STATUS_ERR cannot occur: servoOFF and '
                                       'alarms end the pause (resume is then ignored, OK)',
}


def expected(idl: str, n: int) -> tuple[set[int], bool, bool]:
    """``(codes, effect, goal)``: what the cell of ``idl`` on an ``n``-axis robot must show
    (the codes it can return there; its effect observed; an action goal run OK)."""
    motion = idl in {op.idl for op in OPERATIONS if op.motion}
    if idl in _LINES and n < 4 or idl in _CIRCLES and n < 2:
        return {NG}, False, False
    if motion:
        codes = set(_MOTION_REFUSALS)
        if idl in ('openGripper', 'closeGripper'):
            codes.discard(VALUE_ERR)
        return codes, True, True
    if idl.startswith('get'):
        return {OK}, True, False
    codes = {OK}
    if idl.startswith('set'):
        codes.add(VALUE_ERR)
    if idl in ('setBaseOffset', 'setControlPointOffset', 'clearAlarms', 'servoON'):
        codes.add(STATUS_ERR)
    if idl in ('setBaseOffset', 'setControlPointOffset'):
        codes.add(VALUE_ERR)
    effect = not (n == 1 and idl in _CART_SETTINGS)
    return codes, effect, False


def _explanation(idl: str, n: int) -> str | None:
    for (op, axes), why in EXPLAINED.items():
        if op == idl and n in axes:
            return why
    return None


def _seen(run: dict, idl: str) -> tuple[set[int], bool, bool]:
    """The service answers' codes, the effect, an action goal ended OK (a goal halted by
    stop, servoOFF or an alarm ends NG: that NG is its motion's end, not an answer)."""
    return (set(run['codes'].get(idl, ())), idl in run['effects'],
            OK in run['goal_codes'].get(idl, ()))


def holes(runs: dict[str, dict]) -> list[str]:
    """Every cell that lacks an expected code, effect or goal, with no explanation."""
    out = []
    for op in OPERATIONS:
        for robot, n in KINDS:
            if robot not in runs:
                out.append(f'{robot}: no run of the kit')
                continue
            want, want_effect, want_goal = expected(op.idl, n)
            codes, effect, goal = _seen(runs[robot], op.idl)
            missing = [SHORT[c] for c in _ORDER if c in want and c not in codes]
            if want_effect and not effect:
                missing.append('effect')
            if want_goal and not goal:
                missing.append('action goal')
            if missing and _explanation(op.idl, n) is None:
                out.append(f'{op.idl} on {robot}: {", ".join(missing)} never seen')
    return out


def _cell(run: dict, idl: str) -> str:
    codes, effect, goal = _seen(run, idl)
    parts = [SHORT.get(c, str(c)) for c in _ORDER if c in codes]
    parts += [str(c) for c in sorted(codes) if c not in _ORDER]
    if effect:
        parts.append('E')
    if goal:
        parts.append('A')
    return ' '.join(parts) or '-'


def render(runs: dict[str, dict]) -> str:
    """The markdown of docs/coverage.md."""
    head = ['# Coverage: every operation on every kind, through the real node',
            '',
            'Generated by `test/test_conformance.py` from what the conformance kit '
            '(`actctl conformance`, `act_interface/tools/conformance*.py`) ran against the '
            "project's node on each robot; the test fails when this file differs from what "
            'the suite generates or when a cell lacks a code, an effect or an action goal '
            'without an explanation below (`test/coverage_matrix.py`). Regenerate with '
            '`ACT_WRITE_COVERAGE=1 python -m pytest test/test_conformance.py`.',
            '',
            'A cell lists the ReturnId codes the operation\'s service answered on that kind: '
            'OK, NG, VE = VALUE_ERR, NS = NOT_SV_ON_ERR, SE = STATUS_ERR, '
            'FQ = FULL_MOTION_QUEUE_ERR; E = its effect was observed by a passing check '
            '(measured motion, positions, speeds, durations, refusals of what a setting '
            'forbids, values read back exactly); A = an action goal of it ran to its end, OK '
            '(goals halted by stop, servoOFF or an alarm, which end NG, are checked too).',
            '']
    cols = [robot for robot, _ in KINDS]
    lines = ['| # | operation | ' + ' | '.join(cols) + ' |',
             '|---|---|' + '---|' * len(cols)]
    for i, op in enumerate(OPERATIONS, 1):
        cells = [_cell(runs[robot], op.idl) if robot in runs else '?' for robot in cols]
        lines.append(f'| {i} | `{op.idl}` | ' + ' | '.join(cells) + ' |')
    notes = ['', '## Cells holding less, and why', '']
    for (op, axes), why in EXPLAINED.items():
        notes.append(f'- `{op}` on {", ".join(f"{a}-axis" for a in axes)}: {why}')
    return '\n'.join(head + lines + notes) + '\n'
