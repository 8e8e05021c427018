"""The CLI through typer.testing.CliRunner: user errors are one line and a non-zero exit."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from ftplan.cli import app

runner = CliRunner()


def _run(*args: str):
    return runner.invoke(app, [str(a) for a in args], catch_exceptions=False)


def _assert_one_line_error(result, *needles: str) -> None:
    assert result.exit_code != 0
    err = result.stderr.rstrip()  # not lstrip: a blank line before the error is noise too
    assert err.startswith("ftplan: error:") and "\n" not in err, err
    assert "Traceback" not in result.output + result.stderr
    for n in needles:
        assert n in err, err


def test_help_lists_the_cycle():
    r = _run("--help")
    assert r.exit_code == 0
    cmds = ("new", "fly", "fit-baseline", "update", "plan", "report", "campaign", "status")
    for cmd in (*cmds, "export"):
        assert cmd in r.stdout
    r = _run("campaign", "--help")
    assert "--scheduler" in r.stdout and "tcp://HOST:8786" in r.stdout  # how to use a cluster


def test_new_status_json(tmp_path):
    r = _run("new", tmp_path / "s", "--policy", "fixed", "--seed", "4", "--json")
    assert r.exit_code == 0, r.output
    data = json.loads(r.stdout)
    assert data["policy"] == "fixed" and data["next_card"]["kind"] == "baseline"
    r = _run("status", tmp_path / "s", "--json")
    st = json.loads(r.stdout)
    assert st["phase"] == "fly" and st["next_command"].startswith("ftplan fly")
    r = _run("status", tmp_path / "s")
    assert "next: ftplan fly" in r.stdout


def test_new_with_a_fuel_budget_records_it(tmp_path):
    r = _run("new", tmp_path / "s", "--policy", "lookahead", "--fuel-budget", "1500",
             "--fuel-reserve", "50")  # fmt: skip
    assert r.exit_code == 0, r.output
    from ftplan.sortie.folder import Sortie

    fb = Sortie.load(tmp_path / "s").settings.fuel_budget
    assert (fb.budget_lb, fb.reserve_lb) == (1500.0, 50.0)
    _assert_one_line_error(_run("new", tmp_path / "t", "--fuel-budget", "-5"), "--fuel-budget")
    assert not (tmp_path / "t").exists()


@pytest.mark.parametrize(
    ("command", "needle"),
    [
        ("plan", "run `ftplan fly"),
        ("update", "run `ftplan fly"),
        ("fit-baseline", "run `ftplan fly"),
    ],
)
def test_wrong_phase_is_one_line(tmp_path, command, needle):
    _run("new", tmp_path / "s")
    before = sorted(p.name for p in (tmp_path / "s").rglob("*"))
    r = _run(command, tmp_path / "s")
    _assert_one_line_error(r, "phase is 'fly'", needle)
    after = sorted(p.name for p in (tmp_path / "s").rglob("*"))
    assert before == after


def test_bad_arguments(tmp_path):
    _assert_one_line_error(_run("new", tmp_path / "s", "--policy", "random"), "unknown policy")
    _run("new", tmp_path / "s")
    _assert_one_line_error(_run("new", tmp_path / "s"), "already exists")
    _assert_one_line_error(
        _run("fly", tmp_path / "s", "--source", "fs2020", "--no-tui"), "--source"
    )
    _assert_one_line_error(_run("status", tmp_path / "nope"), "no such sortie")
    _assert_one_line_error(_run("report", tmp_path / "s"), "no metrics before fit-baseline")
    _assert_one_line_error(
        _run("campaign", tmp_path / "c", "--policies", "mcts,bogus", "--runs", "1"), "bogus"
    )
    r = _run("campaign", tmp_path / "c", "--runs", "0")  # Typer's own range check
    assert r.exit_code == 2 and "Traceback" not in r.output
    _assert_one_line_error(_run("new", tmp_path / "t", "--config", tmp_path / "no.yaml"), "no.yaml")


def test_corrupt_files_are_one_line(tmp_path):
    _run("new", tmp_path / "s")
    (tmp_path / "s" / "sortie.yaml").write_text("policy: [\n")
    _assert_one_line_error(_run("status", tmp_path / "s"), "sortie.yaml", "not valid YAML")
    _run("new", tmp_path / "t")
    card = tmp_path / "t" / "maneuvers" / "01_baseline" / "card.yaml"
    card.write_text(card.read_text().replace("g_peak: 2.0", "g_peak: lots"))
    _assert_one_line_error(_run("status", tmp_path / "t"), "card.yaml", "g_peak")
    _run("new", tmp_path / "u")
    (tmp_path / "u" / "events.jsonl").write_text("{oops\n")
    _assert_one_line_error(_run("fly", tmp_path / "u", "--no-tui"), "events.jsonl", "line 1")


def test_port_out_of_range_is_refused_before_anything_moves(tmp_path):
    # --port 99999 was an OverflowError traceback from bind() (fly) or packets sent nowhere (sim)
    from ftplan.sim.sender import SenderError, XPlaneSender
    from ftplan.telemetry.listener import Listener, ListenerError

    _run("new", tmp_path / "s")
    for args in (("fly", tmp_path / "s", "--no-tui", "--port", "99999"), ("sim", "--port", "0")):
        r = _run(*args)
        assert r.exit_code == 2 and "--port" in r.stderr and "Traceback" not in r.output
    with pytest.raises(ListenerError, match="99999: not a port"):
        Listener("127.0.0.1", 99999).start()
    with pytest.raises(SenderError, match="not a port"):
        XPlaneSender("127.0.0.1", 99999)


@pytest.mark.parametrize("flag", ["--duration", "--realtime"])
@pytest.mark.parametrize("value", ["-5", "0", "nan"])
def test_nonpositive_duration_or_speed_records_nothing(tmp_path, flag, value):
    _run("new", tmp_path / "s")
    _assert_one_line_error(_run("fly", tmp_path / "s", "--no-tui", flag, value), flag, "positive")
    assert not (tmp_path / "s" / "maneuvers" / "01_baseline" / "telemetry.csv").exists()


def test_campaign_failure_is_one_unwrapped_line(tmp_path):
    # rich wrapped "sortie X failed: <long path>: not valid YAML at line\n2" at 80 columns
    sortie = tmp_path / "a-rather-long-campaign-folder-name" / "ftplan-mcts-00"
    _run("new", sortie, "--source", "sim")
    (sortie / "sortie.yaml").write_text("policy: [\n")
    r = _run("campaign", sortie.parent, "--policies", "mcts", "--runs", "1")
    assert r.exit_code != 0 and "Traceback" not in r.output
    (line,) = [ln for ln in r.stderr.splitlines() if "failed:" in ln]
    assert (
        line.startswith("ftplan: sortie ftplan-mcts-00 failed:")
        and "not valid YAML at line 2" in line
    )


def test_json_output_survives_nan_and_inf(capsys):
    # a hand-edited debrief (U: .nan / .inf) crashed `report --json` with a ValueError
    # traceback: numpy NaN slipped past _plain and strict JSON has no infinities
    import math

    import numpy as np

    from ftplan.cli import _print_json

    _print_json({"a": np.float64("nan"), "b": [math.inf, np.float32(-np.inf)], "c": 1.5})
    assert json.loads(capsys.readouterr().out) == {"a": None, "b": [None, None], "c": 1.5}


def test_busy_port_is_one_line(tmp_path):
    import socket

    _run("new", tmp_path / "s")
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    try:
        port = s.getsockname()[1]
        r = _run("fly", tmp_path / "s", "--no-tui", "--host", "127.0.0.1", "--port", port)
        _assert_one_line_error(r, "already in use")
    finally:
        s.close()
    assert not (tmp_path / "s" / "maneuvers" / "01_baseline" / "telemetry.csv").exists()


def test_headless_xplane_recording_over_udp(tmp_path):
    """fly --no-tui --source xplane records what arrives, stops after --duration."""
    import socket
    import threading
    import time

    from ftplan.telemetry.channels import empty_frame
    from ftplan.telemetry.xplane import default_config, encode_frame

    _run("new", tmp_path / "s")
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    probe.bind(("127.0.0.1", 0))
    port = probe.getsockname()[1]
    probe.close()
    stop = threading.Event()
    cfg = default_config()

    def xplane() -> None:
        tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        f = empty_frame()
        f.update(mach=0.5, nz_g=1.0, alt_ft=15000.0, fuel_lb=5000.0, qbar_psf=200.0)
        while not stop.is_set():
            tx.sendto(encode_frame(f, cfg), ("127.0.0.1", port))
            time.sleep(0.05)
        tx.close()

    th = threading.Thread(target=xplane, daemon=True)
    th.start()
    try:
        r = _run("fly", tmp_path / "s", "--no-tui", "--host", "127.0.0.1", "--port", port,
                 "--duration", "1.5", "--json", "--xplane", "11")  # fmt: skip
    finally:
        stop.set()
        th.join()
    assert r.exit_code == 0, r.output + r.stderr
    summary = json.loads(r.stdout)  # the readout went to stderr
    assert summary["source"] == "xplane" and summary["reason"] == "duration"
    assert "frames" in r.stderr
    csv = tmp_path / "s" / "maneuvers" / "01_baseline" / "telemetry.csv"
    assert csv.exists() and len(csv.read_text().splitlines()) > 5
    st = json.loads(_run("status", tmp_path / "s", "--json").stdout)
    assert st["phase"] == "update"
    _assert_one_line_error(_run("fly", tmp_path / "s", "--no-tui"), "already recorded", "--force")


@pytest.mark.slow
def test_fly_on_the_standin_then_update(tmp_path):
    _run("new", tmp_path / "s", "--source", "sim")
    r = _run("fly", tmp_path / "s", "--no-tui", "--json")
    assert r.exit_code == 0, r.stderr
    rec = json.loads(r.stdout)
    assert rec["source"] == "sim" and rec["reason"] == "complete" and rec["frames"] > 50
    r = _run("update", tmp_path / "s", "--json")
    d = json.loads(r.stdout)
    assert d["index"] == 1 and d["dU"] is None and d["nz_rms_error_g"] < 0.3
    assert "ftplan fly" in _run("status", tmp_path / "s").stdout  # baseline 2 next


@pytest.mark.slow
def test_sim_command_looks_like_xplane(tmp_path):
    """`ftplan sim` flies a card and streams X-Plane DATA that the listener decodes."""
    from ftplan.telemetry.listener import Listener

    _run("new", tmp_path / "s", "--source", "xplane")
    frames = []
    with Listener("127.0.0.1", 0) as listener:
        listener.subscribe(frames.append)
        r = _run("sim", tmp_path / "s", "--port", listener.port, "--realtime", "0",
                 "--hold-after", "0")  # fmt: skip
        import time

        deadline = time.monotonic() + 3.0
        while time.monotonic() < deadline and len(frames) < 100:
            time.sleep(0.05)
    assert r.exit_code == 0, r.stderr
    assert "porpoise" in r.stdout
    assert len(frames) > 100 and all(0.3 < f["mach"] < 0.7 for f in frames[-20:])


@pytest.mark.slow
def test_ctrl_c_during_fly_saves_what_it_has(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    _run("new", tmp_path / "s", "--source", "sim")
    code = "from ftplan.cli import app; app(prog_name='ftplan')"
    p = subprocess.Popen(
        [sys.executable, "-c", code, "fly", str(tmp_path / "s"), "--no-tui", "--realtime", "2"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),  # a shell may ignore it
    )
    csv = tmp_path / "s" / "maneuvers" / "01_baseline" / "telemetry.csv"
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and (not csv.exists() or csv.stat().st_size < 2000):
        time.sleep(0.1)  # wait until the porpoise is being recorded
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=30)
    assert p.returncode == 130 and "Traceback" not in err and "interrupted" in err
    rec = json.loads(_run("status", tmp_path / "s", "--json").stdout)
    assert rec["phase"] == "update"
    summary = (tmp_path / "s" / "maneuvers" / "01_baseline" / "recording.yaml").read_text()
    assert "reason: interrupted" in summary and len(csv.read_text().splitlines()) > 5


def test_profile_recorded_and_shown(tmp_path):
    import yaml

    r = _run("new", tmp_path / "d", "--json")  # default: the ftplan profile
    assert r.exit_code == 0 and json.loads(r.stdout)["profile"] == "ftplan"
    r = _run("new", tmp_path / "p", "--profile", "paper")
    assert r.exit_code == 0 and "profile paper" in r.stdout
    for name, profile in (("d", "ftplan"), ("p", "paper")):
        assert yaml.safe_load((tmp_path / name / "sortie.yaml").read_text())["profile"] == profile
        assert yaml.safe_load((tmp_path / name / "config.yaml").read_text())["profile"] == profile
        st = _run("status", tmp_path / name, "--json")
        assert json.loads(st.stdout)["profile"] == profile
    assert "profile paper" in _run("status", tmp_path / "p").stdout


@pytest.mark.parametrize(
    "args",
    [
        ("new", "{tmp}/x", "--profile", "nope"),
        ("campaign", "{tmp}/c", "--profiles", "paper,nope", "--runs", "1"),
        ("campaign", "{tmp}/c", "--profiles", ",", "--runs", "1"),
    ],
)
def test_bad_profile_is_one_line(tmp_path, args):
    r = _run(*(a.format(tmp=tmp_path) for a in args))
    _assert_one_line_error(r, "profile")
    assert not (tmp_path / "x").exists() and not any((tmp_path / "c").glob("*-*"))


def test_status_notes_a_retired_key_of_an_older_snapshot(tmp_path):
    """The committed samples' snapshots predate the retirement of mcts.seed: status says it
    was ignored (one line), and the JSON interface is unchanged."""
    import shutil
    from pathlib import Path

    d = tmp_path / "planned"
    shutil.copytree(Path(__file__).parent / "samples" / "planned", d)
    r = _run("status", d)
    assert r.exit_code == 0
    (note,) = [ln for ln in r.stdout.splitlines() if ln.startswith("note: ")]
    assert "mcts.seed ignored" in note
    st = json.loads(_run("status", d, "--json").stdout)
    assert "mcts.seed" not in json.dumps(st) and st["phase"] == "fly"


def test_an_abort_is_one_line_not_a_traceback(tmp_path, monkeypatch, capsys):
    """typer's vendored click has no exceptions.Abort: naming it there turned every abort (and
    a SystemExit passing by, e.g. rich's on a closed pipe) into an AttributeError traceback."""
    import typer
    import typer.main

    import ftplan.cycle

    def abort(sortie):
        raise typer.Abort()

    monkeypatch.setattr(ftplan.cycle, "status", abort)
    d = tmp_path / "s"
    assert _run("new", d, "--source", "sim").exit_code == 0
    with pytest.raises(SystemExit) as e:
        typer.main.get_command(app).main(["status", str(d)], standalone_mode=True)
    assert e.value.code == 1
    assert capsys.readouterr().err == "ftplan: aborted\n"


def test_version_is_one_line_and_exit_0():
    from ftplan import __version__

    r = _run("--version")
    assert r.exit_code == 0, r.output
    assert r.stdout == f"ftplan {__version__}\n"


def test_completion_shows_and_installs(tmp_path):
    r = _run("--show-completion", "bash")
    assert r.exit_code == 0, r.output
    assert "complete " in r.stdout and "COMP_WORDS" in r.stdout  # a bash completion script
    home = tmp_path / "home"
    home.mkdir()
    r = runner.invoke(app, ["--install-completion", "bash"], env={"HOME": str(home)})
    assert r.exit_code == 0, r.output
    assert "completion" in (home / ".bashrc").read_text()  # sources the installed script


def test_no_flag_shows_a_type_in_help():
    import typer.main

    names = ["", *typer.main.get_command(app).commands]
    for name in names:
        r = _run(*([name] if name else []), "--help")
        assert r.exit_code == 0, (name, r.output)
        assert "<bool>" not in r.stdout, f"ftplan {name} --help shows <bool>"
    assert "<int range>" in _run("fly", "--help").stdout  # options with a value keep theirs
