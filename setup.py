"""pip install of the ROS-free core and the CLI (``pip install .`` or ``pip install -e .``).

The ROS 2 messages in ``msg/`` are built by CMake (``make setup`` or colcon); this file
installs the Python package, the ``hoist-estimator`` console script and the ``.msg`` files
(into ``share/hoist_estimator/msg``, where the rosbags typestore finds them).
"""
from glob import glob

from setuptools import find_packages, setup

setup(
    name="hoist_estimator",
    version="0.1.0",
    description="Live hook-load estimation for offshore heavy-lift crane vessels",
    packages=find_packages(include=["hoist_estimator", "hoist_estimator.*"]),
    # the live view's page (served from the package, no CDN)
    package_data={"hoist_estimator.ros.view": ["static/*"]},
    python_requires=">=3.10",
    install_requires=[
        "numpy>=2.0",
        "scipy>=1.13",
        "numba>=0.60",
        "PyYAML>=6.0",
        "rosbags>=0.11,<0.12",
        "mcap>=1.1",
        "mcap-ros2-support>=0.5",
        "matplotlib>=3.8",
    ],
    extras_require={"view": ["aiohttp>=3.9", "foxglove-sdk>=0.30"],
                    "batch": ["dask>=2024.1", "distributed>=2024.1"]},
    data_files=[
        ("share/hoist_estimator/msg", sorted(glob("msg/*.msg"))),
        ("share/hoist_estimator/config", sorted(glob("config/*.yaml") + glob("config/*.json"))),
    ],
    entry_points={"console_scripts": ["hoist-estimator = hoist_estimator.cli:main"]},
)
