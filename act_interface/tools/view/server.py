"""The page's web server: viser (its web client is in the wheel: nothing from a CDN), with the
access rule of :mod:`~act_interface.tools.view.access` in front of every request.

viser serves its page and its websocket on one port through ``websockets``' ``serve``, whose
``process_request`` hook sees every HTTP request and every websocket handshake before anything
else.  The guard is put into that hook while the server starts (viser offers no hook of its
own): a refused request is answered HTTP 403 and its websocket never opens.
"""

from __future__ import annotations

import contextlib
import http
import io
import logging
import socket
import sys
import threading

from act_interface.tools.view.access import Access
from act_interface.tools.view.errors import ViewError

__all__ = ['start_server']

_LOG = logging.getLogger('act_interface.view')
_PATCH_LOCK = threading.Lock()


def _guarded(process_request, access: Access, refused: list):
    from websockets.datastructures import Headers
    from websockets.http11 import Response

    def guard(connection, request):
        verdict = access.check(request.path, request.headers)
        if not verdict.allowed:
            refused.append(verdict.reason)
            _LOG.warning('refused %s: %s', request.path.split('?')[0], verdict.reason)
            body = f'403 Forbidden: {verdict.reason}\n'.encode()
            return Response(http.HTTPStatus.FORBIDDEN, 'Forbidden',
                            Headers({'Content-Type': 'text/plain; charset=utf-8',
                                     'Content-Length': str(len(body))}), body)
        response = process_request(connection, request) if process_request else None
        if response is not None and verdict.set_cookie:
            response.headers['Set-Cookie'] = access.cookie_header()
        return response
    return guard


def _check_address(host: str) -> None:
    """Bind ``host`` once (any port) before viser does: viser retries a failing bind on the
    next 1000 ports and then waits forever."""
    try:
        infos = socket.getaddrinfo(host, 0, type=socket.SOCK_STREAM)
    except socket.gaierror as exc:
        raise ViewError(f'--host {host!r} is not an address ({exc})',
                        'give an address of this machine, e.g. 127.0.0.1 (default)') from None
    family, _, _, _, address = infos[0]
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        try:
            probe.bind(address)
        except OSError as exc:
            raise ViewError(f'cannot bind {host} ({exc.strerror})',
                            'give --host an address of this machine (default 127.0.0.1)') \
                from None


def _no_share(server) -> None:
    """viser's "share" opens a tunnel through a public relay when a page asks: a robot's
    control surface is never published that way (and this machine reaches no such host).
    The button is hidden and the request, should a page send it anyway, does nothing."""
    def refused(*_args, **_kwargs):
        _LOG.warning('a page asked for a share URL: refused (actctl view never shares)')
        return None
    server.request_share_url = refused


def start_server(access: Access, port: int, label: str):
    """Start viser on ``access.host``:``port`` behind the guard.

    :param port: TCP port; 0 = any free one.  viser takes the next free port when this one is
        busy: the returned server's ``get_port()`` is the one bound.
    :returns: ``(viser.ViserServer, refused)``: the running server, and the list the guard
        appends each refusal's reason to (for the log and the tests).
    :raises ViewError: the address cannot be bound (not an address of this machine...).
    """
    _check_address(access.host)
    import viser  # noqa: PLC0415 (heavy)
    import websockets.asyncio.server as ws_server

    refused: list[str] = []
    original = ws_server.serve

    def serve(*args, **kwargs):
        kwargs['process_request'] = _guarded(kwargs.get('process_request'), access, refused)
        return original(*args, **kwargs)

    with _PATCH_LOCK:
        ws_server.serve = serve
        try:
            with contextlib.redirect_stdout(io.StringIO()):   # its banner: no token in it
                server = viser.ViserServer(host=access.host, port=port, label=label,
                                           verbose=False)
        except OSError as exc:
            raise ViewError(f'cannot serve the page on {access.host}:{port} ({exc})',
                            'give --host an address of this machine (default 127.0.0.1) and a '
                            'free --port') from None
        finally:
            ws_server.serve = original
    _no_share(server)
    server.gui.configure_theme(control_width='large', show_share_button=False,
                               show_logo=False)
    # No shadow maps and no environment map (image-based lighting): in a software-rendered
    # browser (no GPU) they cost most of a frame; measured 0.8 -> 5.3 frames/s at 1280 x 800
    # (docs/benchmarks.md, "The page").  A hemisphere light keeps the arm readable.
    server.scene.configure_default_lights(enabled=True, cast_shadow=False)
    server.scene.configure_environment_map(hdri=None)
    server.scene.add_light_hemisphere('/hemisphere_light', intensity=1.6)
    if server.get_port() != port and port:
        print(f'actctl view: port {port} is busy, serving on {server.get_port()}',
              file=sys.stderr)
    return server, refused
