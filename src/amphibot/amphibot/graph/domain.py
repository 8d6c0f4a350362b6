"""Is a graph already running in this ROS domain? (`amphibot launch` asks before it starts one.)

Two graphs in one domain talk to each other: the second sim bridge's ticks reach the first
CPG ("the bridge waits at tick 16227, the MCU expected tick 807"), and the names clash. DDS
discovery has no central registry, so the only way to know is to look: one hidden node per
domain (this one and a few candidates for a free one, each in its own rclpy context, all at
once) reads its graph cache until the graph's node names show up or the discovery window
ends. The window is the one the project's `ros2` verbs allow a listing to settle in.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass

DOMAIN_MAX = 101
"""Linux-safe DDS domain ids are 0..101 (higher ones collide with ephemeral ports)."""
WINDOW_S = 2.5
"""How long discovery is given [s] (0.5-3 s on a loaded machine; a graph's nodes show up within 1 s here)."""
POLL_S = 0.05


@dataclass(frozen=True)
class DomainSurvey:
    """What the probe saw: the graph's nodes in ``domain``, and a domain without any node (None: none seen)."""

    domain: int
    graph_nodes: tuple[str, ...]
    free_domain: int | None


def current_domain() -> int:
    """ROS_DOMAIN_ID as the nodes read it (unset or empty: 0)."""
    text = os.environ.get("ROS_DOMAIN_ID", "").strip()
    try:
        return int(text) if text else 0
    except ValueError:
        raise ValueError(f"ROS_DOMAIN_ID = {text!r}, allowed an integer 0..{DOMAIN_MAX}") from None


def candidates(domain: int, n: int = 4) -> list[int]:
    """The next ``n`` domains after ``domain`` (wrapping within 0..DOMAIN_MAX)."""
    return [(domain + k) % (DOMAIN_MAX + 1) for k in range(1, n + 1)]


def survey(node_names: tuple[str, ...], window_s: float = WINDOW_S) -> DomainSurvey:
    """Look for any of ``node_names`` in the current domain, and for a domain with no node at all.

    A domain is free once it stayed empty for the whole window, so the survey takes ``window_s``.
    """
    import rclpy

    domain = current_domain()
    probes = []
    try:
        for d in [domain, *candidates(domain)]:
            context = rclpy.Context()
            rclpy.init(context=context, domain_id=d, args=["--ros-args", "--disable-external-lib-logs"])
            node = rclpy.create_node(f"_amphibot_domain_probe_{os.getpid()}", context=context,
                                     enable_rosout=False, start_parameter_services=False)
            probes.append((d, context, node))
        wanted = {f"/{n}" for n in node_names}
        start = time.monotonic()
        while True:
            seen = {d: {f"{ns.rstrip('/')}/{n}" for n, ns in node.get_node_names_and_namespaces()
                        if not n.startswith("_")} for d, _, node in probes}
            if time.monotonic() - start >= window_s:
                free = next((d for d, _, _ in probes[1:] if not seen[d]), None)
                return DomainSurvey(domain, tuple(sorted(seen[domain] & wanted)), free)
            time.sleep(POLL_S)
    finally:
        for _, context, node in probes:
            node.destroy_node()
            rclpy.try_shutdown(context=context)


def refusal(found: DomainSurvey) -> str | None:
    """The one line `amphibot launch` prints when a graph runs in its domain; None when it may start."""
    if not found.graph_nodes:
        return None
    free = (f"e.g. ROS_DOMAIN_ID={found.free_domain} amphibot launch ..." if found.free_domain is not None
            else "another ROS_DOMAIN_ID")
    return (f"a graph already runs in ROS_DOMAIN_ID {found.domain} ({', '.join(found.graph_nodes)}): two graphs "
            f"in one domain talk to each other; stop it, attach to it (amphibot optimize --attach, amphibot drive "
            f"--attach) or start this one in a free domain, {free}")
