"""README's picture of the page: ``make view-picture`` (``python scripts/view_picture.py OUT.png``).

The node on the simulated 6-axis arm with the demo's cell, the demo program's preparation and
pick (so the trail, the tool offset and the status have something to show), ``actctl view`` on
a free port, and Debian's headless Chromium (Playwright) taking the screenshot.  DDS on
loopback (forced), a ROS domain of its own.
"""

from __future__ import annotations

import argparse
import pathlib
import re
import sys

REPO = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / 'test'))

from act_interface.ros import env as ros_env  # noqa: E402

ros_env.configure(claim_domain=True, force_loopback=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('output', help='the PNG to write')
    a = ap.parse_args(argv)
    import rclpy
    from view_helpers import Browser, ViewProcess, page_stamp, wait_connected, wait_page

    from act_interface.ros.client import ActClient, carpos, hg
    from act_interface.tools.demo import LAYOUTS, start_node, stop_node
    layout = LAYOUTS['default']
    node = start_node('articulated_6axis', '/demo', None,
                      extra=['-p', f'objects:={layout["objects"]}'])
    rclpy.init()
    client = ActClient('/demo', node_name='view_picture')
    view = browser = None
    try:
        assert client.wait_for_node(timeout=120.0), 'the node did not come up'
        view = ViewProcess('-n', '/demo', '--port', '0')
        browser = Browser()
        page = browser.page(view.url)
        wait_connected(page)
        wait_page(lambda: page_stamp(page), 'the page shows the arm')
        for name, fields in (('servoON', {}), ('setSpeedJoint', {'spd_ratio': 60}),
                             ('setSpeedCartesian', {'spd_ratio': 40}),
                             ('setControlPointOffset', {'offset': hg([0.0, 0.0, 90.0])})):
            client.call(name, **fields)
        p0 = client.call('getFeedbackPosCartesian').pos.car_pos.data
        x0, y0, z0 = p0[3], p0[7], p0[11]
        rpy = (180.0, 0.0, 180.0)
        for xyz in ((x0 + 58, y0 - 150, z0 - 68), (x0 + 58, y0 - 150, z0 - 148),
                    (x0 + 58, y0 - 150, z0 - 68)):
            client.move('moveLinearCartesianAbs', car_point=carpos(xyz, rpy))
        client.move('moveCircularCartesianAbs', car_point_r=carpos((x0 + 138, y0, z0 - 68), rpy),
                    car_point_t=carpos((x0 + 58, y0 + 150, z0 - 68), rpy))
        client.call('setSpeedJoint', spd_ratio=20)
        client.move('movePTPJointRel', joint_points=[-40.0, 0, 0, 0, 0, 0])
        client.call('setSpeedJoint', spd_ratio=0)   # a refused Home: an answer to show
        page.get_by_role('button', name='Home', exact=True).click()
        wait_page(lambda: re.search(r'goHome: STATUS_ERR', page.inner_text('body')),
                  'the page shows the answer')
        page.screenshot(path=a.output)
        print(f'wrote {a.output}')
        client.call('stop')
    finally:
        if browser is not None:
            browser.close()
        if view is not None:
            view.stop()
        client.close()
        rclpy.try_shutdown()
        stop_node(node)
    return 0


if __name__ == '__main__':
    sys.exit(main())
