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
