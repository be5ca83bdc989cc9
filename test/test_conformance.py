"""The conformance kit against the project's own node, for all seven robots, and the
operation x kind coverage matrix (docs/coverage.md) generated from what the kit ran.

A run passes only when no check failed and every skip is one the kind's allow-list names
(``SKIP_ALLOWED``): this node offers every optional feature, so an optional skip fails here.
"""

import difflib
import json
import os
import pathlib

import coverage_matrix
import pytest
from ros_helpers import NodeUnderTest

from act_interface.robot import available_configs
from act_interface.tools.conformance import SKIP_ALLOWED, Conformance, format_table

pytestmark = [pytest.mark.ros, pytest.mark.slow]   # the kit on 7 robots: ~8 min
REPO = pathlib.Path(__file__).resolve().parents[1]
COVERAGE_MD = REPO / 'docs' / 'coverage.md'
#: the kit's runs of this session: robot -> (results, coverage)
RUNS: dict = {}


def run_kit(robot: str):
    """The kit's run on ``robot`` (once per session; the coverage test reuses it)."""
    if robot not in RUNS:
        n = NodeUnderTest(robot, f'/conf_{robot}', time_scale=5.0)
        try:
            kit = Conformance(n.client, settle_timeout=60.0)
            results = kit.run()
        finally:
            n.close()
        RUNS[robot] = (results, kit.coverage())
    return RUNS[robot]


@pytest.mark.parametrize('robot', available_configs())
def test_node_passes_the_conformance_kit(robot):
    results, cov = run_kit(robot)
    table = format_table(results)
    print(table)
    assert not [r for r in results if r.passed is False], table
    n = cov['axis_num']
    wrong_skips = [r for r in results if r.passed is None
                   and n not in SKIP_ALLOWED.get(r.id, {})]
    assert not wrong_skips, table
    allowed = sum(1 for ids in SKIP_ALLOWED.values() if n in ids)
    assert sum(1 for r in results if r.passed) == len(results) - allowed >= 25, table


def test_coverage_matrix_is_generated_and_has_no_unexplained_hole():
    runs = {robot: run_kit(robot)[1] for robot, _ in coverage_matrix.KINDS}
    text = coverage_matrix.render(runs)
    if os.environ.get('ACT_WRITE_COVERAGE'):
        COVERAGE_MD.write_text(text)
        (REPO / 'build').mkdir(exist_ok=True)
        (REPO / 'build' / 'coverage_runs.json').write_text(json.dumps(runs, indent=1))
    holes = coverage_matrix.holes(runs)
    assert not holes, 'coverage holes without an explanation:\n' + '\n'.join(holes)
    committed = COVERAGE_MD.read_text() if COVERAGE_MD.exists() else ''
    diff = '\n'.join(difflib.unified_diff(committed.splitlines(), text.splitlines(),
                                          'docs/coverage.md', 'generated', lineterm=''))
    assert committed == text, f'docs/coverage.md differs from what the suite generates ' \
                              f'(ACT_WRITE_COVERAGE=1 rewrites it):\n{diff}'
