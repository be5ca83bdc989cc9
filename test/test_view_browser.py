"""actctl view in a real headless Chromium (Debian's package, driven by Playwright): the page
of a live node, its controls, its access rule, and a bag on its timeline.

One node (in-process, real DDS on loopback) and one ``actctl view`` process are shared by the
module; every wait is on a condition (the page's text, the node's state), never a fixed time.
"""

import re
import urllib.error
import urllib.request

import pytest
from ros_helpers import arm_fixture, wait_until
from view_helpers import (
    PAGE_WAIT_S,
    SCENE_REGION,
    Browser,
    ViewProcess,
    page_stamp,
    screenshot,
    wait_changed,
    wait_connected,
    wait_page,
    wait_stable,
)

pytestmark = [pytest.mark.ros, pytest.mark.slow]
NS = '/viewarm'
TOKEN = 'view-test-token-0123456789'
#: Pixels that must change in the scene for "the arm is there / moved" (the arm covers some
#: 20,000 px of the 1280 x 800 page; noise from software GL is none: same frame, same pixels).
MIN_CHANGED_PX = 1500


arm = arm_fixture('articulated_6axis', NS, time_scale=4.0)


@pytest.fixture(scope='module')
def browser():
    b = Browser()
    yield b
    b.close()


@pytest.fixture(scope='module')
def view(arm):
    proc = ViewProcess('-n', NS, '--port', '0')
    yield proc
    assert proc.stop() == 0, ''.join(proc.stderr)


@pytest.fixture(scope='module')
def page(browser, view):
    page = browser.page(view.url)
    wait_connected(page)
    wait_page(lambda: page_stamp(page), 'the page shows joint_states')
    wait_page(lambda: 'state 0x' in page.inner_text('body'), 'the page shows the status')
    return page


def body(page) -> str:
    return page.inner_text('body')


def test_the_page_loads_from_this_machine_alone_without_console_errors(page, view):
    assert page.console_errors == [], page.console_errors
    host = view.url.split('/')[2]
    assert page.request_hosts == {host}, page.request_hosts     # nothing from a CDN
    text = body(page)
    for words in (NS, 'state 0x', 'queue', 'speed ratio joint', 'soft-limit box'):
        assert words in text, (words, text)


def test_the_screenshot_shows_the_arm(page):
    shown = wait_stable(page)
    page.get_by_text('Show arm').first.click()          # the checkbox's label: hides the arm
    hidden = wait_changed(page, shown, 'the scene changes when the arm is hidden',
                          SCENE_REGION, MIN_CHANGED_PX)
    page.get_by_text('Show arm').first.click()
    wait_changed(page, hidden, 'the arm comes back', SCENE_REGION, MIN_CHANGED_PX)


def test_after_a_move_the_arm_is_drawn_elsewhere(page, arm):
    arm.reset()
    arm.ok('setSpeedJoint', spd_ratio=100)
    wait_page(lambda: re.search(r'joints \[0\.00, ', body(page)), 'the page shows home')
    before = screenshot(page)
    res = arm.client.move('movePTPJointRel', joint_points=[90.0, -20.0, 0.0, 0.0, 0.0, 0.0])
    assert res.return_id.id == 0, res.return_id.comment
    wait_page(lambda: re.search(r'joints \[90\.00, -20\.00', body(page)),
              'the page shows the arm at J1 90, J2 -20')
    wait_changed(page, before, 'the arm drawn where it moved', SCENE_REGION, MIN_CHANGED_PX)
    assert page.console_errors == [], page.console_errors


def test_servo_on_button_turns_the_servo_on(page, arm):
    arm.reset()
    arm.ok('servoOFF')
    arm.wait_state(lambda st: not st & 0x01, 'servo off')
    page.get_by_role('button', name='Servo ON', exact=True).click()
    arm.wait_state(lambda st: st & 0x01, 'servo on after the page\'s click')
    wait_page(lambda: 'servoON: OK (0)' in body(page), 'the page shows servoON\'s answer')


