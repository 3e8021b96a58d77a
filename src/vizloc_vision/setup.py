from setuptools import find_packages, setup

package_name = "vizloc_vision"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="vizloc maintainers",
    maintainer_email="maintainers@vizloc.example.org",
    description="vizloc camera front end: beacon detection into the 80-pixel row, colour learning.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "beacon_detector = vizloc_vision.ros.beacon_detector_node:main",
            "detect_bag = vizloc_vision.ros.detect_bag:main",
            "calibrate_colours = vizloc_vision.ros.calibrate_colours:main",
        ],
    },
)
