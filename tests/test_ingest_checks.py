"""What reaches the model (issue 10, items 2-4): incomplete recordings, bad telemetry shapes,
isolated missing values and impossible cards, through the CLI on real files. Every refused
command leaves the recorded telemetry byte for byte as it was (checksums)."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from ftplan import cycle as wf
from ftplan.cli import app
from ftplan.maneuvers.card import Maneuver
from ftplan.maneuvers.profile import commanded_g, duration_s
from ftplan.settings.aircraft import AircraftLimits
from ftplan.settings.limits import check_card, check_maneuver
from ftplan.sortie.folder import Sortie
from ftplan.telemetry.channels import CHANNEL_NAMES, empty_frame

runner = CliRunner()


def _run(*args):
    return runner.invoke(app, [str(a) for a in args], catch_exceptions=False)


def one_line_error(r, *needles: str) -> str:
    assert r.exit_code != 0, r.stdout
    err = r.stderr.rstrip()
    assert err.startswith("ftplan: error:") and "\n" not in err, err
    assert "Traceback" not in r.output + r.stderr
    for n in needles:
        assert n in err, err
    return err


def checksums(folder: Path) -> dict[str, str]:
    """Every recorded telemetry file (kept or discarded) with its SHA-256."""
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("telemetry*.csv"))
    }


def porpoise_rows(m: Maneuver, flight, rate_hz: float = 5.0) -> list[dict[str, float]]:
    """A flown card: Nz = the commanded profile, every other channel steady and plausible."""
    t = np.arange(0.0, duration_s(m, flight) + 0.4, 1.0 / rate_hz)
    nz = commanded_g(m, flight, t)
    rows = []
    for i, (ti, gi) in enumerate(zip(t, nz, strict=True)):
        f = empty_frame()
        f.update(
            time_s=float(ti), mach=m.mach, rho_slugft3=0.00150, qbar_psf=300.0 + 200 * m.mach,
            p_rads=0.0, q_rads=0.02 * (gi - 1.0), r_rads=0.0, alpha_rad=0.03 + 0.02 * gi,
            de_rad=-0.02 - 0.01 * gi, nz_g=float(gi), vtrue_fps=1000.0 * m.mach,
            alt_ft=15000.0, fuel_flow_pps=1.0, fuel_lb=5000.0 - 0.2 * i, throttle=0.7,
        )  # fmt: skip
        rows.append(f)
    return rows


def record(sortie: Sortie, rows: list[dict[str, float]]) -> Path:
    rec = wf.begin_recording(sortie, source="xplane")
    for r in rows:
        rec.write(r)
    rec.close("duration")
    return rec.slot.telemetry_path


def write_csv(path: Path, rows: list[dict[str, float]], mid: str) -> None:
    """Hand-edited file: the recorder's header, any rows."""
    from ftplan.telemetry.channels import CHANNELS

    head = ",".join(f"{c.name} [{c.unit}]" for c in CHANNELS) + ",maneuver_id"
    lines = [head] + [
        ",".join("" if r[c] != r[c] else repr(float(r[c])) for c in CHANNEL_NAMES) + "," + mid
        for r in rows
    ]
    path.write_text("\n".join(lines) + "\n")


@pytest.fixture
def sortie(tmp_path, settings) -> Sortie:
    return Sortie.create(tmp_path / "s", "fixed", settings, source="xplane")


@pytest.fixture
def card_rows(sortie, settings):
    card = wf.next_card(sortie)
    return card, porpoise_rows(card.maneuver, settings.flight)


def test_a_complete_recording_is_ingested(sortie, card_rows):
    card, rows = card_rows
    record(sortie, rows)
    r = _run("update", sortie.path, "--json")
    assert r.exit_code == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["accepted_partial"] == [] and d["dropped_rows"] == {}


