import importlib.util
import os

from setuptools import Extension, find_packages, setup

package_name = "sim_bridge"

# MuJoCo's headers ship in the mujoco wheel: with them, step_rows can call libmujoco's mj_step itself.
_mujoco = importlib.util.find_spec("mujoco")
_include = os.path.join(os.path.dirname(_mujoco.origin), "include") if _mujoco and _mujoco.origin else ""
_has_headers = bool(_include) and os.path.exists(os.path.join(_include, "mujoco", "mujoco.h"))

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={package_name: ["presets/*.yaml"]},
    # A run of control ticks in one C call (Simulation.step_rows): setpoints, wheel law, mj_step per tick.
    ext_modules=[Extension("sim_bridge._step_c", ["sim_bridge/_step_c.c"],
                           include_dirs=[_include] if _has_headers else [],
                           define_macros=[("HAVE_MUJOCO_H", "1")] if _has_headers else [])],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="AmphiBot emulator team",
    maintainer_email="amphibot-dev@example.com",
    description="MuJoCo body and worlds of AmphiBot II with per-joint PD servos; owns sim time.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "sim_bridge = sim_bridge.node:main",
        ],
    },
)
