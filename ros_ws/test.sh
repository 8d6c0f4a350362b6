#!/usr/bin/env bash
# The README's test command: set up (or update) the workspace, then run every
# package's tests and tests/ with pytest. Extra arguments go to pytest.
# Exit status is pytest's; no collected tests (exit 5) is a failure.
set -eo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bash "$ROOT/ros_ws/bootstrap.sh"
# Test-only system tools (Debian packages, installed when root and missing): tcpdump watches
# the wire for DDS traffic that leaves localhost; tmux is the terminal of the `amphibot drive` test.
need_tool() {
  command -v "$1" >/dev/null 2>&1 || [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null 2>&1 && return 0
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$1" >/dev/null 2>&1 \
    || { apt-get update -qq >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$1" >/dev/null; }
}
need_tool tcpdump
need_tool tmux
# shellcheck disable=SC1091
source "$ROOT/ros_ws/install/setup.bash"
cd "$ROOT"
exec python -m pytest -ra "$@"
