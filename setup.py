"""ament_python package: colcon build, or pip install . (non-editable keeps the share files)."""

from glob import glob

from setuptools import find_packages, setup

package_name = "blind_search_ik"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(include=[package_name, package_name + ".*"]),
    package_data={package_name: ["core/robots/*.urdf", "core/reach/panel.stl"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml", "LICENSE"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
        ("share/" + package_name + "/robots", glob("blind_search_ik/core/robots/*.urdf")),
    ],
    python_requires=">=3.10",
    install_requires=["numpy", "yourdfpy"],
    extras_require={"test": ["pytest", "hypothesis", "PyYAML"],
                    # compiled kernels: SearchConfig.kernel "auto" (default) uses them
                    "fast": ["numba==0.68.1"],
                    # collision checking: the exact check (coal) and mesh files (trimesh)
                    "collision": ["coal==3.0.3", "trimesh==5.2.5"],
                    # bench/run.py's peers, in their own venv (see bench/README.md)
                    "bench": ["pytracik==0.0.3", "ikpy==4.2.1", "pin==4.1.0",
                              "example-robot-data==6.0.0", "matplotlib==3.11.2", "lxml",
                              "numba==0.68.1", "coal==3.0.3", "trimesh==5.2.5"]},
    zip_safe=True,
    maintainer="Blindsearchik maintainers",
    maintainer_email="maintainers@users.noreply.blindsearchik.example",
    description="Blind Search inverse kinematics (Cubero) for serial chains, with a ROS 2 node",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "blind_search_ik_node = blind_search_ik.ros.node:run",
            "blind-search-ik = blind_search_ik.tools.cli:main",
        ],
        # the test kit's fixtures (ik_ros, ik_rig) for users' launch-free tests
        "pytest11": ["blind_search_ik = blind_search_ik.testing.plugin"],
    },
)
