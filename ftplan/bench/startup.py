"""CLI start-up: `python -m ftplan.bench startup [--json] [--runs N]`.

`ftplan --help` against `python -c "import numpy, typer"` (the floor any numpy + Typer CLI
pays), both run N times as subprocesses, interleaved so a loaded machine slows both alike.
Reported: the median CPU seconds (user + sys of the child) and wall seconds of each, and the
CPU ratio. Targets (issue 25): `ftplan --help` <= 0.6 s CPU and <= 3x the floor.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

TARGET_CPU_S = 0.6
TARGET_RATIO = 3.0

COMMANDS: dict[str, list[str]] = {
    "ftplan --help": [sys.executable, "-m", "ftplan.cli", "--help"],
    "import numpy, typer": [sys.executable, "-c", "import numpy, typer"],
}


def _run(cmd: list[str]) -> tuple[float, float]:
    """(CPU s, wall s) of one run of cmd; its output is discarded, a failure raises."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    # wait4 gives this child's own rusage, not the sum over every child this process has had
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    stderr = proc.stderr.read().decode(errors="replace") if proc.stderr else ""
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {proc.returncode}: {stderr.strip()}")
    return usage.ru_utime + usage.ru_stime, wall


def measure(runs: int) -> dict:
    samples: dict[str, list[tuple[float, float]]] = {k: [] for k in COMMANDS}
    for _ in range(runs):
        for name, cmd in COMMANDS.items():
            samples[name].append(_run(cmd))
    med = {
        name: {
            "cpu_s": round(statistics.median(c for c, _ in s), 3),
            "wall_s": round(statistics.median(w for _, w in s), 3),
        }
        for name, s in samples.items()
    }
    cli, floor = med["ftplan --help"], med["import numpy, typer"]
    ratio = cli["cpu_s"] / floor["cpu_s"] if floor["cpu_s"] > 0 else float("inf")
    return {
        "bench": "startup",
        "runs": runs,
        "median": med,
        "cpu_ratio": round(ratio, 2),
        "target_cpu_s": TARGET_CPU_S,
        "target_ratio": TARGET_RATIO,
        "meets_target": cli["cpu_s"] <= TARGET_CPU_S and ratio <= TARGET_RATIO,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ftplan.bench startup", description=__doc__)
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--runs", type=int, default=7, help="runs of each command (median)")
    args = ap.parse_args(argv)
    if args.runs < 1:
        ap.error("--runs must be at least 1")
    result = measure(args.runs)
    if args.json:
        print(json.dumps(result))
        return 0
    for name, m in result["median"].items():
        cpu, wall = m["cpu_s"], m["wall_s"]
        print(f"{name:<22} CPU {cpu:.3f} s  wall {wall:.3f} s  (median of {args.runs})")
    verdict = "meets" if result["meets_target"] else "MISSES"
    print(
        f"ratio {result['cpu_ratio']:.2f}x the numpy + typer floor; {verdict} the target "
        f"(<= {TARGET_CPU_S} s CPU and <= {TARGET_RATIO:.0f}x)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
