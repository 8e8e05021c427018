"""Issue 10, items 5-7 as a hostile or unlucky user meets them: a second writer on a live
sortie (real processes), YAML bombs, devices and FIFOs where files belong, and the error
paths (hand-edited debrief, a deleted model, Typer's usage errors, a header-only CSV).
Every refused command leaves recorded telemetry byte for byte as it was."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from test_ingest_checks import _run, checksums, one_line_error, porpoise_rows, record

from ftplan import cycle as wf
from ftplan.core.errors import SortieError
from ftplan.sortie.folder import Sortie
from ftplan.sortie.lock import LOCK_FILE, sortie_lock

pytestmark = pytest.mark.timeout(120)

BOMB = """\
a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]
b: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a]
c: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b]
d: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c]
e: &e [*d,*d,*d,*d,*d,*d,*d,*d,*d]
f: &f [*e,*e,*e,*e,*e,*e,*e,*e,*e]
g: &g [*f,*f,*f,*f,*f,*f,*f,*f,*f]
h: &h [*g,*g,*g,*g,*g,*g,*g,*g,*g]
i: &i [*h,*h,*h,*h,*h,*h,*h,*h,*h]
"""


@pytest.fixture
def sortie(tmp_path, settings) -> Sortie:
    s = Sortie.create(tmp_path / "s", "fixed", settings, source="xplane")
    wf.next_card(s)
    return s


# --------------------------------------------------------------------------- item 5: the lock


def _wait_for(pred, timeout=30.0) -> None:
    end = time.monotonic() + timeout
    while not pred():
        assert time.monotonic() < end, "timed out"
        time.sleep(0.05)


def test_a_second_writer_on_a_live_fly_gets_one_line_naming_the_pid(sortie):
    """Item 5: `update` during a live fly ingested half the rows and marked the card done;
    `fly --force` moved the growing recording aside. Now both are refused; after the fly is
    SIGKILLed the kernel has released the lock and the header-only CSV it left has one way
    out, named alike by status, update and fly."""
    fly = subprocess.Popen(
        [sys.executable, "-m", "ftplan.cli", "fly", str(sortie.path), "--no-tui",
         "--host", "127.0.0.1", "--port", "0", "--duration", "60"],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
    )  # fmt: skip
    csv = sortie.slot_for(1).telemetry_path
    try:
        lock = sortie.path / LOCK_FILE
        _wait_for(lambda: csv.exists() and lock.read_text().startswith(f"{fly.pid} "))
        before = checksums(sortie.path)
        for args in (("update",), ("fly", "--no-tui", "--force"), ("plan",), ("fit-baseline",)):
            one_line_error(_run(args[0], sortie.path, *args[1:]), "`ftplan fly`", str(fly.pid))
        assert checksums(sortie.path) == before and csv.exists()
        assert not (sortie.path / "maneuvers" / "01_baseline" / "discarded").exists()
    finally:
        fly.send_signal(signal.SIGKILL)
        fly.wait(10)
    assert b"Traceback" not in fly.stderr.read()
    r = _run("status", sortie.path)
    assert f"next: ftplan fly {sortie.path} --force" in r.stdout, r.stdout
    one_line_error(_run("update", sortie.path), f"ftplan fly {sortie.path} --force")
    one_line_error(_run("fly", sortie.path, "--no-tui"), f"ftplan fly {sortie.path} --force")


def test_the_lock_is_released_when_its_holder_ends(sortie):
    busy = rf"in use by `ftplan update` \(PID {os.getpid()}\)"
    with sortie_lock(sortie.path, "update"), pytest.raises(SortieError, match=busy):  # noqa: SIM117
        with sortie_lock(sortie.path, "plan"):
            pass
    with sortie_lock(sortie.path, "plan"):  # released
        pass


# --------------------------------------------------------------------------- item 6: bounded


@pytest.mark.parametrize("target", ["sortie.yaml", "config.yaml", "card.yaml"])
def test_a_yaml_bomb_is_one_quick_line(sortie, target):
    """Item 6: a 485-byte anchor bomb ran ~40 s into a MemoryError traceback."""
    path = sortie.slot_for(1).card_path if target == "card.yaml" else sortie.path / target
    path.write_text(BOMB)
    t0 = time.monotonic()
    err = one_line_error(_run("status", sortie.path), target, "anchors/aliases")
    assert time.monotonic() - t0 < 5 and len(err) < 400


def test_a_yaml_bomb_in_a_debrief_is_one_line(sortie, settings):
    record(sortie, porpoise_rows(wf.next_card(sortie).maneuver, settings.flight))
    wf.update(sortie)
    slot = sortie.slots()[0]
    slot.debrief_path.write_text(BOMB)
    with pytest.raises(SortieError, match="debrief.yaml: YAML anchors/aliases"):
        sortie.read_debrief(slot)


def test_an_error_quotes_at_most_80_characters_of_a_value(sortie):
    p = sortie.path / "sortie.yaml"
    data = yaml.safe_load(p.read_text())
    p.write_text(yaml.safe_dump(dict(data, policy="x" * 500_000)))
    err = one_line_error(_run("status", sortie.path), "sortie.yaml", "policy")
    assert len(err) < 300 and "x" * 70 in err and "x" * 81 not in err


def test_an_oversized_yaml_file_is_refused(sortie):
    (sortie.path / "config.yaml").write_text("# " + "x" * 2_000_000 + "\n")
    one_line_error(_run("status", sortie.path), "config.yaml", "bytes")


@pytest.mark.parametrize("kind", ["dev_zero", "fifo"])
def test_devices_and_fifos_are_not_files(tmp_path, settings, kind):
    """Item 6: `aircraft: /dev/zero` was a MemoryError traceback, a FIFO hung forever."""
    if kind == "fifo":
        target = tmp_path / "pipe.yaml"
        os.mkfifo(target)
    else:
        target = Path("/dev/zero")
    cfg = tmp_path / "cfg.yaml"
    base = yaml.safe_load((Path(settings.source)).read_text())
    base["aircraft"] = str(target)
    base["mean_coefficients"] = str(Path(settings.source).parent / base["mean_coefficients"])
    cfg.write_text(yaml.safe_dump(base))
    t0 = time.monotonic()
    one_line_error(_run("new", tmp_path / "s", "--config", cfg), str(target), "not a regular file")
    assert time.monotonic() - t0 < 10


def test_a_fifo_in_place_of_the_telemetry_is_one_line(sortie, settings):
    csv = sortie.slot_for(1).telemetry_path
    os.mkfifo(csv)
    one_line_error(_run("update", sortie.path), "telemetry.csv", "not a regular file")


# --------------------------------------------------------------------------- item 7: errors


USAGE_ERRORS = [
    ("campaign", "{d}/c", "--runs", "-1"),
    ("campaign", "{d}/c", "--runs", "0"),
    ("campaign", "{d}/c", "--workers", "0"),
    ("campaign", "{d}/c", "--planner-maneuvers", "-2"),
    ("campaign", "{d}/c", "--runs", "many"),
    ("campaign",),
    ("fly", "{s}", "--port", "70000"),
    ("fly", "{s}", "--port", "-1"),
    ("fly", "{s}", "--port", "abc"),
    ("fly", "{s}", "--duration", "soon"),
    ("fly",),
    ("sim", "--port", "0"),
    ("sim", "--realtime", "-1"),
    ("update",),
    ("status", "{s}", "--bogus"),
    ("new", "{d}/n", "--seed", "x"),
    ("report",),
    ("nosuchcommand",),
]


@pytest.mark.parametrize("args", USAGE_ERRORS, ids=lambda a: " ".join(a))
def test_typer_usage_errors_are_one_line(sortie, args):
    """Item 7: 18 kinds of bad argument printed Typer's 5-line box."""
    argv = [a.format(d=sortie.path.parent, s=sortie.path) for a in args]
    r = _run(*argv)
    assert r.exit_code == 2
    err = one_line_error(r)
    assert "--help" in err


