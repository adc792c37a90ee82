"""Which of a student's other exercises a function calls: the helpers its checks depend on.

Some exercises call the student's other exercises (``build_map`` calls ``integrate_scan``; the
catalogue says which, :attr:`labkit.exercises.Exercise.uses`). When such a helper is wrong, the
dependent function's checks fail too, and the student looks in the wrong place. The runner
(:func:`labkit.checks.core.run_checks`) therefore checks the helpers first; this module finds
them: the functions of the notebook's namespace (the checked function's ``__globals__``) that
the function's code names, directly or through other functions of the same namespace (a helper
cell of the student's own), among those the catalogue lists. A helper defined but not called is
not blamed.

Examples
--------
>>> ns = {}
>>> exec("def integrate_scan(*args): pass\\ndef build_map(log, grid, params): integrate_scan()", ns)
>>> sorted(called_helpers(ns["build_map"], ("integrate_scan",)))
['integrate_scan']
>>> called_helpers(ns["integrate_scan"], ("build_map",))
{}
"""

from __future__ import annotations

import dis
from collections.abc import Callable, Iterable
from types import CodeType, FunctionType
from typing import Any

__all__ = ["called_helpers", "global_names"]


def global_names(fn: Callable[..., Any]) -> set[str]:
    """The global names ``fn`` refers to, following the functions of its own namespace.

    Parameters
    ----------
    fn : callable
        A Python function; anything else (a builtin, a ``functools.partial``) refers to none.

    Returns
    -------
    set of str
        Names read from the globals (not attributes, not locals) by ``fn``'s code, its nested
        functions and lambdas, and, transitively, the functions defined in the same namespace
        that it names.
    """
    code = getattr(fn, "__code__", None)
    namespace = getattr(fn, "__globals__", None)
    if not isinstance(code, CodeType) or not isinstance(namespace, dict):
        return set()
    names: set[str] = set()
    seen: set[CodeType] = set()
    todo = [code]
    while todo:
        current = todo.pop()
        if current in seen:
            continue
        seen.add(current)
        for name in _loaded_globals(current):
            names.add(name)
            other = namespace.get(name)
            if isinstance(other, FunctionType) and other.__globals__ is namespace:
                todo.append(other.__code__)
    return names


def _loaded_globals(code: CodeType) -> Iterable[str]:
    for instruction in dis.get_instructions(code):
        if instruction.opname in ("LOAD_GLOBAL", "LOAD_NAME"):
            yield str(instruction.argval)
    for const in code.co_consts:
        if isinstance(const, CodeType):
            yield from _loaded_globals(const)


def called_helpers(fn: Callable[..., Any], uses: Iterable[str]) -> dict[str, Callable[..., Any]]:
    """The helpers among ``uses`` that ``fn`` calls, as the functions its namespace holds.

    Parameters
    ----------
    fn : callable
        The student's function (its ``__globals__`` is the notebook's namespace).
    uses : iterable of str
        The exercises it may call (its catalogue entry's ``uses``).

    Returns
    -------
    dict of str to callable
        By exercise name, in the order of ``uses``: each one ``fn`` names (see
        :func:`global_names`) and its namespace binds to a callable other than ``fn``.
    """
    namespace = getattr(fn, "__globals__", None)
    if not isinstance(namespace, dict):
        return {}
    named = global_names(fn)
    found = {}
    for name in uses:
        helper = namespace.get(name)
        if name in named and callable(helper) and helper is not fn:
            found[name] = helper
    return found
