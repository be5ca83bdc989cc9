"""The vendored interface packages (vendor_msgs/): official text, official type hashes, and
built only when the environment lacks them (never shadowing the real packages).
"""

import hashlib
import json
import pathlib
import re
import subprocess
import sys

import pytest

REPO = pathlib.Path(__file__).resolve().parents[1]
VENDOR = REPO / 'vendor_msgs'
ROW = re.compile(r'^\| (\S+) \| ([0-9a-f]{64}) \| (\S+) \| (RIHS01_[0-9a-f]{64}) \|$')


def _table() -> dict[str, list[tuple[str, str, str]]]:
    """{package: [(file, sha256, (type, hash))...]} from SOURCES.md."""
    out, pkg = {}, None
    for line in (VENDOR / 'SOURCES.md').read_text().splitlines():
        m = re.match(r'^## (\w+) ', line)
        if m:
            pkg = m.group(1)
            continue
        m = ROW.match(line)
        if m:
            out.setdefault(pkg, []).append(m.groups())
    return out


TABLE = _table()
PACKAGES = sorted(p.name for p in VENDOR.iterdir() if p.is_dir())


def test_every_vendored_file_is_listed_with_its_upstream_checksum():
    assert PACKAGES == ['control_msgs', 'tf2_msgs']
    assert sorted(TABLE) == PACKAGES
    checked = 0
    for pkg in PACKAGES:
        files = sorted(str(p.relative_to(VENDOR / pkg)) for p in (VENDOR / pkg).glob('*/*')
                       if p.suffix in ('.msg', '.srv', '.action'))
        assert files == sorted(row[0] for row in TABLE[pkg]), pkg
        for rel, sha, _type, _hash in TABLE[pkg]:
            data = (VENDOR / pkg / rel).read_bytes()
            assert hashlib.sha256(data).hexdigest() == sha, f'{pkg}/{rel} differs from upstream'
            checked += 1
    assert checked == 8


def test_type_hashes_computed_from_the_text_are_the_official_ones():
    checked = 0
    for pkg in PACKAGES:
        files = [str(VENDOR / pkg / row[0]) for row in TABLE[pkg]]
        r = subprocess.run([sys.executable, str(REPO / 'scripts' / 'interface_hash.py'), pkg,
                            *files, '--share', str(pathlib.Path(sys.prefix) / 'share')],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        computed = dict(line.split() for line in r.stdout.splitlines()
                        if line.startswith(pkg + '/'))
        for _rel, _sha, type_name, official in TABLE[pkg]:
            assert computed[type_name] == official, type_name
            checked += 1
    assert checked == 8


def _installed_hash(type_name: str) -> tuple[str, pathlib.Path]:
    from ament_index_python.packages import get_package_share_directory
    pkg, kind, name = type_name.split('/')
    path = pathlib.Path(get_package_share_directory(pkg)) / kind / f'{name}.json'
    hashes = json.loads(path.read_text())['type_hashes']
    return next(h['hash_string'] for h in hashes if h['type_name'] == type_name), path


def test_the_types_in_use_have_the_official_hashes():
    checked = 0
    for pkg in PACKAGES:
        for _rel, _sha, type_name, official in TABLE[pkg]:
            got, _ = _installed_hash(type_name)
            assert got == official, type_name
            checked += 1
    assert checked == 8
    # And the Python classes load (what the node imports).
    from control_msgs.action import FollowJointTrajectory, GripperCommand  # noqa: F401
    from control_msgs.msg import JointTrajectoryControllerState  # noqa: F401
    from control_msgs.srv import QueryTrajectoryState  # noqa: F401
    from tf2_msgs.msg import TFMessage
    assert TFMessage().transforms == []


@pytest.mark.parametrize('pkg', PACKAGES)
def test_built_only_when_the_environment_lacks_it(pkg):
    env_has = (pathlib.Path(sys.prefix) / 'share' / 'ament_index' / 'resource_index' / 'packages'
               / pkg).exists()
    ours = (REPO / 'install' / pkg).exists()
    # Exactly one provider: the environment's own package, or the vendored subset.
    assert env_has != ours, (pkg, env_has, ours)
    _, path = _installed_hash(TABLE[pkg][0][2])
    provider = REPO / 'install' if ours else pathlib.Path(sys.prefix)
    assert str(path).startswith(str(provider) + '/'), (path, provider)
