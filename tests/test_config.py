from pathlib import Path

import pytest
import yaml

from ftplan.core.errors import ConfigError
from ftplan.maneuvers.card import Maneuver
from ftplan.maneuvers.profile import commanded_g, load_factor_profile
from ftplan.settings import PROFILE_DIR, load_settings


def test_paper_numbers(settings):
    assert settings.mcts.depth == 2 and settings.mcts.discount == 0.95
    assert settings.mcts.simulations_per_action * 136 == 680
    assert settings.reward.lambda_fuel == 0.02 and settings.reward.lambda_trans == 0.005
    assert settings.gp.noise_variance == 1e-4
    assert [m.mach for m in settings.baseline] == [0.5, 0.7, 0.9]


def test_profile_shape(settings):
    m = Maneuver(mach=0.7, gdot_up=1.5, gdot_down=-1.5, g_peak=3.0, g_min=-0.5)
    t, g = load_factor_profile(m, settings.flight)
    assert t[1] - t[0] == pytest.approx(0.2)
    # 1.5 s steady + 2/1.5 up + 3.5/1.5 down + 1.5/1.5 return + 1.5 s steady
    assert t[-1] == pytest.approx(1.5 + 2 / 1.5 + 3.5 / 1.5 + 1.0 + 1.5, abs=0.2)
    assert commanded_g(m, settings.flight, 1.5 + 2 / 1.5) == pytest.approx(3.0)
    assert g[0] == 1.0 and g[-1] == 1.0 and g.min() >= -0.5


def _write(tmp_path: Path, mutate) -> Path:
    src = Path(load_settings().source)
    data = yaml.safe_load(src.read_text())
    mutate(data)
    p = tmp_path / "ftplan.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


@pytest.mark.parametrize(
    "mutate, needle",
    [
        (lambda d: d["mcts"].__setitem__("depth", "two"), "mcts.depth: expected an integer"),
        (
            lambda d: d["reward"].__setitem__("lambda_fuel", -1.0),
            "reward.lambda_fuel: -1.0 is outside",
        ),
        (lambda d: d["gp"].pop("noise_variance"), "gp.noise_variance: missing"),
        (lambda d: d["mcts"].__setitem__("bogus", 1), "mcts: unknown field(s) bogus"),
        (lambda d: d.__setitem__("bogus", 1), ".yaml: unknown field(s) bogus"),  # not ": : "
        (lambda d: d["baseline"][0].__setitem__("g_peak", 0.5), "baseline[0]: bad maneuver"),
        (  # the deceleration term is the sixth column: it needs the sink term's fifth
            lambda d: d["cost_model"].__setitem__("transition_sink_prior", None),
            "cost_model.transition_slow_prior: need null, or a number >= 0 with a",
        ),
        (  # a retired option switched on cannot be reproduced: refused, not ignored
            lambda d: d["cost_model"].__setitem__("lift_pitch_rate", True),
            "cost_model.lift_pitch_rate: True is retired",
        ),
    ],
)
def test_bad_config_names_file_and_field(tmp_path, mutate, needle):
    p = _write(tmp_path, mutate)
    with pytest.raises(ConfigError) as e:
        load_settings(p)
    msg = str(e.value)
    assert str(p) in msg and needle in msg and "\n" not in msg


def test_snapshot_round_trip(tmp_path, settings):
    p = tmp_path / "snap.yaml"
    p.write_text(yaml.safe_dump(settings.to_dict()))
    assert load_settings(p).to_dict() == settings.to_dict()


def test_older_snapshot_with_the_retired_mcts_seed_loads_with_a_note(tmp_path, settings):
    """Sortie snapshots written before issue 12 carry mcts.seed (never read on the sortie path):
    they still load, the key is dropped with a note, and a new snapshot no longer has it."""
    old = settings.to_dict()
    assert "seed" not in old["mcts"]
    old["mcts"]["seed"] = 3
    p = tmp_path / "config.yaml"
    p.write_text(yaml.safe_dump(old))
    back = load_settings(p)
    assert back.to_dict() == settings.to_dict()
    (note,) = back.notes
    assert str(p) in note and "mcts.seed ignored" in note and "\n" not in note
    assert settings.notes == () and "notes" not in settings.to_dict()
    # the committed sample sorties were written with it, and load
    sample = Path(__file__).parent / "samples" / "planned" / "config.yaml"
    assert "mcts.seed ignored" in load_settings(sample).notes[0]


@pytest.mark.parametrize(
    ("block", "key", "off", "on"),
    [
        ("gp", "mean", "prior", "ridge"),
        ("cost_model", "lift_pitch_rate", False, True),
    ],
)
def test_options_retired_in_round_6_load_off_and_refuse_on(tmp_path, settings, block, key, off, on):
    """Issue 21 retired options no shipped profile selected: a snapshot that had one off still
    loads (a note), one that had it on cannot be reproduced by this code (a one-line error)."""
    snap = settings.to_dict()
    snap[block][key] = off
    p = tmp_path / "config.yaml"
    p.write_text(yaml.safe_dump(snap))
    back = load_settings(p)
    assert back.to_dict() == settings.to_dict() and f"{block}.{key} ignored" in back.notes[0]
    snap[block][key] = on
    p.write_text(yaml.safe_dump(snap))
    with pytest.raises(ConfigError) as e:
        load_settings(p)
    msg = str(e.value).replace("'", "")
    assert f"{block}.{key}: {on} is retired" in msg and "\n" not in msg


