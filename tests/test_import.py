"""ftplan import: flight-test CSV -> sortie folder (T-38 rollercoaster extract, copied to tmp)."""

from __future__ import annotations

import csv
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from ftplan.aero.inertia import inertia_at
from ftplan.aero.moment import cm_from_telemetry
from ftplan.cli import app
from ftplan.importer import load_import_map, read_events
from ftplan.settings import load_settings
from ftplan.sortie.folder import Phase, Sortie
from ftplan.telemetry.recorder import read_telemetry

HERE = Path(__file__).resolve().parent
EXTRACT = HERE / "samples" / "t38" / "rollercoasters_extract.csv"
MAP = HERE.parent / "configs" / "import" / "t38-tps.yaml"
runner = CliRunner()


@pytest.fixture
def extract(tmp_path: Path) -> Path:
    dest = tmp_path / "data" / "rollercoasters.csv"
    dest.parent.mkdir()
    shutil.copy(EXTRACT, dest)
    return dest


def _rows(path: Path) -> tuple[list[str], list[list[str]]]:
    with open(path, encoding="utf-8-sig", newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def _write(
    path: Path, header: list[str], rows: list[list[str]], bom: bool = True, eol: str = "\n"
) -> Path:
    with open(path, "w", encoding="utf-8-sig" if bom else "utf-8", newline="") as f:
        csv.writer(f, lineterminator=eol).writerows([header, *rows])
    return path


def _error(result: object) -> str:
    lines = [ln for ln in result.output.splitlines() if ln.strip()]  # type: ignore[attr-defined]
    assert len(lines) == 1, result.output  # type: ignore[attr-defined]
    return lines[0]


# --------------------------------------------------------------------------- reading


def test_default_events_are_the_tagged_rollercoasters(extract: Path) -> None:
    evs = read_events(extract, load_import_map(MAP))
    assert [e.event for e in evs] == ["2", "7", "20"]  # event 8 (82 rows, 0.5 g span) is not
    assert [e.rows for e in evs] == [120, 120, 120]


def test_channels_against_an_independent_computation(extract: Path) -> None:
    """Density altitude, ISA density, qbar, bias removal and units, recomputed by hand."""
    header, rows = _rows(extract)
    col = {h: i for i, h in enumerate(header)}
    ev = read_events(extract, load_import_map(MAP), ["7"])[0]
    r = ev.first_line - 2  # data row index of the event's first row
    row = rows[r]
    h_p = float(row[col["PRESS_ALT_IC"]])
    t_c = float(row[col["AMB_AIR_TEMP_C"]])
    h_d = h_p + 120.0 * (t_c - (15.0 - 0.0019812 * h_p))  # troposphere lapse 1.98 C / 1000 ft
    rho = 0.0023769 * (1.0 - 6.87559e-6 * h_d) ** 4.2559  # ISA density in slug/ft^3
    v = float(row[col["ADC_TRUE_AIRSPEED"]]) * 6076.11549 / 3600.0
    q_bias = np.mean([float(x[col["EGI_PITCH_RATE_Q"]]) for x in rows[:10]])
    c = ev.columns
    assert c["rho_slugft3"][0] == pytest.approx(rho, rel=2e-4)
    assert c["qbar_psf"][0] == pytest.approx(0.5 * rho * v * v, rel=3e-4)
    assert c["q_rads"][0] == pytest.approx(
        (float(row[col["EGI_PITCH_RATE_Q"]]) - q_bias) * math.pi / 180.0, abs=1e-12
    )
    assert c["alpha_rad"][0] == pytest.approx(math.radians(float(row[col["AOA"]])))
    left, right = float(row[col["EED_LEFT_FUEL_QTY"]]), float(row[col["EED_RIGHT_FUEL_QTY"]])
    assert c["fuel_lb"][0] == pytest.approx(left + right)
    flow = float(row[col["EED_LEFT_ENGINE_FUEL_FLOW"]]) + float(
        row[col["EED_RIGHT_ENGINE_FUEL_FLOW"]]
    )
    assert c["fuel_flow_pps"][0] == pytest.approx(flow / 3600.0)
    assert c["time_s"][0] == pytest.approx(float(row[col["Delta_Irig"]]))


def test_a_file_without_bom_or_with_crlf_reads_the_same(extract: Path, tmp_path: Path) -> None:
    header, rows = _rows(extract)
    assert extract.read_bytes()[:3] == b"\xef\xbb\xbf"
    a = read_events(extract, load_import_map(MAP))
    for other in (
        _write(tmp_path / "plain.csv", header, rows, bom=False),
        _write(tmp_path / "crlf.csv", header, rows, eol="\r\n"),
    ):
        b = read_events(other, load_import_map(MAP))
        for x, y in zip(a, b, strict=True):
            for k in x.columns:
                np.testing.assert_array_equal(x.columns[k], y.columns[k])


# --------------------------------------------------------------------------- bad input


def test_missing_column_is_one_line_naming_file_and_column(extract: Path, tmp_path: Path) -> None:
    header, rows = _rows(extract)
    i = header.index("STAB_POS")
    bad = _write(
        tmp_path / "nostab.csv", header[:i] + header[i + 1 :], [r[:i] + r[i + 1 :] for r in rows]
    )
    res = runner.invoke(app, ["import", str(bad), str(tmp_path / "s"), "--map", str(MAP)])
    assert res.exit_code != 0
    line = _error(res)
    assert "nostab.csv" in line and "'STAB_POS'" in line and "channels.de_rad" in line
    assert not (tmp_path / "s").exists()


def test_bad_cell_names_file_line_and_column(extract: Path, tmp_path: Path) -> None:
    header, rows = _rows(extract)
    rows[40][header.index("AOA")] = "n/a"
    rows[50][header.index("MACH_IC")] = ""
    bad = _write(tmp_path / "bad.csv", header, rows)
    res = runner.invoke(app, ["import", str(bad), str(tmp_path / "s"), "--map", str(MAP)])
    assert res.exit_code != 0
    assert _error(res).endswith("bad.csv: line 42: column AOA: 'n/a' is not a number")
    assert not (tmp_path / "s").exists() and not list(tmp_path.glob(".s.importing-*"))


def test_unknown_unit_names_the_map_and_column(tmp_path: Path, extract: Path) -> None:
    text = MAP.read_text().replace("{column: AOA, unit: deg}", "{column: AOA, unit: grad}")
    bad_map = tmp_path / "bad-map.yaml"
    bad_map.write_text(text)
    res = runner.invoke(app, ["import", str(extract), str(tmp_path / "s"), "--map", str(bad_map)])
    assert res.exit_code != 0
    line = _error(res)
    assert "bad-map.yaml: channels.alpha_rad: unknown unit 'grad' for column AOA" in line


def test_unknown_event_and_non_porpoise(extract: Path, tmp_path: Path) -> None:
    res = runner.invoke(
        app, ["import", str(extract), str(tmp_path / "s"), "--map", str(MAP), "--events", "2,99"]
    )
    assert res.exit_code != 0
    assert "column EVENT: no event 99 (the file has 2, 7, 8, 20)" in _error(res)
    header, rows = _rows(extract)
    for r in rows:  # event 8 held at 1.5 g: no porpoise to describe as a card
        if r[header.index("EVENT")] == "8":
            r[header.index("NZ_NORMAL_ACCEL")] = "1.5"
    steady = _write(tmp_path / "steady.csv", header, rows)
    res = runner.invoke(
        app, ["import", str(steady), str(tmp_path / "s"), "--map", str(MAP), "--events", "8"]
    )
    assert res.exit_code != 0
    assert "event 8: Nz 1.50..1.50 g does not cross 1 g both ways" in _error(res)


# --------------------------------------------------------------------------- the sortie


def test_import_makes_a_read_only_sortie_ready_for_fit_baseline(
    extract: Path, tmp_path: Path
) -> None:
    out = tmp_path / "t38"
    res = runner.invoke(app, ["import", str(extract), str(out), "--map", str(MAP)])
    assert res.exit_code == 0, res.output
    assert "next: ftplan fit-baseline" in res.output
    s = Sortie.load(out)
    assert s.source == "import" and s.is_import
    assert s.phase is Phase.FIT_BASELINE and s.n_baseline == 3
    assert s.settings.aircraft.name == "T-38A"
    tel = read_telemetry(s.slots()[0].telemetry_path)
    ev = read_events(extract, load_import_map(MAP), ["2"])[0]
    for k in ("mach", "qbar_psf", "q_rads", "fuel_left_lb", "fuel_right_lb"):
        np.testing.assert_array_equal(tel[k], ev.columns[k])  # the recorder's repr round-trips
    res = runner.invoke(app, ["fly", str(out), "--no-tui", "--source", "sim"])
    assert res.exit_code != 0 and "read-only to `ftplan fly`" in _error(res)
    res = runner.invoke(app, ["import", str(extract), str(out), "--map", str(MAP)])
    assert res.exit_code != 0 and "already exists and is not empty" in _error(res)


def test_cm_uses_the_inertia_of_each_samples_fuel(extract: Path) -> None:
    """Same rates, different fuel: Cm scales with the T-38A's fuel-dependent Iyy (P = R = 0)."""
    # the map's settings (T-38 action space and cards within its limits), as `import` loads them
    ac = load_settings(overrides=load_import_map(MAP).settings).aircraft
    ev = read_events(extract, load_import_map(MAP), ["7"])[0]
    c = dict(ev.columns)
    c["p_rads"] = np.zeros(ev.rows)
    c["r_rads"] = np.zeros(ev.rows)
    full, _ = cm_from_telemetry(c, ac)
    empty = {**c, "fuel_left_lb": np.zeros(ev.rows), "fuel_right_lb": np.zeros(ev.rows)}
    dry, method = cm_from_telemetry(empty, ac)
    assert method == "pitch_rate"
    iyy = inertia_at(ac, c, ev.rows).iyy
    iyy_dry = inertia_at(ac, empty, ev.rows).iyy
    assert iyy_dry == pytest.approx(ac.inertia_slug_ft2.iyy, abs=1.0)  # no fuel: the base
    assert np.all(iyy > iyy_dry + 500.0)  # ~2,700 lb of fuel adds ~1,000 slug ft^2
    np.testing.assert_allclose(full, dry * iyy / iyy_dry, rtol=1e-12, atol=1e-15)


@pytest.mark.slow
def test_validate_and_plan_on_an_import(t38_fitted: Path, tmp_path: Path) -> None:
    out = tmp_path / "t38"
    shutil.copytree(t38_fitted, out)
    res = runner.invoke(app, ["report", str(out), "--validate", "--json"])
    assert res.exit_code == 0, res.output
    rep = json.loads(res.stdout)
    assert [e["event"] for e in rep["events"]] == ["2", "7", "20"]
    for e in rep["events"]:
        assert 0.0 <= e["gp_coverage_2sigma"] <= 1.0 and e["gp_rmse"] > 0 and e["linear_rmse"] > 0
    assert [Path(p).name for p in rep["figures"]] == [
        "loeo_event_2.png", "loeo_event_7.png", "loeo_event_20.png"
    ]  # fmt: skip
    assert all(Path(p).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in rep["figures"])
    res = runner.invoke(app, ["plan", str(out)])
    assert res.exit_code == 0, res.output
    s = Sortie.load(out)
    card = s.read_card(s.slots()[-1])
    assert card.kind == "planned" and card.maneuver.mach in s.settings.action_space.mach
    assert card.expected_fuel_lb is not None and card.expected_fuel_lb > 0
    assert s.next_command() == f"ftplan report {out}"


def test_import_profile_lies_under_the_maps_settings(extract: Path, tmp_path: Path) -> None:
    """Without --profile the import is the base file (the shipped ftplan method) plus the map;
    --profile paper restores the paper's belief; the map's aircraft-specific settings win
    where both set a key."""
    plain, paper = tmp_path / "plain", tmp_path / "paper"
    for out, extra in ((plain, []), (paper, ["--profile", "paper"])):
        res = runner.invoke(app, ["import", str(extract), str(out), "--map", str(MAP), *extra])
        assert res.exit_code == 0, res.output
    cal, base = Sortie.load(plain).settings, Sortie.load(paper).settings
    assert (base.profile, cal.profile) == ("paper", "ftplan")
    assert (base.gp.scaling, cal.gp.scaling) == ("data", "envelope")
    assert cal.gp.optimizer == "map-lbfgsb" and base.gp.optimizer == "nelder-mead"
    assert base.gp.length_scale_prior_overrides == {}  # the paper overlay's {} replaces
    for s in (base, cal):  # the map's own values, over the profile's
        assert s.gp.max_fit_points == 500  # the profile says 300
        assert s.aircraft.name == "T-38A" and s.aircraft.envelope is not None
    res = runner.invoke(
        app, ["import", str(extract), str(tmp_path / "x"), "--map", str(MAP), "--profile", "nope"]
    )
    assert res.exit_code != 0 and "unknown profile 'nope'" in _error(res)
    assert not (tmp_path / "x").exists()
