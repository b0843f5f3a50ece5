"""The observer against an independent truth: touchdowns flown in JSBSim's 737 (bench/jsbsim_touchdowns.py).

The observer sees the QAR file only, with the aircraft definition built from the 737's published XML
values; the truth is JSBSim's own gear forces. Tolerances from ``bench/observer_independent.py`` (200 Hz over
20 touchdowns: Fz peak error P95 2.0 %, nRMS P95 3.8 %; crab Fy peak error worst 17.7 %, the Fiala curve
below JSBSim's Pacejka one at 3-5 deg slip), with margin, so a broken strut law, timing or axis fails (a
crab taken as no lateral velocity, or a side force of the wrong sign, is a 100 % Fy error; a cornering
stiffness without its load-proportional part, 40 %).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from app.cli.main import cli
from models.flight_data import read_flight_file
from models.gear import MAIN_GEAR_POSITIONS
from models.observer import aircraft_definition_from_dict, observe

jsbsim_touchdowns = pytest.importorskip("bench.jsbsim_touchdowns", exc_type=ImportError)
pytest.importorskip("jsbsim")

#: |peak error| / nRMS of Fz, |peak error| of Fy in the crab
FZ_PEAK, FZ_NRMS, FY_PEAK = 0.05, 0.06, 0.30


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    """A level and a crabbed touchdown (seed 5, which the bench does not use), recorded at 200 Hz."""
    out = tmp_path_factory.mktemp("jsbsim")
    touchdowns = [t for t in jsbsim_touchdowns.draw_touchdowns(1, 5) if t.kind in ("level", "crab")]
    jsbsim_touchdowns.write_touchdowns(out, touchdowns, rate=200.0)
    return out, touchdowns


def _errors(time_obs, observed, time_true, true):
    inside = (time_true >= time_obs[0]) & (time_true <= time_obs[-1])
    errors = {}
    for name, k in (("Fy", 1), ("Fz", 2)):
        peak = true[inside, k][np.abs(true[inside, k]).argmax()]
        extreme = observed[:, k].max() if peak >= 0 else observed[:, k].min()
        on_obs = np.interp(time_obs, time_true, true[:, k])
        nrms = np.sqrt(np.mean((observed[:, k] - on_obs) ** 2)) / np.abs(on_obs).max()
        errors[name] = ((extreme - peak) / abs(peak), nrms, peak)
    return errors


def test_observed_loads_match_jsbsims_gear_forces(flown) -> None:
    out, touchdowns = flown
    aircraft = aircraft_definition_from_dict(json.loads((out / "aircraft.json").read_text()))
    for touchdown in touchdowns:
        loads = observe(read_flight_file(out / f"{touchdown.name}.qar.h5"), aircraft)
        assert len(loads.landings) == 1, touchdown
        time_true, true = jsbsim_touchdowns.read_truth(out / f"{touchdown.name}.truth.h5")
        for position in MAIN_GEAR_POSITIONS:
            gear = loads.landings[0].gears[position]
            errors = _errors(gear.time, gear.axle_load_body, time_true, true[position])
            peak_error, nrms, peak = errors["Fz"]
            assert peak > 50e3, (touchdown, position, peak)  # a real touchdown, not a graze
            assert abs(peak_error) < FZ_PEAK and nrms < FZ_NRMS, (touchdown, position, errors)
            if touchdown.kind == "crab":
                fy_error, _, fy_peak = errors["Fy"]
                assert abs(fy_peak) > 0.1 * peak, (touchdown, position, errors)  # the crab loads the tyres sideways
                assert abs(fy_error) < FY_PEAK, (touchdown, position, errors)


def test_the_cli_observes_jsbsim_files_with_the_737_definition(flown, tmp_path) -> None:
    out, touchdowns = flown
    files = [str(out / f"{t.name}.qar.h5") for t in touchdowns]
    arguments = ["observe", *files, "--aircraft", str(out / "aircraft.json"), "--format", "json"]
    result = CliRunner().invoke(cli, [*arguments, "--out", str(tmp_path / "loads.json")], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    document = json.loads((tmp_path / "loads.json").read_text())
    text = json.dumps(document)
    assert "jsbsim-737" in text and all(t.name in text for t in touchdowns)


def test_the_737_definition_carries_the_published_strut_values() -> None:
    document = jsbsim_touchdowns.aircraft_definition_document()
    gear = document["gear_definition"]["embedded"]["main_gear_left"]
    strut = gear["shock_absorber"]
    # 737.xml: spring_coeff 120000 lbf/ft, damping_coeff 10000 and damping_coeff_rebound 20000 lbf s/ft
    assert strut["spring_stiffness"] == pytest.approx(120_000 * 4.4482216 / 0.3048, rel=1e-6)
    assert strut["compression_damping"] == [pytest.approx(10_000 * 4.4482216 / 0.3048, rel=1e-6)]
    assert strut["rebound_damping"] == [pytest.approx(20_000 * 4.4482216 / 0.3048, rel=1e-6)]
    # left main gear at structural y = -100 in (JSBSim y right) is at +2.54 m (gearlife y left)
    assert gear["attachment"][1] == pytest.approx(2.54)
