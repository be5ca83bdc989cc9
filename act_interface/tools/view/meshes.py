"""Where the mesh files of a URDF are: ``package://``, ``file://`` and plain paths.

A URDF on ``robot_description`` names its meshes as ``package://PKG/meshes/link1.stl`` (the
ROS convention, resolved by RViz through the ament index).  This resolves them the same way,
in this order: the ``--package-path`` folders given to ``actctl view`` (each one a package
folder named PKG or a folder holding package folders, as ``ROS_PACKAGE_PATH`` entries are),
``ROS_PACKAGE_PATH``, then the ament index (``share/PKG`` of every prefix of
``AMENT_PREFIX_PATH``).  ``file:///abs/path`` and absolute paths are taken as they are;
relative paths are looked up in the same folders.
"""

from __future__ import annotations

import dataclasses
import os
import xml.etree.ElementTree as ET

__all__ = ['MeshResolver', 'mesh_filenames']


def mesh_filenames(urdf_text: str) -> list[str]:
    """Every distinct ``<mesh filename=...>`` of the URDF's visual elements, in file order."""
    try:
        root = ET.fromstring(urdf_text)
    except ET.ParseError:
        return []
    names = []
    for visual in root.iter('visual'):
        for mesh in visual.iter('mesh'):
            name = mesh.get('filename', '')
            if name and name not in names:
                names.append(name)
    return names


@dataclasses.dataclass
class MeshResolver:
    """Resolves mesh file names to files of this machine.

    :param package_path: folders searched first (``--package-path``).
    :param environ: the environment (``ROS_PACKAGE_PATH``, ``AMENT_PREFIX_PATH``).
    """

    package_path: tuple[str, ...] = ()
    environ: dict | None = None

    def _roots(self) -> list[str]:
        env = os.environ if self.environ is None else self.environ
        roots = list(self.package_path)
        roots += [p for p in env.get('ROS_PACKAGE_PATH', '').split(os.pathsep) if p]
        return roots

    def _ament_shares(self) -> list[str]:
        env = os.environ if self.environ is None else self.environ
        return [os.path.join(p, 'share') for p in env.get('AMENT_PREFIX_PATH', '').split(
            os.pathsep) if p]

    def searched(self) -> list[str]:
        """The folders searched, in order (for an error message)."""
        return self._roots() + self._ament_shares()

    def resolve(self, filename: str) -> str | None:
        """The file a mesh name means, or ``None`` when it is nowhere."""
        if filename.startswith('file://'):
            path = filename[len('file://'):]
            return path if os.path.isfile(path) else None
        if filename.startswith('package://'):
            package, _, rel = filename[len('package://'):].partition('/')
            for root in self._roots():
                for candidate in (os.path.join(root, package, rel),
                                  os.path.join(root, rel) if os.path.basename(
                                      os.path.normpath(root)) == package else None):
                    if candidate and os.path.isfile(candidate):
                        return candidate
            for share in self._ament_shares():
                candidate = os.path.join(share, package, rel)
                if os.path.isfile(candidate):
                    return candidate
            return None
        if os.path.isabs(filename):
            return filename if os.path.isfile(filename) else None
        for root in self._roots():
            candidate = os.path.join(root, filename)
            if os.path.isfile(candidate):
                return candidate
        return None

    def missing(self, urdf_text: str) -> list[str]:
        """The URDF's visual mesh names that resolve to no file."""
        return [name for name in mesh_filenames(urdf_text) if self.resolve(name) is None]
