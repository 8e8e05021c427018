"""`ftplan campaign` is not silent until its first sortie ends (issue 25 item 7): a heading
line soon after the start, then the cards recorded so far, read from OUT."""

from __future__ import annotations

import time
from pathlib import Path

from ftplan.cli.campaign_progress import CampaignProgress, cards_recorded


class _Status:
    def __init__(self) -> None:
        self.texts: list[str] = []

    def update(self, text: str) -> None:
        self.texts.append(text)


def _record(out: Path, sortie: str, card: str) -> None:
    d = out / sortie / "maneuvers" / card
    d.mkdir(parents=True)
    (d / "telemetry.csv").write_text("time_s\n0.0\n")


def test_heartbeat_counts_the_cards_on_disk(tmp_path, capsys) -> None:
    _record(tmp_path, "ftplan-mcts-00", "01_baseline")
    _record(tmp_path, "ftplan-mcts-00", "02_baseline")
    _record(tmp_path, "ftplan-fixed-00", "01_baseline")
    (tmp_path / "ftplan-fixed-00" / "maneuvers" / "02_baseline").mkdir()  # not recorded yet
    assert cards_recorded(tmp_path) == 3
    status = _Status()
    with CampaignProgress(status, tmp_path, "2 sorties in 2 processes", 2, log=True,
                          first_s=0.01, every_s=0.01) as progress:  # fmt: skip
        deadline = time.monotonic() + 30.0
        while not any("cards recorded" in t for t in status.texts):
            assert time.monotonic() < deadline, status.texts
            time.sleep(0.01)
        progress.finished(1, 2, "ftplan-mcts-00")
    err = capsys.readouterr().err.splitlines()
    assert "flying 2 sorties in 2 processes into" in err[0]
    assert any(ln.endswith("0/2 sorties done, 3 cards recorded") for ln in err)
    assert any(ln.endswith("1/2  ftplan-mcts-00") for ln in err)


def test_no_line_when_the_campaign_ends_before_the_first_beat(tmp_path, capsys) -> None:
    """A bad option fails at once: its error stays the only stderr line."""
    with CampaignProgress(_Status(), tmp_path, "1 sorties", 1, log=True, first_s=60.0):
        pass
    assert capsys.readouterr().err == ""
