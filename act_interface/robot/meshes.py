"""Mesh files of a URDF: every ``<mesh filename=...>`` found on disk, or a ConfigError naming
the URI and every place searched.

Where a URI is looked for, in this order (the first file that exists wins):

- ``package://PKG/rest``:
  1. the YAML's ``packages:`` map (``PKG: /dir/of/PKG``; relative to the YAML file);
  2. ``ROS_PACKAGE_PATH``: each entry ``E`` as ``E/rest`` when it is named ``PKG``, else
     ``E/PKG/rest`` (ROS 1's variable; no recursive crawl);
  3. ``AMENT_PREFIX_PATH``: ``PREFIX/share/PKG/rest`` (a sourced ROS 2 workspace);
  4. the URDF's own folder and each folder above it: ``D/rest`` when ``D`` is named ``PKG``,
     else ``D/PKG/rest`` (a description package used from its source tree, or meshes shipped
     beside the URDF as pybullet_data does);
- ``file:///abs/path``: that path (``file://rel`` is relative to the URDF's folder);
- a plain path: absolute, or relative to the URDF's folder.

A file found must be readable and look like its format (STL, OBJ, DAE: a truncated STL, an OBJ
without vertices, malformed COLLADA are refused here, not by the physics later).
"""

from __future__ import annotations

import os
import pathlib
import xml.etree.ElementTree as ET
from collections.abc import Mapping

from act_interface.errors import ConfigError

__all__ = ['MeshResolver', 'check_mesh']


class MeshResolver:
    """Finds the mesh files of one URDF.

    :param urdf: the URDF file (relative paths start from its folder).
    :param packages: ``package name -> folder`` (the YAML's ``packages:``), already absolute.
    :param source: the config file, for the error messages.
    :param env: the environment to read ``ROS_PACKAGE_PATH`` / ``AMENT_PREFIX_PATH`` from.
    """

    def __init__(self, urdf: pathlib.Path, packages: Mapping[str, pathlib.Path] | None = None,
                 source: str = '', env: Mapping[str, str] | None = None):
        self.urdf = urdf
        self.packages = dict(packages or {})
        self.source = source or str(urdf)
        env = os.environ if env is None else env
        self.ros_package_path = _entries(env.get('ROS_PACKAGE_PATH', ''))
        self.ament_prefix_path = _entries(env.get('AMENT_PREFIX_PATH', ''))
        self._found: dict[str, pathlib.Path] = {}

    def candidates(self, uri: str) -> list[pathlib.Path]:
        """Every path where ``uri`` is looked for, in search order."""
        here = self.urdf.parent
        if uri.startswith('package://'):
            pkg, _, rest = uri[len('package://'):].partition('/')
            out = []
            if pkg in self.packages:
                out.append(self.packages[pkg] / rest)
            for e in self.ros_package_path:
                out.append(e / rest if e.name == pkg else e / pkg / rest)
            out += [p / 'share' / pkg / rest for p in self.ament_prefix_path]
            for d in (here, *here.parents):
                out.append(d / rest if d.name == pkg else d / pkg / rest)
            return out
        if uri.startswith('file://'):
            p = pathlib.Path(uri[len('file://'):])
            return [p if p.is_absolute() else here / p]
        if '://' in uri:
            return []
        p = pathlib.Path(uri)
        return [p if p.is_absolute() else here / p]

    def resolve(self, uri: str, where: str) -> pathlib.Path:
        """The mesh file of ``uri`` (absolute), checked readable.

        :param where: what refers to it (``link link3 collision``), for the message.
        :raises ConfigError: not found (every place searched listed), another URI scheme, or
            an unreadable file.
        """
        if uri in self._found:
            return self._found[uri]
        cands = self.candidates(uri)
        if not cands:
            raise ConfigError(self.source, 'urdf', uri,
                              f'{self.urdf.name}, {where}: mesh URI scheme not supported '
                              f'(package://, file:// or a path)')
        for c in cands:
            if c.is_file():
                path = c.resolve()
                check_mesh(path, uri, where, self.source)
                self._found[uri] = path
                return path
        hint = ''
        if uri.startswith('package://'):
            pkg = uri[len('package://'):].partition('/')[0]
            hint = (f'; tell where package {pkg!r} is: add "packages: {{{pkg}: /path/to/{pkg}}}"'
                    f' to the robot YAML, or put its folder on ROS_PACKAGE_PATH')
        raise ConfigError(self.source, 'urdf', uri,
                          f'{self.urdf.name}, {where}: mesh not found; searched: '
                          + ', '.join(str(c) for c in _unique(cands)) + hint)


def check_mesh(path: pathlib.Path, uri: str, where: str, source: str) -> None:
    """ConfigError unless ``path`` is a readable mesh of its format (STL, OBJ, DAE; other
    formats: readable and not empty)."""
    def fail(reason: str):
        raise ConfigError(source, 'urdf', uri, f'{where}: mesh {path}: {reason}')

    try:
        with open(path, 'rb') as f:
            head = f.read(84)
            size = os.fstat(f.fileno()).st_size
            suffix = path.suffix.lower()
            if size == 0:
                fail('empty file')
            if suffix == '.stl':
                if head[:5].lower() == b'solid' and b'facet' in f.read(4096) + head:
                    return
                if len(head) < 84:
                    fail('not an STL file (shorter than its 84-byte header)')
                count = int.from_bytes(head[80:84], 'little')
                if count == 0 or size < 84 + 50 * count:
                    fail(f'truncated or not an STL file ({count} triangles announced, '
                         f'{size} bytes)')
            elif suffix == '.obj':
                text = head + f.read()
                if sum(1 for line in text.splitlines() if line.startswith(b'v ')) < 3:
                    fail('not an OBJ mesh (fewer than 3 vertices "v x y z")')
            elif suffix == '.dae':
                f.seek(0)
                try:
                    ET.parse(f)
                except ET.ParseError as exc:
                    fail(f'not well-formed COLLADA XML ({exc})')
    except OSError as exc:
        fail(f'cannot read it ({exc.strerror or exc})')


def _entries(value: str) -> list[pathlib.Path]:
    return [pathlib.Path(v) for v in value.split(os.pathsep) if v]


def _unique(paths: list[pathlib.Path]) -> list[pathlib.Path]:
    seen, out = set(), []
    for p in paths:
        if p not in seen:
            seen.add(p)
            out.append(p)
    return out
