"""What makes long fuel-budgeted sorties fast (issue 9) changes no number: the in-place kernel,
the block Cholesky update, the model store's belief cache, the YAML parse cache; plus the refit
cadence (gp.refit_growth) and the campaign's several fuel budgets."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import scipy.linalg as sla

from ftplan.belief.gp import GPBelief
from ftplan.belief.kernel import Matern52ARD
from ftplan.campaign.run import budget_tag, jobs_for, parse_fuel_budgets
from ftplan.core.boundedio import read_yaml
from ftplan.core.errors import ConfigError
from ftplan.cycle.update import _refit_due
from ftplan.sortie.store import load_belief, save_belief_file

LS = np.array([0.3, 0.5, 0.4, 2.0, 0.25, 2.0, 0.2, 0.6])


def _data(n: int, seed: int = 3) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    x = rng.random((n, 8))
    return x, np.sin(3 * x[:, 6]) * x[:, 0] + rng.normal(0, 0.01, n)


def test_kernel_in_place_blocks_equal_the_plain_formula() -> None:
    # oracle: pairwise distances by broadcasting (no gemm), R&W eq. 4.17; more rows than one block
    rng = np.random.default_rng(1)
    a, b = rng.random((700, 8)), rng.random((90, 8))
    k = Matern52ARD(LS, 0.7)
    r = np.sqrt((((a[:, None, :] - b[None, :, :]) / LS) ** 2).sum(-1))
    ref = 0.7 * (1 + np.sqrt(5) * r + 5 / 3 * r**2) * np.exp(-np.sqrt(5) * r)
    np.testing.assert_allclose(k(a, b), ref, rtol=0, atol=1e-13)
    # and bit for bit the one-line expression the kernel used before (same operations, order)
    d2 = k._sq_dist(a, b)
    r5 = np.sqrt(5.0 * d2)
    np.testing.assert_array_equal(k(a, b), 0.7 * (1.0 + r5 + (5.0 / 3.0) * d2) * np.exp(-r5))


def test_block_cholesky_updates_equal_a_fresh_factorisation(settings) -> None:
    x, y = _data(600)
    belief = GPBelief.from_settings(x[:200], y[:200], settings, LS, 0.7)
    for lo in range(200, 600, 80):  # five maneuvers' worth, one block each
        belief.add_data(x[lo : lo + 80], y[lo : lo + 80])
    assert not belief.fresh
    k = belief.kernel(belief.train_scaled)
    fresh = sla.cholesky(k + belief.observation_variance * np.eye(600), lower=True)
    np.testing.assert_allclose(belief.cholesky, fresh, rtol=0, atol=1e-10)


def test_store_belief_cache_gives_what_reading_the_file_gives(settings, tmp_path) -> None:
    x, y = _data(150)
    path = tmp_path / "gp.npz"
    belief = GPBelief.from_settings(x, y, settings, LS, 0.7)
    save_belief_file(belief, path)
    hit = load_belief(path)
    assert hit is not belief  # a copy: conditioning it must not change what is cached
    read = GPBelief.from_npz(path)
    grid = _data(40, seed=9)[0]
    for a, b in zip(hit.predict(grid), read.predict(grid), strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(hit.cholesky, read.cholesky)
    hit.add_data(*_data(20, seed=5))
    assert load_belief(path).n == 150
    # a block-extended belief is not cached (its factor is not bit for bit the fresh one) ...
    save_belief_file(hit, path)
    assert load_belief(path).fresh
    # ... and a file changed behind the cache's back is read again
    GPBelief.from_settings(x[:50], y[:50], settings, LS, 0.7).to_npz(path)
    assert load_belief(path).n == 50


def test_store_keeps_a_belief_it_read_for_the_next_read(settings, tmp_path, monkeypatch) -> None:
    # update saves an extended belief, plan reads it, the next update reads it again: the
    # second read is a hit, bit for bit the first, and does not refactorise
    path = Path(tmp_path) / "gp.npz"
    x, y = _data(120)
    belief = GPBelief.from_settings(x[:100], y[:100], settings, LS, 0.7).add_data(x[100:], y[100:])
    save_belief_file(belief, path)
    reads = []
    real = GPBelief.from_npz.__func__
    monkeypatch.setattr(
        GPBelief, "from_npz", classmethod(lambda c, p: reads.append(p) or real(c, p))
    )
    first, second = load_belief(path), load_belief(path)
    assert len(reads) == 1 and first is not second
    np.testing.assert_array_equal(first.cholesky, second.cholesky)
    first.add_data(*_data(5, seed=8))  # conditioning a copy leaves the cached one alone
    assert load_belief(path).n == 120 and len(reads) == 1


def test_yaml_cache_is_exact_and_returns_copies(tmp_path) -> None:
    p = tmp_path / "card.yaml"
    p.write_text("mach: 0.5\nlist: [1, 2]\n")
    first = read_yaml(p)
    first["list"].append(3)  # a caller changing what it read does not change the next read
    assert read_yaml(p) == {"mach": 0.5, "list": [1, 2]}
    p.write_text("mach: 0.6\nlist: [1, 2]\n")  # same size, same inode, maybe the same mtime
    assert read_yaml(p)["mach"] == 0.6


def _debrief(n: int, refit: bool) -> SimpleNamespace:
    return SimpleNamespace(n_train=n, refit=refit)  # the two fields _refit_due reads


class _Sortie:
    def __init__(self, settings, n_fit: int) -> None:
        self.settings = settings
        self.model = type("M", (), {"fit_record": staticmethod(lambda: {"n_train": n_fit})})()


def test_refit_growth_refits_once_n_grew_by_the_fraction(ftplan_settings, settings) -> None:
    every = _Sortie(ftplan_settings, 200)
    gp = dataclasses.replace(ftplan_settings.gp, refit_growth=0.0)
    every.settings = dataclasses.replace(ftplan_settings, gp=gp)
    assert _refit_due(every, [], 201)  # growth 0: every update (before issue 9)
    s = _Sortie(ftplan_settings, 200)
    assert s.settings.gp.refit_growth == 0.25  # the ftplan profile
    assert not _refit_due(s, [], 249)  # since fit-baseline's 200
    assert _refit_due(s, [], 250)
    history = [_debrief(250, True), _debrief(290, False)]
    assert not _refit_due(s, history, 312)  # since the refit at 250
    assert _refit_due(s, history, 313)
    assert not _refit_due(_Sortie(settings, 200), [], 10_000)  # paper: never after the baseline


def test_several_fuel_budgets_fly_the_same_seeds_into_named_folders(tmp_path) -> None:
    assert parse_fuel_budgets("none, 1500,none") == [None, 1500.0]
    for bad in ("", "0", "-5", "lots", "nan"):
        with pytest.raises(ConfigError, match="--fuel-budgets"):
            parse_fuel_budgets(bad)
    assert budget_tag(None) == "count" and budget_tag(1500.0) == "1500lb"
    jobs = jobs_for(tmp_path, ["greedy", "fixed"], 2, 7, None, None, ("ftplan",),
                    fuel_budgets=[None, 800.0, 1500.0])  # fmt: skip
    names = [Path(j.path).name for j in jobs]
    # per run: the budgeted (long) sorties first, largest first, then the count-limited one
    assert names[:6] == [
        "ftplan-1500lb-greedy-00", "ftplan-1500lb-fixed-00", "ftplan-800lb-greedy-00",
        "ftplan-800lb-fixed-00", "ftplan-count-greedy-00", "ftplan-count-fixed-00",
    ]  # fmt: skip
    assert {j.seed for j in jobs[:6]} == {7} and {j.seed for j in jobs[6:]} == {8}
    count = [j for j in jobs if "count" in j.path]
    assert all(j.count_limited and j.fuel_budget_lb is None for j in count)
    # without --fuel-budgets the folders keep their names
    plain = jobs_for(tmp_path, ["greedy"], 1, 0, None, None, ("paper",))
    assert Path(plain[0].path).name == "paper-greedy-00" and not plain[0].count_limited


def test_campaign_refuses_both_budget_options_in_one_line(tmp_path) -> None:
    from typer.testing import CliRunner

    from ftplan.cli import app

    args = ["campaign", str(tmp_path / "c"), "--fuel-budget", "800", "--fuel-budgets", "none"]
    r = CliRunner().invoke(app, args)
    assert r.exit_code != 0 and "give one of them" in r.output
    assert "Traceback" not in r.output and not (tmp_path / "c").exists()
    r = CliRunner().invoke(app, ["campaign", str(tmp_path / "d"), "--fuel-budgets", "x"])
    assert r.exit_code != 0 and "--fuel-budgets: 'x'" in r.output


def test_cleaned_telemetry_cache_is_what_parsing_the_file_gives(tmp_path) -> None:
    import shutil

    from ftplan.sortie import acceptance
    from ftplan.sortie.data import clean_telemetry
    from ftplan.sortie.folder import Sortie
    from ftplan.telemetry.recorder import read_telemetry

    shutil.copytree(Path(__file__).parents[1] / "sorties" / "example", tmp_path / "s")
    sortie = Sortie.load(tmp_path / "s")
    slot = next(s for s in sortie.slots() if s.recorded)
    first, second = clean_telemetry(slot, sortie.settings), clean_telemetry(slot, sortie.settings)
    oracle = acceptance.clean(read_telemetry(slot.telemetry_path), sortie.settings.aircraft)
    for name, col in oracle.telemetry.columns.items():
        np.testing.assert_array_equal(second[name], col)
    assert first is not second and first.columns is not second.columns
    with pytest.raises(ValueError):
        second["mach"][0] = 9.0  # cached columns are read-only
    second.columns["extra"] = np.zeros(1)  # a caller's own dict: the next read is unchanged
    assert "extra" not in clean_telemetry(slot, sortie.settings)
    # an in-place rewrite of the same size (the clock cannot tell) is read again
    text = slot.telemetry_path.read_text()
    lines = text.split("\n")
    i = lines[0].split(",").index(next(c for c in lines[0].split(",") if c.startswith("mach ")))
    cells = lines[1].split(",")
    cells[i] = cells[i][:-1] + ("1" if cells[i][-1] != "1" else "2")
    lines[1] = ",".join(cells)
    slot.telemetry_path.write_text("\n".join(lines))
    assert len("\n".join(lines)) == len(text)
    changed = clean_telemetry(slot, sortie.settings)["mach"][0]
    assert changed != first["mach"][0]
    assert changed == float(cells[i])
