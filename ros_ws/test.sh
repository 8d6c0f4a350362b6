#!/usr/bin/env bash
# The README's test command: set up (or update) the workspace, then run every
# package's tests and tests/ with pytest. Extra arguments go to pytest.
# Exit status is pytest's; no collected tests (exit 5) is a failure.
set -eo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bash "$ROOT/ros_ws/bootstrap.sh"
# Test-only system tool: watching the wire for DDS traffic that leaves localhost.
if ! command -v tcpdump >/dev/null 2>&1 && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq tcpdump >/dev/null 2>&1 \
    || { apt-get update -qq >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq tcpdump >/dev/null; }
fi
# Test-only system tool: a terminal for the `amphibot drive` teleop test (keys in, screen out).
if ! command -v tmux >/dev/null 2>&1 && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq tmux >/dev/null 2>&1 \
    || { apt-get update -qq >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq tmux >/dev/null; }
fi
# shellcheck disable=SC1091
source "$ROOT/ros_ws/install/setup.bash"
cd "$ROOT"
exec python -m pytest -ra "$@"
