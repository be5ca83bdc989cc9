"""Conservative advancement: prove stretches of a path free, check configurations only near
contact.

:func:`walk` goes along a path from ``u = 0`` to ``1`` over the configurations of its dense
sampling (:func:`~act_interface.collision.path_sampling.densify`: no two consecutive ones more than
1 deg / 2 mm per joint and 2 mm per link origin apart), but without visiting them all.  For a
stretch between two configurations ``a`` and ``b`` it knows, per checked pair ``p``, the
signed distances ``d_p(a)``, ``d_p(b)`` and a bound of how fast they can change
(:class:`~act_interface.collision.clearance.Clearance`: ``|d_p(x) - d_p(y)| <= rates_p @ travel``,
``travel`` the joints' travel between ``x`` and ``y``).  Along the stretch ``d_p`` is then at
least ``(d_p(a) + d_p(b) - rates_p @ travel(a, b)) / 2``; when that is at least
:data:`CLEARANCE_M` for every pair, every configuration of the stretch keeps that clearance
(the stretch is *proved*) and the samples inside it are skipped.  Otherwise the stretch is
halved, down to consecutive samples, which are both visited: the dense sampling's own check
where the arm comes close.  A pair proved on a stretch is proved on its parts: the halves only
measure the pairs their parent stretch did not prove.

The proof assumes each joint monotone between the path's breaks
(:class:`~act_interface.collision.path_sampling.JointPath`), exactly for waypoints and for
:class:`~act_interface.collision.path_sampling.MonotonePieces`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from act_interface import errors
from act_interface.collision.path_sampling import (
    MAX_SAMPLES,
    JointPath,
    SamplingBound,
    split_interval,
)

__all__ = ['CLEARANCE_M', 'Node', 'WalkStats', 'walk']

#: clearance a proved stretch keeps to everything checked, m.  Bullet's shapes are the exact
#: ones shrunk by its margin, so a pair it finds touching (0.1 mm) is that close by coal too;
#: 1 mm leaves room for both engines' tolerances.
CLEARANCE_M = 1e-3


@dataclass(eq=False)
class Node:
    """A configuration of the path: its parameter, joints, and what was measured there."""

    u: float
    q: np.ndarray
    d: np.ndarray                   # signed distance of each moving pair, m (inf: not measured)
    known: np.ndarray               # which of them were measured
    p: np.ndarray | None = None     # link origins (sampling bound), m


@dataclass
class WalkStats:
    """What one walk measured: configurations where distances were measured and how many
    pair distances in all, link origins computed, configurations visited (given to
    ``visit``), of those how many near, and the proved stretches (``(u0, u1)`` each)."""

    distances: int = 0
    pair_distances: int = 0
    origins: int = 0
    visited: int = 0
    near: int = 0
    proved: list = field(default_factory=list)


def walk(path: JointPath, bound: SamplingBound, rates: np.ndarray,
         distances: Callable[[np.ndarray, np.ndarray | None], np.ndarray],
         origins: Callable[[np.ndarray], np.ndarray],
         visit: Callable[[Node, bool, bool], object], stats: WalkStats | None = None):
    """Walk ``path``; return the first result of ``visit`` that is not ``None``, else None.

    :param rates: ``(pairs, n)`` rate bounds of the pairs ``distances`` measures.
    :param distances: ``(q, rows) -> (len(rows),)`` signed distances of those pairs (``rows``
        ``None``: all), m.
    :param origins: ``q -> (L, 3)`` link origins (the sampling bound's forward kinematics).
    :param visit: ``(node, near, step) -> result | None``, called in path order for the start
        and for every sample the walk stops at: the end of each proved stretch, and each sample
        where the stretch before it could not be proved (``step``: it follows the sample
        visited before it in the dense sampling; ``near``: some pair is closer than
        :data:`CLEARANCE_M` there; ``node.d`` is ``inf`` for the pairs proved on a stretch
        around it).  Samples inside proved stretches keep at least :data:`CLEARANCE_M` to
        everything.
    :raises errors.ActValueError: the path jumps (as :func:`densify`).
    """
    stats = WalkStats() if stats is None else stats
    w = _Walker(path, bound, rates, distances, origins, stats)
    grid = path.grid
    for u, q in zip(grid.tolist(), path.grid_q):
        w.nodes[u] = w.new_node(u, q)
    everything = np.arange(len(rates))
    start = w.measure(w.nodes[float(grid[0])], everything)
    near = w.near(start, everything)
    stats.visited += 1
    stats.near += near
    hit = visit(start, near, False)
    if hit is not None or len(grid) == 1:
        return hit
    stack = [(grid, 0, len(grid) - 1, everything)]
    while stack:
        us, i, j, active = stack.pop()
        a, b = w.node(float(us[i]), active), w.node(float(us[j]), active)
        left = w.unproved(a, b, active)
        step = left.size > 0
        if not step:
            stats.proved.append((a.u, b.u))
        else:
            if j > i + 1:                    # halve the stretch (by sample index)
                mid = (i + j) // 2
                stack.append((us, mid, j, left))
                stack.append((us, i, mid, left))
                continue
            ratio = w.ratio(a, b)
            if ratio > 1.0:                  # one interval of the sampling: its samples
                inner = split_interval(a.u, b.u, ratio)
                if len(w.nodes) + len(inner) > MAX_SAMPLES:
                    raise errors.ActValueError(f'the path needs more than {MAX_SAMPLES} '
                                               f'samples to meet the sampling bound (does '
                                               f'it jump?)')
                stack.append((np.concatenate([[a.u], inner, [b.u]]), 0, len(inner) + 1,
                              left))
                continue
        near = step and w.near(b, left)
        stats.visited += 1
        stats.near += near
        hit = visit(b, near, step)
        if hit is not None:
            return hit
    return None


class _Walker:
    """The nodes of one walk and what is measured at them."""

    def __init__(self, path, bound, rates, distances, origins, stats):
        self.path, self.bound, self.rates = path, bound, rates
        self._distances, self._origins, self.stats = distances, origins, stats
        self.nodes: dict[float, Node] = {}
        self._pairs = len(rates)

    def new_node(self, u: float, q: np.ndarray) -> Node:
        return Node(u, q, np.full(self._pairs, np.inf), np.zeros(self._pairs, dtype=bool))

    def node(self, u: float, rows: np.ndarray) -> Node:
        """The node at ``u``, the distances of ``rows`` measured."""
        nd = self.nodes.get(u)
        if nd is None:
            nd = self.nodes[u] = self.new_node(u, self.path.evaluate(np.array([u]))[0])
        return self.measure(nd, rows)

    def measure(self, nd: Node, rows: np.ndarray) -> Node:
        missing = rows[~nd.known[rows]]
        if missing.size:
            whole = missing.size == self._pairs
            nd.d[missing] = self._distances(nd.q, None if whole else missing)
            nd.known[missing] = True
            self.stats.distances += 1
            self.stats.pair_distances += missing.size
        return nd

    @staticmethod
    def near(nd: Node, rows: np.ndarray) -> bool:
        """Some pair of ``rows`` is closer than the clearance at ``nd``."""
        return bool(rows.size) and float(nd.d[rows].min()) < CLEARANCE_M

    def unproved(self, a: Node, b: Node, rows: np.ndarray) -> np.ndarray:
        """The pairs of ``rows`` not proved to keep :data:`CLEARANCE_M` from ``a`` to
        ``b``."""
        if rows.size == 0:
            return rows
        da, db = a.d[rows], b.d[rows]
        need = self.rates[rows] @ self.path.travel(a.u, a.q, b.u, b.q)
        ok = (da + db - need >= 2.0 * CLEARANCE_M) & (da >= CLEARANCE_M) & (db >= CLEARANCE_M)
        return rows[~ok]

    def ratio(self, a: Node, b: Node) -> float:
        """How many times the interval from ``a`` to ``b`` breaks the sampling bound."""
        for nd in (a, b):
            if nd.p is None:
                nd.p = self._origins(nd.q)
                self.stats.origins += 1
        return float(self.bound.ratios(np.array([a.q, b.q]), np.array([a.p, b.p]))[0])
