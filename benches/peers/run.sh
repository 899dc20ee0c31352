#!/usr/bin/env bash
# The peer benchmark (not part of CI): gaitgen's generated code against Pinocchio 4.1 and
# CasADi 3.8 on published robots and our test trees, in one process, pinned to one core.
#
#   bash benches/peers/run.sh [--rounds N] [--robots ur5,talos] [--core K]
#
# Sets itself up on a fresh machine: Debian's Eigen, g++ and binutils, and a virtual environment
# with pin, casadi and example-robot-data from PyPI (Pinocchio's C++ headers and libraries come
# with the pin wheel). Everything is built in target/peers/; the result is target/peers/peers.json.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
work="${PEERS_DIR:-$repo/target/peers}"
mkdir -p "$work"
if [ ! -f /usr/include/eigen3/Eigen/Core ] || ! command -v objcopy > /dev/null || ! command -v taskset > /dev/null; then
    apt-get update -qq
    apt-get install -y -qq libeigen3-dev g++ binutils util-linux
fi
[ -x "$work/venv/bin/python" ] || python3 -m venv "$work/venv"
"$work/venv/bin/pip" install -q pin==4.1.0 casadi==3.8.2 example-robot-data==6.0.0 cmeel-urdfdom-headers==3.0.0
exec "$work/venv/bin/python" "$here/peers.py" --work "$work" --repo "$repo" "$@"
