"""The command checks, now shipped as ``blind_search_ik.testing.checks`` (re-exported here for
the test modules that import them by this name)."""

from blind_search_ik.testing.checks import (LIMIT_EPS, assert_reaches, bundled_chains,  # noqa: F401
                                            command_problems, setpoint_problems,
                                            trajectory_problems)
