"""Tabular flight files: CSV (gearlife's dialect and FDM tools' exports) and Parquet, read streaming.

gearlife-qar-csv, version 1::

    # gearlife-qar-csv 1
    # tailmark: D-AGLA
    Time [s],Acceleration Normal [g],Pitch [deg]
    0.00,1.002,3.1
    0.02,1.004,

First line is the magic, then ``# key: value`` metadata lines, then one header row of
``Name [units]`` columns starting with ``Time [s]``. A parameter recorded at a lower rate than
the time column leaves its cells empty between samples; its frequency is the reciprocal of its
sample spacing. A sample recorded but invalid (masked in FlightDataAccessor terms) is the cell
``masked``; every other cell is a finite number.

FDM export CSV (no magic line): a header row whose first column is the time (``Time``,
``Time [s]`` or a time name of the operator's mapping), then ``Name [unit]`` columns or recorder
names the operator's :class:`~models.flight_data.mapping.ParameterMapping` maps (e.g. DASHlink's
``VRTG``). Blank cells are samples not taken (slower parameters); ``NaN``/``masked`` cells are
masked samples; time stamps may jitter by up to ``EXPORT_JITTER`` of a parameter's period (its
rate is the mean spacing, snapped to a recorder rate); a row repeating the previous one
(same time, same cells) is dropped with a note; a column of text (e.g. a flight number) that the
observer does not use is skipped with a note.

Parquet: the same table — a time column first, one column per parameter with nulls where a slower
parameter was not sampled, NaN for masked samples; key/value metadata are the file attributes.

Both are read in blocks (``BLOCK_CELLS`` cells, or one Parquet row group at a time): the header
check keeps a few numbers per column, so its memory does not grow with the file.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from models.flight_data.attributes import JsonValue, json_safe
from models.flight_data.container import FlightData, FlightHeader, Parameter, ParameterHeader
from models.flight_data.errors import FlightDataError, UnknownFormatError
from models.flight_data.limits import ReadLimits
from models.flight_data.mapping import BUILTIN, ParameterMapping
from models.flight_data.parameters import QUANTITIES

CSV_MAGIC = "# gearlife-qar-csv 1"
#: cell of a recorded but invalid (masked) sample; an empty cell means "not sampled at this time"
MASKED_CELL = "masked"
#: further cells read as masked samples in FDM exports
EXPORT_MASKED_CELLS = frozenset({"masked", "nan", "NaN", "NAN", "NA", "N/A"})
#: time-stamp jitter tolerated in FDM exports, as a fraction of a parameter's sample period
EXPORT_JITTER = 0.25
#: the gearlife dialect's spacing tolerance (decimal time stamps of exact rates)
EXACT_JITTER = 1e-6
#: cells decoded per block (rows per block = BLOCK_CELLS // columns)
BLOCK_CELLS = 1 << 18
#: longest line, most columns and most metadata lines a CSV may have (a header of millions of
#: columns or one endless line would otherwise cost memory out of proportion to the file)
MAX_LINE_CHARS = 1 << 20
MAX_COLUMNS = 4096
MAX_METADATA_LINES = 1000
_RECORDER_RATES = sorted({2.0**k for k in range(-12, 11)} | {float(k) for k in range(1, 1001)})


def _observed(name: str) -> bool:
    return name in QUANTITIES or name.startswith("Wheel Speed (")


def parse_header_cell(cell: str) -> tuple[str, str | None]:
    """``'Name [units]'`` -> (name, units); a cell without brackets -> (name, None)."""
    cell = cell.strip()
    if cell.endswith("]") and "[" in cell:
        name, _, units = cell[:-1].rpartition("[")
        if name.strip() and "[" not in units and "]" not in name:
            return name.strip(), units.strip()
    if "[" in cell or "]" in cell or not cell:
        raise FlightDataError(f"header cell {cell!r} must be 'Name [units]' or a recorder name")
    return cell, None


# ---------------------------------------------------------------- column accumulation


@dataclass
class _Column:
    recorded: str
    name: str
    units: str
    values_mapping: dict[int, str] | None
    samples: int = 0
    first: float = 0.0
    last: float = 0.0
    shortest: float = math.inf
    longest: float = 0.0
    text: bool = False
    values: list[np.ndarray] = field(default_factory=list)
    masks: list[np.ndarray] = field(default_factory=list)


class _Table:
    """Per-column timing (and, with ``keep``, samples) of a table fed block by block."""

    def __init__(
        self, columns: list[_Column], exact: bool, keep: bool, limits: ReadLimits, only: frozenset[str] | None = None
    ) -> None:
        self.columns, self.exact, self.keep, self.limits, self.only = columns, exact, keep, limits, only
        self.notes: list[str] = []
        self.last_time = -math.inf
        self.total = 0

    def add_block(self, time: np.ndarray, values: np.ndarray, present: np.ndarray, masked: np.ndarray) -> None:
        """Rows of ``time`` (s, strictly increasing), ``values`` (rows x columns), which cells hold a
        sample (``present``) and which samples are masked."""
        if time.size == 0:
            return
        self.last_time = float(time[-1])
        self.total += int(present.sum())
        self.limits.check_samples(self.total)
        for c, column in enumerate(self.columns):
            if column.text:
                continue
            rows = np.flatnonzero(present[:, c])
            if rows.size == 0:
                continue
            t = time[rows]
            if column.samples:
                steps = np.diff(t, prepend=column.last)
            else:
                column.first = float(t[0])
                steps = np.diff(t)
            if steps.size:
                column.shortest = min(column.shortest, float(steps.min()))
                column.longest = max(column.longest, float(steps.max()))
            column.samples += rows.size
            column.last = float(t[-1])
            if self._keeps(column):
                column.values.append(values[rows, c].copy())
                column.masks.append(masked[rows, c].copy())

    def _keeps(self, column: _Column) -> bool:
        return self.keep and (self.only is None or column.name in self.only)

    def _timing(self, column: _Column) -> tuple[float, float]:
        if column.samples < 2:
            raise FlightDataError(f"parameter {column.recorded!r}: fewer than two samples")
        period = (column.last - column.first) / (column.samples - 1)
        tolerance = (EXACT_JITTER * max(1.0, period) + 1e-9) if self.exact else EXPORT_JITTER * period
        if column.longest - period > tolerance or period - column.shortest > tolerance:
            raise FlightDataError(f"parameter {column.recorded!r}: samples are not evenly spaced")
        return _rate(1.0 / period, self.exact), column.first

    def headers(self) -> list[ParameterHeader]:
        out = []
        for column in self.columns:
            if column.text:
                continue
            frequency, offset = self._timing(column)
            out.append(
                ParameterHeader(column.name, frequency, offset, column.units, column.samples, column.values_mapping)
            )
        return out

    def parameters(self) -> list[Parameter]:
        out = []
        for column, header in zip((c for c in self.columns if not c.text), self.headers(), strict=True):
            if not self._keeps(column):
                continue
            mask = np.concatenate(column.masks)
            out.append(
                Parameter(
                    name=header.name,
                    data=np.where(mask, 0.0, np.concatenate(column.values)),
                    frequency=header.frequency,
                    offset=header.offset,
                    units=header.units,
                    mask=mask if mask.any() else None,
                    values_mapping=header.values_mapping,
                )
            )
        return out


def _rate(frequency: float, exact: bool) -> float:
    """A rate read from time stamps, snapped to a recorder rate (exactly: to the micro-hertz, 49.99999999999996 -> 50;
    with jitter: to a power of two or whole hertz within 0.1 %)."""
    if exact:
        snapped = round(frequency, 6)
        return snapped if abs(snapped - frequency) <= 1e-9 * frequency else frequency
    nearest = min(_RECORDER_RATES, key=lambda r: abs(r - frequency))
    return nearest if abs(nearest - frequency) <= 1e-3 * frequency else frequency


def _columns(cells: list[tuple[str, str | None]], mapping: ParameterMapping) -> list[_Column]:
    columns = []
    for recorded, units in cells:
        resolved = mapping.resolve(recorded, units)
        columns.append(_Column(recorded, resolved.name, resolved.units or "", resolved.values_mapping))
    names = [c.name for c in columns]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise FlightDataError(f"column(s) {repeated} appear more than once")
    return columns


# ---------------------------------------------------------------- CSV


def is_export_csv(head: bytes, mapping: ParameterMapping = BUILTIN) -> bool:
    """True if ``head`` (the first bytes) starts like an FDM export: a header row whose first cell is time."""
    first = head.lstrip(b"\xef\xbb\xbf").split(b"\n", 1)[0]
    if b"," not in first:
        return False
    try:
        cell = first.split(b",", 1)[0].decode("utf-8").strip().strip('"')
    except UnicodeDecodeError:
        return False
    return mapping.is_time(cell.split("[", 1)[0])


def _csv_blocks(
    path: Path, mapping: ParameterMapping, keep: bool, limits: ReadLimits, only: frozenset[str] | None = None
) -> tuple[_Table, dict[str, str]]:
    try:
        with path.open(encoding="utf-8-sig", newline="") as fh:
            return _scan_csv(fh, mapping, keep, limits, only)
    except UnicodeDecodeError as exc:
        raise FlightDataError(f"CSV is not UTF-8 text: {exc.reason}") from None
    except csv.Error as exc:
        raise FlightDataError(f"malformed CSV: {exc}") from None


def _bounded_lines(fh: Any, first_line: int) -> Iterator[str]:
    """The lines of ``fh``, each at most ``MAX_LINE_CHARS`` characters (``FlightDataError`` beyond)."""
    number = first_line
    while line := fh.readline(MAX_LINE_CHARS + 1):
        if len(line) > MAX_LINE_CHARS:
            raise FlightDataError(f"line {number}: longer than {MAX_LINE_CHARS} characters")
        yield line
        number += 1


def _scan_csv(
    fh: Any, mapping: ParameterMapping, keep: bool, limits: ReadLimits, only: frozenset[str] | None = None
) -> tuple[_Table, dict[str, str]]:
    attributes: dict[str, str] = {}
    lines = _bounded_lines(fh, 1)
    line = 1
    first = next(lines, "")
    exact = first.strip() == CSV_MAGIC
    if exact:
        header_line = next(lines, "")
        line += 1
        while header_line.startswith("#"):
            key, sep, text = header_line[1:].partition(":")
            if not sep:
                raise FlightDataError(f"line {line}: metadata must be '# key: value'")
            if len(attributes) >= MAX_METADATA_LINES:
                raise FlightDataError(f"line {line}: more than {MAX_METADATA_LINES} metadata lines")
            attributes[key.strip()[:255]] = text.strip()[:4096]
            header_line = next(lines, "")
            line += 1
    elif first.startswith("#"):
        raise UnknownFormatError(f"line 1: expected {CSV_MAGIC!r} or a header row starting with a time column")
    else:
        header_line = first
    header = next(csv.reader([header_line]), None)
    if not header:
        raise FlightDataError("no header row")
    if len(header) > MAX_COLUMNS:
        raise FlightDataError(f"line {line}: {len(header)} columns, more than {MAX_COLUMNS}")
    try:
        cells = [parse_header_cell(cell) for cell in header]
    except FlightDataError as exc:
        raise FlightDataError(f"line {line}: {exc}") from None
    if exact:
        if any(units is None for _, units in cells):
            raise FlightDataError(f"line {line}: header cells must be 'Name [units]'")
        if cells[0] != ("Time", "s"):
            raise FlightDataError(f"line {line}: first column must be 'Time [s]'")
    elif not mapping.is_time(cells[0][0]) or cells[0][1] not in (None, "s"):
        raise FlightDataError(f"line {line}: first column must be the time in seconds ('Time [s]')")
    try:
        columns = _columns(cells[1:], mapping)
    except FlightDataError as exc:
        raise FlightDataError(f"line {line}: {exc}") from None
    table = _Table(columns, exact, keep, limits, only)
    width = len(cells)
    masked_cells = {MASKED_CELL} if exact else EXPORT_MASKED_CELLS
    block_rows = max(16, BLOCK_CELLS // width)
    time = np.empty(block_rows)
    values = np.zeros((block_rows, width - 1))
    present = np.zeros((block_rows, width - 1), dtype=bool)
    masked = np.zeros((block_rows, width - 1), dtype=bool)
    filled, rows, previous, dropped = 0, 0, None, 0
    reader = csv.reader(lines)
    for row in reader:
        number = line + reader.line_num
        if len(row) != width:
            raise FlightDataError(f"line {number}: {len(row)} cells, header has {width}")
        t = _time_cell(row[0], number)
        last = time[filled - 1] if filled else table.last_time
        if t <= last:
            if t == last and row == previous:
                dropped += 1
                continue
            raise FlightDataError(
                f"line {number}: Time [s] must be strictly increasing (got {row[0]!r} after {float(last):.17g})"
            )
        previous = row
        time[filled] = t
        present[filled] = masked[filled] = False
        for c in range(1, width):
            cell = row[c].strip()
            if not cell:
                continue
            column = columns[c - 1]
            if column.text:
                continue
            present[filled, c - 1] = True
            if cell in masked_cells:
                masked[filled, c - 1] = True
                continue
            try:
                value = float(cell)
            except ValueError:
                value = math.nan
            if not math.isfinite(value):
                if exact or _observed(column.name):
                    raise FlightDataError(
                        f"line {number}, column {column.recorded!r}: not a finite number: {cell[:40]!r}"
                        f" (write {MASKED_CELL!r} for an invalid sample)"
                    ) from None
                column.text = True
                table.notes.append(f"parameter {column.recorded!r}: text samples skipped")
                continue
            values[filled, c - 1] = value
        filled += 1
        rows += 1
        if filled == block_rows:
            table.add_block(time, values, present, masked)
            filled = 0
    table.add_block(time[:filled], values[:filled], present[:filled], masked[:filled])
    if rows < 2:
        raise FlightDataError("fewer than two samples")
    if dropped:
        table.notes.append(f"{dropped} repeated row(s) (same time, same cells) dropped")
    return table, attributes


def _time_cell(cell: str, line: int) -> float:
    try:
        t = float(cell)
    except ValueError:
        t = math.nan
    if not math.isfinite(t):
        raise FlightDataError(f"line {line}, column 'Time': not a finite number: {cell[:40]!r}")
    return t


def read_csv(
    path: str | Path,
    mapping: ParameterMapping = BUILTIN,
    limits: ReadLimits | None = None,
    only: frozenset[str] | None = None,
) -> FlightData:
    """Read a CSV flight file (either dialect) in one streaming pass; every error names the line it found it on.
    With ``only``, every column is checked but only those parameters' samples are kept."""
    table, attributes = _csv_blocks(Path(path), mapping, True, limits or ReadLimits(), only)
    return _flight(table, attributes, only)


