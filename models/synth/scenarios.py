"""Landing scenarios drawn reproducibly over the paper's Table 1 ranges (``data/scenario_ranges_v1.json``).

Four kinds: ``level``, ``one_gear`` (rolled, one main gear first), ``side_load`` (crab and drift)
and ``rebound`` (lift held through the first impact). Flight ``i`` of a data set draws from its own
child of ``numpy.random.SeedSequence(seed)``, so it does not depend on how many flights are drawn.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, get_args

import numpy as np

from models.gear.scenario import LandingKind, LandingScenario

DEFAULT_RANGES_PATH = Path(__file__).parent / "data" / "scenario_ranges_v1.json"

LANDING_KINDS: tuple[str, ...] = get_args(LandingKind)

#: scenario fields drawn in degrees and stored in radians
_DEGREE_FIELDS = {"pitch_deg": "pitch", "roll_deg": "roll", "yaw_deg": "yaw"}


@dataclass(frozen=True)
class Range:
    """Uniform range; ``symmetric`` draws the magnitude in [low, high] with a random sign."""

    low: float
    high: float
    symmetric: bool = False

    def draw(self, rng: np.random.Generator) -> float:
        """One value (a sign is drawn first when symmetric)."""
        sign = rng.choice((-1.0, 1.0)) if self.symmetric else 1.0
        return float(sign * rng.uniform(self.low, self.high))


@dataclass(frozen=True)
class ScenarioRanges:
    """Per-kind ranges of every drawn scenario field (degree fields keep their ``_deg`` names)."""

    name: str
    version: str
    kinds: dict[str, dict[str, Range]]


def load_scenario_ranges(path: str | Path | None = None) -> ScenarioRanges:
    """Read a scenario-ranges data file (default: the shipped Table 1 file)."""
    raw = json.loads(Path(path or DEFAULT_RANGES_PATH).read_text())

    def ranges(entries: dict[str, Any]) -> dict[str, Range]:
        return {
            key: Range(float(v["low"]), float(v["high"]), bool(v.get("symmetric", False)))
            for key, v in entries.items()
            if isinstance(v, dict)
        }

    common = ranges(raw["common"])
    kinds = {kind: {**common, **ranges(raw["kinds"][kind])} for kind in LANDING_KINDS}
    return ScenarioRanges(name=raw["name"], version=str(raw["version"]), kinds=kinds)


def draw_scenario(
    kind: str, rng: np.random.Generator, *, runway: str = "even", ranges: ScenarioRanges | None = None
) -> LandingScenario:
    """One scenario of ``kind``; fields are drawn in sorted order, ``seed`` last (a 32-bit int)."""
    table = (ranges or load_scenario_ranges()).kinds[kind]
    values = {key: table[key].draw(rng) for key in sorted(table)}
    for key, field_name in _DEGREE_FIELDS.items():
        values[field_name] = float(np.deg2rad(values.pop(key)))
    return LandingScenario.from_dict({"kind": kind, "runway": runway, "seed": int(rng.integers(2**32)), **values})


def draw_scenarios(
    flights: int,
    seed: int,
    *,
    kinds: Sequence[str] = LANDING_KINDS,
    runways: Sequence[str] = ("even",),
    ranges: ScenarioRanges | None = None,
) -> list[LandingScenario]:
    """``flights`` scenarios; flight ``i`` is of kind ``kinds[i % len(kinds)]``, its runway drawn from ``runways``."""
    unknown = set(kinds) - set(LANDING_KINDS)
    if unknown:
        raise ValueError(f"unknown landing kinds {sorted(unknown)}; known: {list(LANDING_KINDS)}")
    table = ranges or load_scenario_ranges()
    scenarios = []
    for i, child in enumerate(np.random.SeedSequence(seed).spawn(flights)):
        rng = np.random.default_rng(child)
        runway = runways[int(rng.integers(len(runways)))]
        scenarios.append(draw_scenario(kinds[i % len(kinds)], rng, runway=runway, ranges=table))
    return scenarios
