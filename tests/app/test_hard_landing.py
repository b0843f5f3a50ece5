"""Hard-landing screening (``app.processing.hard_landing``): the gross-weight-dependent thresholds, the peak
vertical load against the limit load, and ``GEARLIFE_HARD_LANDING`` overrides."""

from __future__ import annotations

import pytest

from app.config import Settings
from app.processing.hard_landing import HardLandingCriteria, check_landing


def verdicts(criteria: HardLandingCriteria, **landing) -> dict[str, tuple[object, bool]]:
    values = {"normal_load_factor": 1.2, "sink_speed": 1.0, "bounced": False, "peak_vertical_load": {}} | landing
    return {c["criterion"]: (c["threshold"], c["exceeded"]) for c in check_landing(criteria, **values)}


def test_thresholds_drop_above_the_maximum_landing_weight() -> None:
    criteria = HardLandingCriteria()
    light, heavy = criteria.maximum_landing_weight, criteria.maximum_landing_weight + 1.0
    firm = {"normal_load_factor": 2.0, "sink_speed": 2.5}  # within the limits at landing weight, past them above
    assert verdicts(criteria, gross_weight=light, **firm) == {
        "normal_load_factor": (2.6, False),
        "sink_speed": (3.05, False),
        "bounced": (None, False),
    }
    assert verdicts(criteria, gross_weight=heavy, **firm) == {
        "normal_load_factor": (1.7, True),
        "sink_speed": (1.83, True),
        "bounced": (None, False),
    }


def test_each_main_gear_peak_load_is_checked_against_the_limit_load() -> None:
    checks = verdicts(HardLandingCriteria(), gross_weight=60e3, peak_vertical_load={"MLG-L": 430e3, "MLG-R": 400e3})
    assert checks["peak_vertical_load_MLG-L"] == (427.6e3, True)
    assert checks["peak_vertical_load_MLG-R"] == (427.6e3, False)


def test_overrides_from_the_environment_apply_and_unknown_names_are_refused(monkeypatch) -> None:
    monkeypatch.setenv("GEARLIFE_HARD_LANDING", '{"sink_speed": 2.8, "bounced_is_hard": false}')
    criteria = HardLandingCriteria.from_overrides(Settings().hard_landing)
    checks = verdicts(criteria, gross_weight=60e3, sink_speed=2.9, bounced=True)
    assert checks["sink_speed"] == (2.8, True) and checks["bounced"] == (None, False)
    with pytest.raises(ValueError, match="unknown hard-landing criteria"):
        HardLandingCriteria.from_overrides({"sink_rate": 2.8})
