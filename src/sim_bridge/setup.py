from setuptools import Extension, find_packages, setup

package_name = "sim_bridge"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={package_name: ["presets/*.yaml"]},
    # A run of control ticks in one C call (Simulation.step_rows): setpoints, wheel law, mj_step per tick.
    ext_modules=[Extension("sim_bridge._step_c", ["sim_bridge/_step_c.c"])],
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
