"""The conformance kit's re-measurement of path durations (pure: no node, no ROS).

A stall only lengthens a measured motion, so a set of durations that fails its check is
measured again and each duration's shortest is kept; a node that does not honour the setting
fails every attempt (and the check with it)."""

from act_interface.tools.conformance_settings import DURATION_ATTEMPTS, SettingsChecks


def _measurer(runs):
    calls = []

    def measure():
        calls.append(1)
        return list(runs[len(calls) - 1])
    return measure, calls


def test_a_stalled_measurement_is_measured_again_and_the_shortest_kept():
    # the second duration of the first attempt stalled 0.25 s; the second attempt fits
    measure, calls = _measurer([(1.19, 0.94), (1.21, 0.69), (9.0, 9.0)])
    got = SettingsChecks._shortest(measure, lambda t: abs((t[0] - t[1]) - 0.5) < 0.05)
    assert got == [1.19, 0.69] and len(calls) == 2


def test_a_fitting_measurement_is_taken_at_once():
    measure, calls = _measurer([(1.2, 0.7)])
    assert SettingsChecks._shortest(measure, lambda t: True) == [1.2, 0.7]
    assert len(calls) == 1


def test_a_setting_not_honoured_fails_every_attempt():
    # the node ignores the speed: the durations never differ, however often measured
    runs = [(1.2, 1.2)] * DURATION_ATTEMPTS + [(0.0, 0.0)]
    measure, calls = _measurer(runs)
    got = SettingsChecks._shortest(measure, lambda t: t[0] - t[1] > 0.4)
    assert got == [1.2, 1.2] and len(calls) == DURATION_ATTEMPTS
