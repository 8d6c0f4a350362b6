"""nao is ROS-free: no module imports rclpy or a message package, or a project package besides lab_core."""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "nao"
MODULES = sorted(f"nao.{p.stem}" for p in PACKAGE.glob("*.py") if p.stem != "__init__")
OTHER_PROJECT_PACKAGES = {"cpg_node", "sim_bridge", "optimizer_node", "tracker_node", "viewer_node", "amphibot",
                          "amphibot_ros2cli", "amphibot_msgs"}


def _is_ros(name: str) -> bool:
    top = name.split(".")[0]
    return top in {"rclpy", "rosidl_runtime_py", "rcl_interfaces", "builtin_interfaces"} or top.endswith(("_msgs", "_srvs"))


def test_the_expected_modules_exist() -> None:
    assert {"nao.motor", "nao.model", "nao.gait", "nao.sim", "nao.experiment"} <= set(MODULES)


def test_importing_every_module_loads_no_ros() -> None:
    code = (
        "import importlib, json, sys\n"
        f"for m in {MODULES!r}: importlib.import_module(m)\n"
        "print(json.dumps(sorted(sys.modules)))\n"
    )
    path = os.pathsep.join(filter(None, (str(PACKAGE.parent), os.environ.get("PYTHONPATH", ""))))
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, env={**os.environ, "PYTHONPATH": path}
    )
    assert result.returncode == 0, result.stderr
    loaded = json.loads(result.stdout.splitlines()[-1])
    assert set(MODULES) <= set(loaded)
    assert not [m for m in loaded if _is_ros(m)]
    assert not [m for m in loaded if m.split(".")[0] in OTHER_PROJECT_PACKAGES]


def test_static_imports_are_stdlib_numpy_mujoco_lab_core_robot_or_nao() -> None:
    allowed = {"numpy", "mujoco", "nao", "lab_core.robot", "__future__"}
    for path in sorted(PACKAGE.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            for name in names:
                top = name.split(".")[0]
                if top in sys.stdlib_module_names:
                    continue
                ok = top in allowed or name in allowed or (top == "lab_core" and name == "lab_core.robot")
                assert ok and not _is_ros(name), f"{path.name} imports {name}"
