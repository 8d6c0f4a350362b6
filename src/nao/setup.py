from setuptools import find_packages, setup

package_name = "nao"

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
    description="Seed 001's NAO humanoid: MuJoCo model, DC motor model, trajectory gait, walking experiment (ROS-free).",
    license="Apache-2.0",
)
