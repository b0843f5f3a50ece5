"""Mean-stress correction: the fully reversed stress amplitude equivalent to a cycle.

Every method maps (``stress_amplitude`` σa, ``mean_stress`` σm), Pa, to the equivalent
amplitude at zero mean σar, Pa, that the S-N curve (defined on amplitude at σm = 0) takes:

- Goodman (the paper's): ``σar = σa / (1 - σm/σu)``
- Gerber: ``σar = σa / (1 - (σm/σu)^2)``
- Soderberg: ``σar = σa / (1 - σm/σy)``
- Morrow: ``σar = σa / (1 - σm/σ'f)``
- Smith-Watson-Topper: ``σar = sqrt(σmax·σa)``, σmax = σm + σa
- Walker: ``σar = σmax^(1-γ) · σa^γ``

SWT and Walker give σar = 0 (no damage) when σmax <= 0.

Compressive means (σm < 0), policy ``compressive_mean``:

- ``"neglect"`` (default, conservative): a compressive mean is taken as zero, σar = σa.
- ``"formula"``: the formula is applied as written (credit for compression; Gerber, being
  symmetric in σm, then penalises compression like tension).

A tensile mean at or above the ultimate strength (or at or above the strength in a method's
denominator: yield for Soderberg, σ'f for Morrow) is static failure, not fatigue: it raises
:class:`MeanStressError` instead of returning a negative or NaN amplitude.
"""

from __future__ import annotations

import numpy as np

from models.fatigue.materials import Material

MEAN_STRESS_METHODS = ("none", "goodman", "gerber", "soderberg", "morrow", "swt", "walker")
COMPRESSIVE_MEAN_POLICIES = ("neglect", "formula")


class MeanStressError(ValueError):
    """A cycle's mean stress is beyond what the correction (and the material) can carry."""


def _check_below(mean_stress: np.ndarray, limit: float, what: str) -> None:
    worst = float(np.max(mean_stress, initial=-np.inf))
    if worst >= limit:
        raise MeanStressError(
            f"mean stress {worst / 1e6:.1f} MPa is at or above the {what} "
            f"{limit / 1e6:.1f} MPa: static failure, not a fatigue cycle"
        )


def goodman(stress_amplitude: np.ndarray, mean_stress: np.ndarray, ultimate_strength: float) -> np.ndarray:
    """Goodman: ``σa / (1 - σm/σu)``, Pa."""
    _check_below(np.asarray(mean_stress), ultimate_strength, "ultimate strength")
    return stress_amplitude / (1.0 - mean_stress / ultimate_strength)


def gerber(stress_amplitude: np.ndarray, mean_stress: np.ndarray, ultimate_strength: float) -> np.ndarray:
    """Gerber: ``σa / (1 - (σm/σu)^2)``, Pa."""
    _check_below(np.abs(mean_stress), ultimate_strength, "ultimate strength (Gerber, |σm|)")
    return stress_amplitude / (1.0 - (mean_stress / ultimate_strength) ** 2)


def soderberg(stress_amplitude: np.ndarray, mean_stress: np.ndarray, yield_strength: float) -> np.ndarray:
    """Soderberg: ``σa / (1 - σm/σy)``, Pa."""
    _check_below(np.asarray(mean_stress), yield_strength, "yield strength (Soderberg)")
    return stress_amplitude / (1.0 - mean_stress / yield_strength)


def morrow(stress_amplitude: np.ndarray, mean_stress: np.ndarray, fatigue_strength_coefficient: float) -> np.ndarray:
    """Morrow: ``σa / (1 - σm/σ'f)``, Pa."""
    _check_below(np.asarray(mean_stress), fatigue_strength_coefficient, "fatigue strength coefficient")
    return stress_amplitude / (1.0 - mean_stress / fatigue_strength_coefficient)


def smith_watson_topper(stress_amplitude: np.ndarray, mean_stress: np.ndarray) -> np.ndarray:
    """Smith-Watson-Topper: ``sqrt(σmax·σa)``, 0 where σmax <= 0, Pa."""
    maximum_stress = np.maximum(np.add(mean_stress, stress_amplitude), 0.0)
    return np.sqrt(maximum_stress * stress_amplitude)


def walker(stress_amplitude: np.ndarray, mean_stress: np.ndarray, gamma: float) -> np.ndarray:
    """Walker: ``σmax^(1-γ) · σa^γ``, 0 where σmax <= 0, Pa."""
    maximum_stress = np.maximum(np.add(mean_stress, stress_amplitude), 0.0)
    return maximum_stress ** (1.0 - gamma) * np.power(stress_amplitude, gamma)


def check_correction(method: str, compressive_mean: str) -> None:
    """``ValueError`` unless ``method`` is one of :data:`MEAN_STRESS_METHODS` and ``compressive_mean`` one of
    :data:`COMPRESSIVE_MEAN_POLICIES`."""
    if compressive_mean not in COMPRESSIVE_MEAN_POLICIES:
        raise ValueError(f"compressive_mean must be one of {COMPRESSIVE_MEAN_POLICIES}")
    if method not in MEAN_STRESS_METHODS:
        raise ValueError(f"unknown mean-stress method {method!r}; one of {MEAN_STRESS_METHODS}")


def correction_parameter(material: Material, method: str) -> float:
    """The material constant ``method``'s formula takes: the ultimate strength (Goodman, Gerber), the yield
    strength (Soderberg), σ'f (Morrow), all Pa, or γ (Walker); 0 for the methods without one."""
    return {
        "goodman": material.ultimate_strength,
        "gerber": material.ultimate_strength,
        "soderberg": material.yield_strength,
        "morrow": material.fatigue_strength_coefficient,
        "walker": material.walker_gamma,
    }.get(method, 0.0)


def equivalent_amplitude(
    stress_amplitude: np.ndarray,
    mean_stress: np.ndarray,
    material: Material,
    method: str = "goodman",
    compressive_mean: str = "neglect",
) -> np.ndarray:
    """Fully reversed amplitude equivalent to cycles (σa, σm), Pa, by ``method``.

    ``method`` is one of :data:`MEAN_STRESS_METHODS`; ``compressive_mean`` one of
    :data:`COMPRESSIVE_MEAN_POLICIES`. Raises :class:`MeanStressError` for a mean at or above
    the ultimate strength.
    """
    check_correction(method, compressive_mean)
    parameter = correction_parameter(material, method)
    sa = np.asarray(stress_amplitude, dtype=np.float64)
    sm = np.asarray(mean_stress, dtype=np.float64)
    _check_below(sm, material.ultimate_strength, "ultimate strength")
    if compressive_mean == "neglect":
        sm = np.maximum(sm, 0.0)
    if method == "none":
        return sa.copy()
    if method == "swt":
        return smith_watson_topper(sa, sm)
    formula = {"goodman": goodman, "gerber": gerber, "soderberg": soderberg, "morrow": morrow, "walker": walker}
    return formula[method](sa, sm, parameter)


def check_mean_stress_range(
    lowest: float, highest: float, material: Material, method: str = "goodman", compressive_mean: str = "neglect"
) -> None:
    """Raise what :func:`equivalent_amplitude` raises for cycles whose mean stresses span [``lowest``,
    ``highest``] Pa (its checks depend on those two only): :class:`MeanStressError` for a static failure,
    ``ValueError`` for an unknown method or policy. ``lowest > highest``: no cycles."""
    means = np.array([lowest, highest] if lowest <= highest else [], dtype=np.float64)
    equivalent_amplitude(np.zeros_like(means), means, material, method, compressive_mean)
