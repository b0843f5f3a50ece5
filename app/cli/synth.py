"""``gearlife synth``: write a reproducible synthetic in-service data set (logic in ``models.synth``).

``models.synth`` (and with it Pinocchio) is imported only when the command runs, so that the other
commands of the CLI do not load the multibody model.
"""

from __future__ import annotations

from enum import Enum
from pathlib import Path
from typing import Annotated

import typer


class NoiseOption(str, Enum):
    none = "none"
    white = "white"


class FormatOption(str, Enum):
    hdf5 = "hdf5"
    csv = "csv"
    both = "both"


def synth(
    flights: Annotated[int, typer.Option(min=1, help="Number of flights (touchdowns) to generate.")],
    seed: Annotated[int, typer.Option(help="Seed: the same seed and options give byte-identical files.")],
    out: Annotated[Path, typer.Option(help="Output directory (created if missing).")],
    rate: Annotated[
        float,
        typer.Option(help="Primary recorder sample rate, Hz > 0 (paper: 20 / 50 / 200; typical QAR 8 / 16)."),
    ] = 50.0,
    noise: Annotated[
        NoiseOption, typer.Option(help="Measurement noise: none or white (sensor-suite noise levels).")
    ] = NoiseOption.none,
    format: Annotated[FormatOption, typer.Option(help="QAR file format.")] = FormatOption.hdf5,
    bias: Annotated[bool, typer.Option(help="Add the sensor suite's constant offsets.")] = False,
    quantise: Annotated[bool, typer.Option(help="Quantise to the recorder's 12-bit word resolution.")] = False,
    kind: Annotated[
        list[str] | None,
        typer.Option(help="Landing kinds to cycle through (models.synth.LANDING_KINDS) [default: all]."),
    ] = None,
    runway: Annotated[
        list[str] | None,
        typer.Option(help="Runways drawn per flight: even, a shipped profile name or a CSV path [default: even]."),
    ] = None,
    suite: Annotated[
        Path | None,
        typer.Option(
            help="Sensor-suite data file [default: models/synth/data/sensor_suite_v1.json; "
            "a 14 CFR 121 App. M legacy recorder: sensor_suite_app_m_v1.json]."
        ),
    ] = None,
    time_step: Annotated[float | None, typer.Option(help="Simulation time step, s [default: the model's].")] = None,
    tail: Annotated[
        list[str] | None,
        typer.Option(help="Registrations the flights are recorded on, in turn [default: D-AGLA, D-AGLB, D-AGLC]."),
    ] = None,
) -> None:
    """Simulate touchdowns drawn over the paper's Table 1 and write QAR files, truth files and a manifest."""
    from tqdm import tqdm

    from models.flight_data import FlightDataError
    from models.synth.dataset import DEFAULT_TAILS, generate_dataset
    from models.synth.scenarios import LANDING_KINDS

    with tqdm(total=flights, unit="flight", desc="synth") as bar:
        try:
            manifest = generate_dataset(
                out,
                flights,
                seed,
                rate=rate,
                noise=NoiseOption(noise).value,
                bias=bias,
                quantise=quantise,
                format=FormatOption(format).value,
                kinds=tuple(kind or LANDING_KINDS),
                runways=tuple(runway or ("even",)),
                suite_path=suite,
                time_step=time_step,
                tails=tuple(tail or DEFAULT_TAILS),
                on_flight=lambda entry: bar.update(1),
            )
        except (ValueError, FlightDataError) as exc:  # options the data set cannot honour
            raise typer.BadParameter(str(exc)) from None
    typer.echo(f"wrote {len(manifest['flights'])} flights to {out} (manifest.json)")
