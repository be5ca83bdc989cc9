"""The one error of ``actctl render``: the bag cannot be drawn (the fix is in the message)."""

from __future__ import annotations

from act_interface.errors import ActError

__all__ = ['RenderError']


class RenderError(ActError):
    """The bag cannot be drawn: no robot model in it, no joint states, an ambiguous namespace,
    a model with meshes, no video encoder...

    :ivar problem: what is wrong.
    :ivar fix: what the user can do about it ('' when nothing obvious).
    """

    def __init__(self, problem: str, fix: str = ''):
        super().__init__(f'{problem}; {fix}' if fix else problem)
        self.problem = problem
        self.fix = fix
