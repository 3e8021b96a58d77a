from glob import glob

from setuptools import find_packages, setup

package_name = "vizloc_bayes"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
        (f"share/{package_name}/config", sorted(glob("../../config/bayes*.yaml"))),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="vizloc maintainers",
    maintainer_email="maintainers@vizloc.example.org",
    description="vizloc grid Bayes localization.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "bayes_node = vizloc_bayes.node:main",
            "localize_bag = vizloc_bayes.localize_bag:main",
        ],
    },
)
