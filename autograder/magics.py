"""Neutralise IPython magics and shell escapes in a cell, in time linear in the cell's length.

A submitted notebook's code cells may hold IPython syntax that plain Python cannot run (and that
must never run in the grader: ``!rm -rf``, ``%%bash``). :func:`code_of` turns each such line into
``pass`` (or ``target = None``) plus a comment, keeping line numbers. A line that *looks* like a
magic but continues an open bracket, string or backslash (``x = (\\n  % 2)``, a docstring line
starting with ``!``) is Python and is kept: :class:`OpenStatement` tracks that state line by
line, so a cell of ``x = (`` followed by thousands of ``%magic`` lines costs one pass, not one
re-tokenisation of everything before each line (which was quadratic: 4,000 lines took minutes).
"""

from __future__ import annotations

import re
from typing import Any

__all__ = ["OpenStatement", "code_of"]

# Cell magics whose body is Python that IPython runs in the user namespace: keep the body.
_PYTHON_BODY_CELL_MAGICS = frozenset({"time", "capture", "prun"})
_LINE_MAGIC = re.compile(r"^(?P<indent>[ \t]*)(?P<magic>(?:%|!)(?!=).*)$")
_ASSIGNED_MAGIC = re.compile(
    r"^(?P<indent>[ \t]*)(?P<target>[A-Za-z_][\w.]*(?:\s*,\s*[A-Za-z_][\w.]*)*)\s*="
    r"\s*(?P<magic>(?:%|!)(?!=).*)$"
)
_HELP = re.compile(r"^(?P<indent>[ \t]*)(?P<magic>\?{0,2}[A-Za-z_][\w.]*\?{0,2})\s*$")
# Outside strings, what changes the state: a quote, a bracket, a comment or a backslash.
_SIGNIFICANT = re.compile(r"""['"#\\()\[\]{}]""")
_OPENERS, _CLOSERS = frozenset("([{"), frozenset(")]}")
# The tokenizer's own patterns (Lib/tokenize.py), for lines without their newline: a one-quote
# string closed on its line or continued by a final backslash; the rest of a one-quote string
# continued from the line before; the rest of a triple-quoted string, up to its end.
_ONE_QUOTE = {q: re.compile(rf"{q}[^{q}\\]*(?:\\.[^{q}\\]*)*({q}|\\$)") for q in "'\""}
_ONE_QUOTE_REST = {q: re.compile(rf"[^{q}\\]*(?:\\.[^{q}\\]*)*{q}") for q in "'\""}
_TRIPLE_REST = {
    q: re.compile(rf"[^{q}\\]*(?:(?:\\.|{q}(?!{q}{q}))[^{q}\\]*)*{q}{q}{q}") for q in "'\""
}


class OpenStatement:
    """Whether the lines fed so far end inside an open bracket, string or continuation.

    The part of Python's tokenizer state that decides it (bracket depth, an open triple-quoted
    string, a one-quote string or a line continued with a backslash), kept as the tokenizer
    keeps it (``Lib/tokenize.py``: an unclosed one-quote string is an error token of its quote
    alone, and scanning goes on after it), and updated one line at a time in time linear in
    the line's length.

    Examples
    --------
    >>> s = OpenStatement()
    >>> s.feed("x = (1,"); s.open
    True
    >>> s.feed("     2)  # done"); s.open
    False
    >>> s.feed("doc = '''starts"); s.open
    True
    >>> s.feed("!not a shell escape'''"); s.open
    False
    """

    def __init__(self) -> None:
        self.depth = 0  # open brackets less closed ones (an unmatched closer makes it negative)
        self.triple: str | None = None  # the quote of the triple-quoted string we are in
        self.one: str | None = None  # the quote of a one-quote string continued by a backslash
        self.continued = False  # the last line ended with a backslash outside strings
        self._needcont = False  # a one-quote string was continued (tokenize's ``needcont``)

    @property
    def open(self) -> bool:
        """True when the next line continues the current statement."""
        return self.depth != 0 or self.triple is not None or self.one is not None or self.continued

    def feed(self, line: str) -> None:
        """Account for one more line (without its newline)."""
        self.continued = False
        i = self._rest_of_string(line)
        n = len(line)
        while i < n:
            m = _SIGNIFICANT.search(line, i)
            if m is None:
                return
            c, i = m.group(), m.end()
            if c == "#":
                return
            if c == "\\":
                if i == n:
                    self.continued = True
                    return
            elif c in _OPENERS:
                self.depth += 1
            elif c in _CLOSERS:
                self.depth -= 1  # below 0 too: the tokenizer then waits for the statement's end
            elif line.startswith(c * 3, i - 1):
                self.triple = c
                i = self._rest_of_string(line, i + 2, starts_here=True)
            elif s := _ONE_QUOTE[c].match(line, i - 1):
                if s.group(1) != c:  # ends with a backslash: the string goes on
                    self.one, self._needcont = c, True
                    return
                i = s.end()
            # else: an unclosed one-quote string, an error token of its quote alone

    def _rest_of_string(self, line: str, i: int = 0, starts_here: bool = False) -> int:
        """Where code resumes on ``line`` after the string we are in (``len(line)``: never)."""
        quote = self.triple or self.one
        if quote is None:
            return i
        rest = _TRIPLE_REST[quote] if self.triple else _ONE_QUOTE_REST[quote]
        m = rest.match(line, i)
        if m is not None:
            self.triple = self.one = None
            self._needcont = False
            return m.end()
        if not starts_here and self._needcont and not line.endswith("\\"):
            # the tokenizer's error token to the end of the line: the string ends here. (Its
            # flag survives that and also ends a later triple-quoted string on a line without
            # its end: we keep that quirk, so that we agree with it on every cell.)
            self.triple = self.one = None
        return len(line)


