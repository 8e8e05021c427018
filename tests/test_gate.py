"""The physics admissibility gate of nested selection (evaluation/gate.py, nested.py --gate):
the rule on coefficients, and the selection it drives through nested() with stub fits whose
inner NLPD and trend coefficients are set by the test."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

import ftplan.evaluation.nested as nested_mod
from ftplan.evaluation.gate import FALLBACK, admissible_choice, gate_reasons
from ftplan.evaluation.validation import Scores
from ftplan.settings import load_settings


def _c(a: float, q: float, de: float = -0.5) -> dict[str, dict[str, float]]:
    return {n: {"mean": m, "sd": 0.1} for n, m in (("d_alpha", a), ("d_de", de), ("qhat", q))}


def test_gate_reasons() -> None:
    assert gate_reasons(_c(-0.3, -5.0)) == []
    assert gate_reasons(_c(-0.3, 1.46)) == ["Cm_qhat = +1.46 >= 0"]
    assert gate_reasons(_c(0.1, 0.0)) == ["Cm_alpha = +0.1 >= 0", "Cm_qhat = +0 >= 0"]
    assert gate_reasons(None) == ["no trend coefficients"]
    qs = {"d_alpha_sched": {"mean": -0.1}, "d_de_off_sched": {"mean": -1}, "qhat": {"mean": -3}}
    assert gate_reasons(qs)[0].startswith("no single Cm_alpha coefficient")
    assert gate_reasons(_c(float("nan"), -1.0)) == ["Cm_alpha = +nan >= 0"]


def test_admissible_choice() -> None:
    inner = {"a": -4.7, "b": -4.5, "c": -4.0}
    assert admissible_choice(inner, {}) == ("a", False)
    assert admissible_choice(inner, {"a": "x"}) == ("b", False)
    assert admissible_choice(inner, {"a": "x", "b": "y", "c": "z"}) == (FALLBACK, True)


VARIANTS = ["trim/qbar/s5", "trim/qbar/s5/wls", "trim/qbar/s5/wls/maneuver"]
# inner NLPD by variant (wls best, as in round 4) and coefficients by variant and outer fold:
NLPD = {VARIANTS[0]: -4.0, VARIANTS[1]: -4.6, VARIANTS[2]: -4.5}


def _events() -> list:
    rng = np.random.default_rng(1)
    out = []
    for k, mach in enumerate((0.5, 0.65, 0.8)):
        x = np.column_stack([
            mach + 0.01 * rng.standard_normal(30), np.full(30, 1e-3 - 1e-4 * k),
            rng.uniform(200, 500, 30), *(0.01 * rng.standard_normal((3, 30))),
            0.05 + rng.uniform(0, 0.1, 30), -0.01 + rng.uniform(-0.03, 0.01, 30),
        ])  # fmt: skip
        out.append((k, f"E{k}", np.arange(30) * 0.2, x, -0.3 * x[:, 6] + 1e-3 * rng.random(30)))
    return out


@pytest.fixture
def stubbed(monkeypatch):
    events = _events()
    s = load_settings(profile="ftplan")
    sortie = SimpleNamespace(settings=s, path="SORTIE")
    monkeypatch.setattr(nested_mod, "event_data", lambda _: events)

    def fit_gp(settings, train, trims):  # a stub: its variant, and the outer fold's held-out event
        name = next(n for n in VARIANTS if nested_mod.variant_settings(s, n).gp == settings.gp)
        return SimpleNamespace(name=name, held=({0, 1, 2} - {d[0] for d in train}).pop()
                               if len(train) == 2 else None, noise_variance=1e-6)  # fmt: skip

    def score_gp(gp, test):
        return Scores(1e-3, 0.95, NLPD[gp.name]), gp.noise_variance

    def coefficients(gp):  # wls destabilising when event 0 or 1 is held out; joint stable
        if gp.name == VARIANTS[0]:
            return _c(-0.5, -11.0)
        return _c(-0.2, 1.5 if gp.held in (0, 1) else -0.8)

    monkeypatch.setattr(nested_mod, "fit_gp", fit_gp)
    monkeypatch.setattr(nested_mod, "score_gp", score_gp)
    monkeypatch.setattr(nested_mod, "trend_coefficients", coefficients)
    return sortie


def test_nested_gate_rules_out_the_unstable_variants(stubbed) -> None:
    ungated = nested_mod.nested(stubbed, VARIANTS)
    assert [f.chosen for f in ungated] == [VARIANTS[1]] * 3  # lowest inner NLPD, no gate
    assert all(f.excluded == {} for f in ungated)
    log: list[str] = []
    folds = nested_mod.nested(stubbed, VARIANTS, log=log.append, gate=True)
    # held out 0 or 1: both wls variants have Cm_qhat > 0 -> the joint fit, the only admissible
    for f in folds[:2]:
        assert f.chosen == VARIANTS[0] and not f.fallback
        assert f.excluded == dict.fromkeys(VARIANTS[1:], "Cm_qhat = +1.5 >= 0")
        assert f.coefficients[VARIANTS[1]]["qhat"] == 1.5
    assert folds[2].chosen == VARIANTS[1] and folds[2].excluded == {}
    assert any("gate trim/qbar/s5/wls: Cm_qhat = +1.5 >= 0" in m for m in log)


def test_nested_gate_falls_back_when_nothing_is_admissible(stubbed, monkeypatch) -> None:
    monkeypatch.setattr(nested_mod, "trend_coefficients", lambda gp: _c(0.2, 3.0))
    folds = nested_mod.nested(stubbed, VARIANTS[1:], gate=True)
    assert all(f.chosen == FALLBACK and f.fallback for f in folds)
    assert all(set(f.excluded) == set(VARIANTS[1:]) for f in folds)


def test_a_broad_variant_is_its_base_with_the_broad_part_fitted(capsys) -> None:
    s = load_settings(profile="ftplan")
    base = nested_mod.variant_settings(s, "trim/qbar/s5/wls/maneuver")
    broad = nested_mod.variant_settings(s, "trim/qbar/s5/wls/maneuver/broad")
    assert (base.gp.broad, broad.gp.broad) == (s.gp.broad, "fitted")
    assert broad.gp == dataclasses.replace(base.gp, broad="fitted")
    assert not nested_mod.known_variant("trim/qbar/s5/broad/wls")
    assert nested_mod.main(["nowhere", "--variants", "trim/qbar/s9/broad"]) == 1
    assert "unknown variant 'trim/qbar/s9/broad'" in capsys.readouterr().err
