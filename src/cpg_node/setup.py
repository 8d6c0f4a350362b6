from setuptools import Extension, find_packages, setup

package_name = "cpg_node"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    # The MCU firmware in C, the default backend of cpg_node.fixed_point.FixedPointCpg.
    ext_modules=[Extension("cpg_node._mcu_c", ["cpg_node/_mcu_c.c"])],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="AmphiBot emulator team",
    maintainer_email="amphibot-dev@example.com",
    description="Head microcontroller of AmphiBot II: 14 coupled amplitude-controlled phase oscillators, fixed-point Euler at 10 ms.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "cpg_node = cpg_node.node:main",
        ],
    },
)
