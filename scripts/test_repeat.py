"""Flaky-test guard: run test files N times and report every test whose outcome flipped.

``python scripts/test_repeat.py [-n N] [FILES...] [-- PYTEST ARGS]``: default N = 3 and the
node and fault tests (the ones that run real DDS, threads and the simulation together).
Exit code 0 when every run passed; 1 when a test failed in any run (the flips are listed: a
test that passed in some runs and failed in others is flaky); 2 on bad arguments.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET

REPO = pathlib.Path(__file__).resolve().parents[1]
DEFAULT_FILES = ('test/test_node.py', 'test/test_node_program.py', 'test/test_node_recording.py',
                 'test/test_faults.py', 'test/test_robustness.py', 'test/test_reliability.py',
                 'test/test_conformance.py', 'test/test_cli.py', 'test/test_dds.py',
                 'test/test_shutdown.py', 'test/test_concurrency.py')


def outcomes(junit_xml: pathlib.Path) -> dict[str, str]:
    """{test id: 'passed' | 'failed' | 'skipped'} from a JUnit XML report."""
    out = {}
    for case in ET.parse(junit_xml).getroot().iter('testcase'):
        name = f'{case.get("classname")}::{case.get("name")}'
        if case.find('failure') is not None or case.find('error') is not None:
            out[name] = 'failed'
        elif case.find('skipped') is not None:
            out[name] = 'skipped'
        else:
            out[name] = 'passed'
    return out


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    extra = []
    if '--' in argv:
        i = argv.index('--')
        argv, extra = argv[:i], argv[i + 1:]
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('-n', type=int, default=int(os.environ.get('N', '3')))
    ap.add_argument('files', nargs='*', default=list(DEFAULT_FILES))
    a = ap.parse_args(argv)
    if a.n < 1:
        ap.error('N must be at least 1')
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(a.n):
            xml = pathlib.Path(tmp) / f'run{k}.xml'
            t0 = time.monotonic()
            r = subprocess.run([sys.executable, '-m', 'pytest', '-q', '-p', 'no:cacheprovider',
                                f'--junitxml={xml}', *a.files, *extra], cwd=REPO)
            res = outcomes(xml) if xml.exists() else {}
            runs.append(res)
            failed = sum(v == 'failed' for v in res.values())
            print(f'test_repeat: run {k + 1}/{a.n}: {len(res)} tests, {failed} failed, '
                  f'pytest exit {r.returncode}, {time.monotonic() - t0:.0f} s', flush=True)
    names = sorted(set().union(*runs))
    flipped = [n for n in names if len({r.get(n, 'missing') for r in runs}) > 1]
    always = [n for n in names if all(r.get(n) == 'failed' for r in runs)]
    for n in flipped:
        print(f'FLIPPED  {n}: ' + ' '.join(r.get(n, 'missing') for r in runs))
    for n in always:
        print(f'FAILED   {n} (every run)')
    print(f'test_repeat: {a.n} runs of {len(names)} tests: {len(flipped)} flipped, '
          f'{len(always)} failed every run')
    return 0 if not flipped and not always else 1


if __name__ == '__main__':
    sys.exit(main())
