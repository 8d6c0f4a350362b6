from setuptools import find_packages, setup

package_name = "viewer_node"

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
    description="Viewer of the simulated lab: /tf, markers and a Foxglove WebSocket server built from /robot_description.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "viewer_node = viewer_node.node:main",
        ],
    },
)
