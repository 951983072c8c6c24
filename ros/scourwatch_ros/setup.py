"""The nodes as a ROS 2 ament_python package for colcon: the repository's own Python packages
(symlinked here), their executables installed into lib/scourwatch_ros as ROS expects."""

from setuptools import find_packages, setup

PACKAGE = "scourwatch_ros"
CODE = (
    "bridge_model",
    "scour_sim_node",
    "sensor_nodes",
    "locator_node",
    "msgs_schema",
    "scour_ros",
    "scourwatch",
)

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=[p for p in find_packages() if p.split(".")[0] in CODE],
    package_data={"scour_ros": ["fastdds_localhost.xml", "fastdds_udp.xml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    zip_safe=False,
    entry_points={
        "console_scripts": [
            "scour_sim = scour_sim_node.node:main",
            "scour_sensor = sensor_nodes.node:main",
            "scour_axle = sensor_nodes.node:axle_main",
            "scour_locator = locator_node.node:main",
            "scour_record = scourwatch.bag.recorder:main",
            "scour_replay = scourwatch.bag.replay:main",
            "scour_foxglove = scourwatch.live.foxglove_bridge:main",
            "scourwatch = scourwatch.cli:main",
        ]
    },
)
