#!/usr/bin/env bash
# Runs bench/peer_sweep.py, pendulab's numba reference for the sweep benchmark, in its own
# virtual environment: ${PEER_VENV:-$HOME/.cache/pendulab-peer}, made on the first run with numpy
# and numba from PyPI and reused afterwards.
# Usage: bash bench/peer_sweep.sh [COUNT] [OUT.csv]
set -euo pipefail
script_dir=$(cd "$(dirname "$0")" && pwd)
venv=${PEER_VENV:-$HOME/.cache/pendulab-peer}
if ! "$venv/bin/python" -c 'import numba, numpy' 2> /dev/null; then
  echo "peer_sweep.sh: setting up numpy and numba in $venv (first run only)" >&2
  python3 -m venv "$venv"
  "$venv/bin/python" -m pip install --quiet numpy numba >&2
fi
exec "$venv/bin/python" "$script_dir/peer_sweep.py" "$@"
