"""Envelope map: sigma slice against the belief on the evaluation grid, flown cards, figures."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from ftplan.evaluation.envelope import envelope_text, envelopes_for, sortie_envelope
from ftplan.sortie.folder import Sortie

EXAMPLE = Path(__file__).resolve().parent.parent / "sorties" / "example"


def test_sigma_slice_is_the_evaluation_grids_q0_cut():
    """At grid Mach and alpha the map equals the belief's sigma at the stored grid's Q = 0 row."""

    sortie = Sortie.load(EXAMPLE)
    env = sortie_envelope(sortie)
    state = sortie.model.load()
    grid = state.grid
    q0 = np.abs(grid[:, 4]) < 1e-12
    _, var = state.belief.predict(grid[q0])
    checked = 0
    for row, v in zip(grid[q0], var, strict=True):
        j = np.flatnonzero(np.isclose(env.mach, row[0]))
        i = np.flatnonzero(np.isclose(env.alpha_deg, np.degrees(row[6])))
        if j.size and i.size:
            assert env.sigma[i[0], j[0]] == pytest.approx(np.sqrt(v), rel=1e-9)
            checked += 1
    assert checked == 6 * 13  # every Mach x alpha of the grid lies on the text lattice


def test_example_envelope_shows_the_repeated_card():
    env = sortie_envelope(Sortie.load(EXAMPLE))
    text = envelope_text(env)
    # MCTS flew the same M0.5 card seven times after the baseline: obvious at a glance
    assert "M0.50 ×8 (1B 4 5 6 7 8 9 10)" in text
    assert "M0.70 ×1 (2B)" in text and "M0.90 ×1 (3B)" in text
    assert env.summary()["cards_per_mach"] == {"0.50": 8.0, "0.70": 1.0, "0.90": 1.0}
    col = 2 * int(np.flatnonzero(np.isclose(env.mach, 0.5))[0]) + 1  # the 'o' slot of M0.50
    rows = [ln.split("|")[1] for ln in text.splitlines() if ln.strip().endswith("|")]
    assert sum(r[col] == "o" for r in rows) >= 10  # flown from about -6 to +15 deg
    never = 2 * int(np.flatnonzero(np.isclose(env.mach, 1.0))[0]) + 1
    assert all(r[never] != "o" for r in rows)  # M1.0 never flown


def test_campaign_maps_are_per_policy(tmp_path):
    """Two copies under one policy and one under another: RMS of equal maps is the map, the
    counts are per sortie."""
    for name, policy in (("mcts-00", "mcts"), ("mcts-01", "mcts"), ("greedy-00", "greedy")):
        shutil.copytree(EXAMPLE, tmp_path / name)
        meta = yaml.safe_load((tmp_path / name / "sortie.yaml").read_text())
        meta["policy"] = policy
        (tmp_path / name / "sortie.yaml").write_text(yaml.safe_dump(meta))
    envs = envelopes_for([tmp_path], {"mcts-00": "mcts", "mcts-01": "mcts", "greedy-00": "greedy"})
    by = {e.name: e for e in envs}
    assert set(by) == {"mcts", "greedy"} and by["mcts"].sorties == 2
    np.testing.assert_allclose(by["mcts"].sigma, by["greedy"].sigma, rtol=1e-12)
    assert by["mcts"].summary()["cards_per_mach"]["0.50"] == 8.0
    assert "cards by Mach per sortie: M0.50 ×8" in envelope_text(by["mcts"])


def test_report_figures_include_envelope_maps(tmp_path):
    from typer.testing import CliRunner

    from ftplan.cli import app

    shutil.copytree(EXAMPLE, tmp_path / "s")
    res = CliRunner().invoke(app, ["report", str(tmp_path / "s"), "--figures", str(tmp_path / "f")])
    assert res.exit_code == 0, res.output
    assert "posterior σ of Cm over Mach × α" in res.stdout
    for suffix in ("png", "svg"):
        assert (tmp_path / "f" / f"envelope_s.{suffix}").stat().st_size > 1000


def test_cards_per_sortie_are_rounded():
    """14 cards at M0.50 over 3 sorties: "×4.7", not "×4.66667"; whole counts stay whole."""
    from ftplan.evaluation.envelope import EnvelopeMap, Track

    track = np.array([0.5, 0.5])
    tracks = [Track(f"s{i % 3}", i, "planned", 0.5, track, np.array([2.0, 4.0])) for i in range(14)]
    tracks += [
        Track(f"s{i}", 1, "baseline", 0.7, track + 0.2, np.array([2.0, 4.0])) for i in range(3)
    ]
    env = EnvelopeMap(
        "mcts", np.linspace(0.5, 1.0, 6), np.linspace(12.0, -4.0, 9), np.ones((9, 6)) * 0.01,
        tracks, sorties=3, kind="policy",
    )  # fmt: skip
    text = envelope_text(env)
    assert "M0.50 ×4.7" in text and "M0.70 ×1" in text
    assert "4.66" not in text and "M0.70 ×1.0" not in text
