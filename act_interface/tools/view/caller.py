"""The calls of one arm's page controls, one at a time, in the order clicked, off the web
server's threads; and the facts the page asks now and then (the soft-limit box, the base
offset, the robot's axes).

A click queues a :class:`~act_interface.tools.view.commands.Command`; the worker calls it
through :class:`~act_interface.ros.client.ActClient` (the node's services: every rule of the
node applies) and hands the :class:`~act_interface.tools.view.commands.Answer` to the page.  A
page opened ``--read-only`` has no caller that commands: :meth:`Caller.submit` refuses.
"""

from __future__ import annotations

import collections
import dataclasses
import queue
import threading
import time

import numpy as np

from act_interface.tools.view.commands import Answer, Command

__all__ = ['ANSWERS_KEPT', 'ArmFacts', 'Caller']

#: Answers kept for the page (newest first).
ANSWERS_KEPT = 8
#: Clicks waiting at most; more are refused (the answer says so) instead of piling up jogs.
QUEUE_DEPTH = 8
_FACTS_PERIOD_S = 2.0
_CALL_TIMEOUT_S = 10.0


@dataclasses.dataclass
class ArmFacts:
    """What the page asks the node (``None``: not known yet); ACT units as the node answers."""

    axis_num: int | None = None
    manip: str = ''
    units: str = 'mm_deg'
    box_lower_upper: tuple | None = None    # ((x, y, z) lower, (x, y, z) upper), ACT units
    base_offset: np.ndarray | None = None   # 3x4 HgMatrix of getBaseOffset
    prismatic: tuple = ()                   # per arm axis: True for a prismatic joint


class Caller:
    """One worker thread per arm.

    :param client: a connected-or-not ``ActClient`` of the arm's namespace.
    :param read_only: refuse every command (facts are still asked).
    :param on_answer: called (in the worker) with each :class:`Answer`.
    """

    def __init__(self, client, read_only: bool = False, on_answer=None):
        self.client = client
        self.read_only = read_only
        self.on_answer = on_answer or (lambda answer: None)
        self.facts = ArmFacts()
        self.answers: collections.deque[Answer] = collections.deque(maxlen=ANSWERS_KEPT)
        self._queue: queue.Queue[Command | None] = queue.Queue(maxsize=QUEUE_DEPTH)
        self._stopping = threading.Event()
        self._facts_due = 0.0
        self._thread = threading.Thread(target=self._run, name='act_view_caller', daemon=True)

    def start(self) -> Caller:
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stopping.set()
        try:
            self._queue.put_nowait(None)
        except queue.Full:
            pass
        self._thread.join(timeout=_CALL_TIMEOUT_S + 2.0)

    def submit(self, command: Command) -> bool:
        """Queue a call; False (and an answer saying why) when refused."""
        if self.read_only:
            self._answer(Answer(command.button, command.operation, None,
                                'the page is read-only (--read-only): nothing is commanded',
                                time.time()))
            return False
        try:
            self._queue.put_nowait(command)
        except queue.Full:
            self._answer(Answer(command.button, command.operation, None,
                                f'{QUEUE_DEPTH} calls are still waiting: click again once '
                                f'they are answered', time.time()))
            return False
        return True

    def refresh_facts(self) -> None:
        """Ask the facts again at the next chance (after a call that may change them)."""
        self._facts_due = 0.0

    # -- the worker ---------------------------------------------------------------------------

    def _answer(self, answer: Answer) -> None:
        self.answers.appendleft(answer)
        self.on_answer(answer)

    def _run(self) -> None:
        while not self._stopping.is_set():
            wait = max(0.0, self._facts_due - time.monotonic())
            try:
                command = self._queue.get(timeout=min(wait, 0.5) if wait else 0.001)
            except queue.Empty:
                command = None
            if self._stopping.is_set():
                return
            if command is not None:
                self._call(command)
                self._facts_due = 0.0
            elif time.monotonic() >= self._facts_due:
                self._ask_facts()
                self._facts_due = time.monotonic() + _FACTS_PERIOD_S

    def _call(self, command: Command) -> None:
        from act_interface.ros.client import ActCallError  # noqa: PLC0415
        try:
            res = self.client.call(command.operation, timeout=_CALL_TIMEOUT_S,
                                   **command.kwargs())
            answer = Answer(command.button, command.operation, int(res.return_id.id),
                            res.return_id.comment, time.time())
        except ActCallError as exc:
            answer = Answer(command.button, command.operation, None, str(exc), time.time())
        except Exception as exc:  # noqa: BLE001 - a bad request field: shown, never a crash
            answer = Answer(command.button, command.operation, None,
                            f'{type(exc).__name__}: {exc}', time.time())
        self._answer(answer)

    def _ask_facts(self) -> None:
        from act_interface.ros.client import ActCallError  # noqa: PLC0415
        facts = self.facts
        try:
            if facts.axis_num is None:
                info = self.client.call('getManipInfo', timeout=_CALL_TIMEOUT_S).m_info
                facts.axis_num = int(info.axis_num)
                facts.manip = f'{info.manufactur} {info.type}'.strip()
            box = self.client.call('getSoftLimitCartesian', timeout=_CALL_TIMEOUT_S)
            if box.return_id.id == 0:
                limits = (box.x_limit, box.y_limit, box.z_limit)
                facts.box_lower_upper = (tuple(v.lower for v in limits),
                                         tuple(v.upper for v in limits))
            offset = self.client.call('getBaseOffset', timeout=_CALL_TIMEOUT_S)
            if offset.return_id.id == 0:
                facts.base_offset = np.asarray(offset.offset.data, dtype=float).reshape(3, 4)
        except ActCallError:
            pass   # the node is not (yet) there: asked again later; the panel shows its absence
