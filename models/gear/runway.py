"""Runway surface: elevation ``h(x, y)`` in the runway frame W (x along the centreline from the
threshold, y left, z up), m.

Kinds: even; a longitudinal profile from a CSV of (distance m, elevation m), the same across
the width; shipped synthetic rough profiles (``data/runways``); 1-cosine bumps.

Synthetic roughness model: a stationary Gaussian profile with one-sided displacement PSD
``G(n) = G0 (n / n0)^-w`` (spatial frequency ``n`` cycles/m, ``n0 = 0.1`` cycles/m,
waviness ``w = 2``, the classic model of Houbolt for runways and of ISO 8608 for roads),
synthesised as a sum of cosines with random phases between ``n_min`` and ``n_max``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

RUNWAY_DIR = Path(__file__).parent / "data" / "runways"
REFERENCE_SPATIAL_FREQUENCY = 0.1  # cycles/m, n0 of the PSD model


@dataclass(frozen=True)
class Runway:
    """Longitudinal elevation profile ``(distance, elevation)`` sampled on a grid; even if empty."""

    name: str
    distance: np.ndarray  # (m,) m from the threshold, increasing
    elevation_profile: np.ndarray  # (m,) m
    #: dh/dx at the profile points (central differences), set from the profile
    _node_slope: npt.NDArray[np.float64] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        slope = (
            np.gradient(self.elevation_profile, self.distance)
            if self.distance.size > 1
            else np.zeros(self.distance.size)
        )
        object.__setattr__(self, "_node_slope", slope)

    @property
    def is_even(self) -> bool:
        """True for the flat runway (no profile)."""
        return self.distance.size == 0

    def surface(self, x: npt.ArrayLike) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """(elevation m, longitudinal slope dh/dx) at distances ``x`` m; level beyond the profile ends.

        Elevation is linear between profile points; the slope is the interpolated nodal
        (central-difference) slope, continuous so the ground normal does not jump.
        """
        x = np.asarray(x, dtype=float)
        if self.is_even:
            zero = np.zeros_like(x)
            return zero, zero
        slope = np.interp(x, self.distance, self._node_slope, left=0.0, right=0.0)
        return np.interp(x, self.distance, self.elevation_profile), slope

    def elevation(self, x: npt.ArrayLike, y: npt.ArrayLike = 0.0) -> npt.NDArray[np.float64]:
        """Runway elevation at (x, y), m (profiles are uniform across the width)."""
        elevation, _ = self.surface(x)
        return np.broadcast_to(elevation, np.broadcast(elevation, np.asarray(y)).shape).copy()

    @classmethod
    def even(cls) -> Runway:
        """Flat runway at elevation 0."""
        return cls("even", np.empty(0), np.empty(0))

    @classmethod
    def from_csv(cls, path: str | Path) -> Runway:
        """Profile from a CSV with header ``distance,elevation`` (m, m)."""
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
        return cls(Path(path).stem, data[:, 0], data[:, 1])

    @classmethod
    def one_cosine_bump(cls, position: float, length: float, height: float, spacing: float = 0.05) -> Runway:
        """Even runway with one bump ``h = height/2 (1 - cos(2 pi (x - position)/length))``, m."""
        distance = position + np.arange(0.0, length + 0.5 * spacing, spacing)
        bump = 0.5 * height * (1.0 - np.cos(2.0 * np.pi * (distance - position) / length))
        return cls(f"1-cosine(position={position},length={length},height={height})", distance, bump)

    @classmethod
    def from_spec(cls, spec: str) -> Runway:
        """``"even"``, a shipped profile name (``data/runways/<name>.csv``), a CSV path, or
        ``"1-cosine:position=420,length=10,height=0.03"``."""
        if spec == "even":
            return cls.even()
        if spec.startswith("1-cosine:"):
            args = dict(item.split("=") for item in spec.split(":", 1)[1].split(","))
            return cls.one_cosine_bump(**{k.strip(): float(v) for k, v in args.items()})
        shipped = RUNWAY_DIR / f"{spec}.csv"
        return cls.from_csv(shipped if shipped.exists() else spec)


def shipped_runways() -> list[str]:
    """Names of the shipped runway profiles."""
    return sorted(p.stem for p in RUNWAY_DIR.glob("*.csv"))


def synthetic_rough_profile(
    length: float,
    spacing: float,
    roughness_coefficient: float,
    seed: int,
    waviness: float = 2.0,
    spatial_frequency_range: tuple[float, float] = (0.01, 2.0),
    components: int = 2000,
) -> tuple[np.ndarray, np.ndarray]:
    """Random profile with PSD ``G(n) = G0 (n/n0)^-w`` (``roughness_coefficient`` = G0, m^3).

    Returns (distance (m,), elevation (m,)), m; zero mean. Sum of cosines at log-spaced
    spatial frequencies with amplitude ``sqrt(2 G(n_i) dn_i)`` and uniform random phases.
    """
    rng = np.random.default_rng(seed)
    n_min, n_max = spatial_frequency_range
    edges = np.geomspace(n_min, n_max, components + 1)
    n = np.sqrt(edges[:-1] * edges[1:])
    psd = roughness_coefficient * (n / REFERENCE_SPATIAL_FREQUENCY) ** -waviness
    amplitude = np.sqrt(2.0 * psd * np.diff(edges))
    phase = rng.uniform(0.0, 2.0 * np.pi, components)
    distance = np.arange(0.0, length + 0.5 * spacing, spacing)
    elevation = np.zeros_like(distance)
    for a, k, ph in zip(amplitude, 2.0 * np.pi * n, phase):
        elevation += a * np.cos(k * distance + ph)
    return distance, elevation - elevation.mean()
