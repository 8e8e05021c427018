"""Nested leave-one-event-out: the GP's settings chosen without the event that scores them.

For each outer held-out event, every variant in VARIANTS is scored by leave-one-event-out on
the other events alone (inner folds); the variant with the lowest mean inner NLPD is refitted
on all the other events and scores the held-out one. The outer scores so estimate what the
whole procedure (choose, then fit) does on a flight condition it has not seen.

    python -m ftplan.evaluation.nested DIR [--json]    (DIR: an imported sortie, e.g. the T-38's)

The variants (declared in docs/t38-validation.md before any was scored): the trend with or
without Mach terms, or on each maneuver's elevator schedule (trim_qs), with or without the
speed term M - M0 (+dM), x the noise model
(constant sigma_n^2 with the profile's floor, or q-bar scaled with the trend-residual floor),
x the 5 Hz samples all or every 5th (1 s apart), x the trend's coefficients integrated out
with the Matern (joint, no suffix) or by the trend's own weighted least squares (/wls), its
covariance iid or with the leave-one-maneuver-out jackknife (/wls/maneuver); any of them
with the broad kernel part fitted (a /broad suffix: gp.broad: fitted at the map's broad_scale,
belief/broad.py). --gate admits a variant only if its trend fitted on the outer training
events is stable (evaluation/gate.py).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from dataclasses import dataclass, field

import numpy as np

from ftplan.belief.gp import GPBelief
from ftplan.belief.trend import TrimTable, trend_coefficients, trim_table
from ftplan.core.errors import FtplanError
from ftplan.core.threads import one_blas_thread
from ftplan.evaluation.baselines import TrimLinearModel, trim_basis, zero_model
from ftplan.evaluation.gate import admissible_choice, gate_reasons
from ftplan.evaluation.validation import LinearModel, Scores, event_data, scores
from ftplan.settings import Settings
from ftplan.sortie.folder import Sortie

VARIANTS: dict[str, dict[str, object]] = {
    f"{t}{'+dM' if dm else ''}/{n}/s{k}{'' if fit == 'joint' else '/' + fit}": {
        "trend": t, "trend_mach_increment": dm, **noise, "train_stride": k, **fs
    }
    for t in ("trim", "trim_mach", "trim_qs")
    for dm in (False, True)
    for n, noise in (
        ("const", {"noise_model": "constant", "noise_floor_from_trend": False}),
        ("qbar", {"noise_model": "qbar", "noise_floor_from_trend": True}),
    )
    for k in (1, 5)
    for fit, fs in (
        ("joint", {"trend_fit": "joint", "trend_cov": "iid"}),
        ("wls", {"trend_fit": "wls", "trend_cov": "iid"}),
        ("wls/maneuver", {"trend_fit": "wls", "trend_cov": "maneuver"}),
    )
}  # fmt: skip

Event = tuple[int, str, np.ndarray, np.ndarray, np.ndarray]


BROAD = "/broad"  # a variant's suffix: the same with the broad kernel part fitted


def known_variant(name: str) -> bool:
    return name.removesuffix(BROAD) in VARIANTS


def variant_settings(settings: Settings, name: str) -> Settings:
    base = name.removesuffix(BROAD)
    broad = {"broad": "fitted"} if name.endswith(BROAD) else {}
    gp = dataclasses.replace(settings.gp, **VARIANTS[base], **broad)
    return dataclasses.replace(settings, gp=gp)


def fit_gp(settings: Settings, train: list[Event], trims: TrimTable) -> GPBelief:
    k = settings.gp.train_stride
    xt = np.vstack([d[3][::k] for d in train])
    yt = np.concatenate([d[4][::k] for d in train])
    return GPBelief.fit(xt, yt, settings, trims=trims)


def score_gp(gp: GPBelief, test: Event) -> tuple[Scores, float]:
    with one_blas_thread():
        mu, var = gp.predict(test[3])
    return scores(test[4], mu, var + gp.noise_at(test[3])), gp.noise_variance


def gp_scores(
    settings: Settings, train: list[Event], test: Event, trims: TrimTable
) -> tuple[Scores, float]:
    return score_gp(fit_gp(settings, train, trims), test)


@dataclass(frozen=True)
class OuterFold:
    label: str
    n: int
    chosen: str
    inner_nlpd: dict[str, float]
    gp: Scores
    linear: Scores
    trim_linear: Scores
    zero: Scores
    noise_variance: float
    # --gate (evaluation/gate.py): variant -> why it was ruled out; the gated coefficients
    excluded: dict[str, str] = field(default_factory=dict)
    coefficients: dict[str, dict[str, float]] = field(default_factory=dict)
    fallback: bool = False


def nested(
    sortie: Sortie, variants: list[str] | None = None, log=None, gate: bool = False
) -> list[OuterFold]:
    """gate: choose only among variants whose trend, fitted on the outer fold's training
    events, has Cm_alpha < 0 and Cm_qhat < 0 (evaluation/gate.py)."""
    settings = sortie.settings
    data = event_data(sortie)
    if len(data) < 3:
        raise FtplanError(f"{sortie.path}: nested leave-one-event-out needs 3+ maneuvers")
    names = variants or list(VARIANTS)
    trims = trim_table([d[3] for d in data], [d[2] for d in data], settings)
    out = []
    for k, test in enumerate(data):
        rest = [d for j, d in enumerate(data) if j != k]
        inner: dict[str, float] = {}
        for name in names:
            vs = variant_settings(settings, name)
            nl = [gp_scores(vs, [d for d in rest if d is not v], v, trims)[0].nlpd for v in rest]
            inner[name] = float(np.mean(nl))
            if log:
                log(f"event {test[1]}: inner {name} NLPD {inner[name]:.3f}")
        excluded: dict[str, str] = {}
        coefs: dict[str, dict[str, float]] = {}
        fits: dict[str, GPBelief] = {}
        fallback = False
        if gate:
            for name in names:
                fits[name] = fit_gp(variant_settings(settings, name), rest, trims)
                c = trend_coefficients(fits[name]) or {}
                coefs[name] = {n: v["mean"] for n, v in c.items()}
                why = gate_reasons(c or None)
                if why:
                    excluded[name] = "; ".join(why)
                if log:
                    log(f"event {test[1]}: gate {name}: {excluded.get(name, 'admissible')}")
            chosen, fallback = admissible_choice(inner, excluded)
        else:
            chosen = min(inner, key=inner.__getitem__)
        vs = variant_settings(settings, chosen)
        gfit = fits[chosen] if chosen in fits else fit_gp(vs, rest, trims)
        g, sn2 = score_gp(gfit, test)
        xt = np.vstack([d[3] for d in rest])
        yt = np.concatenate([d[4] for d in rest])
        lin = scores(test[4], *LinearModel.fit(xt, yt).predict(test[3]))
        tl = TrimLinearModel.fit(trim_basis(vs, trims), xt, yt)
        out.append(
            OuterFold(
                test[1],
                len(test[4]),
                chosen,
                inner,
                g,
                lin,
                scores(test[4], *tl.predict(test[3])),
                scores(test[4], *zero_model(yt, len(test[4]))),
                sn2,
                excluded,
                coefs,
                fallback,
            )  # fmt: skip
        )
        if log:
            fb = " (fallback)" if fallback else ""
            log(
                f"event {test[1]}: chose {chosen}{fb}, RMSE {g.rmse:.3e}, "
                f"cov {g.coverage_2sigma:.2f}"
            )
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ftplan.evaluation.nested")
    ap.add_argument("sortie")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--variants", default="", help="comma-separated subset of VARIANTS")
    ap.add_argument("--gate", action="store_true", help="Cm_alpha < 0, Cm_qhat < 0 (gate.py)")
    a = ap.parse_args(argv)
    try:
        names = [v for v in a.variants.split(",") if v] or None
        for v in names or []:
            if not known_variant(v):
                raise FtplanError(
                    f"unknown variant {v!r}: choose from {', '.join(VARIANTS)} "
                    f"(each also with {BROAD})"
                )
        log = lambda m: print(m, file=sys.stderr)  # noqa: E731
        folds = nested(Sortie.load(a.sortie), names, log=log, gate=a.gate)
    except FtplanError as e:
        print(f"ftplan: {e}", file=sys.stderr)
        return 1
    if a.json:
        print(json.dumps([dataclasses.asdict(f) for f in folds], indent=1))
        return 0
    print("| event | n | chosen | RMSE GP | lin 8 | trim lin | Cm=0 | 2σ cov GP | NLPD GP | σn² |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for f in folds:
        print(f"| {f.label} | {f.n} | {f.chosen} | {f.gp.rmse:.3e} | {f.linear.rmse:.3e} | "
              f"{f.trim_linear.rmse:.3e} | {f.zero.rmse:.3e} | {f.gp.coverage_2sigma:.2f} | "
              f"{f.gp.nlpd:.2f} | {f.noise_variance:.2e} |")  # fmt: skip
    for f in folds:
        for name, why in f.excluded.items():
            print(f"event {f.label}: gate ruled out {name}: {why}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
