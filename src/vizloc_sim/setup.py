from glob import glob

from setuptools import find_packages, setup

package_name = "vizloc_sim"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
        (
            f"share/{package_name}/config",
            [*sorted(glob("../../config/sim.yaml")), "../../config/vizloc.rviz"],
        ),
        (f"share/{package_name}/config/foxglove", sorted(glob("../../config/foxglove/*.json"))),
        (f"share/{package_name}/scenarios", sorted(glob("../../config/scenarios/*.yaml"))),
        (f"share/{package_name}/launch", sorted(glob("launch/*.launch.py"))),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="vizloc maintainers",
    maintainer_email="maintainers@vizloc.example.org",
    description="vizloc simulator, bag tools and evaluation.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "sim_node = vizloc_sim.ros.sim_node:main",
            "make_bag = vizloc_sim.tools.make_bag:main",
            "record = vizloc_sim.ros.record_node:main",
            "bag_player = vizloc_sim.ros.bag_player_node:main",
            "evaluate = vizloc_sim.evaluation.cli:main",
        ],
    },
)
