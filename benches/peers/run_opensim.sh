#!/usr/bin/env bash
# OpenSim 4.6 beside `gaitgen analyse` on the published Gait2392 walking trial (not part of CI):
#
#   bash benches/peers/run_opensim.sh [--rounds N] [--models DIR]
#
# Builds gaitgen (release), sets up a virtual environment with opensim and numpy from PyPI, and
# writes target/peers/opensim_walk.json. DIR is a checkout (or bare mirror) of
# opensim-org/opensim-models; without it the trial's four files are downloaded.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
work="${PEERS_DIR:-$repo/target/peers}"
mkdir -p "$work"
(cd "$repo" && cargo build --release --bin gaitgen)
[ -x "$work/osim-venv/bin/python" ] || python3 -m venv "$work/osim-venv"
"$work/osim-venv/bin/pip" install -q opensim==4.6 numpy
exec "$work/osim-venv/bin/python" "$here/opensim_walk.py" --work "$work" --repo "$repo" "$@"
