"""What the GP is trained on: every gp.train_stride-th sample of a recording (issue 9)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import yaml

from ftplan.belief import STATE_NAMES
from ftplan.core.errors import ConfigError
from ftplan.settings import load_settings
from ftplan.sortie.data import gp_training_data, training_data
from ftplan.telemetry.recorder import read_telemetry

RECORDING = Path(__file__).resolve().parent / "samples/recorded/maneuvers/01_baseline/telemetry.csv"


def _with_stride(settings, k: int):
    return dataclasses.replace(settings, gp=dataclasses.replace(settings.gp, train_stride=k))


def test_stride_keeps_every_kth_recorded_sample_from_the_first(settings) -> None:
    tel = read_telemetry(RECORDING)
    x_all, y_all, method = training_data(tel, settings)
    assert x_all.shape[0] == len(tel) > 30  # the sample is complete: row i is recorded row i
    for k in (1, 2, 3, 7):
        x, y, m = gp_training_data(tel, _with_stride(settings, k))
        rows = np.arange(0, len(tel), k)  # oracle: the recording's own rows 0, k, 2k, ...
        assert x.shape == (-(-len(tel) // k), len(STATE_NAMES)) and m == method
        np.testing.assert_array_equal(x, np.column_stack([tel[c][rows] for c in STATE_NAMES]))
        np.testing.assert_array_equal(y, y_all[rows])
        # 5 Hz recording: kept samples are k / 5 s apart
        np.testing.assert_allclose(np.diff(tel["time_s"][rows]), k / 5.0, atol=0.02)


def test_paper_and_ftplan_profiles_train_on_every_sample(settings, ftplan_settings) -> None:
    # measured and not shipped for the F-16 (docs/planning-experiment.md, round 4): 2.5 Hz cost
    # true RMSE in the count-limited sortie
    assert settings.gp.train_stride == 1 and ftplan_settings.gp.train_stride == 1
    tel = read_telemetry(RECORDING)
    x, y, _ = gp_training_data(tel, settings)
    np.testing.assert_array_equal(y, training_data(tel, settings)[1])


@pytest.mark.parametrize("bad", [0, -1, 2.5, "two"])
def test_bad_train_stride_is_one_line(tmp_path, bad) -> None:
    data = yaml.safe_load(Path(load_settings().source).read_text())
    data["gp"]["train_stride"] = bad
    p = tmp_path / "ftplan.yaml"
    p.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError) as e:
        load_settings(p)
    assert "gp.train_stride" in str(e.value) and "\n" not in str(e.value)
