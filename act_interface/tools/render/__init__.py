"""``actctl render``: pictures of a recorded run, drawn from the bag itself (its
``robot_description`` and ``joint_states``) with PyBullet's offscreen CPU renderer.

>>> from act_interface.tools.render import RenderOptions, render
>>> render('bags/run.mcap', RenderOptions('run.gif'))       # or run.mp4, run.png (key frames)

Modules: ``options`` (what to draw, checked), ``bagdata`` (the arm in the bag), ``urdf`` (what
PyBullet is not told), ``scene`` (PyBullet), ``camera`` (matrices, framing, projection),
``draw`` (path and label), ``output`` (GIF, PNG, MP4, atomic files), ``pipeline`` (the steps),
``pictures`` (``make pictures``).  No rclpy.

The names are loaded on first use (PEP 562), so that ``actctl``'s parser can read the option
defaults from ``options`` without importing numpy, Pillow and PyBullet.
"""

import importlib

_HOME = {
    'ArmRun': 'bagdata', 'load_run': 'bagdata', 'Camera': 'camera', 'RenderError': 'errors',
    'CameraSpec': 'options', 'RenderOptions': 'options', 'output_kind': 'options',
    'parse_size': 'options', 'RenderResult': 'pipeline', 'animation_times': 'pipeline',
    'render': 'pipeline', 'ArmScene': 'scene', 'read_urdf': 'urdf',
    'tip_link_of': 'urdf',
}

__all__ = ['ArmRun', 'ArmScene', 'Camera', 'CameraSpec', 'RenderError', 'RenderOptions',
           'RenderResult', 'animation_times', 'load_run', 'output_kind',
           'parse_size', 'read_urdf', 'render', 'tip_link_of']


def __getattr__(name: str):
    if name not in _HOME:
        raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
    return getattr(importlib.import_module(f'{__name__}.{_HOME[name]}'), name)
