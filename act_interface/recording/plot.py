"""A PNG of a recording: joint positions and velocities over time, the control point's 3-D path.

:func:`plot` runs four steps: pick the topics, read their samples, draw the joint panels,
draw the path panel (matplotlib, Agg backend; messages decoded from the bag's own schemas).
"""

from __future__ import annotations

import dataclasses
import os

import numpy as np

from act_interface.recording.decode import Decoder
from act_interface.recording.errors import BagError
from act_interface.recording.info import info
from act_interface.recording.reader import TopicInfo, read_messages
from act_interface.recording.summary import topics_of
from act_interface.units import MM_PER_M

__all__ = ['JOINT_STATE_TYPE', 'POSE_TYPES', 'PlotResult', 'plot']

JOINT_STATE_TYPE = 'sensor_msgs/msg/JointState'
POSE_TYPES = ('geometry_msgs/msg/PoseStamped', 'geometry_msgs/msg/Pose')
MAX_POINTS_PER_LINE = 20000     # a 1 kHz recording of an hour stays drawable


@dataclasses.dataclass
class PlotResult:
    """What :func:`plot` drew."""

    path: str
    joint_topic: str | None
    pose_topic: str | None
    joint_samples: int
    pose_samples: int
    joint_names: list[str]


@dataclasses.dataclass
class _Samples:
    """The decoded samples of the joint topic and the pose topic (log times in ns)."""

    joint_ns: list[int] = dataclasses.field(default_factory=list)
    names: list[str] = dataclasses.field(default_factory=list)
    positions: list[np.ndarray] = dataclasses.field(default_factory=list)   # rad | m, per row
    velocities: list[np.ndarray] = dataclasses.field(default_factory=list)  # rad/s | m/s
    pose_ns: list[int] = dataclasses.field(default_factory=list)
    xyz_m: list[tuple[float, float, float]] = dataclasses.field(default_factory=list)

    @property
    def t0_ns(self) -> int:
        """The first sample time of either topic (0 if none)."""
        return min([x[0] for x in (self.joint_ns, self.pose_ns) if x], default=0)


def plot(path, out_png, joint_topic: str | None = 'joint_states',
         pose_topic: str | None = 'tcp_pose', title: str | None = None,
         dpi: int = 110) -> PlotResult:
    """Draw joint positions and velocities over time and the control point's 3-D path.

    Joint values are SI as on the topic (rad for revolute joints, m for prismatic ones); the
    path is drawn in mm (the pose topic is in m).

    :param joint_topic: which ``JointState`` topic (name or suffix; default the one named
        ``joint_states``, else the first).
    :param pose_topic: which ``PoseStamped`` topic (default ``tcp_pose``, else the first).
    :returns: a :class:`PlotResult`.
    :raises BagError: the bag has neither a JointState nor a pose topic with messages.
    """
    import matplotlib  # noqa: PLC0415 (heavy; only plotting needs it)
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt  # noqa: PLC0415

    all_topics = topics_of(path)
    jt = _pick_topic(all_topics, (JOINT_STATE_TYPE,), joint_topic)
    pt = _pick_topic(all_topics, POSE_TYPES, pose_topic)
    if jt is None and pt is None:
        have = ', '.join(f'{n} ({t.type_name}, {t.count})' for n, t in all_topics.items())
        raise BagError(f'{path}: nothing to plot: no {JOINT_STATE_TYPE} or PoseStamped topic '
                       f'with messages (topics: {have or "none"})')
    s = _read_samples(path, all_topics, jt, pt)

    fig = plt.figure(figsize=(15, 8.5), dpi=dpi)
    gs = fig.add_gridspec(2, 2, width_ratios=(1.25, 1.0), hspace=0.25, wspace=0.08,
                          left=0.06, right=0.98, top=0.9, bottom=0.15)
    ax_p = fig.add_subplot(gs[0, 0])
    ax_v = fig.add_subplot(gs[1, 0], sharex=ax_p)
    ax_3 = fig.add_subplot(gs[:, 1], projection='3d')
    _draw_joints(fig, ax_p, ax_v, s, jt, plt.get_cmap('tab10'))
    _draw_path(fig, ax_3, s, pt)
    d = info(path)
    state = '' if d['complete'] else '  [recovered from an unclosed recording]'
    fig.suptitle(title or f'{os.path.basename(os.fspath(path))}: {d["duration_s"]:.2f} s, '
                 f'{d["messages"]} messages{state}', fontsize=13)
    out_png = os.fspath(out_png)
    fig.savefig(out_png)
    plt.close(fig)
    return PlotResult(out_png, jt, pt, len(s.joint_ns), len(s.pose_ns), s.names)


def _pick_topic(topics: dict[str, TopicInfo], types: tuple[str, ...],
                prefer: str | None) -> str | None:
    cands = [n for n, t in topics.items() if t.type_name in types and t.count]
    if prefer is not None:
        exact = [n for n in cands if n == prefer or n.endswith('/' + prefer.lstrip('/'))]
        if exact:
            return exact[0]
    return sorted(cands)[0] if cands else None


