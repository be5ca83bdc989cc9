"""The URDF every engine reads (Pinocchio, PyBullet, coal, the published description): the
user's file, or, when it needs it, a normalised copy of it.

The copy differs from the user's file in two ways only:

- every ``<mesh filename>`` is the absolute ``file://`` URI of the file found by
  :class:`~act_interface.robot.meshes.MeshResolver` (``package://`` and relative paths mean
  nothing to PyBullet and differ between engines);
- when the base link is not the URDF's root, the tree is cut at the base link: the base link
  becomes the root, the links above it and beside it go (their transform to the base at zero
  joint values is kept in :attr:`RobotConfig.base_in_root`).

A URDF without meshes whose root is the base link is used as it is.  The copy is written once
per content into ``$XDG_CACHE_HOME/act_interface/urdf/`` (``~/.cache``; the system's temporary
folder when that is not writable), named after the user's file and a hash of the content.
"""

from __future__ import annotations

import copy
import hashlib
import os
import pathlib
import tempfile
import xml.etree.ElementTree as ET

from act_interface.errors import ConfigError
from act_interface.robot.meshes import MeshResolver
from act_interface.robot.urdf import UrdfTree

__all__ = ['cache_dir', 'prepare_urdf']


def cache_dir() -> pathlib.Path:
    """Where normalised URDFs are written (created when needed)."""
    base = os.environ.get('XDG_CACHE_HOME') or str(pathlib.Path.home() / '.cache')
    for folder in (pathlib.Path(base) / 'act_interface' / 'urdf',
                   pathlib.Path(tempfile.gettempdir()) / 'act_interface-urdf'):
        try:
            folder.mkdir(parents=True, exist_ok=True)
            if os.access(folder, os.W_OK):
                return folder
        except OSError:
            continue
    raise OSError('no writable folder for the normalised URDF (XDG_CACHE_HOME, ~/.cache, '
                  f'{tempfile.gettempdir()})')


def prepare_urdf(tree: UrdfTree, base: str, resolver: MeshResolver) -> pathlib.Path:
    """The URDF file the engines load (the module docstring); every mesh is found and
    checked (:class:`~act_interface.errors.ConfigError` otherwise)."""
    if tree.path is None:
        raise ConfigError(tree.robot_name, 'urdf', None, 'the URDF must be read from a file '
                          '(read_urdf): its mesh paths are relative to it')
    keep = tree.below(base)
    root = copy.deepcopy(tree.element)
    changed = base != tree.root
    if changed:
        for el in list(root):
            if ((el.tag == 'link' and el.get('name') not in keep)
                    or (el.tag == 'joint'
                        and tree.joints[el.get('name', '')].child not in keep - {base})):
                root.remove(el)
    links = {el.get('name'): el for el in root.findall('link')}
    for mesh in tree.meshes:
        if mesh.link not in links:
            continue                     # cut away with the links above the base
        mesh_el = links[mesh.link].findall(mesh.part)[mesh.index].find('geometry/mesh')
        assert mesh_el is not None         # tree.meshes lists the mesh elements there are
        path = resolver.resolve(mesh.filename, f'link {mesh.link} {mesh.part}[{mesh.index}]')
        new = 'file://' + str(path)
        if new != mesh.filename:
            mesh_el.set('filename', new)
            changed = True
    if not changed:
        return tree.path
    text = ('<?xml version="1.0"?>\n<!-- normalised by act_interface from '
            f'{tree.path} (meshes as absolute file:// URIs'
            + (f', tree cut at {base}' if base != tree.root else '') + ') -->\n'
            + ET.tostring(root, encoding='unicode') + '\n')
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    try:
        folder = cache_dir()
        out = folder / f'{tree.path.stem}-{digest}.urdf'
        if not out.is_file():
            # atomic: several nodes (processes or threads) may load the same robot at once
            with tempfile.NamedTemporaryFile('w', dir=folder, suffix='.tmp',
                                             delete=False) as f:
                f.write(text)
            os.replace(f.name, out)
    except OSError as exc:
        raise ConfigError(resolver.source, 'urdf', str(tree.path),
                          f'cannot write the normalised URDF: {exc}') from None
    return out
