#!/usr/bin/env bash
# The README's test command: set up (or update) the workspace, then run every
# package's tests and tests/ with pytest. Extra arguments go to pytest.
# Exit status is pytest's (the first failing pass's); no test collected by either pass (exit 5) is a failure.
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
# Two passes. First every test that does not time the wall clock, on two pytest-xdist workers (each its own
# DDS domain): the graph tests mostly wait on processes and DDS, so two run in the time of about one. Then the
# tests marked serial (rates, periods, realtime pacing, kill points, extra DDS domains) alone on the machine,
# as their timings mean. A pass that collects nothing (exit 5) is fine if the other ran tests.
parallel=0 serial=0
python -m pytest -ra -n 2 -m "not serial" "$@" || parallel=$?
python -m pytest -ra -m serial "$@" || serial=$?
for status in "$parallel" "$serial"; do
  [ "$status" = 0 ] || [ "$status" = 5 ] || exit "$status"
done
[ "$parallel" = 5 ] && [ "$serial" = 5 ] && exit 5
exit 0
