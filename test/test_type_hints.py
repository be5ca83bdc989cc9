"""Type hints on the typed layers (issue 25): every public function and method of the
packages mypy checks (mypy.ini) has every parameter and its return annotated.

A pure source check (ast, no import): the share must stay at 100 %, so an untyped public
function fails here instead of slipping past the type checker, which skips the bodies of
unannotated functions.  Public: a module-level or class-level function (methods of public
classes) whose name has no leading underscore, plus dunder methods; nested functions are
not counted; ``self`` / ``cls`` and the return of ``__init__`` need no hint.
"""

from __future__ import annotations

import ast
import configparser
import pathlib

REPO = pathlib.Path(__file__).resolve().parents[1]
#: the packages that must be fully typed (issue 25 item 5); mypy.ini checks the same ones
TYPED_PACKAGES = ('robot', 'kinematics', 'motion', 'executor', 'core')


def _public(name: str) -> bool:
    return not name.startswith('_') or (name.startswith('__') and name.endswith('__'))


def _functions(tree: ast.AST, public_scope: bool = True):
    """The public functions and methods of a module (not nested in a function)."""
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            if public_scope and _public(node.name):
                yield node
        elif isinstance(node, ast.ClassDef):
            yield from _functions(node, public_scope and _public(node.name))


def _missing(func: ast.FunctionDef | ast.AsyncFunctionDef) -> list[str]:
    """The parameters (and ``return``) of a function without a hint."""
    args = func.args
    params = [*args.posonlyargs, *args.args, *args.kwonlyargs,
              *(a for a in (args.vararg, args.kwarg) if a is not None)]
    out = [a.arg for a in params if a.annotation is None and a.arg not in ('self', 'cls')]
    if func.returns is None and func.name != '__init__':
        out.append('return')
    return out


def annotation_report(package: str) -> tuple[int, list[str]]:
    """``(public functions, 'file:line name (missing)' of those not fully annotated)``."""
    total, untyped = 0, []
    for path in sorted((REPO / 'act_interface' / package).rglob('*.py')):
        tree = ast.parse(path.read_text(), filename=str(path))
        for func in _functions(tree):
            total += 1
            missing = _missing(func)
            if missing:
                untyped.append(f'{path.relative_to(REPO)}:{func.lineno} {func.name} '
                               f'({", ".join(missing)})')
    return total, untyped


def test_every_public_function_of_the_typed_packages_is_annotated():
    lines, complete = [], True
    for package in TYPED_PACKAGES:
        total, untyped = annotation_report(package)
        assert total > 20, f'found only {total} public functions in {package}: the scan broke'
        lines.append(f'{package}: {total - len(untyped)}/{total} fully annotated')
        lines += ['  ' + u for u in untyped]
        complete = complete and not untyped
    assert complete, ('public functions without full type hints (add them: every parameter '
                      'and the return):\n' + '\n'.join(lines))


def test_mypy_checks_the_typed_packages():
    """The type checker's file list is the list of typed packages (neither drifts alone)."""
    config = configparser.ConfigParser()
    config.read(REPO / 'mypy.ini')
    files = {f.strip() for f in config['mypy']['files'].split(',')}
    assert files == {f'act_interface/{p}' for p in TYPED_PACKAGES}, (
        f'mypy.ini [mypy] files = {sorted(files)} must name exactly the typed packages '
        f'{TYPED_PACKAGES} of test_type_hints.py')
