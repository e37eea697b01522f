from glob import glob

from setuptools import find_packages, setup

package_name = "quad_gait_planner"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(include=[package_name, package_name + ".*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", sorted(glob("config/*.yaml"))),
        ("share/" + package_name + "/config/robots", sorted(glob("config/robots/*.yaml"))),
        ("share/" + package_name + "/launch", sorted(glob("launch/*.launch.py"))),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="quad_gait_planner developers",
    maintainer_email="dev@quad-gait-planner.org",
    description="ZMP-constrained crawl-gait planner for an 18-DOF point-foot quadruped.",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "quad-gait = quad_gait_planner.cli:main",
            "planner = quad_gait_planner.ros.nodes.planner:main",
            "plant = quad_gait_planner.ros.nodes.plant:main",
            "viewer = quad_gait_planner.ros.nodes.viewer:main",
            "recorder = quad_gait_planner.ros.nodes.recorder:main",
            "demo = quad_gait_planner.ros.demo:main",
        ],
    },
)
