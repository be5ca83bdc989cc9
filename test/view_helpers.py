"""Helpers of the page's browser tests and benchmark: Debian's Chromium driven by Playwright
(headless, software GL), ``actctl view`` as a subprocess, pictures compared.

Chromium comes from the distribution (scripts/setup.sh installs it with apt); Playwright never
downloads a browser here.  Its flags keep it off the network: no background requests (updates,
component downloads, sync), no QUIC.
"""

from __future__ import annotations

import io
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading

import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CHROMIUM_ARGS = ['--headless=new', '--use-gl=swiftshader', '--enable-unsafe-swiftshader',
                 '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
                 '--disable-background-networking', '--disable-component-update',
                 '--disable-sync']
#: Upper bound of every wait on the page (s): software WebGL on a loaded 2-core machine.
PAGE_WAIT_S = 180.0


def chromium_path() -> str:
    """The distribution's Chromium; a clear failure naming the fix when it is missing."""
    for name in ('chromium', 'chromium-browser'):
        path = shutil.which(name)
        if path:
            return path
    raise AssertionError('chromium is not installed: run scripts/setup.sh (it installs '
                         'Debian\'s chromium with apt) or apt-get install chromium')


class Browser:
    """A headless Chromium with a fresh profile; :meth:`page` opens a page that records its
    console errors, page errors and every request's host."""

    def __init__(self, viewport=(1280, 800)):
        from playwright.sync_api import sync_playwright
        self._profile = tempfile.mkdtemp(prefix='act_view_chromium_')
        self._pw = sync_playwright().start()
        self.context = self._pw.chromium.launch_persistent_context(
            self._profile, executable_path=chromium_path(), headless=True,
            args=CHROMIUM_ARGS, viewport={'width': viewport[0], 'height': viewport[1]})
        self.context.set_default_timeout(PAGE_WAIT_S * 1000)

    def page(self, url: str):
        page = self.context.new_page()
        page.console_errors = []
        page.request_hosts = set()
        page.on('console', lambda m: page.console_errors.append(m.text)
                if m.type == 'error' else None)
        page.on('pageerror', lambda exc: page.console_errors.append(f'pageerror: {exc}'))
        page.on('request', lambda r: page.request_hosts.add(r.url.split('/')[2]))
        page.goto(url)
        return page

    def close(self) -> None:
        try:
            self.context.close()
        finally:
            self._pw.stop()
            shutil.rmtree(self._profile, ignore_errors=True)


def wait_connected(page) -> None:
    """Until the page's websocket is up (viser shows the panel) and software-GL's notice is
    closed (it would cover the scene)."""
    page.get_by_text('Show arm').first.wait_for()
    close = page.locator('.mantine-Notification-closeButton')
    if close.count():
        close.first.click()


def page_stamp(page) -> float | None:
    """The joint_states stamp the page shows (s), or None."""
    text = page.locator('.act-view-stamp').first.get_attribute('data-stamp')
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def wait_page(predicate, what, timeout: float = PAGE_WAIT_S, poll: float = 0.1):
    """Poll ``predicate()`` until true; its value (ros_helpers.wait_until, the page's
    deadline and poll)."""
    from ros_helpers import wait_until
    return wait_until(predicate, timeout, what, poll=poll)


def screenshot(page) -> np.ndarray:
    """The page as an RGB array (H, W, 3)."""
    from PIL import Image
    return np.asarray(Image.open(io.BytesIO(page.screenshot())).convert('RGB'))


def changed_pixels(a: np.ndarray, b: np.ndarray, region=None, threshold: int = 40) -> int:
    """Pixels whose colour differs by more than ``threshold`` (sum over RGB) in ``region``
    ((x0, y0, x1, y1), default all)."""
    if region is not None:
        x0, y0, x1, y1 = region
        a, b = a[y0:y1, x0:x1], b[y0:y1, x0:x1]
    return int((np.abs(a.astype(int) - b.astype(int)).sum(axis=2) > threshold).sum())


def wait_changed(page, reference: np.ndarray, what: str, region=None,
                 min_px: int = 1500) -> np.ndarray:
    """Screenshots until one differs from ``reference`` in more than ``min_px`` pixels of
    ``region`` (the page renders at its own pace); that screenshot."""
    seen = []

    def differs():
        shot = screenshot(page)
        seen[:] = [changed_pixels(reference, shot, region)]
        return shot if seen[0] > min_px else None
    return wait_page(lambda: (lambda shot: (shot,) if shot is not None else None)(differs()),
                     lambda: f'{what} (last: {seen[0] if seen else "-"} px changed)')[0]


def wait_stable(page, what: str = 'the scene stands still', max_px: int = 100) -> np.ndarray:
    """Screenshots until two in a row differ in at most ``max_px`` pixels (the page has drawn
    what it was sent, the camera has settled); the last one."""
    shots = [screenshot(page)]

    def settled():
        shots.append(screenshot(page))
        del shots[:-2]
        return changed_pixels(shots[0], shots[1]) <= max_px
    wait_page(settled, what)
    return shots[-1]


#: The 3D scene's part of a 1280 x 800 page: left of the side panel (which is ~440 px wide).
SCENE_REGION = (0, 0, 820, 800)


class ViewProcess:
    """``actctl view ARGS`` as a subprocess; :attr:`url` from its first stdout line."""

    def __init__(self, *args: str, env=None):
        self.proc = subprocess.Popen([sys.executable, '-m', 'act_interface.tools.cli', 'view',
                                      *args], cwd=REPO, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True, env=env,
                                     start_new_session=True)
        self.stderr: list[str] = []
        threading.Thread(target=self._drain, daemon=True).start()
        line = self.proc.stdout.readline()
        match = re.match(r'view: (http://\S+)', line)
        if not match:
            self.stop()
            raise AssertionError(f'actctl view printed no URL: {line!r}; stderr: '
                                 f'{"".join(self.stderr)}')
        self.url = match.group(1)

    def _drain(self) -> None:
        for line in self.proc.stderr:
            self.stderr.append(line)

    def stop(self, timeout: float = 30.0) -> int:
        import signal
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        return self.proc.returncode
