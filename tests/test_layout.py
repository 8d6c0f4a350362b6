"""Layout of the workspace: which package may import what, and that package.xml says so.

One table (PACKAGES) names every package in src/ and the modules of it that may talk to
ROS; every other module of the package is core. The checks:

a. no core module imports ROS (rclpy, rosidl_runtime_py, rcl_interfaces, builtin_interfaces,
   rosgraph_msgs, any *_msgs / *_srvs package, or another package's ROS-side module such as
   lab_core.ros), by a static scan that also sees imports inside functions and try blocks;
b. importing all core modules of a package in a fresh interpreter loads no ROS module;
c. no node package imports another node package (in any file: node.py and tests included)
   or declares one in package.xml, and lab_core imports no other package of src/;
d. every package.xml declares what its modules import: ROS and project packages by their
   own name, third-party Python modules by their rosdep key (THIRD_PARTY);
e. studies are a room of their own: no node package holds a study module (STUDY_MODULES,
   each of which amphibot.studies holds), so that a node package keeps what runs on its device;
and every package.xml is valid format 3 and named after its folder.

Modules are named relative to their package, subpackages dotted (``studies.reproduce``).
"""

from __future__ import annotations

import ast
import json
import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SRC = REPO / "src"
MSGS = REPO / "msgs"


@dataclass(frozen=True)
class Package:
    ros_side: tuple[str, ...]  # modules of <pkg>/<pkg>/ (dotted below it) that may import ROS; all others are core
    core: tuple[str, ...]  # core modules that must exist (so that no check passes on an empty scan)
    node: bool = False  # a node package: imports no other node package


# The one table: every package in src/, its ROS-side modules and a sample of its core.
PACKAGES: dict[str, Package] = {
    "lab_core": Package(ros_side=("ros",), core=("robot", "robots", "gait", "worlds")),
    "cpg_node": Package(ros_side=("node", "hr18_node", "nao_node"), core=("model", "fixed_point", "mcu", "oscillators"), node=True),
    "sim_bridge": Package(ros_side=("node", "board_bridge", "hr18_node", "nao_node"), core=("robot", "friction", "sim"), node=True),
    "tracker_node": Package(
        ros_side=("node",), core=("homography", "spot", "camera", "head", "tcp_server", "frame_clock"), node=True
    ),
    "optimizer_node": Package(
        ros_side=("node", "operator_node"),
        core=("ask_tell", "driver", "grid", "powell", "cmaes", "dace", "surrogate", "protocols", "space", "store", "validate"),
        node=True,
    ),
    "viewer_node": Package(ros_side=("node",), core=("scene", "foxglove_link"), node=True),
    "nao": Package(ros_side=(), core=("motor", "model", "gait", "sim", "controller", "oscillators", "cpg", "experiment")),
    "hr18": Package(ros_side=(), core=("params", "kinematics", "walking", "model", "sim", "controller", "experiment")),
    # The entry script: the graph benchmark and the DDS optimize client are its ROS side.
    "amphibot": Package(
        ros_side=("graph.bench", "graph.dds_probe", "graph.domain", "drive", "optimize"),
        core=("argtypes", "children", "cli", "graph.launch", "graph.record", "inprocess", "report", "media.video",
              "studies.fitting", "studies.reproduce", "studies.sweep"),
    ),
    # The ros2 CLI: its DDS verbs are ROS-side; the fast path (argument parsing, run, pkg,
    # interface show, message YAML, bag's verb table and `bag info`) must not load rclpy.
    "amphibot_ros2cli": Package(
        ros_side=(
            "action", "bag_play", "bag_qos", "bag_record", "bag_signals", "graph", "node", "param", "service",
            "topic", "topic_echo", "topic_graph", "topic_hz", "topic_pub", "topic_qos",
        ),
        core=(
            "bag", "bag_definitions", "bag_files", "bag_info", "cli", "interface", "message_yaml", "pkg", "run",
            "values",
        ),
    ),
}
NODE_PACKAGES = sorted(name for name, pkg in PACKAGES.items() if pkg.node)

