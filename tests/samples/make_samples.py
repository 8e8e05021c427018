"""Regenerate the sample sortie folders the cockpit's snapshot and Pilot tests start from.

Run by hand from the repository root (it flies the JSBSim stand-in over loopback UDP through
the real cycle, ~1 minute) and commit the result:

    python tests/samples/make_samples.py

  fresh/     a new sortie (mcts): its first baseline card is written, nothing flown
  recorded/  the first baseline card flown on the stand-in, not yet updated (phase update)
  planned/   three baselines flown and updated, fit-baseline done, the first MCTS plan made:
             the first planned card waits to be flown (phase fly)
"""

from __future__ import annotations

import shutil
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent.parent))

from ftplan import cycle  # noqa: E402
from ftplan.settings import load_settings  # noqa: E402
from ftplan.sortie.folder import Phase, Sortie  # noqa: E402
from ftplan.sources import StandInSource, make_standin  # noqa: E402

SEED = 7


def _new(name: str) -> Sortie:
    path = HERE / name
    shutil.rmtree(path, ignore_errors=True)
    return Sortie.create(path, "mcts", load_settings(), seed=SEED, source="sim")


def _fly_next(sortie: Sortie) -> None:
    with StandInSource(make_standin(sortie)) as source:
        source.record_card(sortie)


def main() -> int:
    t0 = time.perf_counter()
    fresh = _new("fresh")
    cycle.next_card(fresh)

    recorded = _new("recorded")
    _fly_next(recorded)
    assert recorded.phase is Phase.UPDATE

    planned = _new("planned")
    for _ in range(planned.n_baseline):
        _fly_next(planned)
        cycle.update(planned)
    cycle.fit_baseline(planned)
    cycle.plan(planned)
    assert planned.phase is Phase.FLY
    size = sum(p.stat().st_size for p in HERE.rglob("*") if p.is_file())
    print(f"samples written in {time.perf_counter() - t0:.1f} s, {size / 1e6:.2f} MB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