def test_jog_buttons_move_one_joint_and_the_tcp_by_the_step(page, arm):
    arm.reset()
    arm.ok('setSpeedJoint', spd_ratio=50)
    arm.ok('setSpeedCartesian', spd_ratio=50)
    j0 = arm.joints()
    page.get_by_role('button', name='J2 +', exact=True).click()
    wait_page(lambda: 'movePTPJointRel: OK (0)' in body(page), 'the jog\'s answer')
    arm.wait_idle()
    wait_until(lambda: abs(arm.joints()[1] - j0[1] - 5.0) < 0.01, what='J2 5 deg further')
    j1 = arm.joints()
    assert abs(j1[0] - j0[0]) < 0.01 and abs(j1[2] - j0[2]) < 0.01
    p0, _ = arm.pose()
    page.get_by_role('button', name='Z -', exact=True).click()
    wait_page(lambda: 'moveLinearCartesianRel: OK (0)' in body(page), 'the Z jog\'s answer')
    arm.wait_idle()
    wait_until(lambda: abs(arm.pose()[0][2] - (p0[2] - 5.0)) < 0.01, what='tcp z 5 mm lower')


def test_a_refused_call_shows_its_return_id_and_comment(page, arm):
    arm.reset()
    arm.ok('setSpeedJoint', spd_ratio=0)             # motions now refused: STATUS_ERR
    page.get_by_role('button', name='Home', exact=True).click()
    wait_page(lambda: re.search(r'goHome: STATUS_ERR \(-2\) - .*setSpeedJoint', body(page)),
              'goHome refused with its reason')


def test_another_host_refuses_without_the_token_and_read_only_commands_nothing(
        browser, arm):
    """127.0.0.2 is loopback on Linux (nothing leaves the machine) but not one of the three
    spellings that need no token: the page requires it."""
    from websockets.exceptions import InvalidStatus
    from websockets.sync.client import connect
    proc = ViewProcess('-n', NS, '--port', '0', '--host', '127.0.0.2', '--token', TOKEN,
                       '--read-only')
    try:
        assert proc.url.startswith('http://127.0.0.2:') and proc.url.endswith(
            f'?token={TOKEN}')
        bare = proc.url.split('?')[0]
        with pytest.raises(urllib.error.HTTPError) as err:
            urllib.request.urlopen(bare, timeout=PAGE_WAIT_S)
        assert err.value.code == 403
        with pytest.raises(InvalidStatus) as refused:
            connect(bare.replace('http://', 'ws://'), subprotocols=['viser-v1.1.1'],
                    open_timeout=PAGE_WAIT_S)
        assert refused.value.response.status_code == 403
        page = browser.page(proc.url)          # with the token: the page and its websocket
        wait_connected(page)
        wait_page(lambda: 'read-only' in body(page), 'the read-only notice')
        assert page.get_by_role('button', name='Servo ON', exact=True).count() == 0
        assert page.get_by_role('button', name='J1 +', exact=True).count() == 0
        assert page.console_errors == [], page.console_errors
        page.close()
    finally:
        assert proc.stop() == 0, ''.join(proc.stderr)


def test_a_bag_plays_pauses_and_scrubs_from_its_own_robot_model(browser):
    import os
    bag = os.path.join(os.path.dirname(__file__), '..', 'bags', 'samples',
                       'demo_articulated_6axis.mcap')
    proc = ViewProcess(bag, '--port', '0')
    try:
        page = browser.page(proc.url)
        wait_connected(page)
        start = wait_page(lambda: page_stamp(page), 'the bag\'s first joint_states')
        first = screenshot(page)
        page.get_by_role('button', name='Play', exact=True).click()
        wait_page(lambda: page_stamp(page) > start + 2.0, 'playing: two bag seconds shown')
        page.get_by_role('button', name='Pause', exact=True).click()

        def still() -> bool:
            a = page_stamp(page)
            page.wait_for_timeout(300)       # one look 0.3 s later: unchanged while paused
            return a == page_stamp(page)
        wait_page(still, 'paused: the time stands')
        # scrub by typing a time: the demo picks beside its home pose at 2.5 s
        page.locator('.mantine-NumberInput-input').first.fill('2.5')
        wait_page(lambda: abs(page_stamp(page) - (start + 2.5)) < 0.02, 'scrubbed to 2.5 s')
        wait_changed(page, first, 'the arm drawn where the bag has it at 2.5 s', SCENE_REGION,
                     MIN_CHANGED_PX)
        slider = page.get_by_role('slider').first
        slider.focus()
        slider.press('End')
        wait_page(lambda: page_stamp(page) > start + 6.0, 'scrubbed to the end')
        slider.press('Home')
        wait_page(lambda: abs(page_stamp(page) - start) < 0.02, 'scrubbed back to the start')
        assert 'Servo ON' not in body(page) and page.console_errors == [], page.console_errors
        page.close()
    finally:
        assert proc.stop() == 0, ''.join(proc.stderr)
