"""Gear schema v2 ``tyre.cornering_stiffness_per_load``: a cornering stiffness that grows with the normal force
(JSBSim's BOGEY side force is a coefficient of the slip angle times the load), numpy and numba alike."""

from __future__ import annotations

import json

import numpy as np
import pytest

from models.gear import kernels
from models.gear.definition import DEFAULT_DEFINITION, gear_definition_from_dict
from models.gear.tyre import TyreArrays, fiala_forces

PER_LOAD = 7.7  # N/rad per N: JSBSim's default slope 0.8 x 0.06 x 2.8 per degree


def _tyre(constant: float, per_load: float):
    document = json.loads(DEFAULT_DEFINITION.read_text())
    document["main_gear"]["tyre"].update(cornering_stiffness=constant, cornering_stiffness_per_load=per_load)
    return gear_definition_from_dict(document).main_gears["MLG-L"].tyre


def test_the_definition_reads_the_key_and_defaults_to_none() -> None:
    assert _tyre(1.0, PER_LOAD).cornering_stiffness_per_load == PER_LOAD
    assert (
        gear_definition_from_dict(json.loads(DEFAULT_DEFINITION.read_text()))
        .main_gears["MLG-L"]
        .tyre.cornering_stiffness_per_load
        == 0.0
    )


@pytest.mark.parametrize("load", [50e3, 150e3])
def test_small_slip_side_force_is_the_slope_times_the_load(load: float) -> None:
    alpha = 0.001  # rad, well inside the adhesive region (Fiala's cubic bends 0.3 % here)
    tyres = TyreArrays.stack([_tyre(0.0, PER_LOAD)])
    _, fy, _ = fiala_forces(tyres, np.array([load]), np.array([0.0]), np.array([alpha]))
    assert fy[0] == pytest.approx(-PER_LOAD * load * np.tan(alpha), rel=0.01)
    # a constant stiffness gives the same side force at any load below saturation
    constant = TyreArrays.stack([_tyre(PER_LOAD * 100e3, 0.0)])
    _, fy_constant, _ = fiala_forces(constant, np.array([load]), np.array([0.0]), np.array([alpha]))
    assert fy_constant[0] == pytest.approx(-PER_LOAD * 100e3 * np.tan(alpha), rel=0.01)


@pytest.mark.parametrize("alpha", [0.004, 0.05, 0.3])
def test_the_compiled_tyre_agrees(alpha: float) -> None:
    tyre = _tyre(2.0e5, PER_LOAD)
    row = np.array([getattr(tyre, c) for c in kernels.TYRE_COLUMNS])
    expected = fiala_forces(TyreArrays.stack([tyre]), np.array([120e3]), np.array([-0.01]), np.array([alpha]))
    assert np.allclose(kernels.fiala(row, 120e3, -0.01, alpha), [e[0] for e in expected], rtol=1e-12)
