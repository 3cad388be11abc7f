"""A study's chunks on a Dask LocalCluster (two worker processes, started here) give the
same answers as the embedded run, chunk for chunk."""

import numpy as np
import pytest

from blind_search_ik.core.reach import ReachStudy, Targets, study_config

from reach_helpers import planar_2r, ring_poses
from test_core_reach_study import assert_same

distributed = pytest.importorskip("distributed")


def test_dask_local_cluster_equals_the_embedded_run():
    """Six chunks on two worker processes (each its own solver, from the pickled job):
    every array equals the local threads' run; progress reaches 6 of 6."""
    arm = planar_2r()
    targets = Targets(ring_poses((0.05, 0.2, 0.35, 0.48, 0.6), 20))
    study = ReachStudy(arm, study_config(position_only=True), chunk_size=17)
    local = study.run(targets, workers=2)
    calls = []
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        remote = study.run(targets, scheduler=client,
                           progress=lambda done, total: calls.append((done, total)))
        by_address = study.run(targets, scheduler=cluster.scheduler_address)
        workers = len(client.scheduler_info()["workers"])
    assert workers == 2 and len(study.jobs(targets)) == 6
    assert [c[0] for c in calls] == [1, 2, 3, 4, 5, 6] and calls[-1] == (6, 6)
    assert_same(local, remote)
    assert_same(local, by_address)
    assert int(local.reached.sum()) == 60  # radii 0.2, 0.35, 0.48
    np.testing.assert_array_equal(local.reached, np.repeat([False, True, True, True, False],
                                                           20))
