"""The one part of an SRDF the node uses: the self-collision pairs it disables.

MoveIt's ``<disable_collisions link1="a" link2="b" reason="Adjacent|Default|Never|..."/>``:
the planning-time collision check and the simulation's contact report skip those pairs, as
MoveIt does.  Groups, states and end effectors are not read.
"""

from __future__ import annotations

import pathlib
import xml.etree.ElementTree as ET

from act_interface.errors import ConfigError

__all__ = ['read_disabled_pairs']


def read_disabled_pairs(path: pathlib.Path, links: set[str],
                        source: str) -> tuple[tuple[str, str], ...]:
    """``((link_a, link_b), ...)`` sorted within each pair, from an SRDF file.

    :raises ConfigError: (key ``srdf``) unreadable, malformed, or naming a link the URDF
        lacks.
    """
    try:
        root = ET.parse(path).getroot()
    except OSError as exc:
        raise ConfigError(source, 'srdf', str(path), f'cannot read the SRDF: {exc}') from None
    except ET.ParseError as exc:
        raise ConfigError(source, 'srdf', str(path), f'not well-formed XML: {exc}') from None
    if root.tag != 'robot':
        raise ConfigError(source, 'srdf', str(path),
                          f'the root element is <{root.tag}>, an SRDF has <robot>')
    pairs: set[tuple[str, str]] = set()
    for el in root.iter('disable_collisions'):
        a, b = el.get('link1', ''), el.get('link2', '')
        for link in (a, b):
            if link not in links:
                raise ConfigError(source, 'srdf', link, f'{path.name}: <disable_collisions> '
                                  f'names link {link!r}, which the URDF does not have')
        pairs.add((min(a, b), max(a, b)))
    return tuple(sorted(pairs))