# Top-level names that are ROS for checks a and b (besides every *_msgs / *_srvs package).
ROS_MODULES = {"rclpy", "rosidl_runtime_py", "rcl_interfaces", "builtin_interfaces", "rosgraph_msgs"}
# Further ROS packages the modules may use (outside the core rule), declared by their own name.
ROS_PACKAGES = ROS_MODULES | {"ament_index_python", "rosidl_parser"}
# Third-party Python modules -> rosdep key ("python3-<name>-pip" where rosdep has no system key).
THIRD_PARTY = {
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "yaml": "python3-yaml",
    "matplotlib": "python3-matplotlib",
    "pytest": "python3-pytest",
    "mujoco": "python3-mujoco-pip",
    "cma": "python3-cma-pip",
    "pdfo": "python3-pdfo-pip",
    "smt": "python3-smt-pip",
    "dask": "python3-dask-pip",
    "foxglove": "python3-foxglove-sdk-pip",
    "imageio_ffmpeg": "python3-imageio-ffmpeg-pip",
    "rich": "python3-rich-pip",
    "rosbags": "python3-rosbags-pip",
    "yourdfpy": "python3-yourdfpy-pip",
}
RUNTIME_TAGS = ("depend", "exec_depend")
TEST_TAGS = (*RUNTIME_TAGS, "test_depend")


def is_ros(module: str) -> bool:
    top = module.split(".")[0]
    return top in ROS_MODULES or top.endswith(("_msgs", "_srvs"))


def package_name(xml_path: Path) -> str:
    return ET.parse(xml_path).getroot().findtext("name", "").strip()


MSGS_PACKAGE = package_name(MSGS / "package.xml")  # amphibot_msgs
PROJECT_PACKAGES = set(PACKAGES) | {MSGS_PACKAGE}


def relative_module(package: str, path: Path) -> str:
    """The module's name below its package: ``node``, ``studies.reproduce``, ``studies`` (an __init__), ``""``."""
    parts = path.relative_to(SRC / package / package).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def module_name(package: str, path: Path) -> str:
    return ".".join(filter(None, (package, relative_module(package, path))))


def file_package(package: str, path: Path) -> str:
    """The package a relative import in ``path`` starts from: its folder as a dotted name (a test: ``package``)."""
    base = SRC / package / package
    if base not in path.parents:
        return package
    return ".".join((package, *path.parent.relative_to(base).parts))


def package_modules(package: str) -> list[Path]:
    return sorted(p for p in (SRC / package / package).rglob("*.py") if "__pycache__" not in p.parts)


def core_modules(package: str) -> list[Path]:
    return [p for p in package_modules(package) if relative_module(package, p) not in PACKAGES[package].ros_side]


def package_tests(package: str) -> list[Path]:
    return sorted((SRC / package / "test").rglob("*.py"))


def all_files(package: str) -> list[Path]:
    return sorted(p for p in (SRC / package).rglob("*.py") if "__pycache__" not in p.parts)


def imports(path: Path, package: str | None = None) -> list[tuple[int, str]]:
    """(line, absolute module name) of every import in the file, wherever it stands.

    Relative imports resolve against `package` (the dotted package the file is in); a call
    importlib.import_module("x") / __import__("x") with a literal name counts too.
    """
    found: list[tuple[int, str]] = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level == 0:
                base = node.module or ""
            elif node.level == 1 and package:
                base = ".".join(filter(None, (package, node.module)))
            else:
                continue
            found.append((node.lineno, base))
            found += [(node.lineno, f"{base}.{alias.name}") for alias in node.names if alias.name != "*"]
        elif isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant):
            func = node.func
            name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)
            literal = node.args[0].value
            if name in ("import_module", "__import__") and isinstance(literal, str):
                found.append((node.lineno, literal))
    return found


def tops(path: Path, package: str | None = None) -> list[tuple[int, str]]:
    """(line, top-level name) of the file's imports, without the standard library."""
    found = dict.fromkeys((line, name.split(".")[0]) for line, name in imports(path, package))
    return [(line, top) for line, top in found if top not in sys.stdlib_module_names]


def rel(path: Path) -> str:
    return str(path.relative_to(REPO))


def forbidden_packages(package: str) -> set[str]:
    """The packages of src/ that `package` must not import (check c)."""
    if package == "lab_core":
        return set(PACKAGES) - {package}
    if PACKAGES[package].node:
        return set(NODE_PACKAGES) - {package}
    return set()


def declared(package_xml: Path, tags: tuple[str, ...]) -> set[str]:
    root = ET.parse(package_xml).getroot()
    return {(el.text or "").strip() for tag in tags for el in root.findall(tag)}


