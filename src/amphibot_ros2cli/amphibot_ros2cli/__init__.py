"""A ros2cli-compatible `ros2` command for machines where ros2cli is not installed.

One module per command (run, pkg, interface, topic, node, param, service, action, bag),
dispatched by `cli.py`; bag and topic hold their argument tables there and their verbs in
modules of their own (`bag_*.py`, `topic_*.py`). The graph verbs share `graph.py` (the
command's own node and the wait for discovery to settle), the message verbs share
`message_yaml.py`.
"""


class CliError(Exception):
    """A user-facing failure: `ros2` prints the message on stderr and exits with status 1."""


DEFAULT_SPIN_TIME_S = 5.0
"""Longest wait for DDS discovery, in seconds (the graph verbs' --spin-time)."""

QUIET_S = 0.5
"""A listing is complete once the graph has not changed for this long, in seconds."""

DISCOVERY_HELP = (
    "Without a ros2 daemon every call discovers the graph anew, which takes 0.5-3 s here. "
    "The command does not sleep a fixed time: it polls the graph until what it asks for "
    f"appears or, for listings, until the graph has been unchanged for {QUIET_S:g} s after the "
    f"first remote node showed up; at most --spin-time seconds (default {DEFAULT_SPIN_TIME_S:g}). "
    "Discovery follows ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE (the workspace sets LOCALHOST)."
)
