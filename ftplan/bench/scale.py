"""Benchmark: the sparse belief (gp.kind: sparse, issue 23) at the size of a test program, with
the exact GP beside it where the exact GP still runs.

    python -m ftplan.bench scale [--json] [--sizes 2000,10000,50000,100000] [--exact-max 3000]

Per n, in a fresh process each (so peak_rss_mb is that size's own), on the `ftplan` profile's
candidates (144 cards, climb synthesis: |U| ~ 5,000 distinct candidate states):

  data      n states of random synthesized cards of the ftplan action space plus sensor-like noise,
            Cm = Morelli mean + a smooth residual + noise (bench/plan.py's recipe), held
            hyperparameters (bench/plan.py's length scales, s2 = 1e-3, sigma_n^2 = 1e-4,
            and the profile's broad part at kappa = 40 where gp.broad is fitted).
  build     the sparse belief on the first n - 100 points: Z = the 390-point evaluation grid plus
            greedy-variance picks (M = gp.inducing_points), A and b from the data.
  update_s  one card's 100 new points streamed in (add_data), the grid's mean and variance (U,
            calibration) and the belief written to an .npz: the belief's share of `update`.
  plan_s    one MCTS planning call of the ftplan profile (wIVR for all candidates + 4,080
            simulations at depth 3); wivr_s is its acquisition part.
  refit_s   a refit: Z chosen again, hyperparameters by the collapsed bound warm-started
            (gp.max_fit_points, gp.refit_max_iterations), A and b rebuilt from all n points.
  *_cpu_s   the same in CPU seconds of the process (above the wall time where the sparse
            wIVR ran its two halves at once); load_average: the machine's 1-min load when the
            plan started (2 cores, shared).
  exact     for n <= --exact-max: the exact GP on the same n points and the same plan;
            jacq_rel_diff_vs_exact = max_a |J_sparse(a) - J_exact(a)| / max_a J_exact(a),
            argmax_same = the same argmax_a J_acq.

Targets (issue 23): at n = 50,000 a plan <= 1 s, an update <= 1 s, peak RSS <= 4 GB;
n = 100,000 runs.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ftplan.belief.gp import GPBelief, morelli_mean_from_settings
from ftplan.belief.kernel import Matern52ARD
from ftplan.belief.scaling import InputScaling
from ftplan.belief.sparse import SparseGPBelief
from ftplan.bench.plan import (
    BENCH_MODELS,
    LENGTH_SCALES,
    NOISE_SD,
    SIGNAL_VARIANCE,
    bench_broad_ratio,
)
from ftplan.maneuvers.profile import action_space
from ftplan.maneuvers.synthesis import Candidate, synthesize
from ftplan.planners import PlanningState, make_planner
from ftplan.planners.acquisition import evaluation_grid, grid_weights, j_acq, wivr
from ftplan.settings import Settings, load_settings

SIZES = (2000, 10000, 50000, 100000)
NEW_POINTS = 100
NOISE_VARIANCE = 1e-4
TARGETS = {"plan_s": 1.0, "update_s": 1.0, "peak_rss_mb": 4096.0}
TARGET_N = 50000


def _data(n: int, settings: Settings, cands: list[Candidate], seed: int) -> tuple:
    rng = np.random.default_rng(seed)
    picks = rng.integers(len(cands), size=n // 40 + len(cands))
    x = np.vstack([cands[int(i)].states for i in picks])[:n]
    x = x + rng.normal(0.0, 1.0, x.shape) * NOISE_SD
    y = morelli_mean_from_settings(settings)(x) + 0.02 * np.sin(5.0 * x[:, 6]) * (1.0 + x[:, 0])
    return x, y + rng.normal(0.0, 0.01, n)


def _timed(fn):  # type: ignore[no-untyped-def]
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def _timed_cpu(fn):  # type: ignore[no-untyped-def]
    """(result, wall s, CPU s of this process): on the shared machine the wall time is the CPU
    time stretched by whatever else runs, or above it where two threads ran (one BLAS thread
    each: the sparse wIVR's large step runs its two halves at once, core/threads.py)."""
    c0, t0 = time.process_time(), time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0, time.process_time() - c0


def run_one(n: int, exact_max: int) -> dict[str, object]:
    settings = load_settings(profile="ftplan")
    settings = dataclasses.replace(settings, gp=dataclasses.replace(settings.gp, kind="sparse"))
    cands = [synthesize(m, BENCH_MODELS, settings) for m in action_space(settings.action_space)]
    grid = evaluation_grid(settings, BENCH_MODELS)
    weights = grid_weights(settings)
    x, y = _data(n, settings, cands, seed=n)
    broad = bench_broad_ratio(settings)  # the profile's kernel
    kernel = Matern52ARD(LENGTH_SCALES, SIGNAL_VARIANCE, broad, settings.gp.broad_scale)
    mean = morelli_mean_from_settings(settings)
    scaling = InputScaling.from_data(x)
    k = n - NEW_POINTS

    def build() -> SparseGPBelief:
        m = settings.gp.inducing_points
        z = SparseGPBelief._inducing(x[:k], grid, scaling, m, kernel)
        return SparseGPBelief(x[:k], y[:k], kernel=kernel, mean=mean, scaling=scaling,
                              noise_variance=NOISE_VARIANCE, inducing=z, anchors=grid)  # fmt: skip

    sparse, build_s = _timed(build)
    with tempfile.TemporaryDirectory() as tmp:

        def update() -> None:
            sparse.add_data(x[k:], y[k:])
            sparse.predict(grid)
            sparse.to_npz(Path(tmp) / "gp.npz")

        _, update_s, update_cpu_s = _timed_cpu(update)
    state = PlanningState(mach=0.7, fuel_remaining_lb=4000.0, step=0)
    planner = make_planner("mcts", settings, seed=0)
    trajectories = [c.states for c in cands]
    load = os.getloadavg()[0]
    plan, plan_s, plan_cpu_s = _timed_cpu(lambda: planner.plan(sparse, grid, weights, state, cands))
    refit, refit_s = _timed(lambda: sparse.refit(settings))
    row: dict[str, object] = {
        "n": n, "m": sparse.m, "plan_s": plan_s, "wivr_s": plan.rationale.acquisition_time_s,
        "update_s": update_s, "refit_s": refit_s, "build_s": build_s, "plan_cpu_s": plan_cpu_s,
        "update_cpu_s": update_cpu_s, "load_average": load,
        "refit_iterations": refit.fit_report.get("iterations"),
        "exact_plan_s": None, "jacq_rel_diff_vs_exact": None, "argmax_same": None,
    }  # fmt: skip
    if n <= exact_max:
        exact = GPBelief(x, y, kernel=kernel, mean=mean, noise_variance=NOISE_VARIANCE,
                         scaling=scaling)  # fmt: skip
        _, exact_plan_s = _timed(lambda: planner.plan(exact, grid, weights, state, cands))
        j_e = j_acq(wivr(exact, trajectories, grid)[0], weights)
        j_s = j_acq(wivr(sparse, trajectories, grid)[0], weights)
        row.update(
            exact_plan_s=exact_plan_s,
            jacq_rel_diff_vs_exact=float(np.max(np.abs(j_s - j_e)) / np.max(j_e)),
            argmax_same=bool(int(np.argmax(j_s)) == int(np.argmax(j_e))),
        )
    row["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return row


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m ftplan.bench scale", description=__doc__)
    p.add_argument("--json", action="store_true", help="one JSON object per line")
    p.add_argument("--sizes", default=",".join(str(s) for s in SIZES))
    p.add_argument("--exact-max", type=int, default=3000, help="largest n for the exact GP")
    p.add_argument("--one", type=int, default=0, help=argparse.SUPPRESS)  # the child process
    a = p.parse_args(argv)
    if a.one:
        print(json.dumps(run_one(a.one, a.exact_max)), flush=True)
        return 0
    rows = []
    for n in (int(v) for v in a.sizes.split(",") if v.strip()):
        cmd = [sys.executable, "-m", "ftplan.bench", "scale", "--one", str(n)]
        out = subprocess.run(cmd + ["--exact-max", str(a.exact_max)], capture_output=True,
                             text=True)  # fmt: skip
        if out.returncode != 0:
            print(f"n = {n}: failed: {out.stderr.strip().splitlines()[-1:]}", file=sys.stderr)
            return 1
        row = json.loads(out.stdout.strip().splitlines()[-1])
        rows.append(row)
        if a.json:
            print(json.dumps(row), flush=True)
    if not a.json:
        _print_table(rows)
    return 0


def _fmt(v: object, spec: str) -> str:
    return "-" if v is None else format(v, spec)


def _print_table(rows: list[dict]) -> None:
    print("sparse belief (ftplan profile, M inducing incl. the 390-point grid); exact GP beside")
    print("it where it runs; each n in its own process (peak RSS its own); cpu: CPU seconds of")
    loads = ", ".join(f"{r['load_average']:.1f}" for r in rows)
    print(f"the process (one BLAS thread per thread; the sparse wIVR's large step on two), "
          f"1-min load ({loads})")  # fmt: skip
    print(f"{'n':>7} {'M':>5} {'plan_s':>7} {'cpu':>5} {'wivr_s':>7} {'update_s':>8} {'cpu':>5} "
          f"{'refit_s':>8} "
          f"{'rss_MB':>7} {'exact_plan_s':>12} {'exact/sparse':>12} {'dJ/maxJ':>8} "
          f"{'argmax':>6}")  # fmt: skip
    for r in rows:
        ratio = None if r["exact_plan_s"] is None else r["exact_plan_s"] / r["plan_s"]
        same = "-" if r["argmax_same"] is None else ("same" if r["argmax_same"] else "DIFF")
        print(
            f"{r['n']:>7} {r['m']:>5} {r['plan_s']:>7.2f} {r['plan_cpu_s']:>5.2f} "
            f"{r['wivr_s']:>7.2f} {r['update_s']:>8.2f} {r['update_cpu_s']:>5.2f} "
            f"{r['refit_s']:>8.1f} {r['peak_rss_mb']:>7.0f} "
            f"{_fmt(r['exact_plan_s'], '.2f'):>12} {_fmt(ratio, '.1f'):>12} "
            f"{_fmt(r['jacq_rel_diff_vs_exact'], '.3f'):>8} {same:>6}"
        )
    at = next((r for r in rows if r["n"] == TARGET_N), None)
    if at is not None:
        verdict = ", ".join(
            f"{k} {at[k]:.2f} <= {v:g}: {'met' if at[k] <= v else 'MISSED'}"
            for k, v in TARGETS.items()
        )
        print(f"targets at n = {TARGET_N}: {verdict}")
