"""Monte Carlo over parameter uncertainty: P5/P50/P95 bands of the observed loads (issue 9, beyond the paper).

The uncertainty specification (``data/uncertainty_v2_2.json``, :func:`load_uncertainty_specification`) gives,
per parameter, the range of the true value's deviation from what the observer assumes: gear flexibility,
strut gas temperature, spring and damping laws, tyre friction, stiffness and damping, accelerometer
position, channel biases, gross weight and CG; and the observer's own structural error (``"error_of":
"observer"``): ``observer_error``, a factor per force and moment component on each sample's observed loads, and
``observer_error_lever``, a lever (m) on the peak vertical load added to a moment whose error is of its own size
(My) (:meth:`ParameterSample.with_observer_error`). Version 1 (``data/uncertainty_v1.json``) had only the
parameters: its bands held the true Mz peak and damage in fewer than 90 % of the study's landings, the
observer's own error being outside them (models/observer/README.md). Version 2.0 (``data/uncertainty_v2.json``)
stated that error as the P95 of the ideal error on observer-1.4, 2.1 (``data/uncertainty_v2_1.json``) on
observer-1.6; 2.2 derives its ranges from the band coverage on calibration scenarios
(``bench/uncertainty_calibration.py``) and replaces 2.1's My factor, which spanned both signs, by the lever.
:func:`observe_uncertainty` observes a flight once with the
nominal parameters and once per drawn :class:`ParameterSample`; the QAR channels are decoded and checked
once and reused by every sample (per sample only the gear forces, the Pinocchio model for that mass/CG,
~4 ms, and the recorded motion are rebuilt, against ~0.25 s for the re-simulation itself).

Bands are distribution-free prediction intervals (:func:`prediction_band`): for ``n`` samples the order
statistics ``x_(k)`` and ``x_(n+1-k)``, ``k = floor(0.05 (n + 1))``, which hold a further draw from the
same distribution with probability ``(n + 1 - 2k) / (n + 1)`` >= 0.9 for n >= 19 (n = 19: min and max).

Damage: :meth:`UncertainLoads.damage_samples` gives a landing's damage counted alone
(:func:`landing_damage`: airborne zero, the touchdown, the static ground load, residue closed) nominally
and per sample. Over many landings the samples are common random numbers (the same ``seed``, so sample
``i`` is the same parameter draw on every flight of one aircraft definition): a component's band is the
order statistic over samples of the per-sample sums, :func:`damage_ratio_band`, never a sum of per-landing
quantiles (which would widen the band with every landing as if the parameters changed from one landing to
the next).
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from models.fatigue import FatigueModel, landing_load_history, static_axle_load
from models.flight_data import FlightData
from models.flight_data.parameters import to_si_factor
from models.gear.definition import GearDefinition, GearParameters
from models.observer.channels import read_channels
from models.observer.definition import DATA_DIR, AircraftDefinition
from models.observer.observation import check_options, observe_channels
from models.observer.result import (
    GearLoads,
    ObservedLanding,
    ObservedLoads,
    ObserverError,
    ObserverOptions,
    load_peaks,
)

#: the shipped specification (its coverage on the accuracy study: models/observer/README.md, "Coverage of the
#: shipped specification")
DEFAULT_UNCERTAINTY = DATA_DIR / "uncertainty_v2_2.json"
FORMAT = "gearlife-observer-uncertainty"
#: nominal coverage of a prediction band (P5 to P95)
BAND_COVERAGE = 0.9
#: axes of a 3-vector parameter (``"axes": 3``)
AXES = ("x", "y", "z")
#: axle-load components, in the column order of ``axle_load``
LOAD_COMPONENTS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
#: the parameter of the observer's own structural error, per load component (a factor on the observed loads)
OBSERVER_ERROR = "observer_error"
#: the observer's own error on a moment as a lever e (m) on the gear's peak vertical load: ``e x |Fz|max`` added to
#: the moment's history (``kind`` offset): an additive term for a moment whose error is of its own size (My, the
#: spin-axis moment of free-rolling wheels, ~1 N m), where a factor spanning both signs breaks a same-sign peak
OBSERVER_ERROR_LEVER = "observer_error_lever"
#: the load components an ``observer_error_lever`` may add to
LEVER_COMPONENTS = ("Mx", "My", "Mz")


@dataclass(frozen=True)
class UncertainValue:
    """One drawn quantity: ``key`` (``parameter`` or ``parameter.component``), ``kind`` ``"scale"`` or
    ``"offset"``, uniform on [``low``, ``high``] in ``unit``."""

    key: str
    parameter: str
    kind: str
    low: float
    high: float
    unit: str


@dataclass(frozen=True)
class UncertaintySpecification:
    """Ranges of the uncertain parameters (see the module docstring); ``document`` is the JSON."""

    name: str
    version: str
    values: tuple[UncertainValue, ...]
    document: dict[str, Any]

    @property
    def parameters(self) -> list[str]:
        """Parameter names, in file order."""
        return list(dict.fromkeys(v.parameter for v in self.values))

    @property
    def truth_parameters(self) -> list[str]:
        """The parameters of the aircraft and its records (not the observer's own error: ``"error_of"``)."""
        entries = self.document.get("parameters", {})
        return [p for p in self.parameters if entries.get(p, {}).get("error_of") != "observer"]

    def only(self, *parameters: str) -> UncertaintySpecification:
        """The specification restricted to ``parameters`` (single-parameter studies)."""
        unknown = set(parameters) - set(self.parameters)
        if unknown:
            raise ObserverError(f"uncertainty specification: unknown parameter(s) {sorted(unknown)}")
        kept = tuple(v for v in self.values if v.parameter in parameters)
        return dataclasses.replace(self, values=kept)

    def draw(self, n: int, seed: int) -> list[ParameterSample]:
        """``n`` independent samples, each value uniform on its range (reproducible from ``seed``)."""
        rng = np.random.default_rng(seed)
        low = np.array([v.low for v in self.values])
        high = np.array([v.high for v in self.values])
        drawn = rng.uniform(low, high, size=(n, low.size))
        return [ParameterSample({v.key: float(x) for v, x in zip(self.values, row)}) for row in drawn]


def uncertainty_specification_from_dict(document: dict[str, Any]) -> UncertaintySpecification:
    """Parse a specification object (format ``gearlife-observer-uncertainty`` version 1)."""
    if document.get("format") != FORMAT or document.get("format_version") != 1:
        raise ObserverError(f"uncertainty specification: format must be {FORMAT!r} version 1")
    values = []
    for name, entry in document.get("parameters", {}).items():
        kind = entry.get("kind")
        if kind not in ("scale", "offset"):
            raise ObserverError(f"uncertainty specification: {name}.kind must be 'scale' or 'offset'")
        if "channels" in entry:
            components = {c: (r["low"], r["high"], r["unit"]) for c, r in entry["channels"].items()}
        elif "components" in entry:  # per axle-load component
            allowed = LEVER_COMPONENTS if name == OBSERVER_ERROR_LEVER else LOAD_COMPONENTS
            unknown = set(entry["components"]) - set(allowed)
            if unknown:
                raise ObserverError(f"uncertainty specification: {name}: unknown load component(s) {sorted(unknown)}")
            if name == OBSERVER_ERROR_LEVER and kind != "offset":
                raise ObserverError(f"uncertainty specification: {name}.kind must be 'offset' (a lever in m)")
            components = {c: (r["low"], r["high"], r.get("unit", "")) for c, r in entry["components"].items()}
        elif entry.get("axes") == 3:
            components = {a: (entry["low"], entry["high"], entry.get("unit", "")) for a in AXES}
        else:
            components = {"": (entry["low"], entry["high"], entry.get("unit", ""))}
        for component, (low, high, unit) in components.items():
            key = f"{name}.{component}" if component else name
            if not (math.isfinite(low) and math.isfinite(high) and low <= high):
                raise ObserverError(f"uncertainty specification: {key} needs finite low <= high")
            values.append(UncertainValue(key, name, kind, float(low), float(high), str(unit)))
    return UncertaintySpecification(
        str(document.get("name", "")), str(document.get("version", "")), tuple(values), document
    )


def load_uncertainty_specification(path: str | Path | None = None) -> UncertaintySpecification:
    """Read a specification JSON (default: the shipped narrow-body's, :data:`DEFAULT_UNCERTAINTY`)."""
    path = Path(path or DEFAULT_UNCERTAINTY)
    try:
        document = json.loads(path.read_text())
    except (OSError, ValueError):
        raise ObserverError(f"uncertainty specification {path.name}: not found or not JSON") from None
    return uncertainty_specification_from_dict(document)


def _times(value: float | None, factor: float) -> float | None:
    """``value * factor``; None (parameter not used by the model) stays None."""
    return None if value is None else value * factor


@dataclass(frozen=True)
class ParameterSample:
    """One draw: ``values`` key -> deviation of the truth from the nominal (a factor for ``scale`` keys, an
    addition in the key's unit for ``offset`` keys; absent keys are nominal)."""

    values: dict[str, float]

    def scale(self, key: str) -> float:
        return self.values.get(key, 1.0)

    def offset(self, key: str) -> float:
        return self.values.get(key, 0.0)

    def gear_definition(self, nominal: GearDefinition) -> GearDefinition:
        """The gear definition with this sample's strut, flexibility and tyre changes on every gear."""
        mains = {name: self._gear(g) for name, g in nominal.main_gears.items()}
        return dataclasses.replace(nominal, main_gears=mains, nose_gear=self._gear(nominal.nose_gear))

    def _gear(self, gear: GearParameters) -> GearParameters:
        spring, damping = self.scale("strut_spring"), self.scale("strut_damping")
        strut = gear.shock_absorber
        if strut.model == "physical":
            strut = dataclasses.replace(
                strut,
                gas_pressure_extended=_times(strut.gas_pressure_extended, spring),
                discharge_coefficient=_times(strut.discharge_coefficient, 1.0 / math.sqrt(damping)),
            )
        else:
            strut = dataclasses.replace(
                strut,
                spring_table_force=tuple(spring * f for f in strut.spring_table_force),
                spring_preload=_times(strut.spring_preload, spring),
                spring_stiffness=_times(strut.spring_stiffness, spring),
                compression_damping=tuple(damping * c for c in strut.compression_damping),
                rebound_damping=tuple(damping * c for c in strut.rebound_damping),
            )
        flexibility, k = gear.flexibility, self.scale("gear_flexibility")
        if flexibility is not None and flexibility.model == "tables":
            table = (k * np.asarray(flexibility.stiffness_table, dtype=float)).tolist()
            flexibility = dataclasses.replace(flexibility, stiffness_table=tuple(table))
        elif flexibility is not None:
            flexibility = dataclasses.replace(
                flexibility,
                bending_stiffness_fore_aft=_times(flexibility.bending_stiffness_fore_aft, k),
                bending_stiffness_lateral=_times(flexibility.bending_stiffness_lateral, k),
                torsional_stiffness=_times(flexibility.torsional_stiffness, k),
            )
        tyre, friction, stiffness = gear.tyre, self.scale("tyre_friction"), self.scale("tyre_stiffness")
        tyre = dataclasses.replace(
            tyre,
            friction_static=friction * tyre.friction_static,
            friction_sliding=friction * tyre.friction_sliding,
            vertical_stiffness=stiffness * tyre.vertical_stiffness,
            longitudinal_slip_stiffness=stiffness * tyre.longitudinal_slip_stiffness,
            cornering_stiffness=stiffness * tyre.cornering_stiffness,
            cornering_stiffness_per_load=stiffness * tyre.cornering_stiffness_per_load,
            vertical_damping=self.scale("tyre_damping") * tyre.vertical_damping,
        )
        return dataclasses.replace(gear, shock_absorber=strut, flexibility=flexibility, tyre=tyre)

    @property
    def imu_shift(self) -> np.ndarray:
        """True minus defined accelerometer position (3,), m, datum axes."""
        return np.array([self.offset(f"imu_position.{a}") for a in AXES])

    def aircraft(self, nominal: AircraftDefinition) -> AircraftDefinition:
        """The aircraft definition as this sample has it (``sha256`` stays the nominal's)."""
        return dataclasses.replace(
            nominal, gear=self.gear_definition(nominal.gear), imu_position=nominal.imu_position + self.imu_shift
        )

    def options(self, nominal: ObserverOptions) -> ObserverOptions:
        """Observer options with the strut gas temperature of this sample."""
        return dataclasses.replace(
            nominal, ambient_temperature=nominal.ambient_temperature + self.offset("strut_temperature")
        )

    def with_observer_error(self, observed: ObservedLoads) -> ObservedLoads:
        """``observed`` with each gear's loads (axle frame and body axes) and peaks times this sample's
        ``observer_error`` factor of each load component, then, on each moment with an ``observer_error_lever``
        e (m), plus the constant ``e x |Fz|max`` (the gear's scaled peak vertical load in the axle frame; the same
        constant in body axes; that component's peak is the new history's); unchanged without either."""
        factors = np.array([self.scale(f"{OBSERVER_ERROR}.{c}") for c in LOAD_COMPONENTS])
        levers = np.array([self.offset(f"{OBSERVER_ERROR_LEVER}.{c}") for c in LOAD_COMPONENTS])
        if np.all(factors == 1.0) and not np.any(levers):
            return observed
        fz = LOAD_COMPONENTS.index("Fz")
        levered = [c for c, e in zip(LOAD_COMPONENTS, levers) if e != 0.0]

        def scaled(gear: GearLoads) -> GearLoads:
            axle_load, body = gear.axle_load * factors, gear.axle_load_body * factors
            peaks = {c: (value * factors[LOAD_COMPONENTS.index(c)], t) for c, (value, t) in gear.peaks.items()}
            if levered and axle_load.size:
                shift = levers * float(np.abs(axle_load[:, fz]).max())
                axle_load, body = axle_load + shift, body + shift
                new = load_peaks(gear.time, axle_load)
                peaks.update({c: new[c] for c in levered})
            return dataclasses.replace(gear, axle_load=axle_load, axle_load_body=body, peaks=peaks)

        landings = [
            dataclasses.replace(landing, gears={p: scaled(g) for p, g in landing.gears.items()})
            for landing in observed.landings
        ]
        return dataclasses.replace(observed, landings=landings)

    def channel_biases(self, units: dict[str, str]) -> dict[str, float]:
        """Channel name -> bias in SI for the recorded channels (``units``: name -> the spec's unit)."""
        prefix = "sensor_offsets."
        return {
            key[len(prefix) :]: value * to_si_factor(units[key])
            for key, value in self.values.items()
            if key.startswith(prefix)
        }


@dataclass(frozen=True)
class Band:
    """P5, P50 (median), P95 of a quantity over the samples (see :func:`prediction_band`)."""

    p5: float
    p50: float
    p95: float

    def holds(self, value: float) -> bool:
        """True if ``value`` lies in [P5, P95]."""
        return self.p5 <= value <= self.p95


def band_coverage(n: int) -> float:
    """Probability ``(n + 1 - 2k) / (n + 1)`` that a :func:`prediction_band` of ``n`` samples holds a further
    draw (0 for no samples)."""
    if n <= 0:
        return 0.0
    k = max(1, int(math.floor(0.5 * (1.0 - BAND_COVERAGE) * (n + 1) + 1e-9)))
    return max(0.0, (n + 1 - 2 * k) / (n + 1))


def prediction_band(values: Iterable[float]) -> Band:
    """Distribution-free prediction band of finite ``values``: ``x_(k)``, median, ``x_(n+1-k)`` with
    ``k = max(1, floor(0.05 (n + 1)))`` (module docstring); NaN for no values."""
    x = np.sort(np.asarray([v for v in values if math.isfinite(v)], dtype=float))
    if x.size == 0:
        return Band(math.nan, math.nan, math.nan)
    k = max(1, int(math.floor(0.5 * (1.0 - BAND_COVERAGE) * (x.size + 1) + 1e-9)))
    return Band(float(x[k - 1]), float(np.median(x)), float(x[x.size - k]))


@dataclass(frozen=True)
class UncertainLoads:
    """Nominal observation, the drawn samples and their observations (None where a sample could not be
    observed: :class:`ObserverError`), and the process time of the samples, s."""

    nominal: ObservedLoads
    samples: list[ParameterSample]
    observations: list[ObservedLoads | None]
    specification: str
    cpu_s: float

    @property
    def observed(self) -> list[ObservedLoads]:
        """The samples' observations that succeeded."""
        return [o for o in self.observations if o is not None]

    def _sample_landing(self, observation: ObservedLoads | None, landing: int) -> ObservedLanding | None:
        """The sample's landing ``landing``; None where the sample failed or found other landings."""
        if observation is None or len(observation.landings) != len(self.nominal.landings):
            return None
        return observation.landings[landing]

    def peak_samples(self, landing: int, position: str, component: str) -> np.ndarray:
        """Per sample (n,) the peak of ``component`` (``"Fx"``...) of gear ``position`` in landing
        ``landing``: the extreme of the nominal peak's sign (signs cannot swap between samples), N or N·m;
        NaN where the sample could not be observed."""
        k = LOAD_COMPONENTS.index(component)
        sign = math.copysign(1.0, self.nominal.landings[landing].gears[position].peaks[component][0])
        peaks = []
        for observation in self.observations:
            drawn = self._sample_landing(observation, landing)
            peaks.append(
                math.nan if drawn is None else sign * float((sign * drawn.gears[position].axle_load[:, k]).max())
            )
        return np.array(peaks, dtype=float)

    def peak_band(self, landing: int, position: str, component: str) -> Band:
        """Band of :meth:`peak_samples`."""
        return prediction_band(self.peak_samples(landing, position, component))

    def damage_samples(self, model: FatigueModel, landing: int, position: str) -> tuple[float, np.ndarray]:
        """Damage of gear ``position`` in landing ``landing`` counted alone (:func:`landing_damage`, each
        sample at its own gross weight): nominal, and per sample (n,) with NaN where a sample failed."""
        nominal = self.nominal.landings[landing]
        damage = []
        for observation in self.observations:
            drawn = self._sample_landing(observation, landing)
            damage.append(math.nan if drawn is None else landing_damage(model, drawn, position))
        return landing_damage(model, nominal, position), np.array(damage, dtype=float)


def landing_damage(model: FatigueModel, landing: ObservedLanding, position: str) -> float:
    """D_LG of one landing of gear ``position`` counted alone: its flight-cycle history (airborne zero, the
    observed touchdown, the static ground load at the landing's gross weight) streamed from a fresh state,
    the residue's half cycles included (:meth:`FatigueModel.assess`)."""
    history = landing_load_history(landing.gears[position].axle_load, static_axle_load(position, landing.gross_weight))
    step = model.flight(model.new_state(), history)
    return float(model.assess(step.damage, step.state, flight_cycles=1).gear_damage)


def damage_ratio_band(nominal: np.ndarray, samples: np.ndarray) -> tuple[Band, np.ndarray]:
    """Band of the damage ratio over several landings of one component, and the per-sample ratios (m,).

    ``nominal`` (landings,) and ``samples`` (landings, n) are :meth:`UncertainLoads.damage_samples` of each
    landing with common random numbers. Per sample ``s`` the ratio ``q_s = sum_l samples[l, s] /
    sum_l nominal[l]`` (the per-sample sum, not a sum of quantiles), both sums over the landings where sample
    ``s`` succeeded (a sample that failed on a few landings of a long-lived component still counts; failures
    are recorded per landing); a sample with no such landing, or no nominal damage on them, is left out. NaN band
    when no sample is left."""
    samples = np.asarray(samples, dtype=float)
    if samples.ndim != 2 or samples.shape[0] != len(nominal):
        raise ValueError(f"samples must have shape ({len(nominal)}, n), got {samples.shape}")
    succeeded = np.isfinite(samples)
    base = np.asarray(nominal, dtype=float) @ succeeded
    usable = base > 0.0
    if not usable.any():
        return Band(math.nan, math.nan, math.nan), np.empty(0)
    ratios = np.where(succeeded, samples, 0.0).sum(axis=0)[usable] / base[usable]
    return prediction_band(ratios), ratios


def observe_uncertainty(
    flight: FlightData,
    aircraft: AircraftDefinition,
    specification: UncertaintySpecification,
    n: int,
    seed: int,
    options: ObserverOptions | None = None,
) -> UncertainLoads:
    """Observe ``flight`` nominally and for ``n`` parameter samples drawn from ``specification`` with
    ``seed`` (see the module docstring). Cost ~ (n + 1) observations; ``n`` >= 19 for a 90 % band."""
    if n < 0:
        raise ObserverError("Monte Carlo sample count must be >= 0")
    options = options or ObserverOptions()
    check_options(options)
    channels = read_channels(flight, aircraft)
    nominal = observe_channels(channels, aircraft, options)
    units = {v.key: v.unit for v in specification.values}
    samples = specification.draw(n, seed)
    observations: list[ObservedLoads | None] = []
    start = time.process_time()
    for sample in samples:
        try:
            observed = observe_channels(
                channels.with_offsets(sample.channel_biases(units)),
                sample.aircraft(aircraft),
                sample.options(options),
                sample.scale("gross_weight"),
                sample.offset("center_of_gravity"),
            )
            observations.append(sample.with_observer_error(observed))
        except ObserverError:
            observations.append(None)
    label = f"{specification.name} v{specification.version}"
    return UncertainLoads(nominal, samples, observations, label, time.process_time() - start)
