from setuptools import find_packages, setup

package_name = "hr18"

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
    description="The HR18 humanoid of seed 002: walking parameters, kinematics, gait generator, MuJoCo model, ramp experiment (ROS-free).",
    license="Apache-2.0",
)
