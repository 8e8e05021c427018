"""`ftplan export` round trips: export -> read back with the user's tools -> equal to the
recorded CSVs (pandas for parquet and CSV, h5py for HDF5, as MATLAB's h5read sees it)."""

from __future__ import annotations

import datetime as dt
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from ftplan.cli import app
from ftplan.sortie.folder import Sortie
from ftplan.telemetry.recorder import read_telemetry

EXAMPLE = Path(__file__).resolve().parent.parent / "sorties" / "example"
CARD = ("mach", "gdot_up", "gdot_down", "g_peak", "g_min")


@pytest.fixture(scope="module")
def sortie_dir(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("export") / "s"
    shutil.copytree(EXAMPLE, d)
    return d


def _read(path: Path, fmt: str) -> tuple[dict[str, np.ndarray], dict[str, str], dict[str, str]]:
    """(columns, units, metadata) as a user's tool reads them."""
    if fmt == "parquet":
        import pandas as pd
        import pyarrow.parquet as pq

        df = pd.read_parquet(path)
        schema = pq.read_schema(path)
        units = {f.name: f.metadata[b"unit"].decode() for f in schema}
        meta = {k.decode(): v.decode() for k, v in schema.metadata.items() if k != b"ftplan"}
        return {c: df[c].to_numpy() for c in df.columns}, units, meta
    if fmt == "hdf5":
        import h5py

        with h5py.File(path, "r") as f:
            g = f["telemetry"]
            names = [n.decode() for n in g.attrs["columns"]]
            cols = {}
            for n in names:
                v = g[n][()]
                cols[n] = np.array([s.decode() for s in v]) if v.dtype.kind == "S" else v
            units = {n: g[n].attrs["unit"].decode() for n in names}
            meta = {
                k: (v.decode() if isinstance(v, bytes) else str(v))
                for k, v in f.attrs.items()
                if k != "units_json"
            }
        return cols, units, meta
    import json

    import pandas as pd

    df = pd.read_csv(path, comment="#", keep_default_na=False, na_values=[""])
    meta, units = {}, {}
    for line in path.read_text().splitlines():
        if not line.startswith("# "):
            break
        k, _, v = line[2:].partition(": ")
        if k == "units":
            units = json.loads(v)
        else:
            meta[k] = v
    return {c: df[c].to_numpy() for c in df.columns}, units, meta


@pytest.mark.parametrize("fmt", ["parquet", "hdf5", "csv"])
def test_round_trip_equals_the_recorded_csvs(sortie_dir, tmp_path, fmt):
    out = tmp_path / f"sortie.{ {'hdf5': 'h5'}.get(fmt, fmt) }"
    res = CliRunner().invoke(app, ["export", str(sortie_dir), str(out), "--format", fmt])
    assert res.exit_code == 0, res.output
    cols, units, meta = _read(out, fmt)
    sortie = Sortie.load(sortie_dir)
    slots = list(sortie.iter_recorded())
    assert sorted(set(cols["maneuver"].tolist())) == [s.index for s in slots]
    first_stamp = None
    for slot in slots:
        tel = read_telemetry(slot.telemetry_path)
        rows = cols["maneuver"] == slot.index
        assert rows.sum() == len(tel)
        for name in tel.channels:  # bit-identical floats, NaN where the recorder had none
            np.testing.assert_array_equal(cols[name][rows].astype(float), tel[name], err_msg=name)
            assert units[name] == tel.units[name]
        assert set(cols["maneuver_id"][rows]) == {tel.maneuver_id}
        assert set(cols["kind"][rows]) == {slot.kind}
        card = sortie.read_card(slot)
        for f in CARD:
            assert set(cols[f"card_{f}"][rows].tolist()) == {getattr(card.maneuver, f)}
        # IRIG day-of-year stamps advance with time_s within a recording
        stamps = cols["irig_time"][rows]
        day, hh, mm, ss = stamps[0].split(":")
        started = dt.datetime.fromisoformat("2026-12-12T00:00:00+00:00")
        assert int(day) == started.timetuple().tm_yday  # 12 Dec 2026 = day 346
        secs = [
            int(s.split(":")[1]) * 3600 + int(s.split(":")[2]) * 60 + float(s.split(":")[3])
            for s in stamps
        ]
        np.testing.assert_allclose(np.diff(secs), np.diff(tel["time_s"]), atol=2e-6)
        first_stamp = first_stamp or secs[0]
        np.testing.assert_allclose(
            cols["delta_irig_s"][rows].astype(float), np.array(secs) - first_stamp, atol=2e-6
        )
    assert meta["aircraft"] == "F-16" and meta["policy"] == "mcts" and meta["source"] == "sim"
    assert meta["profile"] and meta["sortie"] == "s"
    assert units["irig_time"].startswith("DDD:HH:MM:SS")


def test_export_refuses_to_overwrite_and_names_bad_input(sortie_dir, tmp_path):
    runner = CliRunner()
    out = tmp_path / "t.csv"
    assert runner.invoke(app, ["export", str(sortie_dir), str(out)]).exit_code == 0
    before = out.read_bytes()
    res = runner.invoke(app, ["export", str(sortie_dir), str(out)])
    assert res.exit_code != 0 and "exists (use --force" in res.stderr
    assert out.read_bytes() == before
    assert runner.invoke(app, ["export", str(sortie_dir), str(out), "--force"]).exit_code == 0
    res = runner.invoke(app, ["export", str(sortie_dir), str(tmp_path / "t.xlsx")])
    assert res.exit_code != 0 and "--format" in res.stderr and len(res.stderr.splitlines()) == 1
    res = runner.invoke(app, ["export", str(tmp_path / "nope"), str(tmp_path / "n.csv")])
    assert res.exit_code != 0 and len(res.stderr.splitlines()) == 1


def test_missing_library_is_one_line(sortie_dir, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "h5py", None)  # import h5py now raises ImportError
    res = CliRunner().invoke(app, ["export", str(sortie_dir), str(tmp_path / "x.h5")])
    assert res.exit_code != 0
    assert (
        res.stderr.strip()
        == "ftplan: error: --format hdf5 needs h5py: pip install 'ftplan[export]'"
    )
    assert not (tmp_path / "x.h5").exists()


def test_nothing_recorded_is_one_line(tmp_path, settings):
    Sortie.create(tmp_path / "new", "mcts", settings)
    res = CliRunner().invoke(app, ["export", str(tmp_path / "new"), str(tmp_path / "x.csv")])
    assert res.exit_code != 0 and "nothing recorded yet" in res.stderr
