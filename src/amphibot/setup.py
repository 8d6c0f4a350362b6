from setuptools import find_packages, setup

package_name = "amphibot"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={f"{package_name}.studies": ["seed_results.yaml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="AmphiBot emulator team",
    maintainer_email="amphibot-dev@example.com",
    description="The amphibot entry script: launch the graph, optimize, sweep, bench.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "amphibot = amphibot.cli:main",
        ],
    },
)
