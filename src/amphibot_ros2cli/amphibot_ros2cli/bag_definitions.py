"""What a bag stores about a message type: its definition text and its RIHS01 type hash.

The definition is assembled from the installed `.msg` files (else `.idl`) the way
rosbag2's LocalMessageDefinitionSource does, so that other tools (rosbag2 itself,
rosbags, MCAP viewers) can decode the bag without this workspace; the hash is the one
in the type's installed type description.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

DELIMITER = "=" * 80 + "\n"
MAX_DEFINITION_DEPTH = 50
PRIMITIVE_TYPES = frozenset(
    ("bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32", "uint32",
     "int64", "uint64", "string")
)
# rosbag2_cpp/message_definitions/local_message_definition_source.cpp, as Python regexes.
PACKAGE_TYPENAME_RE = re.compile(r"^([a-zA-Z0-9_]+)/(?:msg/|srv/)?([a-zA-Z0-9_]+)$")
MSG_FIELD_TYPE_RE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
IDL_FIELD_TYPE_RE = re.compile(r"(?:^|\n)#include\s+(?:\"|<)([a-zA-Z0-9_/]+)\.idl(?:\"|>)")


class DefinitionNotFound(Exception):
    """No installed definition file for a type."""


def _definition_file(type_name: str, suffix: str) -> tuple[str, str]:
    """(text, package) of the installed .msg/.idl of 'pkg/Name' or 'pkg/msg/Name'."""
    match = PACKAGE_TYPENAME_RE.match(type_name)
    if match is None:
        raise ValueError(type_name)
    package, name = match.groups()
    try:
        share = Path(get_package_share_directory(package))
    except PackageNotFoundError:
        raise DefinitionNotFound(type_name) from None
    path = share / "msg" / f"{name}{suffix}"
    if not path.is_file():
        raise DefinitionNotFound(type_name)
    return path.read_text(), package


def _dependencies(text: str, package: str, idl: bool) -> list[str]:
    if idl:
        found = {m.group(1) for m in IDL_FIELD_TYPE_RE.finditer(text)}
    else:
        found = {
            t if "/" in t else f"{package}/{t}"
            for t in (m.group(1) for m in MSG_FIELD_TYPE_RE.finditer(text))
            if t not in PRIMITIVE_TYPES
        }
    return sorted(found)  # rosbag2 keeps them in a std::set


def message_definition(type_name: str) -> tuple[str, str]:
    """(encoding, text) of a message type as rosbag2 stores it in a bag.

    The .msg text of the type, then that of every type it uses (depth first, each once,
    dependencies of a file in sorted order) behind a line of 80 '=' and 'MSG: pkg/Name';
    where a .msg is missing, the same from the .idl files ('ros2idl'); ('unknown', '')
    when neither is installed or the name is not 'pkg/msg/Name'.
    """

    def assemble(suffix: str) -> str:
        seen: set[str] = set()
        kind = "IDL" if suffix == ".idl" else "MSG"

        def append(name: str, depth: int) -> str:
            if depth <= 0:
                raise ValueError(f"Reached max recursion depth resolving definition of {type_name}")
            text, package = _definition_file(name, suffix)
            for dep in _dependencies(text, package, idl=suffix == ".idl"):
                if dep not in seen:
                    seen.add(dep)
                    text += "\n" + DELIMITER + f"{kind}: {dep}\n" + append(dep, depth - 1)
            return text

        head = DELIMITER + f"IDL: {type_name}\n" if suffix == ".idl" else ""
        return head + append(type_name, MAX_DEFINITION_DEPTH)

    try:
        try:
            return "ros2msg", assemble(".msg")
        except DefinitionNotFound:
            return "ros2idl", assemble(".idl")
    except (DefinitionNotFound, ValueError):
        return "unknown", ""


def installed_type_hash(type_name: str) -> str | None:
    """The RIHS01 hash of an installed interface type from its type description (share/<pkg>/<kind>/<Name>.json).

    Types generated from a service or action ('pkg/action/Name_Feedback') are looked up in
    the interface's own file.
    """
    parts = type_name.split("/")
    if len(parts) != 3:
        return None
    package, kind, name = parts
    try:
        folder = Path(get_package_share_directory(package)) / kind
    except PackageNotFoundError:
        return None
    for stem in dict.fromkeys((name, name.split("_")[0])):
        path = folder / f"{stem}.json"
        if path.is_file():
            for entry in json.loads(path.read_text()).get("type_hashes", []):
                if entry.get("type_name") == type_name:
                    return entry.get("hash_string")
    return None
