"""Landing scenario: the small data record that defines one simulated touchdown (paper Table 1)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any, Literal

LandingKind = Literal["level", "one_gear", "side_load", "rebound"]


@dataclass(frozen=True)
class LandingScenario:
    """Initial and boundary conditions of one touchdown; angles in rad, speeds in m/s.

    The aircraft starts ``initial_height`` above the lowest main-gear tyre contact. Euler
    angles are aerospace ZYX (yaw ``psi`` relative to the runway centreline, pitch ``theta``,
    roll ``phi``). ``lift_ratio_*`` is lift / weight before touchdown and after lift dump,
    ``lift_dump_delay`` the time from first main-gear contact to the start of the lift ramp.
    Defaults are a representative ground-spoiler dump (``models.synth`` scenario ranges v1.1):
    spoilers leave about 0.2-0.4 of the lift at touchdown speed and extend, with the de-rotation,
    over 1-2 s, so lift falls from 1 g to 0.25 g over 1.5 s. A dump to 0 g over 1 s drops the
    airframe onto the struts (main-gear load ~1.6 x static, see ``models/gear/README.md``).
    """

    kind: LandingKind
    mass: float  # kg
    cg_mac: float  # CG position, fraction of MAC (0.22-0.28)
    pitch: float  # rad
    roll: float  # rad
    yaw: float  # rad (crab relative to runway)
    groundspeed: float  # m/s
    sink_speed: float  # m/s, positive down
    lateral_speed: float = 0.0  # m/s (drift), positive to the right
    lift_ratio_initial: float = 1.0
    lift_ratio_final: float = 0.25  # spoilers deployed
    lift_dump_delay: float = 0.3  # s
    lift_dump_duration: float = 1.5  # s
    ambient_temperature: float = 288.15  # K
    runway: str = "even"  # "even" or the name of a shipped/CSV runway profile
    touchdown_distance: float = 400.0  # m from runway threshold
    initial_height: float = 0.05  # m
    duration: float = 3.0  # s simulated
    seed: int = 0
    extra: dict[str, float] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON form."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> LandingScenario:
        """Inverse of :meth:`to_dict`."""
        return cls(**data)


#: maximum landing weight of the reference aircraft, kg (A320-200, Airbus airport planning data, public)
MAXIMUM_LANDING_WEIGHT = 64_500.0
#: CS 25.473 limit descent velocity at the design landing weight, m/s
LIMIT_SINK_SPEED = 3.05


def limit_landing(**changes: Any) -> LandingScenario:
    """CS 25.473 limit landing: 3.05 m/s sink at the maximum landing weight, wings level, 6° pitch,
    60 m/s, lift = weight throughout (CS 25.473(d)); ``changes`` override any field."""
    fields: dict[str, Any] = dict(
        kind="level",
        mass=MAXIMUM_LANDING_WEIGHT,
        cg_mac=0.25,
        pitch=0.10471975511965977,  # 6 deg
        roll=0.0,
        yaw=0.0,
        groundspeed=60.0,
        sink_speed=LIMIT_SINK_SPEED,
        lift_ratio_initial=1.0,
        lift_ratio_final=1.0,
    )
    return LandingScenario.from_dict({**fields, **changes})
