"""bench/uncertainty_calibration.py, the rule the shipped uncertainty specification was derived with: its
after-the-fact error terms are the ones the written file draws, and it never runs on the study's seed."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from models.observer.uncertainty import DEFAULT_UNCERTAINTY, load_uncertainty_specification

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location(
    "bench_uncertainty_calibration", ROOT / "bench" / "uncertainty_calibration.py"
)
calibration = importlib.util.module_from_spec(_spec)
sys.modules["bench_uncertainty_calibration"] = calibration
_spec.loader.exec_module(calibration)

BASE = json.loads(calibration.BASE.read_text())


def test_the_shipped_specification_has_the_layout_the_calibration_measured():
    """Each draw is one row of uniform numbers over the values in file order: the shipped file's values are the
    calibration layout's, so its samples are the ones the calibration scored (a reordered file would not be)."""
    shipped = load_uncertainty_specification()
    measured = calibration.uncertainty_specification_from_dict(
        calibration.layout(BASE, dict.fromkeys(calibration.FACTOR_COMPONENTS, 0.1), 1e-6)
    )
    assert [(v.key, v.kind) for v in shipped.values] == [(v.key, v.kind) for v in measured.values]
    assert DEFAULT_UNCERTAINTY.name == "uncertainty_v2_2.json"


@pytest.mark.parametrize("seed", [20_271_215, 5])
def test_after_the_fact_terms_equal_the_written_files_draws(seed):
    """The factors and levers the calibration applies after the fact, from the draw's uniform numbers, are the
    values a specification with those ranges draws itself (numpy's uniform is low + (high - low) U per value)."""
    widths = {"Fx": 0.116, "Fy": 0.089, "Fz": 0.055, "Mx": 0.121, "Mz": 0.207}
    lever = 1.78e-6
    written = calibration.uncertainty_specification_from_dict(calibration.layout(BASE, widths, lever))
    index = 3
    drawn = written.draw(19, seed + 100_001 + index)
    u = calibration.unit_draws(BASE, 19, seed, index)
    for c, h in widths.items():
        expected = np.array([s.values[f"observer_error.{c}"] for s in drawn])
        np.testing.assert_array_equal(calibration.factor(u[f"observer_error.{c}"], h), expected)
    e = np.array([s.values["observer_error_lever.My"] for s in drawn])
    np.testing.assert_array_equal(-lever + (lever - -lever) * u["observer_error_lever.My"], e)
    # and the truth parameters of each sample are those of the switched-off layout the calibration observed
    off = calibration._off(BASE).draw(19, seed + 100_001 + index)
    truth = set(written.truth_parameters)
    for a, b in zip(drawn, off):
        assert {k: v for k, v in a.values.items() if k.split(".")[0] in truth} == {
            k: v for k, v in b.values.items() if k.split(".")[0] in truth
        }


def test_the_calibration_refuses_the_study_seed(monkeypatch, capsys):
    monkeypatch.setattr(
        sys, "argv", ["uncertainty_calibration.py", "2", "1", "--seed", str(calibration.study.STUDY_SEED)]
    )
    with pytest.raises(SystemExit):
        calibration.main()
    assert "study's seed" in capsys.readouterr().err
