"""Program campaigns (`ftplan campaign OUT --program`, ftplan/program/campaign.py and
campaign_report.py): a real tiny campaign on the stand-in whose JSON is checked against the
program folders read independently (telemetry CSVs, sortie.yaml, the stored model), its Welch
tests against scipy, a resume that flies only what is missing, and bad input as one line."""

from __future__ import annotations

import csv
import importlib.util
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy import stats
from typer.testing import CliRunner

from ftplan.cli import app

ROOT = Path(__file__).resolve().parents[1]


def _cli(*args: str, cwd: Path, timeout: int = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "ftplan.cli", *args],
        cwd=cwd, capture_output=True, text=True, timeout=timeout,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
    )  # fmt: skip


def test_bad_input_is_one_line_and_writes_nothing(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("cm_2sigma: {level: 0.02, statistic: sometimes}\n")
    out = str(tmp_path / "out")
    cases = [
        ("--program", "--fuel-budgets", "none,1500"),
        ("--program", "--fuel-reserve", "50"),
        ("--program", "--spec", str(tmp_path / "nope.yaml")),
        ("--program", "--spec", str(bad)),
        ("--program", "--policies", "greedy,random"),
        ("--program", "--max-sorties", "101"),
        ("--max-sorties", "3"),  # without --program
        ("--spec", str(bad)),
    ]
    for args in cases:  # in-process: the CLI's one-line error path, without a start-up each
        r = CliRunner().invoke(app, ["campaign", out, *args, "--json"])
        assert r.exit_code != 0, args
        assert r.exception is None or isinstance(r.exception, SystemExit), r.exception
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("ftplan: error:"), (args, r.stderr)
        assert "Traceback" not in r.stderr and r.stdout == ""
        assert not (tmp_path / "out").exists(), args


def _welch_entries(fuel: dict[str, list[float]]) -> list[dict]:
    return [
        {"policy": p, "profile": "ftplan", "truth": "nominal", "spec_met": True,
         "censored": False, "fuel_lb": f, "sorties_to_spec": 1 + i % 3, "true_rmse": None,
         "coverage_2sigma": None, "cm_2sigma": None}
        for p, fs in fuel.items() for i, f in enumerate(fs)
    ]  # fmt: skip


def test_welch_rows_match_scipy() -> None:
    from ftplan.program.campaign_report import summarize

    fuel = {"fixed": [2400.0, 2710.0, 2290.0, 2555.0], "greedy": [1200.0, 1710.0, 990.0]}
    s = summarize(_welch_entries(fuel))
    for a, b in (("fixed", "greedy"), ("greedy", "fixed")):
        w = next(
            x for x in s["welch"] if (x["a"], x["b"], x["metric"]) == (a, b, "fuel_to_spec_lb")
        )
        ref = stats.ttest_ind(fuel[a], fuel[b], equal_var=False, alternative="greater")
        assert w["p"] == pytest.approx(ref.pvalue, rel=1e-12)
        assert w["t"] == pytest.approx(ref.statistic, rel=1e-12)
    assert s["policies"]["ftplan/fixed"]["fuel_lb_mean"] == pytest.approx(np.mean(fuel["fixed"]))


# ---------------------------------------------------------------------- the stand-in, flown


def _last_fuel(sortie: Path) -> float:
    """Fuel after the sortie's last recording, from its telemetry.csv read by hand."""
    last = sorted((sortie / "maneuvers").iterdir())[-1] / "telemetry.csv"
    with open(last, newline="") as f:
        rows = list(csv.DictReader(f))
    return next(float(r["fuel_lb [lb]"]) for r in reversed(rows)
                if math.isfinite(float(r["fuel_lb [lb]"])))  # fmt: skip


def _oracle(folder: Path) -> dict:
    """What a program folder says, read without ftplan's status code."""
    info = yaml.safe_load((folder / "program.yaml").read_text())
    sorties = sorted(p for p in (folder / "sorties").iterdir() if (p / "sortie.yaml").exists())
    burned, seeds = 0.0, []
    for s in sorties:
        cfg = yaml.safe_load((s / "config.yaml").read_text())
        burned += cfg["flight"]["initial_fuel_lb"] - _last_fuel(s)
        seeds.append(yaml.safe_load((s / "sortie.yaml").read_text())["seed"])
    last = sorted((sorties[-1] / "maneuvers").iterdir())[-1]
    cal = yaml.safe_load((last / "debrief.yaml").read_text())["calibration"]
    return {"policy": info["policy"], "seed": info["seed"], "sorties": len(sorties),
            "fuel": burned, "seeds": seeds, "true_rmse": cal["true_rmse"],
            "coverage": cal["coverage_2sigma"]}  # fmt: skip


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_tiny_program_campaign_matches_its_folders_and_resumes(tmp_path: Path) -> None:
    from ftplan.evaluation.spec import evaluate_spec, load_spec
    from ftplan.sortie.folder import Sortie

    never = tmp_path / "never.yaml"  # a spec no program meets: every program flies 2 sorties
    never.write_text("name: never\ncm_2sigma: {level: 1.0e-9}\n")
    out = tmp_path / "out"
    args = ("campaign", str(out), "--program", "--policies", "greedy,fixed", "--runs", "2",
            "--max-sorties", "2", "--planner-maneuvers", "1", "--workers", "2", "--seed", "3",
            "--spec", str(never), "--json")  # fmt: skip
    r = _cli(*args, cwd=tmp_path, timeout=800)
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert rep["failures"] == [] and json.loads((out / "report.json").read_text()) == rep
    names = sorted(e["name"] for e in rep["programs"])
    assert names == sorted(f"ftplan-{p}-{i:02d}" for p in ("greedy", "fixed") for i in (0, 1))
    for e in rep["programs"]:
        o = _oracle(Path(e["folder"]))
        assert (e["policy"], e["seed"], e["sorties"]) == (o["policy"], o["seed"], o["sorties"])
        assert o["sorties"] == 2 and o["seed"] == 3 + int(e["name"][-2:])
        assert o["seeds"] == [o["seed"] * 100 + 1, o["seed"] * 100 + 2]  # same across policies
        assert e["spec_met"] is False and e["censored"] is True  # counted with its total fuel
        assert e["fuel_lb"] == pytest.approx(o["fuel"], rel=1e-9)
        assert e["sorties_to_spec"] == 2
        assert e["true_rmse"] == pytest.approx(o["true_rmse"])
        assert e["coverage_2sigma"] == pytest.approx(o["coverage"])
        last = Sortie.load(Path(e["folder"]) / "sorties" / "02")
        st = last.model.load()
        res = evaluate_spec(load_spec(never), st.belief, st.grid, st.weights, st.models,
                            last.settings)  # fmt: skip
        assert e["cm_2sigma"] == pytest.approx(res.cm_2sigma)
        bd = e["burn_down"]
        assert bd[-1]["cum_fuel_lb"] == pytest.approx(o["fuel"], rel=1e-9)
        assert all(x["cum_fuel_lb"] <= y["cum_fuel_lb"] for x, y in zip(bd, bd[1:], strict=False))
    fuel = {p: [e["fuel_lb"] for e in rep["programs"] if e["policy"] == p]
            for p in ("greedy", "fixed")}  # fmt: skip
    for w in (x for x in rep["welch"] if x["metric"] == "fuel_to_spec_lb"):
        ref = stats.ttest_ind(fuel[w["a"]], fuel[w["b"]], equal_var=False, alternative="greater")
        assert w["p"] == pytest.approx(ref.pvalue) and w["censored_a"] == 2
    assert (out / "figures" / "burn_down_by_policy.png").stat().st_size > 10_000
    assert "≥" in (out / "report.txt").read_text()  # censored programs flagged in the text

    # resume: a program that lost its second sortie flies it again; the rest is kept as it is
    kept = out / "ftplan-fixed-01" / "sorties" / "02" / "maneuvers"
    before = {p: p.stat().st_mtime_ns for p in kept.rglob("telemetry.csv")}
    gone = out / "ftplan-greedy-00" / "sorties" / "02"
    fuel_gone = next(e for e in rep["programs"] if e["name"] == "ftplan-greedy-00")["fuel_lb"]
    shutil.rmtree(gone)
    # flown again on a Dask LocalCluster where dask.distributed is installed: a program is a task
    dask = ("--scheduler", "local") if importlib.util.find_spec("distributed") else ()
    r = _cli(*args, *dask, cwd=tmp_path, timeout=800)
    assert r.returncode == 0, r.stderr
    again = json.loads(r.stdout)
    assert (gone / "sortie.yaml").exists()
    assert {p: p.stat().st_mtime_ns for p in kept.rglob("telemetry.csv")} == before
    redo = next(e for e in again["programs"] if e["name"] == "ftplan-greedy-00")
    assert redo["fuel_lb"] == pytest.approx(fuel_gone)  # the same seeds fly the same sortie

    # the same OUT with other options is refused, in one line, before anything flies
    other = list(args)
    other[other.index("--max-sorties") + 1] = "3"
    r = _cli(*other, cwd=tmp_path)
    assert r.returncode != 0 and len(r.stderr.strip().splitlines()) == 1
    assert "max_sorties" in r.stderr


def test_prepare_names_truths_budgets_and_seeds_without_flying(tmp_path: Path) -> None:
    """The folders, as created before anything flies: names, seeds, the truth a program's
    sorties are created on (a development truth), a per-sortie fuel budget; and a resume that
    asks for other options is refused."""
    from ftplan.core.errors import FtplanError
    from ftplan.program.campaign import prepare_programs
    from ftplan.program.folder import Program
    from ftplan.sim.truths import load_truth

    truth = load_truth("cmq-plus30")
    assert truth.role == "development"
    kw = dict(seed=7, truths=[load_truth("nominal"), truth], sortie_fuel_lb=800.0, max_sorties=3)
    jobs = prepare_programs(tmp_path, ["greedy", "fixed"], 2, **kw)
    names = [Path(j.path).name for j in jobs]
    assert names[:4] == ["ftplan-nominal-greedy-00", "ftplan-nominal-fixed-00",
                         "ftplan-cmq-plus30-greedy-00", "ftplan-cmq-plus30-fixed-00"]  # fmt: skip
    assert len(names) == 8 and [j.seed for j in jobs] == [7] * 4 + [8] * 4
    prog = Program.load(tmp_path / "ftplan-cmq-plus30-fixed-01")
    info = yaml.safe_load((prog.path / "program.yaml").read_text())
    assert (info["seed"], info["truth"], info["sortie_fuel_lb"]) == (8, "cmq-plus30", 800.0)
    sortie = prog.next_sortie()  # created on the program's truth, seeded from the program's
    assert sortie.truth_name == "cmq-plus30" and sortie.seed == 801
    assert yaml.safe_load((sortie.path / "truth.yaml").read_text())["cmq_scale"] == truth.cmq_scale
    assert sortie.settings.fuel_budget.budget_lb == 800.0
    again = prepare_programs(tmp_path, ["greedy", "fixed"], 2, **kw)  # resume: the same folders
    assert again == jobs and (sortie.path / "sortie.yaml").exists()
    with pytest.raises(FtplanError, match="sortie_fuel_lb"):
        prepare_programs(tmp_path, ["greedy"], 1, **{**kw, "sortie_fuel_lb": 900.0})


def test_prepare_moves_a_partial_program_aside_and_refuses_a_sortie(tmp_path: Path) -> None:
    from ftplan.core.errors import FtplanError
    from ftplan.program.campaign import prepare_programs

    partial = tmp_path / "a" / "ftplan-fixed-00"  # a killed run: program.yaml not written yet
    partial.mkdir(parents=True)
    (partial / "config.yaml").write_text("half: written\n")
    prepare_programs(tmp_path / "a", ["fixed"], 1)
    assert (partial / "program.yaml").exists()
    (moved,) = (tmp_path / "a" / "discarded").iterdir()
    assert (moved / "config.yaml").read_text() == "half: written\n"
    sortie = tmp_path / "b" / "ftplan-fixed-00"  # a sortie campaign's OUT
    sortie.mkdir(parents=True)
    (sortie / "sortie.yaml").write_text("policy: fixed\n")
    with pytest.raises(FtplanError, match="a sortie, not a program"):
        prepare_programs(tmp_path / "b", ["fixed"], 1)
    assert (sortie / "sortie.yaml").read_text() == "policy: fixed\n"
