"""Dispatch `python -m ftplan.bench NAME [args]` to ftplan.bench.NAME.main(args)."""

from __future__ import annotations

import importlib
import sys

BENCHES = {
    "plan": "one MCTS planning call vs a refit-per-candidate reference",
    "fit": "GP hyperparameter fit: Nelder-Mead (paper) vs MAP L-BFGS-B cold and warm refit",
    "sim": "stand-in speed (simulated s per wall s, pilot + 5 Hz UDP)",
    "listen": "listener throughput on loopback (packets/s, nothing lost)",
    "startup": "`ftplan --help` CPU vs `import numpy, typer`, side by side",
    "scale": "the sparse belief at 2,000-100,000 samples, the exact GP beside it where it runs",
}


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] not in BENCHES:
        print("usage: python -m ftplan.bench {" + ",".join(BENCHES) + "} [--json] [...]")
        for k, v in BENCHES.items():
            print(f"  {k:<7} {v}")
        return 2
    mod = importlib.import_module(f"ftplan.bench.{argv[0]}")
    return int(mod.main(argv[1:]) or 0)


if __name__ == "__main__":
    raise SystemExit(main())
