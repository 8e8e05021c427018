"""The sortie folder: round trip, phases, atomic writes, corrupt files give one line."""

from __future__ import annotations

import dataclasses
import os

import numpy as np
import pytest

from ftplan.core.errors import SortieError
from ftplan.core.fileio import atomic_write_bytes, atomic_write_npz, move_aside, read_npz
from ftplan.sortie.folder import Card, Phase, Sortie


def _card(sortie: Sortie, index: int) -> Card:
    m = sortie.settings.baseline[index - 1]
    return Card(index, "baseline", index, 3, m, expected_duration_s=12.0)


def test_create_load_round_trip(tmp_path, settings):
    s = Sortie.create(tmp_path / "s", "greedy", settings, seed=7, source="sim")
    back = Sortie.load(tmp_path / "s")
    assert back.info == s.info
    assert back.info.policy == "greedy" and back.info.seed == 7 and back.info.source == "sim"
    # the config snapshot reloads to the same settings
    assert dataclasses.replace(back.settings, source="") == dataclasses.replace(settings, source="")
    assert back.phase is Phase.FLY
    assert [e["event"] for e in back.events()] == ["created"]


def test_card_round_trip_and_phases(tmp_path, settings):
    s = Sortie.create(tmp_path / "s", "mcts", settings)
    card = _card(s, 1)
    slot = s.write_card(card)
    assert slot.path.name == "01_baseline"
    assert Sortie.load(s.path).read_card(slot) == card
    assert s.phase is Phase.FLY
    slot.telemetry_path.write_text("time_s\n0\n")
    assert s.phase is Phase.UPDATE
    slot.debrief_path.write_text("index: 1\n")
    assert s.phase is Phase.FLY  # next baseline card
    with pytest.raises(SortieError, match="phase is 'fly'.*ftplan fly"):
        s.require_phase("plan", Phase.PLAN)


def test_phase_reaches_fit_plan_done(tmp_path, settings):
    s = Sortie.create(tmp_path / "s", "fixed", dataclasses.replace(settings, planner_maneuvers=1))
    for i in (1, 2, 3):
        slot = s.write_card(_card(s, i))
        slot.telemetry_path.write_text("x\n")
        slot.debrief_path.write_text("x: 1\n")
    assert s.phase is Phase.FIT_BASELINE
    (s.model.dir / "gp.npz").write_bytes(b"")
    assert s.phase is Phase.PLAN
    m = settings.fixed_card[0]
    slot = s.write_card(Card(4, "planned", 1, 1, m, 10.0, 50.0, "first card"))
    assert slot.path.name == "04_planned"
    slot.telemetry_path.write_text("x\n")
    slot.debrief_path.write_text("x: 1\n")
    assert s.phase is Phase.DONE
    with pytest.raises(SortieError, match="complete"):
        s.require_phase("fly", Phase.FLY)


def test_refuses_existing_folder_and_bad_policy(tmp_path, settings):
    Sortie.create(tmp_path / "s", "mcts", settings)
    with pytest.raises(SortieError, match="already exists"):
        Sortie.create(tmp_path / "s", "mcts", settings)
    with pytest.raises(SortieError, match="unknown policy"):
        Sortie.create(tmp_path / "t", "random", settings)


def test_recorded_card_cannot_change(tmp_path, settings):
    s = Sortie.create(tmp_path / "s", "mcts", settings)
    slot = s.write_card(_card(s, 1))
    slot.telemetry_path.write_text("time_s\n")
    with pytest.raises(SortieError, match="already recorded"):
        s.write_card(_card(s, 1))


@pytest.mark.parametrize(
    ("file", "text", "match"),
    [
        ("sortie.yaml", "policy: [unclosed", "not valid YAML"),
        ("sortie.yaml", "- a list\n", "expected a mapping"),
        ("sortie.yaml", None, "policy: 'bogus' is not one of"),
        ("config.yaml", "flight: 3\n", "config.yaml"),
        ("events.jsonl", '{"event": "created"}\n{not json\n', "line 2 is not valid JSON"),
        ("sortie.yaml", b"\x85\xff\x00policy", "sortie.yaml: not a text file"),
        ("config.yaml", b"\xbc\x01garbage", "config.yaml: not a text file"),
        ("events.jsonl", b'{"event": "created"}\n\xbc\xff\n', "line 2 is not valid JSON"),
    ],
)
def test_corrupt_files_give_one_line(tmp_path, settings, file, text, match):
    s = Sortie.create(tmp_path / "s", "mcts", settings)
    p = s.path / file
    if text is None:
        p.write_text(p.read_text().replace("policy: mcts", "policy: bogus"))
    elif isinstance(text, bytes):  # binary garbage: must not be a UnicodeDecodeError traceback
        p.write_bytes(text)
    else:
        p.write_text(text)
    with pytest.raises(SortieError, match=match) as e:
        Sortie.load(s.path)
    assert "\n" not in str(e.value)


