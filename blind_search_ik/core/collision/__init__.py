"""Collision geometry, pair selection, surroundings and clearance (no ROS).

- :mod:`.shapes`: the shape records (box, sphere, cylinder, mesh, plane).
- :mod:`.uris`: mesh URIs resolved inside allowed roots only; bounded mesh loading.
- :mod:`.geometry`: the URDF's ``<collision>`` elements as shapes, per link.
- :mod:`.bodies`: where each link is, as a function of the chain's joints.
- :mod:`.pairs`: which link pairs are checked (adjacent, sampled, SRDF).
- :mod:`.scene`: static obstacles from a dict/YAML spec; live obstacles.
- :mod:`.spheres`: conservative sphere proxies fitted to the shapes.
- :mod:`.clearance`: the proxy clearance ``(B, n) -> (B,)`` (numpy and numba).
- :mod:`.exact`: the exact check with coal.
"""
