"""README's figures and docs/claims.md stay in step; the harness fails what it should.

docs/claims.md lists every figure README states, with the test (or benchmark) that holds it
and at which tolerance.  The tests here check that the two documents agree, and that an
exception in a thread a test started fails that test (pytest.ini turns pytest's warning
into an error).
"""

import pathlib
import re
import subprocess
import sys

REPO = pathlib.Path(__file__).resolve().parents[1]
README = REPO / 'README.md'
CLAIMS = REPO / 'docs' / 'claims.md'


# ---------------------------------------------------------------- threads in tests ---------

THREAD_TEST = '''
import threading

def test_a_worker_thread_raises():
    t = threading.Thread(target=lambda: 1 / 0)
    t.start()
    t.join()

def test_a_worker_thread_ends_well():
    t = threading.Thread(target=lambda: None)
    t.start()
    t.join()
'''


def test_an_exception_in_a_test_thread_fails_the_test(tmp_path):
    """With the project's pytest.ini, a test whose thread dies of an exception fails (pytest
    alone would only warn and pass it)."""
    (tmp_path / 'test_thread.py').write_text(THREAD_TEST)
    r = subprocess.run([sys.executable, '-m', 'pytest', '-q', '-p', 'no:cacheprovider',
                        '-c', str(REPO / 'pytest.ini'), '--rootdir', str(tmp_path),
                        str(tmp_path / 'test_thread.py')],
                       capture_output=True, text=True, timeout=120, cwd=tmp_path)
    out = r.stdout + r.stderr
    assert r.returncode == 1, out
    assert re.search(r'\b1 failed, 1 passed\b', out), out
    assert 'ZeroDivisionError' in out and 'PytestUnhandledThreadExceptionWarning' in out, out


# ---------------------------------------------------------------- README <-> claims.md -----

# A figure: a number with a unit, a number in scientific notation, or a count of things.
_NUM = r'[-+]?\d[\d,]*(?:\.\d+)?(?:e-?\d+)?'
_UNIT = r'(?:mm/s|deg/s|msg/s|mm|um|deg|rad|ms|us|s|Hz|kHz|MB|GiB|m|%|x)'
_COUNT = (r'(?:checks|poses|configurations|tests|of them|calls|requests|motions|faults|files'
          r'|operations|services|actions|messages)')
FIGURE = re.compile(rf'(?<!ROS )(?<![\w.]){_NUM}(?:\s*(?:-|/|\.\.)\s*{_NUM})*'
                    rf'(?:\s*{_UNIT}(?![\w])|\s+{_COUNT}\b)'
                    rf'|(?<![\w.])\d(?:\.\d+)?e-\d+')


def _words(text: str) -> str:
    return ' '.join(text.split())


def _readme_blocks() -> tuple[str, list[str]]:
    """README without code blocks: its prose and its table rows outside the Benchmarks
    section (that table has its own rule, test_every_benchmark_row_says_what_holds_it)."""
    text = re.sub(r'```.*?```', '', README.read_text(), flags=re.S)
    text = re.sub(r'\n## Benchmarks\n.*?(?=\n## )', '\n', text, flags=re.S)
    lines = text.split('\n')
    prose = [ln for ln in lines if not ln.lstrip().startswith('|')]
    rows = [_words(ln) for ln in lines if ln.lstrip().startswith('|')
            and not re.match(r'\s*\|[-| ]+\|\s*$', ln)]
    return _words('\n'.join(prose)), rows


def readme_prose() -> str:
    """README without code blocks, tables and the Benchmarks section, whitespace collapsed."""
    return _readme_blocks()[0]


def readme_table_rows() -> list[str]:
    """README's table rows outside the Benchmarks section, whitespace collapsed."""
    return _readme_blocks()[1]


def claims_quotes() -> list[str]:
    """The README quotes of docs/claims.md: the first cell of each table row, in backticks."""
    quotes = []
    for line in CLAIMS.read_text().split('\n'):
        m = re.match(r'\| `([^`]+)` \|', line)
        if m:
            quotes.append(_words(m.group(1)))
    return quotes


def test_every_claims_row_quotes_readme():
    readme = _words(README.read_text())
    quotes = claims_quotes()
    assert len(quotes) >= 30, len(quotes)
    missing = [q for q in quotes if q not in readme]
    assert not missing, f'docs/claims.md quotes README text that README no longer has: {missing}'


def _uncovered(text: str, quotes: list[str]) -> list[str]:
    """The figures of ``text`` that no quote of docs/claims.md covers."""
    covered = [False] * len(text)
    for q in quotes:
        for m in re.finditer(re.escape(q), text):
            covered[m.start():m.end()] = [True] * (m.end() - m.start())
    return [text[max(0, f.start() - 40):f.end() + 10] for f in FIGURE.finditer(text)
            if not all(covered[f.start():f.end()])]


def test_every_figure_of_readme_has_a_claims_row():
    prose = readme_prose()
    assert len(list(FIGURE.finditer(prose))) >= 40    # the scan finds README's figures at all
    loose = _uncovered(prose, claims_quotes())
    assert not loose, 'README figures without a row in docs/claims.md:\n' + '\n'.join(loose)


def _first_cell(row: str) -> str:
    return row.strip().strip('|').split('|')[0].strip().replace('`', '')


def claims_table_rows() -> list[str]:
    """The README rows docs/claims.md names (``| row: FIRST CELL | ...``)."""
    return [_words(m.group(1)) for m in re.finditer(r'^\| row: (.*?) \|', CLAIMS.read_text(),
                                                    flags=re.M)]