# --- the table itself ------------------------------------------------------------------


def test_table_lists_every_package_in_src() -> None:
    on_disk = {p.parent.name for p in SRC.glob("*/package.xml")}
    assert not on_disk - set(PACKAGES), f"packages in src/ missing from PACKAGES: {sorted(on_disk - set(PACKAGES))}"
    assert not set(PACKAGES) - on_disk, f"PACKAGES lists packages not in src/: {sorted(set(PACKAGES) - on_disk)}"


@pytest.mark.parametrize("package", sorted(PACKAGES))
def test_table_names_existing_modules(package: str) -> None:
    names = {relative_module(package, p) for p in package_modules(package)}
    listed = set(PACKAGES[package].ros_side) | set(PACKAGES[package].core)
    assert not listed - names, f"{package}: PACKAGES names modules that do not exist: {sorted(listed - names)}"


# --- a. static scan of the core --------------------------------------------------------

# Another package's ROS-side module is ROS too (lab_core.ros, cpg_node.node, ...).
ROS_SIDE_MODULES = {f"{name}.{m}" for name, pkg in PACKAGES.items() for m in pkg.ros_side}


@pytest.mark.parametrize("package", sorted(PACKAGES))
def test_core_sources_import_no_ros(package: str) -> None:
    bad: dict[str, str] = {}  # "file:line" -> the first ROS name imported there
    for path in core_modules(package):
        for line, name in imports(path, file_package(package, path)):
            if is_ros(name) or (name in ROS_SIDE_MODULES and name.split(".")[0] != package):
                bad.setdefault(f"{rel(path)}:{line}", name)
    assert not bad, "core modules import ROS:\n" + "\n".join(f"{where} imports {name}" for where, name in bad.items())


# --- b. importing the core -------------------------------------------------------------


@pytest.mark.parametrize("package", sorted(PACKAGES))
def test_importing_the_core_loads_no_ros_module(package: str) -> None:
    modules = [module_name(package, p) for p in core_modules(package)]
    code = (
        "import importlib, json, sys\n"
        f"for m in {modules!r}: importlib.import_module(m)\n"
        "print(json.dumps(sorted(sys.modules)))\n"
    )
    # This checkout's sources first, then the workspace (install/, venv underlay) as sourced.
    path = [str(SRC / name) for name in sorted(PACKAGES)] + [os.environ.get("PYTHONPATH", "")]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, path))}
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, f"importing {modules} failed:\n{result.stderr}"
    loaded = json.loads(result.stdout.splitlines()[-1])
    assert set(modules) <= set(loaded)
    ros = [m for m in loaded if is_ros(m)]
    assert not ros, f"importing the core of {package} loads ROS modules: {ros}"


# --- c. who may import whom ------------------------------------------------------------


@pytest.mark.parametrize("package", [*NODE_PACKAGES, "lab_core"])
def test_package_imports_no_forbidden_project_package(package: str) -> None:
    forbidden = forbidden_packages(package)
    bad = [
        f"{rel(path)}:{line} imports {top}"
        for path in all_files(package)
        for line, top in tops(path, file_package(package, path))
        if top in forbidden
    ]
    what = "another node package" if package != "lab_core" else "another package of src/"
    assert not bad, f"{package} imports {what}:\n" + "\n".join(bad)


@pytest.mark.parametrize("package", [*NODE_PACKAGES, "lab_core"])
def test_package_xml_declares_no_forbidden_project_package(package: str) -> None:
    xml = SRC / package / "package.xml"
    all_tags = ("depend", "build_depend", "build_export_depend", "exec_depend", "test_depend", "doc_depend")
    bad = sorted(declared(xml, all_tags) & forbidden_packages(package))
    assert not bad, f"{rel(xml)} depends on {bad}"


# --- d. package.xml declares the imports -----------------------------------------------


def dependency_key(top: str) -> str | None:
    """The package.xml name for an imported top-level module; None if the table lacks it."""
    if top in ROS_PACKAGES or top in PROJECT_PACKAGES or is_ros(top):
        return top
    return THIRD_PARTY.get(top)


