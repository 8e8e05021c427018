"""Benchmark: GP hyperparameter fits, the paper's Nelder-Mead path vs ftplan's MAP L-BFGS-B.

    python -m ftplan.bench fit [--json] [--sizes 250,1000,3000] [--nm-max 1000]

Per size n, in one run on the same synthetic data (bench.plan.synthetic_belief: states of random
synthesized porpoises, Cm = Morelli mean + smooth residual + noise):

  nelder-mead  the `paper` profile's fit (length scales + signal variance, numerical search,
               noise held), cold; skipped above --nm-max (minutes per fit).
  map cold     the `ftplan` profile's fit-baseline: MAP with priors, analytic gradients,
               L-BFGS-B from the prior mode plus gp.restarts draws.
  map refit    the `ftplan` profile's refit after an update: warm-started from the MAP fit on
               the first n - 100 points (one maneuver's worth arrives), refitted on all n,
               at most gp.refit_max_iterations L-BFGS-B iterations (what `update` does).
  uncapped     the same refit run to convergence; `logpost lost` = how much log posterior
               the cap leaves for the next update to gain.

Target (issue 15): the refit at n = 1000 in <= 1 s on the 2-core machine.

    --sortie N0,N1,M (default 240,1500,40; `off` skips it)

A fuel-budgeted `ftplan` sortie's belief work card by card (issue 9), from n = N0 to N1 in
cards of M points, both paths in one run on the same data: `every card` is the path before
issue 9 (load = refactorise K, add_data, refit after every update, and the plan's load
refactorises again); `growth 25%` is the ftplan profile now (gp.refit_growth: refit once n grew
25%; the model store hands back the belief it saved when that is what the file would give).
Then the covariance K(X, U) of the wIVR precomputation at n = N1 against 5,000 candidate states,
the one-line formula against the in-place blocks (bit-identical).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time

import numpy as np

from ftplan.belief.gp import GPBelief
from ftplan.bench.plan import BENCH_MODELS, synthetic_belief
from ftplan.maneuvers.profile import action_space
from ftplan.maneuvers.synthesis import synthesize
from ftplan.settings import Settings, load_settings

TARGET_REFIT_S = {1000: 1.0}
NEW_POINTS = 100  # one maneuver at 5 Hz is 60-120 samples


def _timed(fn):  # type: ignore[no-untyped-def]
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ftplan.bench fit")
    ap.add_argument("--sizes", default="250,1000,3000")
    ap.add_argument("--nm-max", type=int, default=1000, help="largest n for Nelder-Mead")
    ap.add_argument("--sortie", default="240,1500,40", help="N0,N1,points per card, or off")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    paper = load_settings(profile="paper")
    ftplan = load_settings(profile="ftplan")
    uncapped = dataclasses.replace(
        ftplan, gp=dataclasses.replace(ftplan.gp, refit_max_iterations=200)
    )
    cands = [synthesize(m, BENCH_MODELS, paper) for m in action_space(paper.action_space)]
    if not a.json:
        print(f"{'n':>5} {'nelder-mead s':>14} {'evals':>6} {'map cold s':>11} {'evals':>6} "
              f"{'map refit s':>12} {'evals':>6} {'uncapped s':>11} {'evals':>6} "
              f"{'logpost lost':>13} {'NM/refit':>9}  target")  # fmt: skip
    for n in (int(v) for v in a.sizes.split(",")):
        data = synthetic_belief(n, paper, cands, seed=n)
        x, y = data.x, data.y
        row: dict[str, object] = {"n": n}
        if n <= a.nm_max:
            nm, t_nm = _timed(lambda: GPBelief.fit(x, y, paper))  # noqa: B023
            row.update(nelder_mead_s=t_nm, nelder_mead_evals=nm.fit_report.get("iterations"))
        else:
            row.update(nelder_mead_s=None, nelder_mead_evals=None)
        cold, t_cold = _timed(lambda: GPBelief.fit(x, y, ftplan))  # noqa: B023
        k = n - NEW_POINTS
        start = GPBelief.fit(x[:k], y[:k], ftplan)
        refit, t_refit = _timed(
            lambda: GPBelief.fit(x, y, ftplan, start=start)  # noqa: B023
        )
        full, t_full = _timed(
            lambda: GPBelief.fit(x, y, uncapped, start=start)  # noqa: B023
        )
        lost = float(full.fit_report["log_posterior"]) - float(refit.fit_report["log_posterior"])
        row.update(
            map_cold_s=t_cold,
            map_cold_evals=cold.fit_report.get("iterations"),
            map_refit_s=t_refit,
            map_refit_evals=refit.fit_report.get("iterations"),
            uncapped_refit_s=t_full,
            uncapped_refit_evals=full.fit_report.get("iterations"),
            log_posterior_lost=lost,
            target_refit_s=TARGET_REFIT_S.get(n),
        )
        if a.json:
            print(json.dumps(row))
            continue
        nm_s = row["nelder_mead_s"]
        ratio = "—" if nm_s is None else f"{nm_s / t_refit:.0f}x"
        target = TARGET_REFIT_S.get(n)
        verdict = (
            "" if target is None else f"<= {target:g} s: {'met' if t_refit <= target else 'MISSED'}"
        )
        print(
            f"{n:>5} {'skipped' if nm_s is None else f'{nm_s:.2f}':>14} "
            f"{row['nelder_mead_evals'] or '—'!s:>6} {t_cold:>11.2f} {row['map_cold_evals']!s:>6} "
            f"{t_refit:>12.2f} {row['map_refit_evals']!s:>6} {t_full:>11.2f} "
            f"{row['uncapped_refit_evals']!s:>6} {lost:>13.3f} {ratio:>9}  {verdict}"
        )
    if a.sortie != "off":
        n0, n1, m = (int(v) for v in a.sortie.split(","))
        _sortie_rows(ftplan, synthetic_belief(n1, paper, cands, seed=n1), n0, m, a.json)
    return 0


def _load(b: GPBelief) -> GPBelief:
    """What reading model/gp.npz costs: a belief built from the data (K refactorised)."""
    return GPBelief(
        b.x, b.y, kernel=b.kernel, mean=b.mean, noise_variance=b.noise_variance,
        scaling=b.scaling, jitter=b.jitter,
    )  # fmt: skip


def _sortie_path(settings: Settings, data: GPBelief, n0: int, m: int, growth: float) -> dict:
    """One sortie's belief work, card by card: update (load, add, refit?) then plan's load."""
    settings = dataclasses.replace(
        settings, gp=dataclasses.replace(settings.gp, refit_growth=growth)
    )
    cached = growth > 0  # the path of issue 9: the store's cache and the refit cadence
    belief = GPBelief.fit(data.x[:n0], data.y[:n0], settings)
    n_refit, refits, t0 = n0, 0, time.perf_counter()
    for lo in range(n0, data.n - m + 1, m):
        b = belief.copy() if cached and belief.fresh else _load(belief)  # update's load
        b.add_data(data.x[lo : lo + m], data.y[lo : lo + m])
        if b.n >= (1.0 + growth) * n_refit:
            b, n_refit, refits = b.refit(settings), b.n, refits + 1
        belief = b.copy() if cached and b.fresh else _load(b)  # plan's load
    return {"s": time.perf_counter() - t0, "refits": refits, "n": belief.n}


def _sortie_rows(settings: Settings, data: GPBelief, n0: int, m: int, as_json: bool) -> None:
    from ftplan.core.threads import one_blas_thread

    with one_blas_thread():
        old = _sortie_path(settings, data, n0, m, 0.0)
        new = _sortie_path(settings, data, n0, m, 0.25)
        rng = np.random.default_rng(0)
        zx, zu = data.train_scaled, rng.random((5000, data.x.shape[1]))
        kern = data.kernel
        t0 = time.perf_counter()
        a, b = zx / kern.length_scales, zu / kern.length_scales  # the plain, one-pass-each form
        d2 = np.maximum((a * a).sum(1)[:, None] + (b * b).sum(1)[None, :] - 2.0 * (a @ b.T), 0.0)
        r5 = np.sqrt(5.0 * d2)
        plain = kern.signal_variance * (1.0 + r5 + (5.0 / 3.0) * d2) * np.exp(-r5)
        t_plain = time.perf_counter() - t0
        t0 = time.perf_counter()
        blocks = kern(zx, zu)
        t_blocks = time.perf_counter() - t0
    row = {
        "sortie_n": [n0, data.n, m], "every_card_s": old["s"], "every_card_refits": old["refits"],
        "growth25_s": new["s"], "growth25_refits": new["refits"], "kernel_plain_s": t_plain,
        "kernel_blocks_s": t_blocks, "kernel_identical": bool(np.array_equal(plain, blocks)),
    }  # fmt: skip
    if as_json:
        print(json.dumps(row))
        return
    print(
        f"\nsortie n {n0} -> {data.n} in cards of {m}:  every card {old['s']:.1f} s "
        f"({old['refits']} refits)   growth 25% {new['s']:.1f} s ({new['refits']} refits)   "
        f"{old['s'] / new['s']:.1f}x"
    )
    print(
        f"K(X, U) {data.n} x 5000:  plain formula {t_plain:.2f} s   in-place blocks "
        f"{t_blocks:.2f} s   {t_plain / t_blocks:.1f}x   identical: {row['kernel_identical']}"
    )