def _read_samples(path, all_topics: dict[str, TopicInfo], jt: str | None,
                  pt: str | None) -> _Samples:
    """Joint rows (padded with NaN to the first message's joints) and pose positions."""
    dec = Decoder(all_topics)
    s = _Samples()
    for m in read_messages(path, [t for t in (jt, pt) if t]):
        msg = dec.decode(m)
        if m.topic == jt:
            if not s.names:
                s.names = list(msg.name)
            n = len(s.names)
            p = np.full(n, np.nan)
            v = np.full(n, np.nan)
            k = min(n, len(msg.position))
            p[:k] = msg.position[:k]
            k = min(n, len(msg.velocity))
            v[:k] = msg.velocity[:k]
            s.joint_ns.append(m.log_time_ns)
            s.positions.append(p)
            s.velocities.append(v)
        else:
            pose = msg.pose if hasattr(msg, 'pose') else msg
            s.pose_ns.append(m.log_time_ns)
            s.xyz_m.append((pose.position.x, pose.position.y, pose.position.z))
    return s


def _draw_joints(fig, ax_p, ax_v, s: _Samples, jt: str | None, colors) -> None:
    """Positions (top) and velocities (bottom) per joint, one legend for both."""
    if s.joint_ns:
        step = max(1, len(s.joint_ns) // MAX_POINTS_PER_LINE)
        ts = (np.asarray(s.joint_ns[::step]) - s.t0_ns) / 1e9
        P = np.vstack(s.positions[::step])
        V = np.vstack(s.velocities[::step])
        lines = []
        for i, name in enumerate(s.names):
            c = colors(i % 10)
            # gripper joints (metres, small) dashed, so they read apart from the arm's
            style = '--' if any(k in name.lower() for k in ('grip', 'finger')) else '-'
            lines += ax_p.plot(ts, P[:, i], style, color=c, lw=1.4, label=name)
            ax_v.plot(ts, V[:, i], style, color=c, lw=1.2)
        fig.legend(lines, s.names, loc='lower left', bbox_to_anchor=(0.06, 0.01),
                   ncol=min(len(s.names), 5), fontsize=9, frameon=False)
    else:
        for ax in (ax_p, ax_v):
            ax.text(0.5, 0.5, 'no joint_states in this bag', ha='center', va='center',
                    transform=ax.transAxes, color='0.4')
    ax_p.set_title(f'joint positions  ({jt or "-"})', fontsize=11, loc='left')
    ax_p.set_ylabel('position [rad | m]')
    ax_v.set_title('joint velocities', fontsize=11, loc='left')
    ax_v.set_ylabel('velocity [rad/s | m/s]')
    ax_v.set_xlabel('time since start of the bag [s]')
    for ax in (ax_p, ax_v):
        ax.grid(True, alpha=0.3)
        ax.axhline(0.0, color='0.6', lw=0.6)


def _draw_path(fig, ax_3, s: _Samples, pt: str | None) -> None:
    """The control point's path in mm, coloured by time, in an equal-aspect cube."""
    if s.xyz_m:
        X = np.asarray(s.xyz_m) * MM_PER_M
        tp = (np.asarray(s.pose_ns) - s.t0_ns) / 1e9
        ax_3.plot(X[:, 0], X[:, 1], X[:, 2], color='0.35', lw=1.0, alpha=0.7)
        sc = ax_3.scatter(X[:, 0], X[:, 1], X[:, 2], c=tp, cmap='viridis', s=6, depthshade=False)
        # a hollow ring, so an end marker on the same spot (a program back home) shows inside
        ax_3.scatter(*X[0], facecolors='none', edgecolors='tab:green', linewidths=2.2, s=140,
                     marker='o', label='start', depthshade=False)
        ax_3.scatter(*X[-1], color='tab:red', s=70, marker='X', label='end', depthshade=False)
        lo, hi = X.min(axis=0), X.max(axis=0)
        mid, half = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 1.0) * 1.1
        ax_3.set_xlim(mid[0] - half, mid[0] + half)
        ax_3.set_ylim(mid[1] - half, mid[1] + half)
        ax_3.set_zlim(mid[2] - half, mid[2] + half)
        ax_3.set_box_aspect((1, 1, 1))
        cb = fig.colorbar(sc, ax=ax_3, shrink=0.5, pad=0.02, location='bottom',
                          fraction=0.04, aspect=40)
        cb.set_label('time since start of the bag [s]')
        ax_3.legend(loc='upper right', fontsize=9)
    else:
        ax_3.text2D(0.5, 0.5, 'no control point pose in this bag', ha='center',
                    transform=ax_3.transAxes, color='0.4')
    ax_3.set_title(f'control point path  ({pt or "-"})', fontsize=11, y=1.0, pad=-4)
    ax_3.set_xlabel('x [mm]')
    ax_3.set_ylabel('y [mm]')
    ax_3.set_zlabel('z [mm]')
