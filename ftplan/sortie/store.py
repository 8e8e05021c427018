"""The model store: the one owner of a sortie's model/ and plans/NN/ folders and their files.

    model/aero.yaml      fitted lift / fuel-flow / trim models
    model/gp.npz         GP training data, frozen hyperparameters, input scaling (its presence
                         marks fit-baseline done: it is written last)
    model/grid.npz       evaluation grid, weights (and the stand-in's true Cm)
    model/fit.yaml       U_0, n_train and the frozen hyperparameters, for reading by eye
    plans/NN/rationale.json, candidates.npz, gp.npz   what the planner saw and why it chose
    plans/NN/aero.yaml   the cost models that plan used (model/aero.yaml changes with refits)
    plans/NN/predicted.npz   the chosen card's predicted trajectory and fuel

Nothing else in ftplan spells these names: the cycle saves and loads through this class, the
metrics and the cockpit read through it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ftplan.aero import AeroModels
from ftplan.belief import STATE_NAMES
from ftplan.belief.gp import GPBelief
from ftplan.belief.kinds import belief_from_npz
from ftplan.core.errors import FtplanError, SortieError
from ftplan.core.fileio import (
    atomic_write_json,
    atomic_write_npz,
    atomic_write_yaml,
    read_json,
    read_mapping,
    read_npz,
    stat_key,
)
from ftplan.maneuvers.card import Maneuver
from ftplan.maneuvers.synthesis import Candidate

_GP = "gp.npz"
_GRID = "grid.npz"
_AERO = "aero.yaml"
_FIT = "fit.yaml"
_RATIONALE = "rationale.json"
_CANDIDATES = "candidates.npz"
_PREDICTED = "predicted.npz"


@dataclass(frozen=True)
class ModelState:
    """What model/ holds, loaded and validated."""

    models: AeroModels
    belief: GPBelief
    grid: np.ndarray
    weights: np.ndarray
    true_cm: np.ndarray | None
    U0: float


# The beliefs this process saved last, by file: (inode, mtime, size) when written, and the
# belief. A sortie's update saves model/gp.npz and its plan loads it straight back; loading
# refactorises K (O(n^3), ~0.3 s at n = 2,500). Only a belief whose factor is what loading would
# compute (GPBelief.fresh: fitted or refitted, not block-extended) is kept, and so is a belief
# just read from the file (the next step reads the same file: plan after update, update after
# plan), so a cache hit gives bit for bit what reading the file would; any other change to the
# file (a new inode, size or mtime) misses. Two entries: a campaign worker flies one sortie at
# a time.
_BELIEF_CACHE: dict[Path, tuple[tuple[int, int, int], GPBelief]] = {}
_BELIEF_CACHE_SIZE = 2


def save_belief_file(belief: GPBelief, path: Path) -> None:
    """belief.to_npz(path), remembering the belief for load_belief (see _BELIEF_CACHE)."""
    path = Path(path).absolute()
    _BELIEF_CACHE.pop(path, None)
    belief.to_npz(path)
    key = stat_key(path)
    if belief.fresh and key is not None:
        _remember(path, key, belief)


def _remember(path: Path, key: tuple[int, int, int], belief: GPBelief) -> None:
    _BELIEF_CACHE.pop(path, None)
    _BELIEF_CACHE[path] = (key, belief.copy())
    while len(_BELIEF_CACHE) > _BELIEF_CACHE_SIZE:
        _BELIEF_CACHE.pop(next(iter(_BELIEF_CACHE)))


def load_belief(path: Path) -> GPBelief:
    where = Path(path).absolute()
    cached = _BELIEF_CACHE.get(where)
    if cached is not None and cached[0] == stat_key(where):
        return cached[1].copy()  # a copy: the caller may condition it further
    read_npz(path, ("x", "y", "length_scales"))  # one-line error for a missing/corrupt file
    key = stat_key(where)
    try:
        belief = belief_from_npz(path)
    except FtplanError as e:
        raise SortieError(str(e)) from None
    if key is not None and key == stat_key(where):  # what was read is what is there now
        _remember(where, key, belief)
    return belief


class ModelStore:
    """model/ and plans/NN/ of the sortie folder at `root`."""

    def __init__(self, root: Path) -> None:
        self.root = Path(root)
        self.dir = self.root / "model"

    def create(self) -> None:
        """The empty model/ and plans/ folders of a new sortie."""
        self.dir.mkdir(exist_ok=True)
        (self.root / "plans").mkdir(exist_ok=True)

    @property
    def fitted(self) -> bool:
        return (self.dir / _GP).exists()

    # ---- model/

    def fit_record(self) -> dict[str, Any]:
        """fit.yaml as written by save_fit (U0, true_rmse, n_train, hyperparameters)."""
        if not (self.dir / _FIT).exists():
            raise SortieError(f"{self.root}: no model yet; run `ftplan fit-baseline {self.root}`")
        return read_mapping(self.dir / _FIT)

    def u0(self) -> float:
        u0 = self.fit_record().get("U0")
        if isinstance(u0, bool) or not isinstance(u0, (int, float)) or not u0 > 0:
            raise SortieError(f"{self.dir / _FIT}: U0: expected a positive number")
        return float(u0)

    def load(self) -> ModelState:
        if not self.fitted:
            raise SortieError(f"{self.root}: no model yet; run `ftplan fit-baseline {self.root}`")
        g = read_npz(self.dir / _GRID, ("grid", "weights"))
        u0 = self.u0()
        grid, weights = g["grid"], g["weights"]
        if grid.ndim != 2 or grid.shape[1] != len(STATE_NAMES) or weights.shape != (grid.shape[0],):
            raise SortieError(f"{self.dir / _GRID}: grid/weights have wrong shapes")
        return ModelState(
            models=self._models(),
            belief=load_belief(self.dir / _GP),
            grid=grid,
            weights=weights,
            true_cm=g.get("true_cm"),
            U0=u0,
        )

    def _models(self) -> AeroModels:
        try:
            return AeroModels.from_dict(read_mapping(self.dir / _AERO))
        except SortieError:
            raise
        except FtplanError as e:
            raise SortieError(f"{self.dir / _AERO}: {e}") from None

    def save_fit(
        self,
        models: AeroModels,
        belief: GPBelief,
        grid: np.ndarray,
        weights: np.ndarray,
        truth: np.ndarray | None,
        record: dict[str, Any],
    ) -> None:
        arrays = {"grid": grid, "weights": weights}
        if truth is not None:
            arrays["true_cm"] = truth
        atomic_write_yaml(self.dir / _AERO, models.to_dict())
        atomic_write_npz(self.dir / _GRID, **arrays)
        atomic_write_yaml(self.dir / _FIT, record)
        self.save_belief(belief)  # last: its presence marks the phase done

    def save_models(self, models: AeroModels) -> None:
        """model/aero.yaml after a refit on the flown data (cost_model.refit)."""
        atomic_write_yaml(self.dir / _AERO, models.to_dict())

    def save_belief(self, belief: GPBelief) -> None:
        save_belief_file(belief, self.dir / _GP)

    def belief_file(self) -> Path:
        """Where the current belief lives (for error messages naming the file)."""
        return self.dir / _GP

    # ---- plans/NN/

    def plan_dir(self, index: int) -> Path:
        return self.root / "plans" / f"{index:02d}"

    def save_plan(
        self,
        index: int,
        cands: list[Candidate],
        trans_fuel: np.ndarray,
        belief: GPBelief,
        rationale: dict[str, Any],
        models: AeroModels | None = None,
        prediction: dict[str, np.ndarray] | None = None,
    ) -> None:
        """prediction: the chosen card's time_s, states, nz_g and fuel_lb (predicted.npz)."""
        pdir = self.plan_dir(index)
        _save_candidates(pdir / _CANDIDATES, cands, trans_fuel)
        belief.to_npz(pdir / _GP)  # the belief this plan saw, for re-analysis
        if models is not None:
            atomic_write_yaml(pdir / _AERO, models.to_dict())  # and its cost models
        if prediction is not None:
            atomic_write_npz(pdir / _PREDICTED, **prediction)
        atomic_write_json(pdir / _RATIONALE, rationale)

    def prediction(self, index: int) -> dict[str, np.ndarray] | None:
        """plans/NN/predicted.npz, or None when that plan has none."""
        path = self.plan_dir(index) / _PREDICTED
        if not path.exists():
            return None
        return read_npz(path, ("time_s", "states", "fuel_lb"))

    def rationale(self, index: int) -> dict[str, Any] | None:
        """plans/NN/rationale.json, or None when that plan has none."""
        path = self.plan_dir(index) / _RATIONALE
        if not path.exists():
            return None
        data = read_json(path)
        return data if isinstance(data, dict) else None

    def plan_belief(self, index: int) -> GPBelief:
        return load_belief(self.plan_dir(index) / _GP)

    def candidates(self, index: int) -> list[tuple[Maneuver, np.ndarray]]:
        """(maneuver, trajectory) per candidate from plans/NN/candidates.npz."""
        z = read_npz(self.plan_dir(index) / _CANDIDATES, ("maneuvers", "states", "offsets"))
        out = []
        for i, row in enumerate(z["maneuvers"]):
            m = Maneuver(*(float(v) for v in row))
            out.append((m, z["states"][z["offsets"][i] : z["offsets"][i + 1]]))
        return out


def _save_candidates(path: Path, cands: list[Candidate], trans_fuel: np.ndarray) -> None:
    lengths = np.array([c.states.shape[0] for c in cands])
    m = [c.maneuver for c in cands]
    atomic_write_npz(
        path,
        maneuvers=np.array([[x.mach, x.gdot_up, x.gdot_down, x.g_peak, x.g_min] for x in m]),
        states=np.vstack([c.states for c in cands]),
        offsets=np.concatenate([[0], np.cumsum(lengths)]),
        base_fuel_lb=np.array([c.base_fuel_lb for c in cands]),
        transition_fuel_lb=trans_fuel,
        duration_s=np.array([c.duration_s for c in cands]),
        fuel_flow_pps=np.array([c.fuel_flow_pps for c in cands]),
        state_names=np.array(STATE_NAMES),
    )
