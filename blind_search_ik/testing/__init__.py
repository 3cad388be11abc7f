"""A test kit for tests of the blind_search_ik node: launch-free pytest, in process.

The pytest plugin :mod:`.plugin` (loaded by pytest wherever this package is
installed) gives the fixtures ``ik_ros`` and ``ik_rig``; :mod:`.harness` has the
rig (a node plus a client that records and checks every command), :mod:`.actions`
what a test does with it (send targets, wait for their outcomes, ask compute_ik,
stop, set parameters), :mod:`.checks` the command checks against the joint limits,
the velocity caps and joint_trajectory_controller's own validation. Nothing is
imported here, so that loading the plugin imports no ROS package.
"""
