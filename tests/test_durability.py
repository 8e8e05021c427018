"""Where ftplan forces bytes to disk (ftplan.durability): every write path fsyncs by default;
inside sync_deferred (a campaign's stand-in sortie) none does, and leaving it syncs once."""

from __future__ import annotations

import os

import numpy as np
import pytest

from ftplan.belief.gp import GPBelief
from ftplan.core import durability
from ftplan.core.fileio import atomic_write_text, read_mapping
from ftplan.sortie.eventlog import append_event
from ftplan.telemetry.recorder import Recorder, read_telemetry


@pytest.fixture
def syncs(monkeypatch) -> dict[str, int]:
    calls = {"fsync": 0, "sync": 0}

    def fsync(fd: int) -> None:
        calls["fsync"] += 1

    def sync() -> None:
        calls["sync"] += 1

    monkeypatch.setattr(os, "fsync", fsync)
    monkeypatch.setattr(os, "sync", sync)
    return calls


def _write_everything(tmp_path, settings) -> None:
    atomic_write_text(tmp_path / "card.yaml", "mach: 0.5\n")
    append_event(tmp_path / "events.jsonl", "flown", {"index": 1})
    rng = np.random.default_rng(0)
    x = rng.random((20, 8))
    GPBelief.from_settings(x, x[:, 0], settings, np.full(8, 0.5), 0.3).to_npz(tmp_path / "gp.npz")
    rec = Recorder(tmp_path / "telemetry.csv", "M0.50")
    rec.write({"time_s": 0.0, "mach": 0.5})
    rec.close()


def test_every_write_path_fsyncs_by_default(tmp_path, settings, syncs) -> None:
    _write_everything(tmp_path, settings)
    # file + folder for the atomic write; the log append; the belief; the recorder's close
    assert syncs["fsync"] >= 5 and syncs["sync"] == 0


def test_deferred_writes_skip_fsync_and_sync_once_on_leaving(tmp_path, settings, syncs) -> None:
    with durability.sync_deferred():
        with durability.sync_deferred():  # nested: only the outermost exit syncs
            _write_everything(tmp_path, settings)
        assert syncs == {"fsync": 0, "sync": 0}
    assert syncs == {"fsync": 0, "sync": 1}
    # the files are whole: atomic renames and appends do not depend on fsync
    assert read_mapping(tmp_path / "card.yaml") == {"mach": 0.5}
    assert read_telemetry(tmp_path / "telemetry.csv")["mach"][0] == 0.5
    assert GPBelief.from_npz(tmp_path / "gp.npz").n == 20
    atomic_write_text(tmp_path / "after.txt", "x")  # and fsync is back afterwards
    assert syncs["fsync"] == 2


def test_leaving_by_an_exception_still_syncs(syncs) -> None:
    with pytest.raises(RuntimeError), durability.sync_deferred():
        raise RuntimeError("a sortie failed")
    assert syncs["sync"] == 1 and not durability._deferred


def test_campaign_job_flies_its_sortie_with_syncs_deferred(monkeypatch, syncs) -> None:
    from ftplan.campaign import run as campaign

    seen = []

    def fly(job: object) -> str:
        seen.append(durability._deferred)
        return "p"

    monkeypatch.setattr(campaign, "fly_sortie", fly)
    assert campaign._run_job(object()) == ("p", None)  # type: ignore[arg-type]
    assert seen == [1] and syncs["sync"] == 1
