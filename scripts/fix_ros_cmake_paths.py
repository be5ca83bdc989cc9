#!/usr/bin/env python3
"""Rewrite build-host paths baked into the ROS 2 wheels' exported CMake files.

The PyPI wheels of ROS 2 Jazzy were built in a manylinux image whose Python lives in
``/opt/python/cp311-cp311``.  Their ``share/**/*.cmake`` exports name that interpreter's
include directory and numpy's include directory, so CMake fails at generate time on any
other machine.  This script replaces those paths with the ones of the interpreter that
runs it (the project venv's), and is idempotent.

Usage: ``python fix_ros_cmake_paths.py VENV_PREFIX``
"""

import pathlib
import sys
import sysconfig

import numpy

BUILD_HOST_PREFIX = '/opt/python/cp311-cp311'


def replacements() -> list[tuple[str, str]]:
    """Return (build-host path, local path) pairs, most specific first."""
    host_numpy = f'{BUILD_HOST_PREFIX}/lib/python3.11/site-packages/numpy/_core/include'
    host_python = f'{BUILD_HOST_PREFIX}/include/python3.11'
    return [
        (host_numpy, numpy.get_include()),
        (host_python, sysconfig.get_paths()['include']),
    ]


def fix_tree(prefix: pathlib.Path) -> int:
    """Rewrite every CMake file under ``prefix/share``; return how many changed."""
    pairs = replacements()
    changed = 0
    for path in sorted((prefix / 'share').rglob('*.cmake')):
        text = path.read_text(encoding='utf-8')
        if BUILD_HOST_PREFIX not in text:
            continue
        new = text
        for old, local in pairs:
            new = new.replace(old, local)
        if new != text:
            path.write_text(new, encoding='utf-8')
            changed += 1
    return changed


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    prefix = pathlib.Path(argv[1]).resolve()
    if not (prefix / 'share').is_dir():
        print(f'error: {prefix}/share does not exist (is {prefix} the venv?)', file=sys.stderr)
        return 2
    n = fix_tree(prefix)
    print(f'fix_ros_cmake_paths: {n} CMake file(s) rewritten under {prefix}/share')
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
