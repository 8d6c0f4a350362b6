"""The command's own node and the wait for DDS discovery to settle, shared by the graph verbs.

There is no ros2 daemon here, so every call starts a fresh DDS participant that knows
nothing about the graph; discovery then takes 0.5-3 s on this machine. Instead of a
fixed sleep, `settle()` polls the local graph cache (no spinning needed: the RMW
fills it from its own discovery threads) and returns as soon as the requested entity
is there, or, for listings, once the graph has stopped changing for QUIET_S after
the first remote node appeared, and at the latest after --spin-time seconds.
Hidden nodes (other ros2 calls) do not count, so a busy shell can neither keep a
listing from settling nor end it before the real nodes are known."""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, NamedTuple

import rclpy
from rclpy.client import Client
from rclpy.node import Node, NodeNameNonExistentError
from rclpy.parameter import Parameter

from amphibot_ros2cli import DEFAULT_SPIN_TIME_S, DISCOVERY_HELP, QUIET_S, CliError

NODE_NAME_PREFIX = "_ros2cli"
UNKNOWN_NODE_NAME = "_NODE_NAME_UNKNOWN_"
"""The RMW's node name for an endpoint whose participant has not yet told its nodes."""
POLL_S = 0.05
DEFAULT_SERVICE_TIMEOUT_S = 5.0


def graph_verbs(parser: argparse.ArgumentParser) -> Callable[[str, str], argparse.ArgumentParser]:
    """Sub-commands of ``parser`` that talk to the graph: ``verb(name, summary)`` adds one with the common options."""
    verbs = parser.add_subparsers(title="Commands", metavar="<verb>", required=True)

    def verb(name: str, summary: str) -> argparse.ArgumentParser:
        p = verbs.add_parser(name, help=summary, description=summary)
        add_node_arguments(p)
        return p

    return verb