def test_cut_short_before_the_pull_is_refused_then_accepted_explicitly(sortie, card_rows):
    """Item 2: fly killed before the pull-up was ingested with 'Nz peak +1.01 g' against a
    +2 g card (here: the first 12 rows, 2.4 s: steady segment and the start of the ramp)."""
    card, rows = card_rows
    csv = record(sortie, rows[:12])
    before = checksums(sortie.path)
    err = one_line_error(_run("update", sortie.path), str(csv), "never reached", "g_peak")
    assert "fly" in err and "--force" in err and "--accept-partial" in err
    assert checksums(sortie.path) == before and not (csv.parent / "debrief.yaml").exists()
    r = _run("update", sortie.path, "--accept-partial", "--json")
    assert r.exit_code == 0, r.stderr
    d = json.loads(r.stdout)
    assert any("g_peak" in p for p in d["accepted_partial"])
    assert checksums(sortie.path) == before


@pytest.mark.parametrize(
    ("shape", "needle", "hard"),
    [
        ("two_rows", "2 usable row(s)", True),
        ("three_rows", "fewer than the", False),
        ("reversed", "time not strictly increasing", True),
        ("shuffled", "time not strictly increasing", True),
        ("constant_time", "time not strictly increasing", True),
        ("constant_nz", "never reached", False),
        ("time_jump", "jump by 1e+12 s", True),
        ("pause", "gap", False),
    ],
)
def test_bad_telemetry_shapes_are_refused(sortie, card_rows, shape, needle, hard):
    """Item 3: 2-/3-row, reversed, shuffled, constant or 1e12-jump files were ingested."""
    card, rows = card_rows
    if shape == "two_rows":
        rows = rows[:2]
    elif shape == "three_rows":
        rows = rows[:3]
    elif shape == "reversed":
        rows = [dict(r, time_s=-r["time_s"]) for r in rows]
    elif shape == "shuffled":
        order = np.random.default_rng(0).permutation(len(rows))
        rows = [dict(rows[i], fuel_lb=rows[j]["fuel_lb"]) for j, i in enumerate(order)]
    elif shape == "constant_time":
        rows = [dict(r, time_s=1.0) for r in rows]
    elif shape == "constant_nz":
        rows = [dict(r, nz_g=1.0) for r in rows]
    elif shape == "pause":  # X-Plane paused 8 s mid-maneuver
        rows = [dict(r, time_s=r["time_s"] + (8 if i > 40 else 0)) for i, r in enumerate(rows)]
    elif shape == "time_jump":
        rows = [dict(r, time_s=r["time_s"] + (1e12 if i > 40 else 0)) for i, r in enumerate(rows)]
    record(sortie, rows)
    before = checksums(sortie.path)
    one_line_error(_run("update", sortie.path), "telemetry.csv", needle)
    r = _run("update", sortie.path, "--accept-partial")
    if hard:  # no accepting a file whose time order is broken: only fly --force
        err = one_line_error(r, needle, "--force")
        assert "--accept-partial" not in err
    else:
        assert r.exit_code == 0, r.stderr
    assert checksums(sortie.path) == before


def test_an_isolated_missing_value_is_dropped_and_counted(sortie, card_rows):
    """Item 3: one blank qbar_psf cell in 1 of 100 rows rejected the whole maneuver."""
    card, rows = card_rows
    rows[40]["qbar_psf"] = float("nan")
    record(sortie, rows)
    r = _run("update", sortie.path, "--json")
    assert r.exit_code == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["dropped_rows"] == {"missing_qbar_psf": 1} and d["samples"] == len(rows) - 1


