from glob import glob

from setuptools import find_packages, setup

package_name = "vizloc_mcl"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
        (f"share/{package_name}/config", sorted(glob("../../config/mcl*.yaml"))),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="vizloc maintainers",
    maintainer_email="maintainers@vizloc.example.org",
    description="vizloc Monte Carlo localization.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "mcl_node = vizloc_mcl.node:main",
            "localize_bag = vizloc_mcl.localize_bag:main",
        ],
    },
)
