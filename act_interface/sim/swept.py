"""Conservative advancement: prove stretches of a path free, check configurations only near
contact.

:func:`walk` goes along a path from ``u = 0`` to ``1`` over the configurations of its dense
sampling (:func:`~act_interface.sim.path_sampling.densify`: no two consecutive ones more than
1 deg / 2 mm per joint and 2 mm per link origin apart), but without visiting them all.  For a
stretch between two configurations ``a`` and ``b`` it knows, per checked pair ``p``, the
signed distances ``d_p(a)``, ``d_p(b)`` and a bound of how fast they can change
(:class:`~act_interface.sim.clearance.Clearance`: ``|d_p(x) - d_p(y)| <= rates_p @ travel``,
``travel`` the joints' travel between ``x`` and ``y``).  Along the stretch ``d_p`` is then at
least ``(d_p(a) + d_p(b) - rates_p @ travel(a, b)) / 2``; when that is at least
:data:`CLEARANCE_M` for every pair, every configuration of the stretch keeps that clearance
(the stretch is *proved*) and the samples inside it are skipped.  Otherwise the stretch is
halved, down to consecutive samples, which are both visited: the dense sampling's own check
where the arm comes close.

The proof assumes each joint monotone between the path's breaks
(:class:`~act_interface.sim.path_sampling.JointPath`), exactly for waypoints and for
:class:`~act_interface.sim.path_sampling.MonotonePieces`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from act_interface import errors
from act_interface.sim.path_sampling import MAX_SAMPLES, JointPath, SamplingBound, split_interval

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
    d: np.ndarray | None = None     # signed distance of every moving pair, m
    d_min: float = np.inf           # the smallest of them
    p: np.ndarray | None = None     # link origins (sampling bound), m

    @property
    def near(self) -> bool:
        """Some pair is closer than the clearance (contact must be checked here)."""
        return self.d_min < CLEARANCE_M


@dataclass
class WalkStats:
    """What one walk measured: configurations whose distances were computed, link origins
    computed, configurations visited (given to ``visit``) and of those how many near."""

    distances: int = 0
    origins: int = 0
    visited: int = 0
    near: int = 0


def walk(path: JointPath, bound: SamplingBound, rates: np.ndarray,
         distances: Callable[[np.ndarray], np.ndarray],
         origins: Callable[[np.ndarray], np.ndarray],
         visit: Callable[[Node, bool], object], stats: WalkStats | None = None):
    """Walk ``path``; return the first result of ``visit`` that is not ``None``, else None.

    :param rates: ``(pairs, n)`` rate bounds of the pairs ``distances`` measures.
    :param distances: ``q -> (pairs,)`` signed distances, m.
    :param origins: ``q -> (L, 3)`` link origins (the sampling bound's forward kinematics).
    :param visit: ``(node, near, step) -> result | None``, called in path order for the start
        and for every sample the walk stops at: the end of each proved stretch, and each sample
        where the stretch before it could not be proved (``step``: it follows the sample
        visited before it in the dense sampling; ``near``: some pair is closer than
        :data:`CLEARANCE_M` there).  Samples inside proved stretches keep at least
        :data:`CLEARANCE_M` to everything.
    :raises errors.ActValueError: the path jumps (as :func:`densify`).
    """
    stats = WalkStats() if stats is None else stats
    w = _Walker(path, bound, rates, distances, origins, stats)
    grid = path.grid
    for u, q in zip(grid.tolist(), path.grid_q):
        w.nodes[u] = Node(u, q)
    start = w.nodes[float(grid[0])]
    w.measure(start)
    stats.visited += 1
    stats.near += start.near
    hit = visit(start, start.near, False)
    if hit is not None or len(grid) == 1:
        return hit
    stack = [(grid, 0, len(grid) - 1, True)]
    while stack:
        us, i, j, try_proof = stack.pop()
        a, b = w.node(float(us[i])), w.node(float(us[j]))
        step = not (try_proof and w.proved(a, b))
        if step:
            if j > i + 1:                    # halve the stretch (by sample index)
                mid = (i + j) // 2
                stack.append((us, mid, j, True))
                stack.append((us, i, mid, True))
                continue
            ratio = w.ratio(a, b)
            if ratio > 1.0:                  # one interval of the sampling: its samples
                inner = split_interval(a.u, b.u, ratio)
                stack.append((np.concatenate([[a.u], inner, [b.u]]), 0, len(inner) + 1,
                              False))
                if len(w.nodes) + len(inner) > MAX_SAMPLES:
                    raise errors.ActValueError(f'the path needs more than {MAX_SAMPLES} '
                                               f'samples to meet the sampling bound (does '
                                               f'it jump?)')
                continue
        near = b.near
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

    def node(self, u: float) -> Node:
        """The node at ``u``, its distances measured."""
        nd = self.nodes.get(u)
        if nd is None:
            nd = self.nodes[u] = Node(u, self.path.evaluate(np.array([u]))[0])
        return self.measure(nd)

    def measure(self, nd: Node) -> Node:
        if nd.d is None:
            nd.d = self._distances(nd.q)
            if nd.d.size:
                nd.d_min = float(nd.d.min())
            self.stats.distances += 1
        return nd

    def proved(self, a: Node, b: Node) -> bool:
        """Every pair keeps :data:`CLEARANCE_M` on the stretch from ``a`` to ``b``."""
        if a.d_min < CLEARANCE_M or b.d_min < CLEARANCE_M:
            return False
        if a.d.size == 0:
            return True
        need = self.rates @ self.path.travel(a.u, a.q, b.u, b.q)
        return float((a.d + b.d - need).min()) >= 2.0 * CLEARANCE_M

    def ratio(self, a: Node, b: Node) -> float:
        """How many times the interval from ``a`` to ``b`` breaks the sampling bound."""
        for nd in (a, b):
            if nd.p is None:
                nd.p = self._origins(nd.q)
                self.stats.origins += 1
        return float(self.bound.ratios(np.array([a.q, b.q]), np.array([a.p, b.p]))[0])