def add_node_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options every graph verb takes (ros2cli's node-strategy options) and the discovery note."""
    parser.epilog = DISCOVERY_HELP
    parser.add_argument(
        "--spin-time",
        type=float,
        default=DEFAULT_SPIN_TIME_S,
        metavar="S",
        help=f"Longest wait for discovery, in seconds (default {DEFAULT_SPIN_TIME_S:g})",
    )
    parser.add_argument("--use-sim-time", action="store_true", help="Use the /clock topic as time source")
    parser.add_argument(
        "--no-daemon", action="store_true", help="Accepted for ros2cli compatibility; there is never a daemon here"
    )


@contextmanager
def cli_node(args: argparse.Namespace, node_name: str | None = None) -> Iterator[Node]:
    """Initialise rclpy and yield the command's node (hidden name, no parameter services, no rosout).

    rclpy's SIGINT/SIGTERM handlers shut the context down; whatever that makes fail
    surfaces as KeyboardInterrupt.
    """
    # --disable-external-lib-logs: a CLI call should not leave a log file behind.
    rclpy.init(args=["--ros-args", "--disable-external-lib-logs"])
    node = None
    try:
        node = rclpy.create_node(
            node_name or f"{NODE_NAME_PREFIX}_{os.getpid()}",
            use_global_arguments=False,
            enable_rosout=False,
            start_parameter_services=False,
            parameter_overrides=[Parameter("use_sim_time", value=bool(getattr(args, "use_sim_time", False)))],
            automatically_declare_parameters_from_overrides=True,
        )
        yield node
    except Exception:
        if rclpy.ok():
            raise
        raise KeyboardInterrupt from None
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


class TopicState(NamedTuple):
    """One topic as the graph cache knows it (counts include hidden nodes' endpoints)."""

    name: str
    types: tuple[str, ...]
    publishers: int
    subscriptions: int
    anonymous: int
    """Endpoints whose node is not known yet (the DDS participant is, its node list not)."""


NamesAndTypes = frozenset[tuple[str, tuple[str, ...]]]


class GraphSnapshot(NamedTuple):
    """What the node's graph cache knows at one instant."""

    nodes: frozenset[str]
    """Fully qualified names of the other nodes, hidden ones included (the command's own left out)."""
    topics: frozenset[TopicState]
    services: NamesAndTypes
    visible: frozenset[tuple[str, NamesAndTypes, NamesAndTypes, NamesAndTypes, NamesAndTypes]]
    """Per non-hidden node: its name, publishers, subscriptions, service servers and clients.

    Discovery is still going on while this changes. Hidden nodes (other ros2 calls,
    coming and going all the time) are left out, so that a busy shell cannot keep a
    listing from settling, nor make it stop before the real nodes are known.
    """
    duplicates: tuple[str, ...] = ()
    """A name once for each further node that has it (two graphs in one domain): with :attr:`nodes`,
    every node; sorted."""

    @property
    def settled_view(self) -> tuple:
        """What a listing shows, hidden nodes left out: the non-hidden nodes with their endpoints,
        and how many nodes share each name. Discovery goes on while it changes: the quiet window
        of :func:`settle` watches it."""
        return self.visible, self.duplicates

    @property
    def complete(self) -> bool:
        """False while some endpoints cannot be told apart by node yet."""
        return not any(t.anonymous for t in self.topics)

    def topic_types(self, include_hidden: bool = True) -> list[tuple[str, list[str]]]:
        """Sorted (name, types) of the topics, hidden ones only if asked for."""
        return sorted((t.name, list(t.types)) for t in self.topics if include_hidden or not is_hidden(t.name))

    def service_types(self, include_hidden: bool = True) -> list[tuple[str, list[str]]]:
        """Sorted (name, types) of the services, hidden ones only if asked for."""
        return sorted((n, list(t)) for n, t in self.services if include_hidden or not is_hidden(n))

    def topic(self, name: str) -> TopicState | None:
        """One topic's state, None if it is unknown."""
        return next((t for t in self.topics if t.name == name), None)

    def types_of_topic(self, name: str) -> list[str]:
        """The types of one topic, empty if it is unknown."""
        state = self.topic(name)
        return list(state.types) if state else []

    def publisher_count(self, name: str) -> int:
        """Publishers on one topic, hidden nodes' included (0 if unknown)."""
        state = self.topic(name)
        return state.publishers if state else 0


def _names_and_types(entries: list[tuple[str, list[str]]]) -> NamesAndTypes:
    return frozenset((name, tuple(types)) for name, types in entries)


def _visible_nodes(node: Node, nodes: frozenset[str]) -> frozenset:
    visible = []
    for full_name in nodes:
        if is_hidden(full_name):
            continue
        namespace, name = split_node_name(full_name)
        try:
            visible.append(
                (
                    full_name,
                    _names_and_types(node.get_publisher_names_and_types_by_node(name, namespace)),
                    _names_and_types(node.get_subscriber_names_and_types_by_node(name, namespace)),
                    _names_and_types(node.get_service_names_and_types_by_node(name, namespace)),
                    _names_and_types(node.get_client_names_and_types_by_node(name, namespace)),
                )
            )
        except NodeNameNonExistentError:
            continue  # it left between the two queries
    return frozenset(visible)


def _topic_state(node: Node, name: str, types: list[str]) -> TopicState:
    publishers = node.get_publishers_info_by_topic(name)
    subscriptions = node.get_subscriptions_info_by_topic(name)
    anonymous = sum(e.node_name == UNKNOWN_NODE_NAME for e in (*publishers, *subscriptions))
    return TopicState(name, tuple(types), len(publishers), len(subscriptions), anonymous)


def snapshot(node: Node) -> GraphSnapshot:
    """Read the node's current view of the graph."""
    own = node.get_fully_qualified_name()
    names = [name for name in (full_node_name(ns, n) for n, ns in node.get_node_names_and_namespaces()) if name != own]
    nodes = frozenset(names)
    duplicates = tuple(sorted(n for n in nodes for _ in range(names.count(n) - 1)))
    topics = frozenset(_topic_state(node, name, types) for name, types in node.get_topic_names_and_types())
    services = _names_and_types(node.get_service_names_and_types())
    return GraphSnapshot(nodes, topics, services, _visible_nodes(node, nodes), duplicates)


def settle(
    node: Node,
    args: argparse.Namespace,
    until: Callable[[GraphSnapshot], bool] | None = None,
    quiet_s: float = QUIET_S,
    by_node: bool = True,
) -> GraphSnapshot:
    """Wait for discovery and return the last snapshot.

    Returns once `until(snapshot)` holds (or, without `until`, once a non-hidden node is
    known), every endpoint is known by node (unless `by_node` is False: a subscriber
    needs only the topic's type and QoS), and what a listing shows (the non-hidden nodes,
    their endpoints and how many nodes share each name: :attr:`GraphSnapshot.settled_view`)
    has not changed for `quiet_s` seconds; at the latest after `args.spin_time` seconds,
    whatever the graph looks like then. A second graph in the domain, whose nodes have the
    first one's names and endpoints, so keeps the wait going while it is being discovered
    (by name alone it changed nothing, and a listing stopped on a part of it).
    """
    start = time.monotonic()
    last = snapshot(node).settled_view
    changed_at = start
    while True:
        now = time.monotonic()
        current = snapshot(node)
        view = current.settled_view
        if view != last:
            last, changed_at = view, now
        ready = (current.complete or not by_node) and (until(current) if until is not None else bool(current.visible))
        if (ready and now - changed_at >= quiet_s) or now - start >= args.spin_time:
            return current
        time.sleep(POLL_S)


def is_hidden(name: str) -> bool:
    """ROS 2's rule: a topic, service or node name is hidden if any of its tokens starts with '_'."""
    return any(token.startswith("_") for token in name.split("/"))


def full_node_name(namespace: str, name: str) -> str:
    """'/ns' + 'name' -> '/ns/name'; '/' + 'name' -> '/name'."""
    return f"{namespace.rstrip('/')}/{name}"


def absolute_node_name(name: str) -> str:
    """A node name as the user typed it, made absolute ('talker' -> '/talker')."""
    return name if name.startswith("/") else f"/{name}"


def split_node_name(full_name: str) -> tuple[str, str]:
    """'/ns/name' -> ('/ns', 'name'); '/name' -> ('/', 'name')."""
    namespace, _, name = full_name.rpartition("/")
    return namespace or "/", name


def require_node(node: Node, args: argparse.Namespace, node_name: str, not_found: str = "Node not found") -> str:
    """Wait until the node `node_name` is discovered and return its absolute name.

    :raises CliError: with the message `not_found` (ros2param's wording by default) if the
        node does not appear within --spin-time.
    """
    full_name = absolute_node_name(node_name)
    if full_name not in settle(node, args, until=lambda g: full_name in g.nodes).nodes:
        raise CliError(not_found)
    return full_name


IDEMPOTENT_FIRST_RESEND_S = 0.25
IDEMPOTENT_RESEND_S = 2.0
"""An idempotent request (the parameter services) goes out again after IDEMPOTENT_FIRST_RESEND_S
without an answer, then after twice as long each time, at most IDEMPOTENT_RESEND_S apart."""


def call_service(node: Node, client: Client, request: Any, timeout_s: float, idempotent: bool = False) -> Any:
    """Call a service and return the response, spinning `node` while waiting.

    DDS may drop the answer to a request sent before the server's side of discovery matched this
    client (the server answers a reader it does not know yet). An ``idempotent`` request is
    therefore sent again, 0.25 s after the first and then backing off to every ``IDEMPOTENT_RESEND_S``,
    until an answer comes (the first answer wins; later ones are ignored); any other goes out once.

    :raises CliError: if no server appears or no response comes within timeout_s seconds each.
    """
    if not client.wait_for_service(timeout_sec=timeout_s):
        raise CliError(f"Service '{client.srv_name}' not available after {timeout_s:g} s")
    deadline = time.monotonic() + timeout_s
    futures = [client.call_async(request)]
    resend_s = IDEMPOTENT_FIRST_RESEND_S if idempotent else timeout_s
    while not any(f.done() for f in futures) and time.monotonic() < deadline:
        resend_at = min(deadline, time.monotonic() + resend_s)
        while not any(f.done() for f in futures) and time.monotonic() < resend_at:
            rclpy.spin_once(node, timeout_sec=POLL_S)
        if idempotent and not any(f.done() for f in futures) and time.monotonic() < deadline:
            futures.append(client.call_async(request))
            resend_s = min(2.0 * resend_s, IDEMPOTENT_RESEND_S)
    future = next((f for f in futures if f.done()), futures[-1])
    if not future.done():
        raise CliError(f"No response from service '{client.srv_name}' within {timeout_s:g} s")
    if future.exception() is not None:
        raise CliError(f"Exception while calling service: {future.exception()!r}")
    return future.result()
