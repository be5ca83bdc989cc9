"""The collision alarm (0x401) after clearAlarms: a contact that persists, or flickers in and
out from one cycle to the next (a blocked arm resting on the floor), is acknowledged and does
not raise the alarm again; a pair apart for ``CONTACT_MEMORY_CYCLES`` and touching again does.
The safety monitor of a real core, fed the contacts the test wants."""

from dataclasses import dataclass

from safety_helpers import fresh_monitor

from act_interface.codes import ALARM_COLLISION
from act_interface.core.safety import CONTACT_MEMORY_CYCLES


@dataclass(frozen=True)
class _Contact:
    kind: str
    link_a: str
    link_b: str

    def __str__(self) -> str:
        return f'{self.kind}: {self.link_a} - {self.link_b}'


class _Contacts:
    """What the monitor asks a backend for: the contacts of this cycle, no e-stop."""

    emergency_stop_active = False

    def __init__(self) -> None:
        self.now: list = []

    def contacts(self) -> list:
        return self.now


def test_a_flickering_contact_stays_acknowledged_a_new_one_alarms():
    with fresh_monitor() as (core, sim, snap, monitor, raised):
        backend = _Contacts()
        finger = _Contact('floor', 'gripper_finger', 'floor')
        other = _Contact('floor', 'link5', 'floor')

        def cycle(*contacts):
            backend.now = list(contacts)
            monitor.check(snap, backend, {code: None for code in raised}, True, snap.q,
                          core.settings)

        cycle(finger)
        assert raised == [ALARM_COLLISION]
        raised.clear()
        cycle()                     # clearAlarms comes in a cycle the finger is apart
        monitor.acknowledge({})
        for k in range(3 * CONTACT_MEMORY_CYCLES):   # on, off, on...: the same contact
            cycle(*([finger] if k % 3 else []))
        assert raised == []
        cycle(finger, other)        # a new pair touches: the alarm again
        assert raised == [ALARM_COLLISION]
        raised.clear()
        monitor.acknowledge({})
        for _ in range(CONTACT_MEMORY_CYCLES):       # both apart long enough...
            cycle()
        cycle(finger)               # ...then touching again is a new collision
        assert raised == [ALARM_COLLISION]

