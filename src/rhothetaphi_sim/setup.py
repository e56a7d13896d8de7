from setuptools import find_packages, setup

package_name = "rhothetaphi_sim"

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
    maintainer="rhothetaphi developers",
    maintainer_email="dev@rhothetaphi.invalid",
    description="The plant: simulator node integrating the Lagrange equations.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "simulator = rhothetaphi_sim.simulator_node:main",
        ],
    },
)
