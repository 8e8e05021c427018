"""Benchmark: one full MCTS planning call vs a naive re-conditioning reference, and the exact
depth-2 lookahead's search time beside MCTS's.

    python -m ftplan.bench plan [--json] [--sizes 750,3000] [--repeat 3] [--ref-max N]

ftplan: `MCTSPlanner.plan` = wIVR for all 136 candidates (batched, exact) + 680 simulations.
reference: for each candidate, a plain numpy GP on X u Z_a (same hyperparameters and scaling) is
factorised from scratch and the grid variances recomputed; dvar = var_before - var_after. The
same tree search time is added so both columns are whole planning calls. The reference runs on
one BLAS thread, like ftplan's wIVR (on this shared 2-core machine that is its faster setting
too, e.g. 0.05 vs 0.09 s per candidate at n = 750). At large n the
reference is timed on an evenly spaced subset of candidates and scaled linearly (the printed
`ref_timed` column says how many). The beliefs are synthetic but realistic: states of random
synthesized porpoises plus sensor-like noise, Cm = Morelli mean + a smooth residual + noise,
fixed length scales.

lookahead: the same planning call with policy "lookahead" (every pair of the 136 actions,
18,496 sequences, exactly); `la_search_s` is its time beyond the wIVR precomputation, which both
policies share. Target: <= 0.1 s at n = 750.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np
import scipy.linalg as sla

from ftplan.aero import AeroModels, FuelModel, LiftModel, TrimModel
from ftplan.belief.gp import GPBelief, morelli_mean_from_settings
from ftplan.core.threads import one_blas_thread
from ftplan.maneuvers.profile import action_space
from ftplan.maneuvers.synthesis import Candidate, synthesize
from ftplan.planners import PlanningState, make_planner
from ftplan.planners.acquisition import evaluation_grid, grid_weights, wivr
from ftplan.settings import Settings, load_settings

# Plausible F-16-like models at 15,000 ft (what a baseline fit returns, to within a few %).
BENCH_MODELS = AeroModels(
    LiftModel(cl0=0.05, a0=3.3, b0=3.3), FuelModel((0.2, 1.0, -0.1)), TrimModel(-0.02, -10.0)
)
LENGTH_SCALES = np.array([0.3, 0.5, 0.4, 1.0, 0.3, 1.0, 0.25, 0.5])
SIGNAL_VARIANCE = 1e-3
# the broad part's kappa where the profile fits one (gp.broad: fitted): the fits on the
# development programs and sorties gave 35-43 (docs/broad-kernel.md)
BROAD_RATIO = 40.0
NOISE_SD = np.array([0.003, 1e-6, 1.0, 0.003, 0.003, 0.003, 0.003, 0.002])  # per state channel
TARGET_S = {750: 0.5, 3000: 3.0}
TARGET_RATIO = 20.0
LOOKAHEAD_TARGET_S = 0.1


def synthetic_belief(
    n: int, settings: Settings, candidates: list[Candidate], seed: int = 0
) -> GPBelief:
    """n noisy states from random porpoises, Cm from the Morelli mean plus a smooth residual."""
    rng = np.random.default_rng(seed)
    rows: list[np.ndarray] = []
    total = 0
    while total < n:
        s = candidates[int(rng.integers(len(candidates)))].states
        rows.append(s)
        total += s.shape[0]
    x = np.vstack(rows)[:n]
    x = x + rng.normal(0.0, 1.0, x.shape) * NOISE_SD
    y = (
        morelli_mean_from_settings(settings)(x)
        + 0.02 * np.sin(5.0 * x[:, 6]) * (1.0 + x[:, 0])
        + rng.normal(0.0, 0.01, n)
    )
    return GPBelief.from_settings(
        x, y, settings, LENGTH_SCALES, SIGNAL_VARIANCE, broad_ratio=bench_broad_ratio(settings)
    )


def bench_broad_ratio(settings: Settings) -> float:
    """The profile's kernel: BROAD_RATIO where gp.broad is fitted, else none."""
    return BROAD_RATIO if settings.gp.broad == "fitted" else 0.0


def reference_dvar(
    belief: GPBelief, z: np.ndarray, grid: np.ndarray, before: np.ndarray
) -> np.ndarray:
    """Naive: re-factorise K(X u Z) + sigma_n^2 I and recompute the grid variances."""
    zx = belief.scaled(np.vstack([belief.x, z]))
    zg = belief.scaled(grid)
    k = belief.kernel(zx) + belief.noise_variance * np.eye(zx.shape[0])
    chol = sla.cholesky(k, lower=True)
    v = sla.solve_triangular(chol, belief.kernel(zx, zg), lower=True)
    after = belief.kernel.diag(zg) - np.einsum("ij,ij->j", v, v)
    return before - after


