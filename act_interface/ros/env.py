"""Keep DDS on loopback, and give each run its own ROS domain.

This machine (and any CI box like it) may send nothing off loopback, and DDS discovery
multicasts on every interface by default.  Everything that starts ROS in this project (tests,
the demo, the node launcher, the CLI) calls :func:`configure` before rclpy is imported or
initialised.  It must not import rclpy itself.
"""

from __future__ import annotations

import fcntl
import os
import sys

__all__ = ['LOOPBACK', 'NetworkDiscoveryError', 'check_loopback', 'configure']

LOOPBACK = 'LOCALHOST'
_DOMAIN_LOCK_DIR = '/tmp/act_interface_domains'
_held_locks: list[int] = []


class NetworkDiscoveryError(RuntimeError):
    """Someone asked DDS to discover beyond loopback."""


def check_loopback(environ=None) -> None:
    """Raise :class:`NetworkDiscoveryError` if the environment points DDS at the network.

    :param environ: the environment to check (default ``os.environ``).
    """
    env = os.environ if environ is None else environ
    rng = env.get('ROS_AUTOMATIC_DISCOVERY_RANGE', '')
    if rng not in ('', LOOPBACK):
        raise NetworkDiscoveryError(
            f'ROS_AUTOMATIC_DISCOVERY_RANGE={rng!r}: this project keeps DDS on loopback; '
            f'unset it or set it to {LOOPBACK!r}')
    peers = env.get('ROS_STATIC_PEERS', '')
    if peers.strip():
        raise NetworkDiscoveryError(
            f'ROS_STATIC_PEERS={peers!r}: static peers off this machine are not allowed; unset it')
    if env.get('ROS_LOCALHOST_ONLY', '') == '0' and rng != LOOPBACK:
        raise NetworkDiscoveryError('ROS_LOCALHOST_ONLY=0 asks for network discovery; unset it')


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


def configure(domain_id: int | None = None, claim_domain: bool = False) -> int:
    """Force loopback discovery and pick the ROS domain; return the domain id.

    :param domain_id: use this domain (overrides ``ROS_DOMAIN_ID``).
    :param claim_domain: claim a domain unique on this machine (for test runs); otherwise
        keep ``ROS_DOMAIN_ID`` if set (default 0).
    :raises NetworkDiscoveryError: the environment asks for network discovery.
    """
    check_loopback()
    if 'rclpy' in sys.modules:
        import rclpy  # noqa: F401  (already imported by someone else: only check its state)
        if sys.modules['rclpy'].ok():
            raise NetworkDiscoveryError(
                'rclpy was initialised before act_interface.ros.env.configure(): '
                'discovery settings may not have applied')
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = LOOPBACK
    if domain_id is None:
        domain_id = _claim_domain() if claim_domain else int(os.environ.get('ROS_DOMAIN_ID', '0'))
    os.environ['ROS_DOMAIN_ID'] = str(domain_id)
    return domain_id
