"""ament_python build of rotor_sim (colcon build; ros2 run rotor_sim <exe>)."""

from glob import glob

from setuptools import find_packages, setup

package_name = "rotor_sim"

setup(
    name=package_name,
    version="0.2.0",
    packages=find_packages(exclude=["test", "tests"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        # config/ is a symlink to the repository's top-level config/ (one source of truth).
        ("share/" + package_name + "/config", sorted(glob("config/*.yaml"))),
        ("share/" + package_name + "/config/scenarios", sorted(glob("config/scenarios/*.yaml"))),
        ("share/" + package_name + "/config/datasets", sorted(glob("config/datasets/*.yaml"))),
        ("share/" + package_name + "/launch", sorted(glob("launch/*.py"))),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="rotor_sim developers",
    maintainer_email="rotor-sim@example.com",
    description="Virtual rotor rig on short journal bearings for ROS 2 Jazzy",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "rotor_sim = rotor_sim.cli:console_main",
            "simulator = rotor_sim.nodes.entry:simulator",
            "analyzer = rotor_sim.nodes.entry:analyzer",
            "recorder = rotor_sim.nodes.entry:recorder",
            "player = rotor_sim.nodes.entry:player",
            "rig = rotor_sim.nodes.entry:rig",
        ],
    },
)
