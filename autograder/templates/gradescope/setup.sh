#!/usr/bin/env bash
# labkit autograder: set-up on Gradescope's Ubuntu image (run once, as root, with network).
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="${GRADESCOPE_ROOT:-/autograder}"
export DEBIAN_FRONTEND=noninteractive

apt-get update -q
apt-get install -y -q --no-install-recommends bubblewrap ca-certificates

PY=""
for candidate in python3.13 python3.12 python3.11; do
    if command -v "$candidate" >/dev/null 2>&1; then PY="$candidate"; break; fi
done
if [ -z "$PY" ]; then  # Ubuntu 22.04 ships 3.10; its universe has 3.11
    apt-get install -y -q --no-install-recommends python3.11 python3.11-venv
    PY=python3.11
fi
if ! "$PY" -m venv --help >/dev/null 2>&1 || ! "$PY" -c 'import ensurepip' 2>/dev/null; then
    apt-get install -y -q --no-install-recommends "$PY-venv"
fi

"$PY" -m venv "$ROOT/venv"
"$ROOT/venv/bin/python" -m pip install --quiet --upgrade pip
"$ROOT/venv/bin/python" -m pip install --quiet -r "$HERE/requirements.txt"
# Warm matplotlib's font cache once, so that no submission pays for it.
MPLBACKEND=Agg "$ROOT/venv/bin/python" -c 'import matplotlib.pyplot'
chmod +x "$HERE/run_autograder"
echo "labkit autograder ready: $("$ROOT/venv/bin/python" --version)"
