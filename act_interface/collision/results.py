"""What the planning-time collision checks answer: a colliding pair, the first colliding
configuration of a path, and which contacts count along a path."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from act_interface.units import MM_PER_M

__all__ = ['Collision', 'PathCollision', 'StartContacts']


@dataclass(frozen=True)
class Collision:
    """A colliding pair: touching (0.1 mm), or within the margin of the floor or a box.

    :ivar kind: ``'self'`` (two links of the arm), ``'floor'`` or ``'object'`` (a box).
    :ivar link_a: the arm link (URDF name).
    :ivar link_b: the other arm link, ``'floor'`` or the box name.
    :ivar distance_m: signed distance, m (negative: penetration depth).
    """

    kind: str
    link_a: str
    link_b: str
    distance_m: float

    def __str__(self) -> str:
        return (f'{self.kind}: {self.link_a} - {self.link_b} '
                f'({self.distance_m * MM_PER_M:.2f} mm)')


class PathCollision:
    """The first colliding configuration of a path.

    :ivar index: its index among the samples of :meth:`CollisionWorld.sample` (or of the
        samples given to :meth:`CollisionWorld.check_path`).  The swept check does not visit
        every sample, so it counts them on first access (the path is sampled then, while the
        world is open).
    :ivar fraction: where on the path, 0..1 (the path parameter ``u`` of the sample, or
        ``index / (samples - 1)`` when only the samples were given).
    :ivar q: its joint values (rad | m).
    :ivar collision: the worst pair there.
    """

    __slots__ = ('_index', 'fraction', 'q', 'collision')

    def __init__(self, index, fraction: float, q: np.ndarray, collision: Collision):
        self._index = index       # an int, or a function that counts it
        self.fraction = fraction
        self.q = q
        self.collision = collision

    @property
    def index(self) -> int:
        if callable(self._index):
            self._index = int(self._index())
        return self._index

    def __str__(self) -> str:
        return (f'collision at {self.fraction * 100.0:.1f} % of the path (sample '
                f'{self.index}, joints {np.round(self.q, 6).tolist()}): {self.collision}')


class StartContacts:
    """Which contacts count along a path, configuration by configuration in path order.

    Every contact counts; with ``leave``, a pair touching at the start does not while the arm
    moves out of it (after alarm 0x401, say), and counts again once it has come free (not
    touching at a checked configuration).  ``moving``: the pairs the clearance measures (a
    configuration where they all keep it frees those; the others never change).
    """

    def __init__(self, leave: bool, moving: frozenset):
        self.leave, self.moving = leave, moving
        self.start: frozenset | None = None
        self.released: set = set()

    def hit(self, pairs: list[Collision] | None) -> Collision | None:
        """The pair that counts at the next configuration (``pairs``: its touching pairs, the
        worst first; ``None``: no moving pair touches), or None."""
        if self.start is None:           # the start
            if pairs and not self.leave:
                return pairs[0]
            self.start = frozenset((c.link_a, c.link_b) for c in pairs or ())
            return None
        if pairs is None:
            self.released |= self.start & self.moving
            return None
        self.released |= self.start - {(c.link_a, c.link_b) for c in pairs}
        for c in pairs:
            key = (c.link_a, c.link_b)
            if key not in self.start or key in self.released:
                return c
        return None