def test_implausible_rows_in_a_file_do_not_reach_the_model(sortie, card_rows):
    """Item 1 at ingest: a file with Mach 5.8e34 / Nz 2.7e38 rows (recorded before the gate,
    or hand-edited) is refused; accepting drops those rows, and the debrief says so."""
    card, rows = card_rows
    csv = sortie.slot_for(1).telemetry_path
    for i in (10, 20, 30):
        rows[i] = dict(rows[i], mach=5.8e34, nz_g=2.7e38)
    write_csv(csv, rows, card.maneuver.id)
    before = checksums(sortie.path)
    one_line_error(_run("update", sortie.path), "3 implausible row(s)", "mach 3")
    r = _run("update", sortie.path, "--accept-partial", "--json")
    d = json.loads(r.stdout)
    assert d["dropped_rows"] == {"implausible_mach": 3}
    assert d["nz_peak_g"] < 2.5 and d["mach_mean"] == pytest.approx(card.maneuver.mach)
    assert checksums(sortie.path) == before


# --------------------------------------------------------------------------- cards (item 4)


def test_check_maneuver_against_limits_and_action_space(settings):
    lim = AircraftLimits.of(settings.aircraft)
    space = settings.action_space
    ok = Maneuver(0.7, 0.5, -0.5, 2.0, -1.0)
    assert check_maneuver(ok, lim, space) == []
    assert check_maneuver(Maneuver(0.5, 1.5, -1.5, 4.0, -0.5), lim, space) == []  # fixed card
    (why,) = check_maneuver(Maneuver(0.7, 0.5, -0.5, 40.0, -1.0), lim)
    assert "load limit 9 g" in why
    assert any(
        "gdot_up 1000" in w for w in check_maneuver(Maneuver(0.7, 1000, -0.5, 2, -1), lim, space)
    )
    assert check_maneuver(Maneuver(2.9, 0.5, -0.5, 2.0, -1.0), lim) == [
        "mach 2.9 is outside the envelope 0.2..2"
    ]


@pytest.mark.parametrize(
    ("edit", "needle"),
    [
        (("maneuver", "g_peak", 40.0), "g_peak 40"),
        (("maneuver", "g_min", -40.0), "g_min -40"),
        (("maneuver", "gdot_up", 1000.0), "gdot_up 1000"),
        (("maneuver", "mach", 2.9), "mach 2.9"),
        ((None, "expected_duration_s", -1.0), "expected_duration_s -1"),
    ],
)
def test_impossible_cards_are_refused_at_every_command(sortie, settings, edit, needle):
    """Item 4: g_peak 40 was flown and ingested, mach 2.9 passed status."""
    wf.next_card(sortie)
    card_path = sortie.slot_for(1).card_path
    data = yaml.safe_load(card_path.read_text())
    block, key, value = edit
    (data[block] if block else data)[key] = value
    card_path.write_text(yaml.safe_dump(data))
    xplane = ("fly", "--no-tui", "--host", "127.0.0.1", "--port", "0")
    for cmd in (("status",), xplane, ("fly", "--no-tui", "--source", "sim")):
        one_line_error(_run(*cmd[:1], sortie.path, *cmd[1:]), "card.yaml", needle)
    assert not sortie.slot_for(1).telemetry_path.exists()


def test_update_refuses_a_card_edited_after_recording(sortie, card_rows):
    card, rows = card_rows
    record(sortie, rows)
    before = checksums(sortie.path)
    p = sortie.slot_for(1).card_path
    p.write_text(p.read_text().replace("g_peak: 2.0", "g_peak: 40.0"))
    one_line_error(_run("update", sortie.path), "card.yaml", "g_peak 40")
    assert checksums(sortie.path) == before


def test_a_card_outside_the_limits_is_never_written(sortie, settings):
    from dataclasses import replace

    from ftplan.core.errors import SortieError

    card = wf.next_card(sortie)
    bad = replace(card, maneuver=Maneuver(0.7, 0.5, -0.5, 12.0, -1.0))
    before = sortie.slot_for(1).card_path.read_bytes()
    with pytest.raises(SortieError, match="g_peak 12 g exceeds"):
        sortie.write_card(bad)
    assert sortie.slot_for(1).card_path.read_bytes() == before
    assert check_card(card, AircraftLimits.of(settings.aircraft), settings.action_space) == []
