"""RIHS01 type hashes computed from interface definition text, without building anything.

``python scripts/interface_hash.py PACKAGE FILE... [--share DIR ...]``: each FILE is a
``msg/X.msg``, ``srv/X.srv`` or ``action/X.action`` of PACKAGE (its path relative to the
package root is taken from the last two components); dependencies are looked up in the
``share/`` directories given (default: the venv's and install/'s). Prints ``type_name hash``
for every top-level type.

Used to show that the vendored interface packages (``vendor_msgs/``) have the type hashes of
the official Jazzy definitions: the same rosidl code (rosidl_adapter, rosidl_parser,
rosidl_generator_type_description) that a build runs, applied to the text alone.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
import tempfile


def default_share_dirs() -> list[pathlib.Path]:
    top = pathlib.Path(__file__).resolve().parents[1]
    dirs = [pathlib.Path(sys.prefix) / 'share']
    dirs += sorted((top / 'install').glob('*/share'))
    return [d for d in dirs if d.is_dir()]


def compute(package: str, files: list[pathlib.Path], share_dirs: list[pathlib.Path]) -> dict:
    """{type_name: 'RIHS01_...'} of the top-level types defined by ``files``."""
    from rosidl_adapter.action import convert_action_to_idl
    from rosidl_adapter.msg import convert_msg_to_idl
    from rosidl_adapter.srv import convert_srv_to_idl
    from rosidl_generator_type_description import generate_type_hash

    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        pkg_dir = tmp / 'src' / package
        idl_dir = tmp / 'idl'
        out_dir = tmp / 'out'
        tuples = []
        for f in files:
            sub = f.parent.name  # msg | srv | action
            dst = pkg_dir / sub / f.name
            dst.parent.mkdir(parents=True, exist_ok=True)
            dst.write_bytes(f.read_bytes())
            convert = {'.msg': convert_msg_to_idl, '.srv': convert_srv_to_idl}.get(
                f.suffix, convert_action_to_idl)
            out = convert(pkg_dir, package, pathlib.Path(sub) / f.name, idl_dir / sub)
            tuples.append(f'{idl_dir}:{sub}/{out.name}')
        includes = {}
        for share in share_dirs:
            for dep in share.iterdir():
                if dep.is_dir() and dep.name != package:
                    includes.setdefault(dep.name, dep)
        args = {'package_name': package, 'output_dir': str(out_dir), 'idl_tuples': tuples,
                'include_paths': [f'{k}:{v}' for k, v in includes.items()]}
        args_file = tmp / 'args.json'
        args_file.write_text(json.dumps(args))
        hashes = {}
        for path in generate_type_hash(str(args_file)):
            data = json.loads(pathlib.Path(path).read_text())
            top = data['type_hashes'][0]
            hashes[top['type_name']] = top['hash_string']
        return hashes


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('package')
    ap.add_argument('files', nargs='+', type=pathlib.Path)
    ap.add_argument('--share', action='append', type=pathlib.Path, default=None)
    a = ap.parse_args(argv)
    for name, h in sorted(compute(a.package, a.files, a.share or default_share_dirs()).items()):
        print(name, h)
    return 0


if __name__ == '__main__':
    sys.exit(main())
