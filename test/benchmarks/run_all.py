"""Every benchmark of the project in one command, one table.

Run:  ``python test/benchmarks/run_all.py [--quick] [--only node,ik,planning,sim,recorder,cdr]
[--markdown table.md] [--log-dir DIR]`` (``make bench`` runs the full version).

Runs ``bench_node.py`` (call latency, motion acceptance, 1 kHz loop, accuracy, time optimality,
scale), ``bench_ik.py``, ``bench_planning.py``, ``bench_meshed.py`` (PTP acceptance on meshed
third-party arms), ``bench_sim.py``, ``bench_recorder.py``, ``bench_cdr.py`` (the recorder's
CDR encoder against rosbags' serializer), ``bench_trajectory.py`` (FollowJointTrajectory
acceptance and tracking), ``bench_trajectory_preempt.py`` (FollowJointTrajectory acceptance and
preemption latency), ``bench_view.py`` (the page: joint_states-to-page latency in the browser,
the page server's CPU per arm) and ``bench_backend.py`` (the ros2_control backend against the
simulation backend),
each as its own process with a time limit, keeps their full output in the log directory, and
prints one Markdown table with the machine and the date: every figure next to the baseline
measured in the same run, the ratio, the target and whether it holds.  The full run takes
about 4 minutes here, ``--quick`` about 1.5.  DDS stays on loopback (``ros_env.configure`` before
anything starts ROS; the node benchmark claims a ROS domain of its own).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import pathlib
import platform
import re
import subprocess
import sys
import tempfile
import time

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(REPO))

from act_interface.ros import env as ros_env  # noqa: E402

ros_env.configure(force_loopback=True)  # loopback for every child process (inherited)

# name -> (script, full args, quick args, time limit full / quick in s)
BENCHES = {
    'node': ('bench_node.py', [], ['--quick'], 900, 360),
    'ik': ('bench_ik.py', ['--n', '10000', '--trac-n', '10000', '--n-elbow', '1000'],
           ['--n', '1000', '--trac-n', '1000', '--n-elbow', '100'], 3600, 900),
    'planning': ('bench_planning.py', ['--repeat', '200'], ['--repeat', '30'], 240, 60),
    'sim': ('bench_sim.py', ['--cycles', '1500'], ['--cycles', '300'], 240, 60),
    'recorder': ('bench_recorder.py', ['--seconds', '8'], ['--seconds', '2'], 240, 60),
    'cdr': ('bench_cdr.py', ['--n', '20000'], ['--n', '3000'], 240, 60),
    'meshed': ('bench_meshed.py', ['--repeat', '100', '--baseline-repeat', '3'],
               ['--repeat', '20', '--baseline-repeat', '1'], 300, 150),
    'trajectory': ('bench_trajectory.py', ['--goals', '20', '--trajectories', '5'],
                   ['--goals', '5', '--trajectories', '2'], 300, 120),
    'backend': ('bench_backend.py', ['--repeat', '3'], ['--repeat', '1'], 600, 300),
    'view': ('bench_view.py', ['--seconds', '20'], ['--seconds', '8'], 600, 400),
    'trajectory_preempt': ('bench_trajectory_preempt.py', ['--goals', '20'], ['--goals', '5'],
                           300, 120),
}


def machine() -> str:
    cpu = '?'
    try:
        for line in open('/proc/cpuinfo'):
            if line.startswith('model name'):
                cpu = line.split(':', 1)[1].strip()
                break
    except OSError:
        pass
    mem = ''
    try:
        for line in open('/proc/meminfo'):
            if line.startswith('MemTotal'):
                mem = f', {int(line.split()[1]) / 1048576:.1f} GiB RAM'
                break
    except OSError:
        pass
    return (f'{cpu}, {os.cpu_count()} logical CPUs{mem}, Linux {platform.release()}, '
            f'Python {platform.python_version()}')


def loadavg() -> str:
    try:
        return ' '.join(open('/proc/loadavg').read().split()[:3])
    except OSError:
        return '?'


class Rows:
    def __init__(self):
        self.rows = []

    def add(self, group, figure, value, baseline='', ratio='', target='', ok=None):
        self.rows.append((group, figure, value, baseline, ratio, target,
                          '' if ok is None else ('yes' if ok else '**no**')))


def _f(v, unit='', digits=3):
    if v is None:
        return '-'
    if isinstance(v, str):
        return v
    a = abs(v)
    if a == 0:
        s = '0'
    elif a < 1e-3 or a >= 1e5:
        s = f'{v:.2e}'
    else:
        s = f'{v:.{digits}g}'
    return s + (f' {unit}' if unit else '')


# ------------------------------------------------------------------ parsers of each output ---

def rows_node(rows: Rows, json_path: str, text: str) -> None:
    try:
        data = json.load(open(json_path))
    except (OSError, ValueError):
        rows.add('node', 'bench_node produced no figures (see its log)', '-')
        return
    names = {'cycle': '0 control cycle (profile)', 'latency': '1 latency',
             'accept': '2 acceptance', 'loop': '3 loop 1 kHz', 'accuracy': '4 accuracy',
             'optimality': '5 time optimality', 'scale': '7 scale'}
    for r in data:
        val = r['value'] if isinstance(r['value'], str) else _f(r['value'], r['unit'])
        fig = r['figure'] + (f' ({r["note"]})' if r['note'] else '')
        base = '' if r['baseline'] is None else f'{_f(r["baseline"], r["unit"])} {r["base_label"]}'
        ratio = '' if r['ratio'] is None else f'{r["ratio"]:.2f}'
        rows.add(names.get(r['section'], r['section']), fig, val, base, ratio,
                 r['target'] or '', r['ok'])


def rows_ik(rows: Rows, text: str) -> None:
    pat = re.compile(r'^(\S+)\s+(ik|ik, elbow given|ik_track, 1 mm steps|TRAC-IK)'
                     r'\s+(\d+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+(\d+)\s*$', re.M)
    verdict = {m.group(1): (float(m.group(2)), m.group(3), m.group(4)) for m in re.finditer(
        r'^(\S+): ik mean time = ([\d.]+) x TRAC-IK.*?target ([\d.]+) ms \((?:closed form|'
        r'numerical)\): (holds|not met)', text, re.M)}
    solver = {m.group(1): m.group(2) for m in re.finditer(r'^solver (\S+): (.*)$', text, re.M)}
    base = {}
    found = list(pat.finditer(text))
    for m in found:
        if m.group(2) == 'TRAC-IK':
            base[m.group(1)] = (float(m.group(4)), float(m.group(5)), m.group(6))
    for m in found:
        robot, label, n, succ, mean, p99, per_fk = m.groups()
        if label == 'TRAC-IK':
            continue
        succ, mean = float(succ), float(mean)
        b = base.get(robot)
        v = verdict.get(robot) if label == 'ik' else None
        name = f' [{solver[robot]}]' if label == 'ik' and robot in solver else ''
        rows.add('6 IK', f'{robot} {label}{name}: success % / mean ms (p99 {p99} ms, {n} poses, '
                 f'{per_fk} FK calls)', f'{succ:.2f} % / {mean:.3f} ms',
                 f'{b[0]:.2f} % / {b[1]:.3f} ms (p99 {b[2]} ms) TRAC-IK' if b and label == 'ik'
                 else '', f'{v[0]:.3f}' if v else '',
                 f'>= 99.9 %, <= {v[1]} ms, ahead of TRAC-IK' if v else '',
                 (v[2] == 'holds') if v else None)
    if not found:
        rows.add('6 IK', 'bench_ik printed no table (see its log)', '-')


def rows_planning(rows: Rows, text: str) -> None:
    robot = None
    n = 0
    for line in text.splitlines():
        m = re.match(r'^(\S+): baselines \(CPU median\)\s+ruckig 1-DoF ([\d.]+) us, ik_track '
                     r'([\d.]+) us', line)
        if m:
            robot, ruck = m.group(1), float(m.group(2))
            continue
        m = re.match(r'^\s+(ptp|linear|circular)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+'
                     r'([\d.]+)\s+(\d+)\s+([\d.]+)\s+(\d+)\s+([\d.]+)\s+([\d.]+)\s+(.*)$', line)
        if m and robot:
            kind, wmed, wp99, cmed, cp99, tgt, xr, xik, segs, dur, step, ok = m.groups()
            rows.add('6 planning', f'{robot} {kind} plan, CPU median (p99 {cp99} ms; wall '
                     f'{wmed} ms; executor step {step} us)', f'{cmed} ms',
                     f'{ruck:.1f} us Ruckig 1-DoF', xr, f'< {tgt} ms',
                     ok.split()[-1] == 'ok')   # the last column: the target checked
            n += 1
            continue
        # planning with the collision check: plan, plan + swept, plan + dense, the checks
        m = re.match(r'^\s+with (ptp|linear|circular)\s+([\d.]+) / ([\d.]+)\s+([\d.]+) / '
                     r'([\d.]+)\s+([\d.]+) / ([\d.]+)\s+([\d.]+) / ([\d.]+)', line)
        if m and robot:
            kind, plan, _, swept, swept99, dense, _, check, _ = m.groups()
            rows.add('6 planning', f'{robot} {kind} plan + swept collision check, CPU median '
                     f'(p99 {swept99} ms; the check alone {check} ms)', f'{swept} ms',
                     f'{dense} ms plan + dense check (every sample)',
                     f'{float(swept) / float(dense):.3f}', '', None)
    if not n:
        rows.add('6 planning', 'bench_planning printed no table (see its log)', '-')


def rows_meshed(rows: Rows, text: str) -> None:
    pat = re.compile(r'^meshed (\S+) ptp: accept \(plan \+ check\) ([\d.]+) / ([\d.]+) ms, plan '
                     r'([\d.]+) / [\d.]+ ms, hull check ([\d.]+) / [\d.]+ ms, triangle check '
                     r'\(before\) ([\d.]+) / [\d.]+ ms, (\d+) motions', re.M)
    found = list(pat.finditer(text))
    for m in found:
        arm, med, p99, plan, hull, tri, n = m.groups()
        rows.add('6 planning', f'meshed {arm} PTP acceptance (plan + collision check on convex '
                 f'hulls), CPU median (p99 {p99} ms; plan {plan} ms, check {hull} ms; {n} '
                 f'motions)', f'{med} ms', f'{tri} ms check on the triangles (before)',
                 f'{float(hull) / float(tri):.5f}', '< 5 ms', float(med) < 5.0)
    if not found:
        rows.add('6 planning', 'bench_meshed printed no table (see its log)', '-')


def rows_sim(rows: Rows, text: str) -> None:
    pat = re.compile(r'^(\w+)\s+(\d+)ms\s+(\d+)/\s*(\d+)\s+(\d+)/\s*(\d+)\s+(\d+)/\s*(\d+)\s+'
                     r'([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+([\d.e+-]+) \| (\S+)', re.M)
    found = list(pat.finditer(text))
    for m in found:
        (name, cyc, b50, b99, s50, s99, c50, c99, ratio, frac, per_ms, track, stand) = m.groups()
        rows.add('6 simulation', f'{name} cycle (command + step + feedback + collisions), '
                 f'median (p99 {c99} us; {frac} of its {cyc} ms cycle; tracking max {track} '
                 f'deg|mm)', f'{c50} us', f'{b50} us bare PyBullet', ratio)
    m = re.search(r'all seven arms, one loop: (\d+) us median, (\d+) us p99', text)
    if m:
        rows.add('6 simulation', f'all seven arms stepped in one loop, median (p99 {m.group(2)} '
                 f'us)', f'{m.group(1)} us', '1000 us (a 1 ms cycle)',
                 f'{int(m.group(1)) / 1000:.2f}')
    if not found:
        rows.add('6 simulation', 'bench_sim printed no table (see its log)', '-')


def rows_recorder(rows: Rows, text: str) -> None:
    n = 0
    m = re.search(r'serialize_message\s+([\d.]+) us.*?\n\s+exact_cdr\s+([\d.]+) us\s+='
                  r'\s+([\d.]+) x', text, re.S)
    if m:
        rows.add('6 recording', 'exact_cdr, one JointState', f'{m.group(2)} us',
                 f'{m.group(1)} us rclpy serialize_message', m.group(3))
        n += 1
    m = re.search(r'deque.append\(tuple\)\s+([\d.]+) us.*?\n\s+BagRecorder.write\s+([\d.]+) us\s+='
                  r'\s+([\d.]+) x baseline; p50 ([\d.]+) us, p99 ([\d.]+) us', text, re.S)
    if m:
        rows.add('6 recording', f'BagRecorder.write() cost to the caller (p99 {m.group(5)} us)',
                 f'{m.group(2)} us', f'{m.group(1)} us deque.append', m.group(3))
        n += 1
    for m in re.finditer(r'^\s+(zstd|lz4|none)\s*:\s+(\d+) msg/s =\s+([\d.]+) x the 1 kHz needed; '
                         r'file\s+([\d.]+) B/msg', text, re.M):
        rows.add('6 recording', f'writer throughput, {m.group(1)} ({m.group(4)} B/msg on disk)',
                 f'{m.group(2)} msg/s', '1000 msg/s (1 kHz joint_states)', m.group(3), '>= 1',
                 float(m.group(3)) >= 1.0)
        n += 1
    for m in re.finditer(r'^\s+(recorder \w+)\s+cycle body.*?\n\s+lateness p50\s+(\d+) us '
                         r'\(\s*([\d.]+) x\)\s+p99\s+(\d+) us \(\s*([\d.]+) x\).*?CPU\s+([\d.]+) % '
                         r'\(\s*([\d.]+) x\)', text, re.M):
        rows.add('6 recording', f'1 kHz loop lateness p99 with the {m.group(1)} (CPU '
                 f'{m.group(6)} % = {m.group(7)} x)', f'{m.group(4)} us',
                 'same loop, no recorder', m.group(5))
        n += 1
    if not n:
        rows.add('6 recording', 'bench_recorder printed no figures (see its log)', '-')


def rows_cdr(rows: Rows, text: str) -> None:
    pat = re.compile(r'^cdr (\S+): exact_cdr ([\d.]+) us, rosbags from rclpy ([\d.]+) us = '
                     r'([\d.]+) x, rosbags alone ([\d.]+) us = ([\d.]+) x, rclpy ([\d.]+) us, '
                     r'identical bytes (\w+)', re.M)
    found = list(pat.finditer(text))
    for m in found:
        topic, ours, via, ratio, alone, _, _, same = m.groups()
        rows.add('6 recording', f'CDR of one {topic} message, exact_cdr (rosbags alone, without '
                 f'the rclpy conversion: {alone} us; identical bytes: {same})', f'{ours} us',
                 f'{via} us rosbags from the rclpy message', f'{float(ours) / float(via):.2f}',
                 '<= 1 (else replace it by rosbags)', float(ours) <= float(via) and same == 'yes')
    if not found:
        rows.add('6 recording', 'bench_cdr printed no figures (see its log)', '-')


def rows_trajectory(rows: Rows, text: str) -> None:
    group = '6 FollowJointTrajectory'
    n = 0
    m = re.search(r'acceptance send -> queued: median ([\d.]+) ms p99 ([\d.]+) ms \(n=(\d+)\); '
                  r'goal response median ([\d.]+) ms; movePTPJointAbs action median ([\d.]+) ms '
                  r'p99 ([\d.]+) ms; ratio ([\d.]+)', text)
    if m:
        med, p99, cnt, resp, base, _bp99, ratio = m.groups()
        rows.add(group, f'6-axis, 50 points: goal acceptance, send -> queued, median (p99 {p99} '
                 f'ms, n = {cnt}; goal response {resp} ms)', f'{med} ms',
                 f'{base} ms movePTPJointAbs action', ratio, '< 50 ms', float(med) < 50.0)
        n += 1
    m = re.search(r'core follow_joint_trajectory \(checks \+ plan \+ queue\): CPU median '
                  r'([\d.]+) ms p99 ([\d.]+) ms', text)
    if m:
        rows.add(group, f'the core\'s checks + interpolation + queueing, CPU median (p99 '
                 f'{m.group(2)} ms)', f'{m.group(1)} ms')
        n += 1
    for m in re.finditer(r'tracking vs (interpolated reference|time parameterisation): p50 '
                         r'(\S+) rad p99 (\S+) rad max (\S+) rad \((\d+) cycles, (\d+) traj', text):
        what, p50, p99, mx, cycles, trajs = m.groups()
        target = what == 'interpolated reference'
        rows.add(group, f'tracking error vs the {what}, p50 / p99 (max {mx} rad; {cycles} '
                 f'cycles, {trajs} trajectories)', f'{p50} / {p99} rad',
                 '0.01 rad, a MoveIt-like path tolerance' if target else '', '',
                 'p99 < 0.01 rad' if target else '', float(p99) < 0.01 if target else None)
        n += 1
    if not n:
        rows.add(group, 'bench_trajectory printed no figures (see its log)', '-')


def rows_backend(rows: Rows, text: str) -> None:
    group = '8 ros2_control'
    pat = re.compile(r'^backend (simulation|ros2_control stream|ros2_control goal): end error ptp '
                     r'([\d.]+) mm linear ([\d.]+) mm circular ([\d.]+) mm; line deviation '
                     r'([\d.]+) mm, with pause/resume ([\d.]+ mm|failed \(.*?\)); latency '
                     r'p50 (\d+) p99 (\d+) cycles \((\d+) cycles\)', re.M)
    found = {m.group(1): m.groups()[1:] for m in pat.finditer(text)}
    base = found.get('simulation')
    if base is None or len(found) < 2:
        rows.add(group, 'bench_backend printed no figures (see its log)', '-')
        return
    bp, bl, bc, bline = (float(v) for v in base[:4])
    bpause = base[4]
    for label in ('ros2_control stream', 'ros2_control goal'):
        if label not in found:
            rows.add(group, f'{label}: no figures (see the log)', '-')
            continue
        p, lin, c, line, pause, l50, l99, n = found[label]
        p, lin, c, line = (float(v) for v in (p, lin, c, line))
        pause_mm = float(pause.split()[0]) if pause.endswith(' mm') else None
        worst = max(abs(p - bp), abs(lin - bl), abs(c - bc))
        rows.add(group, f'{label}: end pose error PTP / linear / circular', f'{p:.4f} / '
                 f'{lin:.4f} / {c:.4f} mm', f'{bp:.4f} / {bl:.4f} / {bc:.4f} mm simulation '
                 f'backend', '', 'within 0.01 mm of the simulation\'s', worst <= 0.01)
        rows.add(group, f'{label}: deviation from the line during linear moves / with pause '
                 f'and resume', f'{line:.4f} mm / {pause}', f'{bline:.4f} mm / {bpause} '
                 f'simulation backend', '', '<= 0.1 mm',
                 pause_mm is not None and max(line, pause_mm) <= 0.1)
        rows.add(group, f'{label}: command-to-feedback latency p50 / p99 ({n} cycles of '
                 f'motion)', f'{l50} / {l99} cycles', '0 / 0 cycles simulation backend', '',
                 'p99 <= 2 cycles', int(l99) <= 2)


def rows_view(rows: Rows, text: str) -> None:
    group = '9 page (actctl view)'
    m = re.search(r'view latency: p50 ([\d.]+) ms p99 ([\d.]+) ms; dds p50 ([\d.]+) ms p99 '
                  r'([\d.]+) ms; rate ([\d.]+) Hz; cpu per arm ([\d.]+) % \(1 arm\) ([\d.]+) % '
                  r'\(2 arms\)', text)
    if not m:
        rows.add(group, 'bench_view printed no figures (see its log)', '-')
        return
    p50, p99, d50, d99, rate, cpu1, cpu2 = (float(v) for v in m.groups())
    rows.add(group, f'joint_states -> page latency in the browser, one arm, p50 / p99 (page '
             f'updates {rate:.0f} Hz)', f'{p50:.1f} / {p99:.1f} ms',
             f'{d50:.2f} / {d99:.2f} ms DDS alone (rclpy subscription)', '', 'p99 <= 100 ms',
             p99 <= 100.0)
    rows.add(group, 'page server CPU per arm, 1 arm / 2 arms (% of a core)',
             f'{cpu1:.1f} / {cpu2:.1f} %')


def rows_trajectory_preempt(rows: Rows, text: str) -> None:
    group = '6 FollowJointTrajectory'
    n = 0
    m = re.search(r'n=(\d+)\nacceptance send -> goal response: p50 ([\d.]+) ms p99 ([\d.]+) ms; '
                  r'movePTPJointAbs action send -> goal handle p50 ([\d.]+) ms p99 ([\d.]+) ms',
                  text)
    if m:
        cnt, p50, p99, b50, b99 = m.groups()
        rows.add(group, f'6-axis, 50 points, time_scale 1: acceptance, send -> goal response, '
                 f'p50 / p99 (n = {cnt})', f'{p50} / {p99} ms',
                 f'{b50} / {b99} ms movePTPJointAbs action', f'{float(p50) / float(b50):.2f}',
                 '< 50 ms', float(p99) < 50.0)
        n += 1
    m = re.search(r'preemption send B -> B commanded: p50 ([\d.]+) ms p99 ([\d.]+) ms; -> '
                  r'measured joints (\S+) rad off A\'s path: p50 ([\d.]+) ms p99 ([\d.]+) ms; '
                  r'B\'s goal response p50 ([\d.]+) ms; takeover lead p50 ([\d.]+) ms', text)
    if m:
        s50, s99, thr, l50, l99, resp, lead = m.groups()
        rows.add(group, f'preemption: goal B sent while A runs -> the arm leaves A\'s path (the '
                 f'first cycle commanding B; B\'s goal response {resp} ms, takeover lead {lead} '
                 f'ms), p50 / p99', f'{s50} / {s99} ms',
                 f'measured joints {thr} rad off A\'s path {l50} / {l99} ms', '', '< 100 ms',
                 float(s99) < 100.0)
        n += 1
    if not n:
        rows.add(group, 'bench_trajectory_preempt printed no figures (see its log)', '-')


# ------------------------------------------------------------------ main ---------------------

def run(name, quick, log_dir, extra=()):
    script, full, q, t_full, t_quick = BENCHES[name]
    args = [sys.executable, str(HERE / script)] + (q if quick else full) + list(extra)
    limit = t_quick if quick else t_full
    log = pathlib.Path(log_dir) / f'{name}.log'
    t0 = time.monotonic()
    print(f'run_all: {name} ({" ".join(args[1:])}), limit {limit} s ...', file=sys.stderr,
          flush=True)
    try:
        p = subprocess.run(args, capture_output=True, text=True, timeout=limit, cwd=str(REPO))
        out, rc = p.stdout + p.stderr, p.returncode
    except subprocess.TimeoutExpired as exc:
        out = ((exc.stdout or b'').decode(errors='replace') if isinstance(exc.stdout, bytes)
               else (exc.stdout or '')) + f'\n[run_all: stopped after {limit} s]'
        rc = -9
    log.write_text(out)
    dt = time.monotonic() - t0
    print(f'run_all: {name} done in {dt:.0f} s (exit {rc}), log {log}', file=sys.stderr,
          flush=True)
    return out, rc, dt


def table_md(rows: Rows, header: str) -> str:
    out = [header, '',
           '| figure | measured | baseline (same run) | ratio | target | holds |',
           '|---|---|---|---|---|---|']
    group = None
    for g, fig, val, base, ratio, tgt, ok in rows.rows:
        if g != group:
            out.append(f'| **{g}** | | | | | |')
            group = g
        cells = [str(c).replace('|', '/') for c in (fig, val, base, ratio, tgt, ok)]
        out.append('| ' + ' | '.join(cells) + ' |')
    return '\n'.join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--quick', action='store_true', help='about 1.5 minutes instead of 4')
    ap.add_argument('--only', default=','.join(BENCHES), help='comma-separated subset')
    ap.add_argument('--markdown', default='', help='also write the table to this file')
    ap.add_argument('--log-dir', default='', help='keep every benchmark\'s output here')
    a = ap.parse_args(argv)
    log_dir = a.log_dir or tempfile.mkdtemp(prefix='act_bench_')
    os.makedirs(log_dir, exist_ok=True)
    started = datetime.datetime.now(datetime.UTC)
    load0 = loadavg()
    rows = Rows()
    times = {}
    for name in a.only.split(','):
        if name not in BENCHES:
            print(f'run_all: unknown benchmark {name!r}; choose from {", ".join(BENCHES)}',
                  file=sys.stderr)
            return 2
        if name == 'node':
            js = os.path.join(log_dir, 'node.json')
            out, rc, dt = run(name, a.quick, log_dir, ['--json', js])
            rows_node(rows, js, out)
        else:
            out, rc, dt = run(name, a.quick, log_dir)
            {'ik': rows_ik, 'planning': rows_planning, 'sim': rows_sim,
             'recorder': rows_recorder, 'cdr': rows_cdr, 'trajectory': rows_trajectory,
             'meshed': rows_meshed, 'view': rows_view,
             'trajectory_preempt': rows_trajectory_preempt,
             'backend': rows_backend}[name](rows, out)
        times[name] = (dt, rc)
    total = sum(t for t, _ in times.values())
    order = {'0': -1, '1': 0, '2': 1, '3': 2, '4': 3, '5': 4, '6': 5, '7': 6, '8': 7, '9': 8}
    rows.rows.sort(key=lambda r: order.get(r[0][:1], 9))   # stable: keeps each group's order
    header = (f'## Benchmarks ({"quick" if a.quick else "full"} run)\n\n'
              f'- date: {started:%Y-%m-%d %H:%M} UTC, {total:.0f} s in all ('
              + ', '.join(f'{k} {t:.0f} s' + ('' if rc == 0 else f' exit {rc}')
                          for k, (t, rc) in times.items()) + ')\n'
              f'- machine: {machine()}\n'
              f'- load average (1/5/15 min) at the start {load0}, at the end {loadavg()} '
              f'(shared machine: compare each figure with its baseline, measured in the same run)'
              f'\n- full outputs: {log_dir}')
    md = table_md(rows, header)
    print(md)
    if a.markdown:
        pathlib.Path(a.markdown).write_text(md + '\n')
    return 0 if all(rc == 0 for _, rc in times.values()) else 1


if __name__ == '__main__':
    sys.exit(main())