def run_size(
    n: int,
    settings: Settings,
    candidates: list[Candidate],
    grid: np.ndarray,
    weights: np.ndarray,
    repeat: int,
    ref_max: int,
) -> dict[str, float | int | bool | str]:
    belief = synthetic_belief(n, settings, candidates)
    state = PlanningState(mach=0.7, fuel_remaining_lb=4000.0, step=0)
    planner = make_planner("mcts", settings, seed=0)
    walls, acqs = [], []
    for _ in range(repeat):
        r = planner.plan(belief, grid, weights, state, candidates)
        walls.append(r.rationale.wall_time_s)
        acqs.append(r.rationale.acquisition_time_s)
    ftplan_s = statistics.median(walls)
    search_s = statistics.median(w - a for w, a in zip(walls, acqs, strict=True))
    lookahead = make_planner("lookahead", settings, seed=0)
    la_search = []
    for _ in range(repeat):
        r = lookahead.plan(belief, grid, weights, state, candidates)
        la_search.append(r.rationale.wall_time_s - r.rationale.acquisition_time_s)
    la_search_s = statistics.median(la_search)

    a_total = len(candidates)
    n_ref = min(a_total, ref_max)
    picks = np.unique(np.linspace(0, a_total - 1, n_ref).round().astype(int))
    dvar, _ = wivr(belief, [c.states for c in candidates], grid)
    with one_blas_thread():
        t0 = time.perf_counter()
        _, before = belief.predict(grid)  # once per planning call, shared by all candidates
        t1 = time.perf_counter()
        ref = [reference_dvar(belief, candidates[i].states, grid, before) for i in picks]
        t2 = time.perf_counter()
    ref_acq_s = (t1 - t0) + (t2 - t1) * a_total / picks.size
    max_diff = float(max(np.abs(r - dvar[i]).max() for r, i in zip(ref, picks, strict=True)))
    reference_s = ref_acq_s + search_s
    ratio = reference_s / ftplan_s
    target = TARGET_S.get(n)
    return {
        "n": n,
        "ftplan_s": round(ftplan_s, 4),
        "acquisition_s": round(statistics.median(acqs), 4),
        "search_s": round(search_s, 4),
        "la_search_s": round(la_search_s, 4),
        "la_meets_target": bool(n != 750 or la_search_s <= LOOKAHEAD_TARGET_S),
        "reference_s": round(reference_s, 3),
        "ratio": round(ratio, 1),
        "ref_timed": int(picks.size),
        "ref_scaled": bool(picks.size < a_total),
        "max_abs_diff": max_diff,
        "candidates": a_total,
        "simulations": settings.mcts.simulations_per_action * a_total,
        "target_s": target if target is not None else "",
        "meets_target": bool((target is None or ftplan_s <= target) and ratio >= TARGET_RATIO),
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m ftplan.bench plan", description=__doc__)
    p.add_argument("--json", action="store_true", help="one JSON object per line")
    p.add_argument("--sizes", default="750,3000", help="training-set sizes n, comma separated")
    p.add_argument("--repeat", type=int, default=3, help="planning calls per size (median)")
    p.add_argument("--ref-max", type=int, default=0, help="reference candidates to time (0: auto)")
    args = p.parse_args(argv)
    settings = load_settings()
    candidates = [
        synthesize(m, BENCH_MODELS, settings) for m in action_space(settings.action_space)
    ]
    grid = evaluation_grid(settings, BENCH_MODELS)
    weights = grid_weights(settings)
    sizes = [int(v) for v in args.sizes.split(",") if v.strip()]
    rows = []
    for n in sizes:
        ref_max = args.ref_max or (34 if n <= 1000 else 8)
        row = run_size(n, settings, candidates, grid, weights, max(args.repeat, 1), ref_max)
        rows.append(row)
        if args.json:
            print(json.dumps(row), flush=True)
    if not args.json:
        _print_table(rows)
    return 0


def _print_table(rows: list[dict]) -> None:
    head = (
        f"{'n':>6} {'ftplan_s':>9} {'wIVR_s':>7} {'search_s':>8} {'la_search_s':>11} "
        f"{'reference_s':>11} "
        f"{'ratio':>7} {'ref_timed':>9} {'max|d dvar|':>11} {'target':>7} {'ok':>3}"
    )
    print("one MCTS planning call: wIVR for 136 candidates + 680 simulations (median of repeats);")
    print("la_search_s: exact depth-2 lookahead (18,496 sequences) beyond the same wIVR")
    print(head)
    for r in rows:
        timed = f"{r['ref_timed']}/{r['candidates']}" + ("*" if r["ref_scaled"] else "")
        target = f"{r['target_s']:g}s" if r["target_s"] != "" else "-"
        print(
            f"{r['n']:>6} {r['ftplan_s']:>9.3f} {r['acquisition_s']:>7.3f} {r['search_s']:>8.3f} "
            f"{r['la_search_s']:>11.3f} {r['reference_s']:>11.2f} {r['ratio']:>6.1f}x {timed:>9} "
            f"{r['max_abs_diff']:>11.1e} "
            f"{target:>7} {'yes' if r['meets_target'] else 'NO':>3}"
        )
    if any(r["ref_scaled"] for r in rows):
        print("* reference timed on that many candidates and scaled linearly to all 136")
    print(f"targets: <= 0.5 s at n=750, <= 3 s at n=3000, >= {TARGET_RATIO:g}x the reference")
    ok = all(r["la_meets_target"] for r in rows)
    print(f"lookahead: <= {LOOKAHEAD_TARGET_S:g} s beyond wIVR at n=750: {'yes' if ok else 'NO'}")