@pytest.mark.parametrize("package", sorted(PACKAGES))
def test_package_xml_declares_what_the_modules_import(package: str) -> None:
    xml = SRC / package / "package.xml"
    runtime, test = declared(xml, RUNTIME_TAGS), declared(xml, TEST_TAGS)
    # Imports that check c forbids are reported there: declaring them would only hide them.
    # ... and the package's own test helpers (its test/ folder is on pytest's path) need no declaration.
    skip = {package} | forbidden_packages(package) | {p.stem for p in (SRC / package / "test").glob("*.py")}
    problems: dict[tuple[str, str], str] = {}  # (file, import) -> the first line's complaint
    files = [(p, runtime, "exec_depend") for p in package_modules(package)]
    files += [(p, test, "test_depend") for p in package_tests(package)]
    for path, have, tag in files:
        for line, top in tops(path, file_package(package, path)):
            key = dependency_key(top)
            if top in skip or key in have or (rel(path), top) in problems:
                continue
            problems[rel(path), top] = f"{rel(path)}:{line} imports {top}: " + (
                f"{rel(xml)} lacks <{tag}>{key}</{tag}>"
                if key
                else "unknown module: add it to ROS_PACKAGES or THIRD_PARTY"
            )
    assert not problems, f"{rel(xml)} misses dependencies:\n" + "\n".join(sorted(problems.values()))


# --- e. studies in their own room ------------------------------------------------------

# What only a study uses (fits, comparisons, switch analysis) lives in amphibot.studies, which may
# import every node package; a node package that held one would need a second copy of what it
# uses from another node package (as cpg_node's GA fit once copied the genetic optimizer's operators).
# (Not "oscillators": amphibot.studies.oscillators is the study, cpg_node.oscillators the models the MCU runs.)
STUDY_MODULES = (
    "calibrate", "compare", "conditions", "findings", "fitting", "fixed_point_error", "reproduce", "reproduce_report",
    "study_folder", "sweep", "switching", "tune", "workers",
)
STUDIES = SRC / "amphibot" / "amphibot" / "studies"


def test_study_modules_are_in_the_studies() -> None:
    missing = [name for name in STUDY_MODULES if not (STUDIES / f"{name}.py").is_file()]
    assert not missing, f"STUDY_MODULES names modules that {rel(STUDIES)} lacks: {missing}"


@pytest.mark.parametrize("package", NODE_PACKAGES)
def test_no_study_module_in_a_node_package(package: str) -> None:
    bad = [rel(path) for path in package_modules(package) if path.stem in STUDY_MODULES]
    assert not bad, f"study modules in the node package {package} (they belong in {rel(STUDIES)}): {bad}"


# --- package.xml is well formed ---------------------------------------------------------


@pytest.mark.parametrize("xml", [*sorted(SRC.glob("*/package.xml")), MSGS / "package.xml"], ids=rel)
def test_package_xml_is_valid_format_3(xml: Path) -> None:
    catkin_pkg = pytest.importorskip("catkin_pkg.package")
    manifest = catkin_pkg.parse_package(xml)  # validates; raises InvalidPackage
    assert manifest.package_format == 3, f"{rel(xml)}: format {manifest.package_format}"
    expected = MSGS_PACKAGE if xml.parent == MSGS else xml.parent.name
    assert manifest.name == expected, f"{rel(xml)}: <name>{manifest.name}</name>, folder {xml.parent.name}"
    assert all(m.email for m in manifest.maintainers), f"{rel(xml)}: a maintainer without e-mail"


def _outside_lab_core() -> list[Path]:
    # dds_probe sends LockstepAck only as the payload of its round-trip timing (amphibot bench), to no gate
    return [p for p in SRC.rglob("*.py") if "lab_core" not in p.parts and "test" not in p.parts
            and p.name != "dds_probe.py"]


def test_the_lockstep_participant_and_the_radio_live_in_lab_core_only():
    """Issue 18: one participant (lab_core.lockstep.Participant) and one radio (lab_core.link): outside lab_core a
    /lockstep/ack is only ever built from a Participant's Ack, and no module decides a radio copy's fate itself."""
    for path in _outside_lab_core():
        text = path.read_text()
        for call in re.findall(r"LockstepAck\((.*?)\)", text):
            assert call.startswith("tick=ack.tick"), f"{path.relative_to(REPO)}: LockstepAck({call}) not from an Ack"
        assert not re.search(r"\.(decide|draw)\(\s*(UPLINK|DOWNLINK|rng|self\._link_rng)", text), path
        assert "blake2b" not in text, f"{path.relative_to(REPO)}: hashes of its own for the link or the reports"
