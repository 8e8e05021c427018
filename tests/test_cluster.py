"""Campaigns on a Dask LocalCluster: the report equals the process-pool run on the same seeds,
a worker that dies fails only its sortie, and the re-run flies it with its seed."""

from __future__ import annotations

import concurrent.futures as cf
import json
import os
import sys
from typing import Any

import pytest
from typer.testing import CliRunner

from ftplan.campaign.run import SortieJob, run_campaign
from ftplan.cli import app
from ftplan.report import build_report

POLICIES = ["greedy", "fixed"]
ARGS = dict(planner_maneuvers=1, seed=4)


class KillOnce(cf.Executor):
    """Wraps an executor; the first job for `victim` runs os._exit(1) on its worker instead."""

    def __init__(self, inner: cf.Executor, victim: str) -> None:
        self.inner, self.victim, self.killed = inner, victim, False

    def submit(self, fn: Any, job: SortieJob) -> cf.Future:  # type: ignore[override]
        if job.path.endswith(self.victim) and not self.killed:
            self.killed = True
            return self.inner.submit(os._exit, 1)
        return self.inner.submit(fn, job)


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_local_cluster_equals_process_pool_and_survives_a_dying_worker(tmp_path):
    import dask
    import distributed  # noqa: F401  (its config defaults must exist before dask.config.set)

    from ftplan.campaign.cluster import dask_executor

    pool = run_campaign(tmp_path / "pool", POLICIES, 1, workers=2, **ARGS)
    assert pool.failures == []
    expected = build_report(pool.sortie_dirs).summary

    out = tmp_path / "dask"
    # no rescheduling after a worker death: the sortie fails at once and must be reported
    with (
        dask.config.set({"distributed.scheduler.allowed-failures": 0}),
        dask_executor("local", 2) as ex,
    ):
        first = run_campaign(out, POLICIES, 1, executor=KillOnce(ex, "ftplan-greedy-00"), **ARGS)
    assert [p.name for p in first.sortie_dirs] == ["ftplan-fixed-00"]  # default profile
    ((name, why),) = first.failures
    assert name == "ftplan-greedy-00" and "worker lost" in why and "seed 4" in why

    kept = out / "ftplan-fixed-00" / "maneuvers" / "04_planned" / "telemetry.csv"
    before = kept.stat().st_mtime_ns
    args = f"campaign {out} --policies {','.join(POLICIES)} --runs 1 --planner-maneuvers 1"
    args += " --seed 4 --scheduler local --workers 2 --json"
    r = CliRunner().invoke(app, args.split(), catch_exceptions=False)
    assert r.exit_code == 0, r.stdout + r.stderr
    rep = json.loads(r.stdout)
    assert rep["failures"] == []
    assert kept.stat().st_mtime_ns == before  # the finished sortie was kept, not flown again
    assert rep["policies"] == expected["policies"]
    assert rep["sorties"] == expected["sorties"]
    assert rep["envelope"] == expected["envelope"]


def test_bad_scheduler_is_one_line(tmp_path, monkeypatch):
    runner = CliRunner()
    res = runner.invoke(app, ["campaign", str(tmp_path / "c"), "--scheduler", "nonsense"])
    assert res.exit_code != 0
    assert res.stderr.strip().startswith("ftplan: error: --scheduler 'nonsense': expected")
    import ftplan.campaign.cluster

    monkeypatch.setattr(ftplan.campaign.cluster, "CONNECT_TIMEOUT_S", 1)
    res = runner.invoke(app, ["campaign", str(tmp_path / "c"), "--scheduler", "tcp://127.0.0.1:9"])
    assert res.exit_code != 0 and "cannot reach the scheduler" in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1
    monkeypatch.setitem(sys.modules, "distributed", None)
    res = runner.invoke(app, ["campaign", str(tmp_path / "c"), "--scheduler", "local"])
    assert res.stderr.strip() == (
        "ftplan: error: --scheduler needs dask.distributed: pip install 'ftplan[cluster]'"
    )
    assert not (tmp_path / "c").exists() or not any((tmp_path / "c").iterdir())
