"""``python -m autograder.fixture_builders [--check]``: rewrite (or check) the derived fixtures."""

from __future__ import annotations

import argparse
import sys

from autograder.fixture_builders import stale, write_all


def main(argv: list[str] | None = None) -> int:
    """Write the derived fixtures, or with ``--check`` say which are stale (exit status 1).

    Parameters
    ----------
    argv : list of str, optional
        The command line's arguments (``sys.argv[1:]`` by default).

    Returns
    -------
    int
        The exit status.
    """
    parser = argparse.ArgumentParser(prog="python -m autograder.fixture_builders")
    parser.add_argument("--check", action="store_true", help="write nothing; exit 1 if stale")
    args = parser.parse_args(argv)
    if args.check:
        names = stale()
        for name in names:
            print(f"{name}.derived.json is stale: run python -m autograder.fixture_builders")
        return 1 if names else 0
    for path in write_all():
        print(f"wrote {path} ({path.stat().st_size} bytes)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
