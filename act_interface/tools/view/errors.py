"""The one error of ``actctl view``: the page cannot be served or shown (the fix is in the
message)."""

from __future__ import annotations

from act_interface.errors import ActError

__all__ = ['ViewError']


class ViewError(ActError):
    """The view cannot start or show what it was asked: a bad ``--host`` / ``--token``, a
    robot model it cannot read, a mesh it cannot find, a bag without an arm...

    :ivar problem: what is wrong.
    :ivar fix: what the user can do about it ('' when nothing obvious).
    """

    def __init__(self, problem: str, fix: str = ''):
        super().__init__(f'{problem}; {fix}' if fix else problem)
        self.problem = problem
        self.fix = fix
