from glob import glob

from setuptools import find_packages, setup

package_name = "rhothetaphi_model"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        # The robot descriptions: src/rhothetaphi_model/config/robots in the source tree.
        ("share/" + package_name + "/config/robots", glob("config/robots/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="rhothetaphi developers",
    maintainer_email="dev@rhothetaphi.invalid",
    description="ROS-free Lagrange model of tree-structured manipulators and the RHOTHETAPHI arm.",
    license="Apache-2.0",
)