def _flight(table: _Table, attributes: dict[str, Any], only: frozenset[str] | None) -> FlightData:
    """The table's kept parameters; with ``only``, the headers of all of them as ``recorded``."""
    flight = FlightData(attributes=dict(attributes), notes=table.notes)
    if only is not None:
        flight.recorded = {h.name: h for h in table.headers()}
    for parameter in table.parameters():
        flight.add(parameter)
    return flight


def read_csv_header(
    path: str | Path, mapping: ParameterMapping = BUILTIN, limits: ReadLimits | None = None
) -> FlightHeader:
    """The header of a CSV flight file from one streaming pass, every cell checked, no sample kept."""
    table, attributes = _csv_blocks(Path(path), mapping, False, limits or ReadLimits())
    return FlightHeader(parameters={h.name: h for h in table.headers()}, attributes=dict(attributes), notes=table.notes)


def parse_csv(text: str, mapping: ParameterMapping = BUILTIN) -> FlightData:
    """Parse CSV text (see the module docstring)."""
    import io

    try:
        table, attributes = _scan_csv(io.StringIO(text.removeprefix("\ufeff"), newline=""), mapping, True, ReadLimits())
    except csv.Error as exc:
        raise FlightDataError(f"malformed CSV: {exc}") from None
    flight = FlightData(attributes=dict(attributes), notes=table.notes)
    for parameter in table.parameters():
        flight.add(parameter)
    return flight


