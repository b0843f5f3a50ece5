"""Compiled per-cycle damage: mean-stress correction, S-N and Miner's rule in one pass over the cycles.

:func:`accumulate_cycle_damage` is the chain's hot loop (about 1e6 cycles per noisy flight): it evaluates, per
cycle, what :func:`models.fatigue.meanstress.equivalent_amplitude`, :meth:`models.fatigue.sn.SNCurve.damage` and
``np.bincount`` give composed (those stay the reference and the public functions; the tests hold the two equal
to 1e-13 relative, plus :data:`DAMAGE_FLOOR` per cycle), without the full-size temporaries of each step.

A cycle whose damage is below :data:`DAMAGE_FLOOR` (the small cycles of sensor noise, 1e-40 and less under
Haibach's slope) is not evaluated: the logarithm and exponential of every such cycle were most of the chain's
time on a noisy flight, and the sum of all of them is below 1e-20, under the rounding of any damage that
reaches a fatigue index.
"""

from __future__ import annotations

import math

import numpy as np

from models.compiled import kernel
from models.fatigue.meanstress import MEAN_STRESS_METHODS

#: method codes of :func:`accumulate_cycle_damage`, the index in :data:`MEAN_STRESS_METHODS`
NONE, GOODMAN, GERBER, SODERBERG, MORROW, SWT, WALKER = range(len(MEAN_STRESS_METHODS))
#: Miner damage of one cycle below which it is not evaluated (counted as 0)
DAMAGE_FLOOR = 1e-30


def negligible_ratio(knee_cycles: float, slope_below: float, damage_floor: float = DAMAGE_FLOOR) -> float:
    """Amplitude ratio to the knee below which one (whole) cycle's damage ``(ratio)^k_below / knee_cycles`` is
    under ``damage_floor``; 1 (the knee) for an endurance limit (``slope_below`` inf: no damage below it)."""
    return float(min((damage_floor * knee_cycles) ** (1.0 / slope_below), 1.0))


@kernel(error_model="numpy")
def accumulate_cycle_damage(
    stress_range: np.ndarray,
    mean_stress: np.ndarray,
    count: np.ndarray,
    channel: np.ndarray,
    start: int,
    stop: int,
    first_channel: int,
    method: int,
    parameter: float,
    neglect_compressive: bool,
    knee_amplitude: float,
    knee_cycles: float,
    slope: float,
    slope_below: float,
    floor_ratio: float,
    damage: np.ndarray,
) -> tuple[float, float]:
    """Add the Miner damage ``n/N`` of cycles ``start:stop`` to ``damage[channel - first_channel]``.

    Per cycle: amplitude ``stress_range/2`` and ``mean_stress`` (Pa), the mean set to 0 if compressive and
    ``neglect_compressive``, the equivalent fully reversed amplitude by ``method`` (a code above;
    ``parameter``: the ultimate strength for Goodman and Gerber, the yield strength for Soderberg, σ'f for
    Morrow, γ for Walker, Pa or -), then ``N = knee_cycles (σar/knee_amplitude)^-k`` with ``k = slope`` at or
    above the knee amplitude and ``slope_below`` under it; cycles with ``σar/knee_amplitude < floor_ratio``
    (:func:`negligible_ratio`) add nothing. Returns the lowest and highest mean stress of the cycles as given
    (Pa; ``(inf, -inf)`` for none), for the caller's static-failure check
    (:func:`models.fatigue.meanstress.check_mean_stress_range`), which must run before the result is used.
    """
    lowest, highest = math.inf, -math.inf
    for i in range(start, stop):
        amplitude, mean = 0.5 * stress_range[i], mean_stress[i]
        lowest, highest = min(lowest, mean), max(highest, mean)
        if neglect_compressive:
            mean = max(mean, 0.0)
        if method == GOODMAN or method == SODERBERG or method == MORROW:
            equivalent = amplitude / (1.0 - mean / parameter)
        elif method == GERBER:
            equivalent = amplitude / (1.0 - (mean / parameter) ** 2)
        elif method == SWT:
            equivalent = math.sqrt(max(mean + amplitude, 0.0) * amplitude)
        elif method == WALKER:
            equivalent = max(mean + amplitude, 0.0) ** (1.0 - parameter) * amplitude**parameter
        else:
            equivalent = amplitude
        ratio = equivalent / knee_amplitude
        if ratio < floor_ratio:
            continue
        k = slope if ratio >= 1.0 else slope_below
        # ratio^-k as exp(-k log ratio): ~0.6x the time of pow, within ~1e-14 relative (k |log ratio| < 100)
        damage[channel[i] - first_channel] += count[i] / (knee_cycles * math.exp(-k * math.log(ratio)))
    return lowest, highest
