"""Shared fixtures of the collision tests: the 4-joint arm with primitive shapes, and
mesh files written on the fly."""

import os
import struct

import numpy as np

ARM4 = os.path.join(os.path.dirname(__file__), "urdf", "collision", "arm4_collision.urdf")
ARM4_POSITIONS = {"pan_joint": 0.5}
PROBE = os.path.join(os.path.dirname(__file__), "urdf", "collision", "probe.urdf")

# The unit cube [-0.5, 0.5]^3 as 12 triangles.
CUBE_VERTICES = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5)
                          for z in (-0.5, 0.5)])
CUBE_FACES = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                       [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])


def write_binary_stl(path, vertices, faces) -> None:
    """A binary STL of the triangles ``vertices[faces]``."""
    with open(path, "wb") as f:
        f.write(b"\0" * 80 + struct.pack("<I", len(faces)))
        for tri in vertices[faces]:
            f.write(struct.pack("<12fH", 0, 0, 0, *tri.reshape(-1), 0))


def urdf_with_mesh(uri: str, scale: str = "1 1 1") -> str:
    """A one-joint URDF whose moving link ``arm`` has the mesh ``uri``."""
    return f"""<?xml version="1.0"?>
<robot name="mesh_arm">
  <link name="base"/>
  <link name="arm">
    <collision><origin xyz="0 0 0.5"/>
      <geometry><mesh filename="{uri}" scale="{scale}"/></geometry></collision>
  </link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"""


# The 4-joint arm fixture's scene: a table, a bin and the floor (tests add their own shapes).
ARM4_SCENE = {"table": {"type": "box", "size": [0.6, 1.0, 0.04], "xyz": [0.55, 0, 0.3]},
              "bin": {"type": "cylinder", "radius": 0.1, "length": 0.3, "xyz": [0, -0.5, 0.3]},
              "floor": {"type": "plane", "xyz": [0, 0, 0]}}


def arm4_checker(margin: float, scene: dict):
    """``(CollisionChecker, chain)`` of the 4-joint arm fixture (base_link -> tool) in
    ``scene`` (``load_obstacles``' dict), its pan joint at ARM4_POSITIONS."""
    from blind_search_ik.core.collision.checker import CollisionChecker
    from blind_search_ik.core.collision.geometry import load_geometry
    from blind_search_ik.core.collision.scene import load_obstacles

    g = load_geometry(ARM4)
    chain = g.model.chain("base_link", "tool")
    return CollisionChecker(g, chain, margin, load_obstacles(scene), ARM4_POSITIONS), chain


def mesh_cube_checker(tmp_path, wall_xyz, margin: float):
    """``(CollisionChecker, chain)`` of a one-joint arm whose link is an STL cube (edge 0.2,
    written to ``tmp_path``) at (0, 0, 0.5) turning about z, and a box "wall" (edge 0.2) at
    ``wall_xyz``."""
    from blind_search_ik.core.collision.checker import CollisionChecker
    from blind_search_ik.core.collision.geometry import load_geometry
    from blind_search_ik.core.collision.scene import load_obstacles

    write_binary_stl(tmp_path / "cube.stl", CUBE_VERTICES * 0.2, CUBE_FACES)
    g = load_geometry(urdf_with_mesh("cube.stl"), mesh_path=[tmp_path], ament_prefix_path="")
    chain = g.model.chain("base", "arm")
    wall = load_obstacles({"wall": {"type": "box", "size": [0.2, 0.2, 0.2],
                                    "xyz": list(wall_xyz)}})
    return CollisionChecker(g, chain, margin, wall), chain
