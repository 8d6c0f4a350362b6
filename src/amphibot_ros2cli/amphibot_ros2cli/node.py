"""`ros2 node`: list and info, with ros2node's output."""

from __future__ import annotations

import argparse
import sys

from rclpy.action import get_action_client_names_and_types_by_node, get_action_server_names_and_types_by_node

from amphibot_ros2cli.graph import add_node_arguments, cli_node, is_hidden, require_node, settle, split_node_name

DUPLICATE_WARNING = ("WARNING: Be aware that there are nodes in the graph that share an exact name, which can have "
                     "unintended side effects.")
"""ros2node's words for two nodes of one name (two graphs in one domain)."""


def _list(args: argparse.Namespace) -> None:
    with cli_node(args) as node:
        graph = settle(node, args)
    # as ros2node lists them: every node, one line each, duplicates included
    names = sorted([n for n in graph.nodes if args.all or not is_hidden(n)]
                   + [n for n in graph.duplicates if args.all or not is_hidden(n)])
    if args.count_nodes:
        print(len(names))
    elif names:
        print(*names, sep="\n")
    if graph.duplicates:
        print(DUPLICATE_WARNING, file=sys.stderr)


def _print_names_and_types(entries: list[tuple[str, list[str]]], include_hidden: bool) -> None:
    # print(*[]) prints one empty line: ros2node shows an empty section that way.
    print(
        *[
            f"    {name}: {', '.join(types)}"
            for name, types in sorted(entries)
            if include_hidden or not is_hidden(name)
        ],
        sep="\n",
    )


def _info(args: argparse.Namespace) -> None:
    with cli_node(args) as node:
        full_name = require_node(node, args, args.node_name, not_found=f"Unable to find node '{args.node_name}'")
        namespace, name = split_node_name(full_name)
        same_name = [n for n, ns in node.get_node_names_and_namespaces() if (n, ns) == (name, namespace)]
        if len(same_name) > 1:
            print(
                f'WARNING: There are {len(same_name)} nodes in the graph with the exact name "{full_name}". '
                "You are seeing information about only one of them.",
                file=sys.stderr,
            )
        sections = (
            ("Subscribers", node.get_subscriber_names_and_types_by_node(name, namespace)),
            ("Publishers", node.get_publisher_names_and_types_by_node(name, namespace)),
            ("Service Servers", node.get_service_names_and_types_by_node(name, namespace)),
            ("Service Clients", node.get_client_names_and_types_by_node(name, namespace)),
            ("Action Servers", get_action_server_names_and_types_by_node(node, name, namespace)),
            ("Action Clients", get_action_client_names_and_types_by_node(node, name, namespace)),
        )
        print(full_name)
        for title, entries in sections:
            print(f"  {title}:")
            _print_names_and_types(entries, args.include_hidden)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the node verbs."""
    verbs = parser.add_subparsers(title="Commands", metavar="<verb>", required=True)
    p = verbs.add_parser(
        "list", help="Output a list of available nodes", description="Output a list of available nodes"
    )
    add_node_arguments(p)
    p.add_argument("-a", "--all", action="store_true", help="Display all nodes even hidden ones")
    p.add_argument("-c", "--count-nodes", action="store_true", help="Only display the number of nodes discovered")
    p.set_defaults(main=_list)
    p = verbs.add_parser("info", help="Output information about a node", description="Output information about a node")
    add_node_arguments(p)
    p.add_argument("node_name", help="Fully qualified node name to request information with Node Interfaces")
    p.add_argument("--include-hidden", action="store_true", help="Display hidden topics, services, and actions as well")
    p.set_defaults(main=_info)
