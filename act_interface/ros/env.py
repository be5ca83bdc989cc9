"""DDS discovery and the ROS domain, decided before rclpy starts.

Two modes:

- **The product** (``act_node``, ``actctl``, the demo) honours the user's discovery settings:
  with none of ``ROS_AUTOMATIC_DISCOVERY_RANGE``, ``ROS_STATIC_PEERS`` and
  ``ROS_LOCALHOST_ONLY`` set it stays on loopback (safe by default: DDS would otherwise
  multicast on every interface); when the user sets them, they apply (README "Two
  computers").
- **Loopback forced**: the test harness, CI, the benchmarks and the Makefile set
  ``ACT_INTERFACE_FORCE_LOOPBACK=1`` (:func:`configure` with ``force_loopback=True`` sets it
  for the child processes too).  Then anything but loopback is refused at once with the
  message of :func:`check_loopback`, before DDS starts.

Everything that starts ROS in this project calls :func:`configure` before rclpy is imported or
initialised; the decision itself is the pure function :func:`discovery_plan`.  This module
must not import rclpy.
"""

from __future__ import annotations

import fcntl
import os
import sys
from collections.abc import Mapping

__all__ = ['DISCOVERY_RANGES', 'FORCE_LOOPBACK_VAR', 'LOOPBACK', 'NetworkDiscoveryError',
           'check_loopback', 'configure', 'describe_discovery', 'discovery_plan',
           'loopback_forced']

LOOPBACK = 'LOCALHOST'
#: The values ROS 2 Jazzy accepts for ROS_AUTOMATIC_DISCOVERY_RANGE.
DISCOVERY_RANGES = ('OFF', 'LOCALHOST', 'SUBNET', 'SYSTEM_DEFAULT')
#: Set (to 1) by the test harness, CI, benchmarks and make targets: loopback or nothing.
FORCE_LOOPBACK_VAR = 'ACT_INTERFACE_FORCE_LOOPBACK'
_RANGE, _PEERS, _LOCALHOST_ONLY = ('ROS_AUTOMATIC_DISCOVERY_RANGE', 'ROS_STATIC_PEERS',
                                   'ROS_LOCALHOST_ONLY')
_DOMAIN_LOCK_DIR = '/tmp/act_interface_domains'
_held_locks: list[int] = []


class NetworkDiscoveryError(RuntimeError):
    """Discovery settings that cannot be used (network ones where loopback is forced)."""


def check_loopback(environ=None) -> None:
    """Raise :class:`NetworkDiscoveryError` if the environment points DDS at the network.

    :param environ: the environment to check (default ``os.environ``).
    """
    env = os.environ if environ is None else environ
    rng = env.get(_RANGE, '')
    if rng not in ('', LOOPBACK):
        raise NetworkDiscoveryError(
            f'ROS_AUTOMATIC_DISCOVERY_RANGE={rng!r}: this project keeps DDS on loopback; '
            f'unset it or set it to {LOOPBACK!r}')
    peers = env.get(_PEERS, '')
    if peers.strip():
        raise NetworkDiscoveryError(
            f'ROS_STATIC_PEERS={peers!r}: static peers off this machine are not allowed; unset it')
    if env.get(_LOCALHOST_ONLY, '') == '0' and rng != LOOPBACK:
        raise NetworkDiscoveryError('ROS_LOCALHOST_ONLY=0 asks for network discovery; unset it')


def loopback_forced(environ: Mapping) -> bool:
    """True under the test harness, CI, benchmarks and make targets."""
    return environ.get(FORCE_LOOPBACK_VAR, '') not in ('', '0')


def _user_set(environ: Mapping) -> bool:
    return bool(environ.get(_RANGE, '') or environ.get(_PEERS, '').strip()
                or environ.get(_LOCALHOST_ONLY, ''))


