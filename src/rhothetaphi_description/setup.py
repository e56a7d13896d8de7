from glob import glob

from setuptools import find_packages, setup

package_name = "rhothetaphi_description"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/urdf", glob("urdf/*.urdf")),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
        ("share/" + package_name + "/rviz", glob("rviz/*.rviz")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="rhothetaphi developers",
    maintainer_email="dev@rhothetaphi.invalid",
    description="RHOTHETAPHI's URDF with a ros2_control block, its controllers and RViz config.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "urdf = rhothetaphi_description.urdf:main",
        ],
    },
)
