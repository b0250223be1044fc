"""Install tipover_core: with colcon (ament_python) or with pip, with or without ROS."""

from setuptools import find_packages, setup

PACKAGE = "tipover_core"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    # the machine, hydraulics and scenario YAML files ship inside the package
    package_data={f"{PACKAGE}.data": ["*.yaml", "scenarios/*.yaml"]},
    data_files=[
        # The ament index marker and package.xml make the package findable by ROS tools.
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    python_requires=">=3.11",
    # the same pins as the workspace's requirements-lock.txt, as ranges a user can resolve
    install_requires=["numpy>=2.0,<2.6", "scipy>=1.13", "numba>=0.61", "pyyaml>=6.0"],
    zip_safe=False,  # numba caches its compiled kernels beside the modules
    maintainer="tipover maintainers",
    maintainer_email="tipover@example.com",
    description="ROS-free model, prediction and monitor of a log-loader's tip-over stability.",
    license="Apache-2.0",
)