def test_privileged_port_is_refused(sortie):
    one_line_error(_run("fly", sortie.path, "--no-tui", "--port", "1"), "--port", "privileged")


@pytest.mark.slow
def test_hand_edited_debrief_and_deleted_model_are_one_line(tmp_path, settings):
    """Item 7: `U: "abc"` was a TypeError traceback at update; deleting model/gp.npz made
    status say fit-baseline, which rebuilt the model from the baselines alone."""
    import dataclasses

    s = Sortie.create(
        tmp_path / "s", "fixed", dataclasses.replace(settings, planner_maneuvers=2), source="sim"
    )
    for _ in range(3):
        record(s, porpoise_rows(wf.next_card(s).maneuver, settings.flight))
        wf.update(s)
    wf.fit_baseline(s)
    wf.plan(s)
    record(s, porpoise_rows(wf.next_card(s).maneuver, settings.flight))
    d3 = s.slots()[2].debrief_path
    d3.write_text(d3.read_text() + "U: abc\n")
    before = checksums(s.path)
    gp = s.model.belief_file().read_bytes()
    one_line_error(_run("update", s.path), "03_baseline/debrief.yaml", "U")
    assert checksums(s.path) == before and s.model.belief_file().read_bytes() == gp
    d3.write_text(d3.read_text().replace("U: abc\n", ""))
    assert _run("update", s.path).exit_code == 0
    s.model.belief_file().unlink()
    for cmd in ("status", "plan", "fit-baseline", "update"):
        one_line_error(_run(cmd, s.path), "model/gp.npz", "missing although planned")
    assert not any(e["event"] == "fit_baseline" for e in s.events()[-3:])
