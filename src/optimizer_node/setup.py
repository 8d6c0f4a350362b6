from setuptools import find_packages, setup

package_name = "optimizer_node"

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
    description="Online gait optimization of AmphiBot II: ask/tell Powell and grid, evaluation protocols, run store.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "optimizer_node = optimizer_node.node:main",
            "operator = optimizer_node.operator_node:main",
        ],
    },
)
