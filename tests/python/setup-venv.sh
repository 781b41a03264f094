#!/usr/bin/env bash
# Creates the Python environment of the interop tests at $1 (default target/py-venv): numpy and
# the official nuScenes devkit, pinned in requirements.txt. Idempotent.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
venv="${1:-$here/../../target/py-venv}"
if [ -x "$venv/bin/python" ] && [ -f "$venv/.complete" ] && cmp -s "$here/requirements.txt" "$venv/.complete"; then
    exit 0
fi
python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$here/requirements.txt"
cp "$here/requirements.txt" "$venv/.complete"
