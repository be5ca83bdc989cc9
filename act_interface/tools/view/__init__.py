"""``actctl view``: the arms live in 3D in a web page (viser), their status and controls, or a
bag with a timeline.

Modules: ``access`` (who may open the page: host, token, origin), ``server`` (viser behind the
access guard), ``model`` (the URDF's shapes and forward kinematics, yourdfpy), ``meshes``
(``package://`` files), ``tf_tree`` (the newest TF), ``frames`` (root link, ``robot``, ``tcp``),
``scene`` (one arm's 3D nodes), ``status_text`` and ``panel`` (the side panel), ``commands``
(what each control calls), ``caller`` (the calls, one worker per arm), ``live`` (the
subscriptions), ``live_arm`` and ``live_view`` (the live page), ``playback`` (a bag),
``command`` (the ``actctl view`` options), ``session`` (``make view``).  docs/view.md.

The names are loaded on first use (PEP 562): actctl's parser imports ``command`` alone.
"""

import importlib

_HOME = {
    'Access': 'access', 'make_access': 'access', 'ArmModel': 'model', 'ArmScene': 'scene',
    'BagView': 'playback', 'Caller': 'caller', 'LiveView': 'live_view',
    'MeshResolver': 'meshes', 'TfTree': 'tf_tree', 'ViewError': 'errors',
    'load_recording': 'playback', 'start_server': 'server',
}

__all__ = sorted(_HOME)


def __getattr__(name: str):
    if name not in _HOME:
        raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
    return getattr(importlib.import_module(f'{__name__}.{_HOME[name]}'), name)
