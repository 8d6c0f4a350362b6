"""`ros2 param`: list, get, set through the nodes' standard rcl_interfaces parameter services."""

from __future__ import annotations

import argparse
import sys

from rcl_interfaces.msg import Parameter, ParameterType
from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, SetParameters
from rclpy.node import Node
from rclpy.parameter import get_parameter_value

from amphibot_ros2cli import CliError
from amphibot_ros2cli.graph import (
    DEFAULT_SERVICE_TIMEOUT_S,
    call_service,
    cli_node,
    graph_verbs,
    is_hidden,
    require_node,
    settle,
)

# Per ParameterType: (field of ParameterValue, label of `param get`, name shown by `param list --param-type`), as ros2param.
_TYPES = {
    ParameterType.PARAMETER_BOOL: ("bool_value", "Boolean value is:", "boolean"),
    ParameterType.PARAMETER_INTEGER: ("integer_value", "Integer value is:", "integer"),
    ParameterType.PARAMETER_DOUBLE: ("double_value", "Double value is:", "double"),
    ParameterType.PARAMETER_STRING: ("string_value", "String value is:", "string"),
    ParameterType.PARAMETER_BYTE_ARRAY: ("byte_array_value", "Byte values are:", "byte array"),
    ParameterType.PARAMETER_BOOL_ARRAY: ("bool_array_value", "Boolean values are:", "boolean array"),
    ParameterType.PARAMETER_INTEGER_ARRAY: ("integer_array_value", "Integer values are:", "integer array"),
    ParameterType.PARAMETER_DOUBLE_ARRAY: ("double_array_value", "Double values are:", "double array"),
    ParameterType.PARAMETER_STRING_ARRAY: ("string_array_value", "String values are:", "string array"),
}


def _call(node: Node, srv_type: type, node_name: str, service: str, request: object, timeout_s: float) -> object:
    client = node.create_client(srv_type, f"{node_name}/{service}")
    try:
        return call_service(node, client, request, timeout_s, idempotent=True)  # get/set/list/describe
    finally:
        node.destroy_client(client)


def _list(args: argparse.Namespace) -> None:
    with cli_node(args) as node:
        if args.node_name:
            node_names = [require_node(node, args, args.node_name)]
        else:
            graph = settle(node, args)
            services = {name for name, _ in graph.service_types()}
            node_names = sorted(
                n
                for n in graph.nodes
                if (args.include_hidden_nodes or not is_hidden(n)) and f"{n}/list_parameters" in services
            )
        for node_name in node_names:
            request = ListParameters.Request(prefixes=args.param_prefixes)
            try:
                response = _call(node, ListParameters, node_name, "list_parameters", request, args.service_timeout)
            except CliError as e:
                print(f"Exception while calling service of node '{node_name}': {e}", file=sys.stderr)
                continue
            names = sorted(response.result.names)
            types = {}
            if args.param_type:
                described = _call(
                    node,
                    DescribeParameters,
                    node_name,
                    "describe_parameters",
                    DescribeParameters.Request(names=names),
                    args.service_timeout,
                )
                types = {d.name: _TYPES.get(d.type, ("", "", "not set"))[2] for d in described.descriptors}
            if not args.node_name:
                print(f"{node_name}:")
            for name in names:
                print(f"  {name} (type: {types[name]})" if args.param_type else f"  {name}")


def _get(args: argparse.Namespace) -> None:
    with cli_node(args) as node:
        node_name = require_node(node, args, args.node_name)
        request = GetParameters.Request(names=[args.parameter_name])
        response = _call(node, GetParameters, node_name, "get_parameters", request, args.service_timeout)
    if not response.values:
        raise CliError("Parameter not set")
    value = response.values[0]
    if value.type == ParameterType.PARAMETER_NOT_SET:
        print("Parameter not set.")
        return
    if value.type not in _TYPES:
        raise CliError(f"Unknown parameter type '{value.type}'")
    field, label, _ = _TYPES[value.type]
    print(getattr(value, field) if args.hide_type else f"{label} {getattr(value, field)}")


def _set(args: argparse.Namespace) -> None:
    parameter = Parameter(name=args.parameter_name, value=get_parameter_value(string_value=args.value))
    with cli_node(args) as node:
        node_name = require_node(node, args, args.node_name)
        request = SetParameters.Request(parameters=[parameter])
        response = _call(node, SetParameters, node_name, "set_parameters", request, args.service_timeout)
    result = response.results[0]
    reason = f": {result.reason}" if result.reason else ""
    if not result.successful:
        raise CliError(f"Setting parameter failed{reason}")
    print(f"Set parameter successful{reason}")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the param verbs."""
    graph_verb = graph_verbs(parser)

    def verb(name: str, summary: str) -> argparse.ArgumentParser:
        p = graph_verb(name, summary)
        p.add_argument("--include-hidden-nodes", action="store_true", help="Consider hidden nodes as well")
        p.add_argument(
            "--service-timeout",
            type=float,
            default=DEFAULT_SERVICE_TIMEOUT_S,
            metavar="S",
            help=f"Longest wait for the parameter service and its response, in seconds (default {DEFAULT_SERVICE_TIMEOUT_S:g})",
        )
        return p

    p = verb("list", "Output a list of available parameters")
    p.add_argument("node_name", nargs="?", help="Name of the ROS node")
    p.add_argument("--param-prefixes", nargs="+", default=[], help="Only list parameters with the provided prefixes")
    p.add_argument("--param-type", action="store_true", help="Print parameter types with parameter names")
    p.set_defaults(main=_list)
    p = verb("get", "Get parameter")
    p.add_argument("node_name", help="Name of the ROS node")
    p.add_argument("parameter_name", help="Name of the parameter")
    p.add_argument("--hide-type", action="store_true", help="Hide the type information")
    p.set_defaults(main=_get)
    p = verb("set", "Set parameter")
    p.add_argument("node_name", help="Name of the ROS node")
    p.add_argument("parameter_name", help="Name of the parameter")
    p.add_argument("value", help="Value of the parameter (YAML: 40.0 is a double, 40 an integer, true a boolean)")
    p.set_defaults(main=_set)
