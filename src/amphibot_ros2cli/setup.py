from setuptools import find_packages, setup

package_name = "amphibot_ros2cli"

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
    description="A small ros2 command-line tool compatible with ros2cli (run, topic, node, param, service, action, interface, bag), for machines without ros2cli.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "ros2 = amphibot_ros2cli.cli:main",
        ],
    },
)
