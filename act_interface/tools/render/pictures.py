"""``make pictures``: an animation (.gif) and a strip of key frames (.png) of every arm in each
bag given, written into one folder; a bag without a robot model is skipped, with the reason.

``python -m act_interface.tools.render.pictures bags/samples/*.mcap --out-dir bags`` writes
``bags/<bag name>.gif`` and ``.png`` (``<bag name>_<namespace>.*`` for a bag of several arms).
Exit 1 if a bag that holds a robot model could not be drawn.
"""

from __future__ import annotations

import argparse
import os
import sys

from act_interface.recording import bag
from act_interface.tools.render.bagdata import find_arms
from act_interface.tools.render.errors import RenderError
from act_interface.tools.render.options import RenderOptions
from act_interface.tools.render.pipeline import render

__all__ = ['main', 'pictures_of']


def pictures_of(bag_path: str, out_dir: str) -> list[str]:
    """Draw every arm of ``bag_path`` into ``out_dir``; returns the files written.

    :raises RenderError: the bag holds no arm (no robot_description with joint_states), or one
        cannot be drawn.
    """
    arms, desc = find_arms(bag.topics_of(bag_path))
    if not arms:
        why = ('robot_description without joint_states beside it' if desc
               else 'no robot_description topic')
        raise RenderError(f'{os.path.basename(bag_path)}: {why}')
    stem = os.path.splitext(os.path.basename(bag_path))[0]
    written = []
    for ns in arms:
        name = stem if len(arms) == 1 else f'{stem}_{ns.strip("/").replace("/", "_") or "root"}'
        for ext in ('.gif', '.png'):
            out = os.path.join(out_dir, name + ext)
            res = render(bag_path, RenderOptions(out, namespace=ns))
            print(f'wrote {out} ({res})')
            written.append(out)
    return written


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('bags', nargs='+')
    ap.add_argument('--out-dir', default='bags')
    args = ap.parse_args(argv)
    failed = 0
    for path in args.bags:
        try:
            topics = bag.topics_of(path)
        except bag.BagError as exc:
            print(f'FAILED {path}: {exc}', file=sys.stderr)
            failed += 1
            continue
        if not find_arms(topics)[0]:
            print(f'skipped {path}: no robot model in it (robot_description with joint_states); '
                  f'record it again with a node that publishes robot_description')
            continue
        try:
            pictures_of(path, args.out_dir)
        except (RenderError, bag.BagError) as exc:
            print(f'FAILED {path}: {exc}', file=sys.stderr)
            failed += 1
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