def discovery_plan(environ: Mapping) -> dict[str, str]:
    """The environment variables :func:`configure` sets (a pure function of ``environ``).

    :returns: ``{'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}`` when loopback applies (the
        default, or forced), ``{}`` when the user's own settings apply.
    :raises NetworkDiscoveryError: network settings while loopback is forced (the message of
        :func:`check_loopback`), or a range value ROS 2 does not know.
    """
    if loopback_forced(environ):
        check_loopback(environ)
        return {_RANGE: LOOPBACK}
    rng = environ.get(_RANGE, '')
    if rng and rng not in DISCOVERY_RANGES:
        raise NetworkDiscoveryError(
            f'ROS_AUTOMATIC_DISCOVERY_RANGE={rng!r} is not one of {", ".join(DISCOVERY_RANGES)} '
            f'(unset it for loopback; SUBNET to find nodes on other computers)')
    return {} if _user_set(environ) else {_RANGE: LOOPBACK}


def describe_discovery(environ: Mapping) -> str:
    """One line for the log: which discovery applies and where it comes from."""
    rng = environ.get(_RANGE, '') or 'SUBNET (the ROS 2 default)'
    peers = environ.get(_PEERS, '').strip()
    if loopback_forced(environ):
        source = f'forced by {FORCE_LOOPBACK_VAR}'
    elif _user_set(environ) and environ.get(_RANGE, '') != LOOPBACK:
        source = 'from the environment'
    else:
        source = 'the default; set ROS_AUTOMATIC_DISCOVERY_RANGE / ROS_STATIC_PEERS for more'
    text = f'DDS discovery {rng}' + (f', static peers {peers}' if peers else '')
    if environ.get(_LOCALHOST_ONLY, ''):
        text += f', ROS_LOCALHOST_ONLY={environ[_LOCALHOST_ONLY]}'
    return f'{text}, domain {environ.get("ROS_DOMAIN_ID", "0")} ({source})'


def _claim_domain() -> int:
    """Claim a ROS domain id no other live process of this project holds (1..100)."""
    os.makedirs(_DOMAIN_LOCK_DIR, exist_ok=True)
    start = os.getpid() % 100
    for k in range(100):
        dom = 1 + (start + k) % 100
        fd = os.open(os.path.join(_DOMAIN_LOCK_DIR, f'{dom}.lock'), os.O_CREAT | os.O_RDWR, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            continue
        _held_locks.append(fd)  # held (and so reserved) until this process exits
        return dom
    raise RuntimeError('no free ROS domain id in 1..100')


def configure(domain_id: int | None = None, claim_domain: bool = False,
              force_loopback: bool = False) -> int:
    """Settle discovery (:func:`discovery_plan`) and the ROS domain; return the domain id.

    :param domain_id: use this domain (overrides ``ROS_DOMAIN_ID``).
    :param claim_domain: claim a domain unique on this machine (test runs, the demo); a
        ``ROS_DOMAIN_ID`` the user set is kept instead unless loopback is forced.
    :param force_loopback: refuse anything but loopback, here and in child processes (sets
        ``ACT_INTERFACE_FORCE_LOOPBACK=1``): the test harness, CI, benchmarks.
    :raises NetworkDiscoveryError: see :func:`discovery_plan`.
    """
    env = os.environ
    if force_loopback:
        env[FORCE_LOOPBACK_VAR] = '1'
    changes = discovery_plan(env)
    if 'rclpy' in sys.modules:
        import rclpy  # noqa: F401  (already imported by someone else: only check its state)
        if sys.modules['rclpy'].ok():
            raise NetworkDiscoveryError(
                'rclpy was initialised before act_interface.ros.env.configure(): '
                'discovery settings may not have applied')
    env.update(changes)
    if domain_id is None:
        keep = 'ROS_DOMAIN_ID' in env and not loopback_forced(env)
        if claim_domain and not keep:
            domain_id = _claim_domain()
        else:
            domain_id = int(env.get('ROS_DOMAIN_ID', '0'))
    env['ROS_DOMAIN_ID'] = str(domain_id)
    return domain_id
