"""End to end: a short campaign (1 run x 3 policies, 2 planner maneuvers) flown on the stand-in
over real loopback UDP in worker processes, then reported."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from ftplan.cli import app
from ftplan.core.fileio import read_mapping
from ftplan.sortie.folder import Phase, Sortie

pytestmark = [pytest.mark.slow, pytest.mark.timeout(400)]


def test_short_campaign_end_to_end(tmp_path):
    out = tmp_path / "camp"
    r = CliRunner().invoke(
        app,
        [
            "campaign",
            str(out),
            "--runs",
            "1",
            "--planner-maneuvers",
            "2",
            "--workers",
            "2",
            "--seed",
            "5",
            "--profiles",
            "paper",  # frozen hyperparameters: dU > 0 below is the paper's monotone U_k
            "--json",
        ],  # fmt: skip
        catch_exceptions=False,
    )
    assert r.exit_code == 0, r.stdout + r.stderr
    rep = json.loads(r.stdout)
    assert rep["failures"] == []
    assert set(rep["policies"]) == {"mcts", "greedy", "fixed"}
    for p, row in rep["policies"].items():
        assert row["n"] == 1, p
        assert row["dU_tot_mean"] > 0 and row["fuel_mean"] > 0
        assert row["true_rmse_mean"] is not None  # stand-in sorties carry truth
        assert len(row["cum_dU_mean"]) == 2
    assert len(rep["sorties"]) == 3
    for s in rep["sorties"]:
        sortie = Sortie.load(out / s["name"])
        assert sortie.phase is Phase.DONE and sortie.seed == 5
        slots = sortie.slots()
        assert [x.kind for x in slots] == ["baseline"] * 3 + ["planned"] * 2
        # dU/fuel from the debrief files on disk: (U0 - U after the last card) / U0 / fuel
        planned = [read_mapping(x.debrief_path) for x in slots if x.kind == "planned"]
        fuel = sum(d["fuel_since_previous_lb"] for d in planned)
        per_fuel = (planned[0]["U0"] - planned[-1]["U"]) / planned[0]["U0"] / fuel
        assert s["fuel_lb"] == pytest.approx(fuel)
        assert s["dU_per_fuel"] == pytest.approx(per_fuel)
        assert rep["policies"][s["policy"]]["dU_per_fuel_mean"] == pytest.approx(per_fuel)  # n=1
        for slot in slots:  # every porpoise came through the listener and the recorder
            rec = read_mapping(slot.recording_path)
            assert rec["source"] == "sim" and rec["reason"] == "complete" and rec["frames"] > 50
        events = [e["event"] for e in sortie.events()]
        assert "frames_lost" not in events
        assert events.count("planned") == 2 and events.count("fit_baseline") == 1
    fixed = next(s for s in rep["sorties"] if s["policy"] == "fixed")
    assert fixed["cards"][0].startswith("M0.60 2/-0.5 g")  # Table I, first card
    assert (out / "report.json").exists() and (out / "report.txt").exists()
    assert (out / "figures" / "cumulative_dU.png").exists()
    # `report` over the same folder gives the same numbers
    r2 = CliRunner().invoke(app, ["report", str(out), "--json"], catch_exceptions=False)
    assert json.loads(r2.stdout)["policies"] == rep["policies"]


def test_any_executor_and_resume(tmp_path):
    """run_campaign takes any concurrent.futures executor; a finished OUT is kept on re-run.
    Flown with the default (ftplan) profile: MAP fit, envelope scaling, refit after update."""
    import concurrent.futures as cf
    import multiprocessing as mp

    from ftplan.campaign.run import run_campaign

    out = tmp_path / "c"
    with cf.ProcessPoolExecutor(1, mp_context=mp.get_context("spawn")) as ex:
        res = run_campaign(out, ["fixed"], 1, planner_maneuvers=1, seed=1, executor=ex)
    assert res.failures == [] and [p.name for p in res.sortie_dirs] == ["ftplan-fixed-00"]
    sortie = Sortie.load(res.sortie_dirs[0])
    assert sortie.profile == "ftplan" and sortie.info.profile == "ftplan"
    d = sortie.read_debrief(sortie.slots()[-1])
    assert d.refit is True and d.calibration is not None and d.heldout is not None
    assert 0.0 <= d.calibration.coverage_2sigma <= 1.0 and d.heldout.n > 50
    csv = out / "ftplan-fixed-00" / "maneuvers" / "04_planned" / "telemetry.csv"
    before = csv.stat().st_mtime_ns
    again = run_campaign(out, ["fixed"], 1, planner_maneuvers=1, seed=1, workers=1)
    assert again.sortie_dirs == res.sortie_dirs and csv.stat().st_mtime_ns == before


def test_every_sortie_of_a_campaign_has_the_config_snapshot_of_its_start(tmp_path, monkeypatch):
    """configs/ is read once, when the campaign starts: a config edited while it runs (changed,
    then left half-written) reaches no sortie. Every sortie's config.yaml is the start's,
    byte for byte; the jobs cross to the worker as pickles (the process pool's and Dask's way).
    Each sortie stops right after it is created (no flight needed to see its config)."""
    import concurrent.futures as cf
    import pickle
    import shutil

    import ftplan.campaign.run
    from ftplan.campaign.run import run_campaign
    from ftplan.core.errors import FtplanError
    from ftplan.settings import DEFAULT_CONFIG

    cfg = tmp_path / "ftplan.yaml"  # its aircraft / coefficient files resolve in configs/
    shutil.copy(DEFAULT_CONFIG, cfg)
    text = cfg.read_text()
    edits = [
        text.replace("simulations_per_action: 5 ", "simulations_per_action: 9 "),
        text[: len(text) // 2],  # a partial write
    ]
    assert edits[0] != text

    class EditingSerial(cf.Executor):
        """Runs each job here, from its pickle, editing the config before every job but the
        first: the sorties are created while configs/ changes under them."""

        def __init__(self) -> None:
            self.ran = 0

        def submit(self, fn, job):  # type: ignore[override]
            if self.ran:
                cfg.write_text(edits[self.ran - 1])
            self.ran += 1
            fut: cf.Future = cf.Future()
            fut.set_result(fn(pickle.loads(pickle.dumps(job))))
            return fut

    def stop_after_creation(*args, **kwargs):
        raise FtplanError("stopped after creation")

    monkeypatch.setattr(ftplan.campaign.run, "make_standin", stop_after_creation)
    res = run_campaign(
        tmp_path / "c", ["fixed", "greedy", "mcts"], 1, config=cfg, executor=EditingSerial()
    )
    assert [why for _, why in res.failures] == ["stopped after creation"] * 3
    snapshots = {(tmp_path / "c" / name / "config.yaml").read_bytes() for name, _ in res.failures}
    assert len(snapshots) == 1
    assert b"simulations_per_action: 5\n" in snapshots.pop()