def on_csv_grid(frequency: float, offset: float, fastest: float, start: float) -> bool:
    """True if samples at ``frequency`` Hz from ``offset`` s fall on the CSV time grid of the
    ``fastest`` rate starting at ``start`` s (CSV has one time column)."""
    ratio, shift = fastest / frequency, (offset - start) * fastest
    return abs(ratio - round(ratio)) <= 1e-9 and abs(shift - round(shift)) <= 1e-6


def _grid(flight: FlightData) -> tuple[float, float, int, list[tuple[Parameter, int, int]]]:
    """Time grid of the fastest parameter: (start s, rate Hz, rows, per parameter (parameter, first row, step))."""
    params = list(flight.parameters.values())
    if not params:
        raise FlightDataError("nothing to write: flight has no parameters")
    fastest = max(p.frequency for p in params)
    start = min(p.offset for p in params)
    rows = max(
        int(round((p.offset - start) * fastest)) + (p.data.size - 1) * int(round(fastest / p.frequency)) + 1
        for p in params
    )
    placed = []
    for p in params:
        if not on_csv_grid(p.frequency, p.offset, fastest, start):
            raise FlightDataError(f"parameter {p.name!r}: rate/offset not on the {fastest} Hz grid")
        placed.append((p, int(round((p.offset - start) * fastest)), int(round(fastest / p.frequency))))
    return start, fastest, rows, placed


