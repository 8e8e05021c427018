"""Output that survives a pipe (issue 25 item 6): the CLI run as a user runs it, stdout a pipe,
on sortie folders and a small campaign folder: no cell or header cut to "…", no line broken."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "sorties" / "example"
SAMPLES = ROOT / "tests" / "samples"

# Headers Rich cut when the page was narrower than the table (docs/campaign-experiment-*.txt).
SORTIE_HEADERS = ("ΔU/fuel ×1e-4", "held-out RMSE", "pred. fuel", "fuel pred/flown lb")
CAMPAIGN_HEADERS = (
    "ΔU/fuel (×10⁻⁴)", "RMSE red./fuel (×10⁻⁶)", "RMSE end/base", "RMSE all grid",
    "ΔU(F)/F (×10⁻⁴)", "RMSE red.(F)/F (×10⁻⁶)", "MCTS-wIVR", "Greedy-wIVR", "Fixed card",
)  # fmt: skip


def _ftplan(*args: str | Path) -> subprocess.CompletedProcess[str]:
    """`ftplan ARGS | cat`: this checkout's CLI with stdout and stderr pipes."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.pop("COLUMNS", None)
    return subprocess.run(
        [sys.executable, "-m", "ftplan.cli", *map(str, args)],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )


@pytest.fixture(scope="module")
def campaign_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Three sorties under three policies: the many-sortie report with its widest tables."""
    out = tmp_path_factory.mktemp("campaign")
    for policy in ("mcts", "greedy", "fixed"):
        shutil.copytree(EXAMPLE, out / f"{policy}-00")
        meta_path = out / f"{policy}-00" / "sortie.yaml"
        meta = yaml.safe_load(meta_path.read_text())
        meta["policy"] = policy
        meta_path.write_text(yaml.safe_dump(meta))
    return out


@pytest.mark.parametrize("sortie", [SAMPLES / "planned", EXAMPLE], ids=["planned", "example"])
def test_sortie_report_in_a_pipe_cuts_nothing(sortie: Path) -> None:
    r = _ftplan("report", sortie)
    assert r.returncode == 0, r.stderr
    assert "…" not in r.stdout, r.stdout
    for header in SORTIE_HEADERS:
        assert header in r.stdout, header
    assert "cards by Mach" in r.stdout


def test_campaign_report_in_a_pipe_cuts_nothing(campaign_dir: Path) -> None:
    r = _ftplan("report", campaign_dir)
    assert r.returncode == 0, r.stderr
    assert "…" not in r.stdout, r.stdout
    for header in CAMPAIGN_HEADERS:
        assert header in r.stdout, header


def test_report_txt_cuts_nothing(campaign_dir: Path) -> None:
    """The text a campaign saves as OUT/report.txt."""
    from ftplan.report import build_report

    text = build_report([campaign_dir]).text()
    assert "…" not in text
    for header in CAMPAIGN_HEADERS:
        assert header in text, header


def test_a_long_console_line_stays_one_line_in_a_pipe() -> None:
    """`fly --no-tui` prints one status line per tick; a pipe or log must get it whole."""
    line = (
        "  t  12.4 s  frames   62  link " + "receiving 5.0 pkt/s, 62 frames " * 8 + "alt 15000 ft"
    )
    code = f"from ftplan.cli.base import out; out.print({line!r}, markup=False)"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    assert r.stdout == line + "\n"
