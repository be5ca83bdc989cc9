"""Who may open the page: the bind address, the token, and the check of every request.

The rule (README "actctl view", docs/view.md):

- The page binds ``127.0.0.1`` unless ``--host`` says otherwise.
- A host that is exactly ``127.0.0.1``, ``localhost`` or ``::1`` needs no token (only programs
  of this machine reach it).  Any other host (``0.0.0.0``, an interface's address, and also
  ``127.0.0.2``: loopback on Linux, but not one of those three spellings) needs a token: the
  one given with ``--token`` or a random one printed at start.  A token given with a loopback
  host is required too.
- With a token, a request is served only when its URL carries ``?token=TOKEN`` or its cookie
  does (the first page load sets the cookie, so the page's own requests and its websocket need
  nothing more); every other request is answered HTTP 403 and its websocket is never opened.
- Whatever the host, a websocket opened by a page of another origin is refused (a web site in
  the user's browser must not drive the arm), and on a loopback bind the ``Host`` header must
  be a loopback name (no DNS rebinding).
"""

from __future__ import annotations

import dataclasses
import hmac
import ipaddress
import re
import secrets
from http.cookies import SimpleCookie
from urllib.parse import parse_qs, urlsplit

from act_interface.tools.view.errors import ViewError

__all__ = ['COOKIE_NAME', 'LOOPBACK_HOSTS', 'Access', 'Verdict', 'make_access', 'new_token']

#: The host spellings that need no token.
LOOPBACK_HOSTS = ('127.0.0.1', 'localhost', '::1')
COOKIE_NAME = 'act_view_token'
_TOKEN_RE = re.compile(r'^[A-Za-z0-9_\-]{16,128}$')
_MIN_TOKEN_CHARS = 16


def new_token() -> str:
    """A random token (32 URL-safe characters, 192 bits)."""
    return secrets.token_urlsafe(24)


@dataclasses.dataclass(frozen=True)
class Verdict:
    """The answer to one request: allowed, or refused with the reason (for the log and the
    403 body); ``set_cookie`` when the request's URL carried the right token."""

    allowed: bool
    reason: str = ''
    set_cookie: bool = False


@dataclasses.dataclass(frozen=True)
class Access:
    """The access rule of one server.

    :param host: the bind address.
    :param token: the token every request must carry, or ``None`` (no token: loopback only).
    """

    host: str
    token: str | None

    @property
    def loopback_only(self) -> bool:
        return self.host in LOOPBACK_HOSTS

    def url(self, port: int) -> str:
        """The page's address, with the token when one is required."""
        host = '127.0.0.1' if self.host in ('0.0.0.0', '::') else self.host
        host = f'[{host}]' if ':' in host else host
        return f'http://{host}:{port}/' + (f'?token={self.token}' if self.token else '')

    def check(self, path: str, headers) -> Verdict:
        """The verdict on one HTTP request or websocket handshake.

        :param path: the request target (``/index.html?token=...``).
        :param headers: its headers (``.get(name)``: websockets' ``Headers`` or a dict).
        """
        host_header = headers.get('Host') or ''
        if self.loopback_only and not _is_loopback_name(_host_part(host_header)):
            return Verdict(False, f'Host header {host_header!r} is not a loopback name')
        origin = headers.get('Origin')
        is_websocket = (headers.get('Upgrade') or '').lower() == 'websocket'
        if is_websocket and origin is not None and urlsplit(origin).netloc != host_header:
            return Verdict(False, f'websocket from another origin ({origin}, page '
                                  f'{host_header})')
        if self.token is None:
            return Verdict(True)
        query = parse_qs(urlsplit(path).query).get('token', [])
        if any(hmac.compare_digest(q.encode(), self.token.encode()) for q in query):
            return Verdict(True, set_cookie=True)
        cookie = SimpleCookie()
        try:
            cookie.load(headers.get('Cookie') or '')
        except Exception:  # noqa: BLE001 - a malformed cookie is a missing one
            cookie = SimpleCookie()
        sent = cookie.get(COOKIE_NAME)
        if sent is not None and hmac.compare_digest(sent.value.encode(), self.token.encode()):
            return Verdict(True)
        return Verdict(False, 'no valid token (open the URL printed at start, with ?token=)')

    def cookie_header(self) -> str:
        """The ``Set-Cookie`` value that lets the page's own requests through."""
        return f'{COOKIE_NAME}={self.token}; Path=/; HttpOnly; SameSite=Strict'


def _host_part(host_header: str) -> str:
    if host_header.startswith('['):
        return host_header[1:].split(']', 1)[0]
    return host_header.rsplit(':', 1)[0] if host_header.count(':') == 1 else host_header


def _is_loopback_name(name: str) -> bool:
    if name == 'localhost':
        return True
    try:
        return ipaddress.ip_address(name).is_loopback
    except ValueError:
        return False


def make_access(host: str, token: str | None) -> Access:
    """The rule for ``--host`` / ``--token``: a token is required off the three loopback
    spellings (a random one when none is given), and with any host when one is given.

    :raises ViewError: an empty host, or a token that is not 16-128 characters of letters,
        digits, ``-`` and ``_``.
    """
    host = host.strip()
    if not host:
        raise ViewError('--host is empty', 'give an address to bind, e.g. 127.0.0.1 (default)')
    if token is not None and not _TOKEN_RE.match(token):
        raise ViewError(f'--token must be {_MIN_TOKEN_CHARS}-128 characters of letters, digits, '
                        f'"-" and "_" (got {len(token)} characters)',
                        'use a longer random one, or leave --token out to get one printed')
    if token is None and host not in LOOPBACK_HOSTS:
        token = new_token()
    return Access(host, token)