def write_csv(flight: FlightData, path: str | Path) -> None:
    """Write ``flight`` as gearlife-qar-csv on the time grid of its fastest parameter."""
    start, fastest, rows, placed = _grid(flight)
    columns: list[list[str]] = []
    for p, first, step in placed:
        col = [""] * rows
        for k, value in enumerate(p.data):
            col[first + k * step] = MASKED_CELL if p.mask is not None and p.mask[k] else repr(float(value))
        columns.append(col)
    with Path(path).open("w", newline="") as fh:
        fh.write(CSV_MAGIC + "\n")
        for key, value in flight.attributes.items():
            fh.write(f"# {key}: {value}\n")
        w = csv.writer(fh)
        w.writerow(["Time [s]"] + [f"{p.name} [{p.units}]" for p, _, _ in placed])
        for i in range(rows):
            w.writerow([repr(start + i / fastest)] + [c[i] for c in columns])


# ---------------------------------------------------------------- Parquet

PARQUET_MAGIC = b"PAR1"


def write_parquet(flight: FlightData, path: str | Path, row_group_rows: int = 65536) -> None:
    """Write ``flight`` as a Parquet table on the time grid of its fastest parameter: ``Time [s]``
    first, ``Name [units]`` columns with nulls where not sampled and NaN for masked samples."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    start, fastest, rows, placed = _grid(flight)
    arrays = [pa.array(start + np.arange(rows) / fastest)]
    for p, first, step in placed:
        values = np.zeros(rows)
        present = np.zeros(rows, dtype=bool)
        index = first + np.arange(p.data.size) * step
        values[index] = np.where(p.mask, np.nan, p.data) if p.mask is not None else p.data
        present[index] = True
        arrays.append(pa.array(values, mask=~present))
    names = ["Time [s]"] + [f"{p.name} [{p.units}]" for p, _, _ in placed]
    metadata = {str(k): str(v) for k, v in flight.attributes.items()}
    table = pa.Table.from_arrays(arrays, names=names).replace_schema_metadata(metadata)
    pq.write_table(table, path, row_group_size=row_group_rows, compression="zstd")


def _parquet_blocks(
    path: Path, mapping: ParameterMapping, limits: ReadLimits, keep: bool, only: frozenset[str] | None = None
) -> tuple[_Table, dict[str, JsonValue]]:
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        file = pq.ParquetFile(path)
        meta = file.metadata
        schema = file.schema_arrow
    except (pa.ArrowException, OSError, ValueError):
        raise FlightDataError("unreadable Parquet file (corrupt or truncated)") from None
    if meta.num_columns > MAX_COLUMNS:
        raise FlightDataError(f"{meta.num_columns} Parquet columns, more than {MAX_COLUMNS}")
    limits.check_samples(meta.num_rows * max(meta.num_columns - 1, 0))
    for index in range(meta.num_row_groups):
        size = meta.row_group(index).total_byte_size
        if size > limits.max_decompressed_bytes // 4:
            raise FlightDataError(f"Parquet row group {index} of {size} bytes decoded exceeds the limit")
    cells = []
    for f in schema:
        if not (
            pa.types.is_floating(f.type)
            or pa.types.is_integer(f.type)
            or pa.types.is_boolean(f.type)
            or pa.types.is_string(f.type)
            or pa.types.is_large_string(f.type)
        ):
            raise FlightDataError(f"Parquet column {f.name[:80]!r}: type {f.type} is not a number or text")
        cells.append(parse_header_cell(f.name))
    if len(cells) < 2 or not mapping.is_time(cells[0][0]) or cells[0][1] not in (None, "s"):
        raise FlightDataError("the first Parquet column must be the time in seconds ('Time [s]')")
    columns = _columns(cells[1:], mapping)
    table = _Table(columns, exact=False, keep=keep, limits=limits, only=only)
    for c, f in enumerate(list(schema)[1:]):
        if pa.types.is_string(f.type) or pa.types.is_large_string(f.type):
            if _observed(columns[c].name):
                raise FlightDataError(f"Parquet column {f.name[:80]!r}: text, a number was expected")
            columns[c].text = True
            table.notes.append(f"parameter {columns[c].recorded!r}: text samples skipped")
    try:
        for index in range(meta.num_row_groups):
            time = _numbers(file.read_row_group(index, columns=[schema.names[0]], use_threads=False).column(0))
            if np.isnan(time).any() or np.any(np.diff(time, prepend=table.last_time) <= 0):
                raise FlightDataError(f"Parquet row group {index}: Time [s] must be present and strictly increasing")
            width = len(columns)
            values = np.zeros((time.size, width))
            present = np.zeros((time.size, width), dtype=bool)
            masked = np.zeros((time.size, width), dtype=bool)
            for c in range(width):
                if columns[c].text:
                    continue
                column = file.read_row_group(index, columns=[schema.names[c + 1]], use_threads=False).column(0)
                numbers = _numbers(column)
                valid = ~np.asarray(column.is_null().to_numpy(zero_copy_only=False), dtype=bool)
                if np.isinf(numbers[valid]).any():
                    raise FlightDataError(f"Parquet column {columns[c].recorded!r}: not a finite number")
                present[:, c] = valid
                masked[:, c] = valid & np.isnan(numbers)
                values[:, c] = np.where(present[:, c] & ~masked[:, c], numbers, 0.0)
            table.add_block(time, values, present, masked)
    except (pa.ArrowException, OSError, IndexError, KeyError):
        raise FlightDataError("unreadable Parquet file (corrupt or truncated)") from None
    raw = schema.metadata or {}
    attributes = json_safe({k.decode("utf-8", "replace"): v for k, v in list(raw.items())[:256]})
    return table, attributes


def _numbers(column: Any) -> np.ndarray:
    return np.asarray(column.to_numpy(zero_copy_only=False), dtype=np.float64)


def read_parquet(
    path: str | Path,
    limits: ReadLimits | None = None,
    mapping: ParameterMapping = BUILTIN,
    only: frozenset[str] | None = None,
) -> FlightData:
    """Read a Parquet flight table one row group at a time (see the module docstring); with ``only``,
    every column is checked but only those parameters' samples are kept."""
    table, attributes = _parquet_blocks(Path(path), mapping, limits or ReadLimits(), True, only)
    return _flight(table, attributes, only)


def read_parquet_header(
    path: str | Path, limits: ReadLimits | None = None, mapping: ParameterMapping = BUILTIN
) -> FlightHeader:
    """The header of a Parquet flight table, every row group decoded and checked, no sample kept."""
    table, attributes = _parquet_blocks(Path(path), mapping, limits or ReadLimits(), keep=False)
    return FlightHeader(parameters={h.name: h for h in table.headers()}, attributes=attributes, notes=table.notes)
