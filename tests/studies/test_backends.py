"""Local process pool and a real Dask LocalCluster give results identical to in-process runs."""

import json

import pytest

from equivsys.cli import main
from equivsys.studies import run_study


def test_process_pool_matches_in_process(tmp_path):
    a = run_study("plant-a", quick=True, workers=1, out=tmp_path / "one")
    b = run_study("plant-a", quick=True, workers=2, out=tmp_path / "two")
    assert a.rows == b.rows
    one, two = (tmp_path / d / "results.csv" for d in ("one", "two"))
    assert one.read_bytes() == two.read_bytes()


def test_dask_local_cluster_matches_local(tmp_path, capsys):
    distributed = pytest.importorskip("dask.distributed")
    local = run_study("step-size", quick=True, workers=2, out=tmp_path / "local")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        rc = main(["study", "step-size", "--quick", "--scheduler", cluster.scheduler_address,
                   "--out", str(tmp_path / "dask")])
    assert rc == 0
    assert "[asserted]" in capsys.readouterr().out
    assert (tmp_path / "dask/results.csv").read_bytes() == \
        (tmp_path / "local/results.csv").read_bytes()
    stored = [json.loads(p.read_text()) for p in (tmp_path / "dask/cases").glob("*.json")]
    assert sum(len(s["cases"]) for s in stored) == len(local.rows)
