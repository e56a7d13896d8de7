from glob import glob

from setuptools import find_packages, setup

package_name = "rhothetaphi_bringup"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
        ("share/" + package_name + "/config/panda", glob("config/panda/*.yaml")),
        ("share/" + package_name + "/config/ur5", glob("config/ur5/*.yaml")),
        ("share/" + package_name + "/config/rhothetaphi", glob("config/rhothetaphi/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="rhothetaphi developers",
    maintainer_email="dev@rhothetaphi.invalid",
    description="Launch file, parameter files, the paper's demo and the command-line tools.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "composed = rhothetaphi_bringup.composed:main",
            "demo = rhothetaphi_bringup.demo:main",
            "offline = rhothetaphi_bringup.offline:main",
            "param_set = rhothetaphi_bringup.param_set:main",
            "reset = rhothetaphi_bringup.reset:main",
            "watch = rhothetaphi_bringup.watch:main",
            "study = rhothetaphi_bringup.study:main",
        ],
    },
)
