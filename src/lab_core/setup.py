from setuptools import find_packages, setup

package_name = "lab_core"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="AmphiBot emulator team",
    maintainer_email="amphibot-dev@example.com",
    description="What crosses AmphiBot II's devices: robot constants, gait parameters, worlds, the lockstep protocol and the tick's step order (ROS-free).",
    license="Apache-2.0",
)