def test_torn_last_event_line_is_ignored_and_cut_before_the_next(tmp_path, settings):
    # A process killed while appending leaves half a line with no newline: the folder still
    # loads, and the next event starts on its own line instead of gluing onto the fragment.
    s = Sortie.create(tmp_path / "s", "mcts", settings)
    p = s.path / "events.jsonl"
    with open(p, "a") as f:
        f.write('{"time": "x", "ev')
    assert [e["event"] for e in Sortie.load(s.path).events()] == ["created"]
    s.log("after")
    assert [e["event"] for e in Sortie.load(s.path).events()] == ["created", "after"]
    assert p.read_text().endswith("\n")


def test_deleted_recording_or_debrief_is_one_line_not_a_wrong_phase(tmp_path, settings):
    # A deleted telemetry.csv under a debrief made the phase 'fly' again (the card would be
    # flown into a folder that is already debriefed); a deleted earlier debrief sent the
    # sortie back to 'fly' as well. Both are now reported, naming the missing file.
    s = Sortie.create(tmp_path / "s", "mcts", settings)
    for i in (1, 2):
        slot = s.write_card(_card(s, i))
        slot.telemetry_path.write_text("t\n")
        slot.debrief_path.write_text("index: 1\n")
    first, second = s.slots()
    second.telemetry_path.unlink()
    with pytest.raises(SortieError, match="02_baseline/telemetry.csv: missing although debrief"):
        Sortie.load(s.path)
    second.telemetry_path.write_text("t\n")
    first.debrief_path.unlink()
    with pytest.raises(SortieError, match="01_baseline/debrief.yaml: missing although later"):
        Sortie.load(s.path)


def test_hand_edited_card_and_folder_names(tmp_path, settings):
    s = Sortie.create(tmp_path / "s", "mcts", settings)
    slot = s.write_card(_card(s, 1))
    slot.card_path.write_text(slot.card_path.read_text().replace("mach: 0.5", "mach: fast"))
    with pytest.raises(SortieError, match=r"card.yaml: maneuver.*mach"):
        s.read_card(slot)
    (s.path / "maneuvers" / "05_planned").mkdir()
    with pytest.raises(SortieError, match="out of sequence"):
        Sortie.load(s.path)


def test_atomic_write_leaves_old_file_on_failure(tmp_path, monkeypatch):
    target = tmp_path / "f.bin"
    atomic_write_bytes(target, b"old")

    def boom(*_a, **_k):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError):
        atomic_write_bytes(target, b"new")
    monkeypatch.undo()
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["f.bin"]  # no temp file left behind


def test_atomic_write_to_an_unwritable_folder_names_the_target(tmp_path, monkeypatch):
    # read-only folder: the error named the random .f.bin.XXXX.tmp, not the file being written
    import errno
    import tempfile

    def refuse(*_a, **_k):
        raise OSError(errno.EROFS, "Read-only file system", str(tmp_path / ".f.bin.x.tmp"))

    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    with pytest.raises(OSError) as e:
        atomic_write_bytes(tmp_path / "f.bin", b"new")
    assert e.value.filename == str(tmp_path / "f.bin") and "Read-only" in e.value.strerror


def test_npz_round_trip_and_corruption(tmp_path):
    p = tmp_path / "a.npz"
    atomic_write_npz(p, x=np.arange(5.0))
    assert np.array_equal(read_npz(p, ("x",))["x"], np.arange(5.0))
    with pytest.raises(SortieError, match="missing array"):
        read_npz(p, ("x", "y"))
    p.write_bytes(b"PK\x03\x04garbage")
    with pytest.raises(SortieError, match="a.npz"):
        read_npz(p)


def test_move_aside_keeps_the_data(tmp_path):
    p = tmp_path / "telemetry.csv"
    p.write_text("rows\n")
    dest = move_aside(p)
    assert not p.exists()
    assert dest.parent.name == "discarded" and dest.read_text() == "rows\n"
