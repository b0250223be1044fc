"""Install the tipover_ros ament_python package (built by colcon)."""

from setuptools import find_packages, setup

PACKAGE = "tipover_ros"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="tipover maintainers",
    maintainer_email="tipover@example.com",
    description="ROS 2 adapters shared by the tipover nodes (conversion, QoS, parameters).",
    license="Apache-2.0",
)
