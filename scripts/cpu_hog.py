"""A bounded CPU hog for ``make test-loaded``: keeps every core busy, touches no network.

``python scripts/cpu_hog.py [--procs N] [--max-s S]``: N busy processes (default: one per
core) that end after S seconds (default 3600), on SIGTERM/SIGINT, or when the process that
started this script is gone, whichever comes first.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import signal
import sys
import time


def _burn(deadline: float, parent: int) -> None:
    os.nice(5)  # busy, but the suite under test still gets its share of each core
    x = 0
    while True:
        for _ in range(200_000):
            x = (x * 1103515245 + 12345) & 0x7FFFFFFF
        if time.monotonic() > deadline or os.getppid() != parent:
            return


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--procs', type=int, default=os.cpu_count() or 2)
    ap.add_argument('--max-s', type=float, default=3600.0)
    args = ap.parse_args(argv)
    deadline = time.monotonic() + args.max_s
    procs = [mp.Process(target=_burn, args=(deadline, os.getpid()), daemon=True)
             for _ in range(max(1, args.procs))]
    for p in procs:
        p.start()

    def stop(*_):
        for p in procs:
            p.terminate()
        sys.exit(0)

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    starter = os.getppid()
    while any(p.is_alive() for p in procs):
        if os.getppid() != starter:  # whoever started the hog is gone: stop with it
            stop()
        time.sleep(1.0)
    return 0


if __name__ == '__main__':
    sys.exit(main())