def test_a_misspelt_mcts_key_is_still_an_error(tmp_path):
    p = _write(tmp_path, lambda d: d["mcts"].__setitem__("sed", 0))
    with pytest.raises(ConfigError, match=r"mcts: unknown field\(s\) sed"):
        load_settings(p)


def test_missing_referenced_file_names_the_referring_file(tmp_path):
    # was "<package>/configs/nope.yaml: cannot read", a path the user never wrote
    p = _write(tmp_path, lambda d: d.__setitem__("aircraft", "nope.yaml"))
    with pytest.raises(ConfigError, match=r"aircraft: 'nope.yaml' not found") as e:
        load_settings(p)
    assert str(e.value).startswith(str(p))


def test_not_yaml(tmp_path):
    p = tmp_path / "x.yaml"
    p.write_text("a: [1, 2\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_settings(p)


# --------------------------------------------------------------------------- profiles


def test_ftplan_profile_is_the_base_file(ftplan_settings):
    base = load_settings()
    assert ftplan_settings.profile == "ftplan" and base.profile == "ftplan"
    assert ftplan_settings.to_dict() == base.to_dict()
    assert yaml.safe_load((PROFILE_DIR / "ftplan.yaml").read_text()) == {}


def test_paper_profile_overlays_the_base(settings, ftplan_settings):
    a, b = settings.to_dict(), ftplan_settings.to_dict()
    assert a["profile"] == "paper" and b["profile"] == "ftplan"
    assert b["gp"]["optimizer"] == "map-lbfgsb" and b["gp"]["scaling"] == "envelope"
    # deep merge: keys the overlay leaves alone keep the base's values, in the same block too
    assert b["gp"]["kernel"] == a["gp"]["kernel"]
    assert {**b["action_space"], "prune": None} == {**a["action_space"], "prune": None}
    assert a["gp"]["optimizer"] == "nelder-mead" and a["gp"]["refit"] == "baseline"
    # the paper's hand-pruned M0.5 / 4 g is left to the feasibility model in ftplan
    assert a["action_space"]["prune"] and not b["action_space"]["prune"]
    assert b["feasibility"]["prune"] and not a["feasibility"]["prune"]
    # a mapping value is replaced, not merged: the paper has no length-scale overrides
    assert b["gp"]["length_scale_prior_overrides"] and a["gp"]["length_scale_prior_overrides"] == {}


def test_profile_snapshot_keeps_its_profile(tmp_path, ftplan_settings):
    p = tmp_path / "config.yaml"
    p.write_text(yaml.safe_dump(ftplan_settings.to_dict()))
    again = load_settings(p)
    assert again.profile == "ftplan" and again.to_dict() == ftplan_settings.to_dict()


def test_unknown_profile_is_one_line():
    with pytest.raises(ConfigError, match=r"unknown profile 'nope': choose from ftplan, paper$"):
        load_settings(profile="nope")


def test_overlay_is_validated_like_the_base(tmp_path, monkeypatch):
    from ftplan.settings import load as config

    prof = tmp_path / "profiles"
    prof.mkdir()
    monkeypatch.setattr(config, "PROFILE_DIR", prof)
    (prof / "typo.yaml").write_text("gp:\n  optimiser: map-lbfgsb\n")
    with pytest.raises(ConfigError) as e:
        load_settings(profile="typo")
    assert str(e.value) == f"{prof / 'typo.yaml'}: gp: unknown field(s) optimiser"
    (prof / "bad.yaml").write_text("gp:\n  restarts: -1\n")
    with pytest.raises(ConfigError, match=r"bad.yaml: gp.restarts: -1 is outside"):
        load_settings(profile="bad")
    (prof / "nm.yaml").write_text("gp:\n  optimizer: nelder-mead\n")  # the priors need MAP
    with pytest.raises(ConfigError, match=r"nm.yaml: gp.optimizer: nelder-mead fits"):
        load_settings(profile="nm")


@pytest.mark.parametrize(
    "change, needle",
    [
        ({"length_scale_prior_overrides": {"alpha": [0.1, 0.2]}}, "'alpha' is not a GP input"),
        ({"length_scale_prior_overrides": {"mach": [0.0, 0.2]}}, "need median > 0"),
        ({"length_scale_prior": "none"}, "need a length_scale_prior"),
    ],
)
def test_length_scale_prior_overrides_are_checked(tmp_path, monkeypatch, change, needle):
    from ftplan.settings import load as config

    overlay = {"gp": change}
    prof = tmp_path / "profiles"
    prof.mkdir()
    (prof / "x.yaml").write_text(yaml.safe_dump(overlay))
    monkeypatch.setattr(config, "PROFILE_DIR", prof)
    with pytest.raises(ConfigError, match=needle):
        load_settings(profile="x")
