"""What a program's sortie plans toward (issue 24): the acquisition's targets when the sortie
belongs to a program with a spec, in place of the sortie's weighted Cm grid.

A target t is a linear functional c_t^T f(P) of the latent Cm over a set of states P: a grid
point (c_t = e_i) or a derivative along the 1 g trim line (a central difference of two states,
exact for the Matern-5/2 kernel up to O(h^2)). Its state in the search is not its posterior
variance but the excess over the spec's level, e_t = (var_t - tau_t)^+ with tau_t = (band/2)^2:
the in-tree cap min(dvar_{a,t}, e_t) of J_acq (Sec. III) then credits a card only with the
variance it removes above the spec, so a met target contributes nothing and an open one at most
what closes it. Built by cycle/spec_targets.py; SearchProblem.from_belief consumes it (this
module only sees arrays: planners/base imports it, not the other way round).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Targets:
    points: np.ndarray  # (P, 8) states in physical units
    combine: np.ndarray  # (T, P): row t is c_t
    level_var: np.ndarray  # (T,) tau_t, the variance at the spec's level
    weights: np.ndarray  # (T,) w_t of J_acq = sum_t w_t min(dvar_t, e_t)
    labels: tuple[str, ...]  # one per target (e.g. "cm M0.50 a-2 q0", "cm_alpha M1.00")
    per_lb: bool = True  # reward: information toward the spec per lb (else the sortie's form)

    def __post_init__(self) -> None:
        t = self.combine.shape[0]
        if self.combine.shape != (t, self.points.shape[0]):
            raise ValueError("combine must be (targets, points)")
        for name in ("level_var", "weights"):
            if getattr(self, name).shape != (t,):
                raise ValueError(f"{name} must have one entry per target ({t})")
        if len(self.labels) != t:
            raise ValueError(f"labels must have one entry per target ({t})")


def fuel_price(acq_norm: np.ndarray, fuel_norm: np.ndarray) -> float:
    """mu = max_a (J_acq(a) / J~) / (f(a) / f~) over the kept (flyable) cards given: the best
    information toward the spec per lb at the root, the transition from here in f(a).

    Toward a spec what counts is the ratio sum J / sum f along the program, and a ratio does not
    add along a search path (a sum of per-card ratios let lookahead buy a 280-lb card for the
    cheap follow-up it left room for). Dinkelbach's parametric form R = J / J~ - mu f / f~ is
    additive, so MCTS and lookahead sum it as they sum the sortie's reward, and at depth 1 it
    picks the best-ratio card (reward 0, every other <= 0): greedy flies the best rate, and a
    sequence is worth the information it gains beyond what the current rate buys with its fuel.
    """
    if acq_norm.size == 0:
        return 0.0
    return float(np.max(acq_norm / np.maximum(fuel_norm, 1e-9)))


def spec_reward(
    acq_norm: np.ndarray,
    priced_fuel: np.ndarray,
    trans_term: np.ndarray,
    gap: np.ndarray,
    root_gap: float,
) -> np.ndarray:
    """R(s, a) = J_acq(s, a) / J~ - mu f(a) / f~ - lambda_trans J_trans (S, A), and 0 from a
    state whose excess is all gone: the spec is met there and the program flies nothing more
    (without this a search must price a pointless next card after closing the spec, and
    prefers to put the closing card off: lookahead flew M0.7 five times in front of M1.0).
    priced_fuel: mu f(a) / f~; trans_term: lambda_trans J_trans; gap: each state's weighted
    excess, root_gap the root's (a state is met when its excess is ~0 against the root's)."""
    total = acq_norm - priced_fuel - trans_term
    total[gap <= 1e-9 * max(root_gap, 1e-300)] = 0.0
    return total
