"""Magic neutralising (autograder.magics) against Python's own tokenizer, and in linear time.

The oracle is :mod:`tokenize`: after each line of a cell, "is the statement still open?" is
what tokenizing every line so far says (``TokenError`` at the end: an open bracket, string or
continuation). That is how the grader decided it before, re-tokenizing the whole prefix for
each magic-looking line, which made a cell of ``x = (`` and thousands of ``%magic`` lines cost
minutes. :class:`OpenStatement` must agree with the oracle on every line of random cells, and
:func:`code_of` must give what the re-tokenizing version gave.
"""

from __future__ import annotations

import io
import tokenize

from hypothesis import assume, given, settings
from hypothesis import strategies as st

from autograder.magics import OpenStatement, _neutralise, code_of


def tokenizer_says_open(lines: list[str]) -> bool:
    """The oracle: Python's tokenizer on the lines so far ends inside a statement."""
    try:
        for _ in tokenize.generate_tokens(io.StringIO("\n".join(lines) + "\n").readline):
            pass
    except tokenize.TokenError:
        return True
    except SyntaxError:  # an inconsistent dedent: the old code's "not ours to judge"
        return False
    return False


def dedents_consistently(lines: list[str]) -> bool:
    """Whether the tokenizer gets through the lines without an indentation error.

    Where it does not, the old code answered "not open" whatever the brackets said; the new
    state ignores indentation (it cannot change whether a statement is open), so such cells
    are left out of the comparison.
    """
    try:
        for _ in tokenize.generate_tokens(io.StringIO("\n".join(lines) + "\n").readline):
            pass
    except tokenize.TokenError:
        return True
    except SyntaxError:
        return False
    return True


def code_of_by_retokenizing(source: str) -> str:
    """The previous, quadratic neutraliser (line magics only), as an oracle for the new one."""
    out: list[str] = []
    continued = False
    for line in source.split("\n"):
        if continued:
            out.append(f"# {line}")
            continued = line.rstrip().endswith("\\")
            continue
        new = _neutralise(line)
        if new is not line and tokenizer_says_open(out):
            new = line
        if new is not line:
            continued = line.rstrip().endswith("\\")
        out.append(new)
    return "\n".join(out)


# Fragments that move the tokenizer's state: brackets, every kind of quote and prefix, escapes,
# comments, continuations, and magic-looking starts.
FRAGMENTS = [
    "(", ")", "[", "]", "{", "}", "'", '"', "'''", '"""', "\\", "\\\\", "\\'", '\\"', "#",
    "x", " ", "1", "=", "r'", 'b"', "f'", "rb'''", "%time x", "%m", "!ls", "?", "a.b?", "%",
]  # fmt: skip
line_strategy = st.lists(st.sampled_from(FRAGMENTS), max_size=8).map("".join)
indent = st.sampled_from(["", "    "])
cell_lines = st.lists(st.tuples(indent, line_strategy).map("".join), min_size=1, max_size=12)


@settings(max_examples=600, deadline=None)
@given(cell_lines)
def test_open_statement_agrees_with_the_tokenizer_after_every_line(lines: list[str]) -> None:
    assume(all(dedents_consistently(lines[:k]) for k in range(1, len(lines) + 1)))
    state = OpenStatement()
    for k, line in enumerate(lines, start=1):
        state.feed(line)
        assert state.open == tokenizer_says_open(lines[:k]), lines[:k]


@settings(max_examples=400, deadline=None)
@given(cell_lines)
def test_code_of_gives_what_retokenizing_gave(lines: list[str]) -> None:
    source = "\n".join(lines)
    neutralised = code_of_by_retokenizing(source).split("\n")
    assume(all(dedents_consistently(neutralised[:k]) for k in range(1, len(lines) + 1)))
    if source.lstrip().startswith("%%"):
        return  # cell magics take another path, the same in both
    try:
        compile(source, "<cell>", "exec", dont_inherit=True)
    except (SyntaxError, ValueError, OverflowError):
        pass
    else:
        return  # valid Python is returned unchanged by both
    assert code_of(source) == code_of_by_retokenizing(source)


def test_magic_lines_inside_an_open_bracket_are_kept_as_python() -> None:
    source = "x = (1 +\n%2\n)\n%matplotlib inline"
    assert code_of(source).split("\n") == [
        "x = (1 +",
        "%2",
        ")",
        "pass  # labkit: not run: %matplotlib inline",
    ]


def test_a_docstring_line_starting_like_a_shell_escape_is_kept() -> None:
    source = 'def f():\n    """Doc.\n!not a command\n    """\n!rm -rf /tmp/x'
    lines = code_of(source).split("\n")
    assert lines[2] == "!not a command"
    assert lines[4] == "pass  # labkit: not run: !rm -rf /tmp/x"


def test_thousands_of_magics_after_an_open_bracket_scan_each_line_once(monkeypatch) -> None:
    """The red-team cell: ``x = (`` then 20,000 ``%magic`` lines.

    Each line is fed to the state once (the old code re-tokenized the whole prefix per line:
    2 * 10^8 lines for this cell).
    """
    fed: list[int] = []
    original = OpenStatement.feed

    def counting(self: OpenStatement, line: str) -> None:
        fed.append(len(line))
        original(self, line)

    monkeypatch.setattr(OpenStatement, "feed", counting)
    lines = ["x = ("] + ["%who"] * 20_000
    out = code_of("\n".join(lines))
    assert len(fed) == len(lines) and sum(fed) == sum(map(len, lines))
    assert out.split("\n") == lines  # inside the bracket, all of it is (broken) Python