def code_of(cell: Any) -> str:
    """The Python source of a code cell, with IPython magics and shell escapes neutralised.

    Line magics (``%matplotlib inline``), shell escapes (``!pip install x``, ``files = !ls``),
    help requests (``np.mean?``) and cell magics (``%%bash``) never run: each such line becomes
    ``pass`` (or ``target = None``) plus a comment, so line numbers stay those of the cell.
    Python that IPython would run once is kept: the statement of ``%time STMT`` and the body of
    ``%%time``, ``%%capture`` and ``%%prun`` cells. Lines that continue an open bracket, string
    or backslash are never taken for magics, and a cell that already compiles as Python is
    returned unchanged. Time and memory are linear in the cell's length.

    Parameters
    ----------
    cell : notebook cell, dict or str
        A cell (its ``source``) or a source string.

    Returns
    -------
    str
        Python source with as many lines as the cell.

    Examples
    --------
    >>> print(code_of("%matplotlib inline\\n!touch /tmp/x\\nfiles = !ls\\nx = 1"))
    pass  # labkit: not run: %matplotlib inline
    pass  # labkit: not run: !touch /tmp/x
    files = None  # labkit: not run: !ls
    x = 1
    """
    source = cell if isinstance(cell, str) else cell.get("source", "")
    if not isinstance(source, str):
        source = "".join(source)
    try:
        compile(source, "<cell>", "exec", dont_inherit=True)
    except SyntaxError:
        pass
    except (ValueError, OverflowError):  # null bytes and the like: leave it to the runner
        return source
    else:
        return source
    lines = source.split("\n")
    first = next((i for i, line in enumerate(lines) if line.strip()), None)
    if first is not None and lines[first].lstrip().startswith("%%"):
        magic = lines[first].strip()
        name = magic[2:].split(maxsplit=1)[0] if len(magic) > 2 else ""
        lines[first] = f"pass  # labkit: not run: {magic}"
        if name not in _PYTHON_BODY_CELL_MAGICS:
            lines[first + 1 :] = [f"# {line}" if line else "" for line in lines[first + 1 :]]
            return "\n".join(lines)
    out: list[str] = []
    state = OpenStatement()
    continued = False  # the previous neutralised line ended with a backslash
    for line in lines:
        if continued:
            new = f"# {line}"
            continued = line.rstrip().endswith("\\")
        else:
            new = _neutralise(line)
            if new is not line and state.open:
                new = line  # e.g. "  % 2)" continuing an expression, or a line of a docstring
            if new is not line:
                continued = line.rstrip().endswith("\\")
        out.append(new)
        state.feed(new)
    return "\n".join(out)


def _neutralise(line: str) -> str:
    """``line`` itself when it is plain Python, else its harmless replacement."""
    if m := _ASSIGNED_MAGIC.match(line):
        return f"{m['indent']}{m['target']} = None  # labkit: not run: {m['magic'].strip()}"
    if m := _LINE_MAGIC.match(line):
        magic = m["magic"].strip()
        if magic.startswith("%time ") and magic[6:].strip():  # %time STMT runs STMT, once
            return f"{m['indent']}{magic[6:].strip()}  # labkit: was %time"
        return f"{m['indent']}pass  # labkit: not run: {magic}"
    if "?" in line and (m := _HELP.match(line)):
        return f"{m['indent']}pass  # labkit: not run: {m['magic'].strip()}"
    return line