def test_every_figure_in_readme_tables_has_a_claims_row():
    """The tables outside Benchmarks (layout, parameters, the IK and planning tables, the
    robustness table): every row stating a figure has a row in docs/claims.md, named by its
    first cell, and every such claims row names a README row."""
    rows = [r for r in readme_table_rows() if FIGURE.search(r)]
    assert sum(len(list(FIGURE.finditer(r))) for r in rows) >= 50, rows
    named = claims_table_rows()
    cells = [_words(_first_cell(r)) for r in rows]
    missing = [c for c in cells if not any(c.startswith(n) for n in named)]
    assert not missing, 'README table rows with figures and no row in docs/claims.md:\n' + \
        '\n'.join(missing)
    stale = [n for n in named if not any(c.startswith(n) for c in cells)]
    assert not stale, f'docs/claims.md names README table rows README no longer has: {stale}'


def test_the_interface_package_has_its_9_messages_44_services_12_actions():
    """README's layout table: msg_defs/ holds 9 messages, 44 services, 12 actions."""
    defs = REPO / 'msg_defs'
    counts = [len(list((defs / kind).glob(f'*.{kind}'))) for kind in ('msg', 'srv', 'action')]
    assert counts == [9, 44, 12], counts


def test_every_benchmark_row_says_what_holds_it():
    text = README.read_text()
    section = re.search(r'\n## Benchmarks\n(.*?)\n## ', text, flags=re.S).group(1)
    rows = [ln for ln in section.split('\n') if ln.startswith('| ') and not ln.startswith('|--')]
    header, rows = rows[0], rows[1:]
    assert header.rstrip(' |').endswith('held by a test') and len(rows) >= 15
    for row in rows:
        last = row.rstrip(' |').rsplit('|', 1)[1].strip()
        assert last == 'bench only' or re.search(r'test_\w+\.py', last), row
        for name in re.findall(r'test_\w+\.py', last):
            assert (REPO / 'test' / name).exists(), (name, row)


# The tolerance column: a figure there is the tolerance of the test named in the row; it
# must be one of that test module's numbers (as written, or in the SI unit: mm -> m, um -> m,
# deg -> rad, % -> fraction; numbers in its strings count: environment defaults, child
# scripts), so that the column cannot drift from what the tests assert.
_TOL_FIGURE = re.compile(r'(?<![\w.])(\d[\d,]*(?:\.\d+)?(?:e-?\d+)?)\s*(mm|um|deg|rad|m|s|ms|x|%)?'
                         r'(?![\w.])')


def _number_literals(path: pathlib.Path) -> set[float]:
    import io
    import tokenize
    out = set()
    for tok in tokenize.generate_tokens(io.StringIO(path.read_text()).readline):
        if tok.type == tokenize.NUMBER:
            texts = [tok.string.replace('_', '')]
        elif tok.type == tokenize.STRING:    # environment defaults ('3400'), child scripts
            texts = re.findall(r'(?<![\w.])\d+(?:\.\d+)?(?:e-?\d+)?(?![\w.])', tok.string)
        else:
            continue
        for text in texts:
            try:
                out.add(float(text))
            except ValueError:
                pass
    return out


def claims_rows() -> list[tuple[str, str, str]]:
    """``(quote or README row, held by, tolerance)`` of every row of docs/claims.md's
    tables."""
    rows = []
    for line in CLAIMS.read_text().split('\n'):
        m = re.match(r'\| (`[^`]+`|row: [^|]+?) \| (.*?) \| (.*?) \|\s*$', line)
        if m:
            rows.append(tuple(m.groups()))
    return rows


def test_the_tolerance_column_is_what_the_tests_assert():
    import math
    helpers = set()
    for p in (REPO / 'test').glob('*.py'):
        if not p.name.startswith('test_'):
            helpers |= _number_literals(p)
    checked, wrong = 0, []
    for quote, held, tol in claims_rows():
        files = set(re.findall(r'(test_\w+\.py)', held))
        if not files or not tol.strip():
            continue
        numbers = set(helpers)
        for name in files:
            numbers |= _number_literals(REPO / 'test' / name)
        for figure, unit in _TOL_FIGURE.findall(tol):
            v = float(figure.replace(',', ''))
            candidates = [v, v * 1e-3, v * 1e-6, v / 100.0] + \
                ([math.radians(v)] if unit == 'deg' else [])
            checked += 1
            if not any(abs(c - n) <= 1e-9 * max(1.0, abs(c)) for c in candidates
                       for n in numbers):
                wrong.append(f'{quote[:50]!r}: {figure} {unit} is in none of {sorted(files)}')
    assert checked >= 60, checked
    assert not wrong, 'tolerances of docs/claims.md no test asserts:\n' + '\n'.join(wrong)


def test_every_test_claims_md_names_exists():
    for name in set(re.findall(r'\b(test_\w+\.py)', CLAIMS.read_text())):
        assert (REPO / 'test' / name).exists(), name
    for name, test in re.findall(r'\b(test_\w+\.py)::(test_\w+)', CLAIMS.read_text()):
        assert re.search(rf'^def {test}\(', (REPO / 'test' / name).read_text(), flags=re.M), \
            (name, test)


# ---------------------------------------------------------------- figures held here --------

def test_command_cycles_per_kind():
    """README (Running the node): 4 ms on the 6/7-axis arms, 8 ms SCARA/5-axis, 10 ms
    Cartesian."""
    from act_interface.robot import available_configs, load_config
    want = {'cartesian': 10, 'scara': 8}
    seen = {}
    for name in available_configs():
        cfg = load_config(name)
        expected = want.get(cfg.kind, 8 if cfg.axis_num == 5 else 4)
        seen[name] = cfg.cmd_cycle_ms
        assert cfg.cmd_cycle_ms == expected, (name, cfg.cmd_cycle_ms)
    assert len(seen) == 7, seen
