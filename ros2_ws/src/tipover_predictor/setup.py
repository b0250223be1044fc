"""Install the tipover_predictor ament_python package (built by colcon)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "tipover_predictor"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    # the operator view's page (tipover view), read with importlib.resources
    package_data={"tipover_predictor.view": ["static/*.html", "static/*.js", "static/*.css"]},
    data_files=[
        # The ament index marker and package.xml make the package findable by ROS tools.
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/launch", glob("launch/*launch.py")),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="tipover maintainers",
    maintainer_email="tipover@example.com",
    description="Tip-over predictor nodes, bag tools and CLI for a hydraulic log-loader.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "tipover = tipover_predictor.cli:main",
            "predictor_node = tipover_predictor.predictor_node:main",
        ]
    },
)
