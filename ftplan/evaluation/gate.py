"""A physics admissibility gate for nested selection (python -m ftplan.evaluation.nested --gate).

The inner folds score held-out Cm, which cannot see a trend whose derivatives no aircraft of
this kind has. A variant is admissible in an outer fold only if its trend, fitted on that
fold's training events alone (no held-out data), is statically stable and pitch-damped:

    Cm_alpha < 0   (the d_alpha coefficient)      and      Cm_qhat < 0   (the qhat coefficient)

with the coefficients of belief/trend.py's trend_coefficients: the joint posterior mean for
gp.trend_fit: joint, beta-hat for wls. Only the plain trim basis names Cm_alpha and Cm_qhat as
single coefficients (trim_qs and the Mach terms make them state-dependent): any other variant,
or one without a trend, is ruled out with the reason said. When no variant is admissible the
selection falls back to FALLBACK, the map shipped in T-38 round 3.
"""

from __future__ import annotations

from ftplan.belief.wlstrend import GATED, unstable_reasons

FALLBACK = "trim/qbar/s5"


def gate_reasons(coefs: dict[str, dict[str, float]] | None) -> list[str]:
    """Why a trend fails the gate (empty: admissible); coefs as trend_coefficients returns."""
    if coefs is None:
        return ["no trend coefficients"]
    for key, label in GATED:
        if key not in coefs:
            return [f"no single {label} coefficient (basis {', '.join(coefs)})"]
    return unstable_reasons({k: v["mean"] for k, v in coefs.items()})  # the fit's own gate


def admissible_choice(inner: dict[str, float], excluded: dict[str, str]) -> tuple[str, bool]:
    """(the lowest mean inner NLPD among the variants not in excluded, False) or, when every
    variant is excluded, (FALLBACK, True)."""
    ok = {k: v for k, v in inner.items() if k not in excluded}
    if not ok:
        return FALLBACK, True
    return min(ok, key=ok.__getitem__), False
