"""The `ros2` entry point: one argparse command per module, imported only when it is used.

`ros2 --help` and `ros2 run` stay fast because rclpy is imported only by the graph
commands (topic, node, param, service, action).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import textwrap

from amphibot_ros2cli import DISCOVERY_HELP, CliError

COMMANDS: dict[str, str] = {
    "action": "Various action related sub-commands",
    "bag": "Various rosbag related sub-commands",
    "interface": "Show information about ROS interfaces",
    "node": "Various node related sub-commands",
    "param": "Various param related sub-commands",
    "pkg": "Various package related sub-commands",
    "run": "Run a package specific executable",
    "service": "Various service related sub-commands",
    "topic": "Various topic related sub-commands",
}

DESCRIPTION = "\n\n".join(
    textwrap.fill(paragraph, width=79)
    for paragraph in (
        "ros2 is an extensible command-line tool for ROS 2.",
        "This is amphibot_ros2cli, the AmphiBot workspace's ros2cli-compatible subset, installed where "
        "ros2cli is not: the same syntax and output formats, for the commands and verbs listed by -h.",
        DISCOVERY_HELP,
    )
)


def build_parser(command: str | None) -> argparse.ArgumentParser:
    """The full parser; only `command`'s module is imported to add its verbs and options."""
    parser = argparse.ArgumentParser(
        prog="ros2",
        description=DESCRIPTION,
        epilog="Call `ros2 <command> -h` for more detailed usage.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    commands = parser.add_subparsers(title="Commands", dest="command", metavar="<command>")
    for name, summary in COMMANDS.items():
        sub = commands.add_parser(name, help=summary, description=summary)
        if name == command:
            importlib.import_module(f"amphibot_ros2cli.{name}").add_arguments(sub)
    return parser


def _dispatch(argv: list[str]) -> int:
    command = argv[0] if argv and argv[0] in COMMANDS else None
    parser = build_parser(command)
    args = parser.parse_args(argv)
    if not hasattr(args, "main"):
        parser.print_help()
        return 0
    return args.main(args) or 0


def main(argv: list[str] | None = None) -> int:
    """Parse the command line and run the verb; CliError -> message on stderr, exit status 1."""
    # ros2cli line-buffers stdout so that `ros2 topic echo ... | grep` shows messages at once.
    sys.stdout.reconfigure(line_buffering=True)
    try:
        return _dispatch(sys.argv[1:] if argv is None else argv)
    except CliError as e:
        print(e, file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        # The reader went away (`ros2 topic echo ... | head`): stop quietly, as after SIGPIPE.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())
