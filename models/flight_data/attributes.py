"""File-level attributes made safe to store: JSON values, bounded, never unpickled; the recording start.

FlightDataAccessor stores free-form root attributes pickled (``hdf_file.set_attr``:
``pickle.dumps(value, protocol=0)``, hdfaccess/file.py:551-568, e.g. FlightDataAnalyzer's
``aircraft_info``), the start as POSIX seconds in ``start_timestamp`` (file.py:417-453) and the
aircraft's registration in the root attribute ``tailmark`` (as gearlife's CSV ``# tailmark:`` line).
A pickle is never loaded here: :func:`plain_pickle` interprets the opcode stream
(``pickletools.genops`` parses without executing) and accepts only plain values (None, bool,
int, float, text, bytes, list, tuple, dict); anything naming a class or function is left out.
"""

from __future__ import annotations

import json
import math
import pickletools
import unicodedata
from datetime import UTC, datetime, timedelta
from typing import Any

import numpy as np

from models.flight_data.errors import FlightDataError

JsonValue = None | bool | int | float | str | list["JsonValue"] | dict[str, "JsonValue"]

#: attributes holding the recording start, in order of preference: FDA's POSIX seconds, gearlife's ISO 8601
START_ATTRIBUTES = ("start_timestamp", "start_datetime")
EARLIEST_YEAR, LATEST_YEAR = 1900, 9998  # as app.fields: clear of datetime.min/max in any time zone
#: attribute values with more elements (arrays, decoded pickles) are left out
MAX_ATTRIBUTE_ELEMENTS = 4096
MAX_NAME_LENGTH = 255
#: JSON bytes of all file attributes a flight stores
MAX_ATTRIBUTES_BYTES = 256 * 1024

_EPOCH = datetime(1970, 1, 1, tzinfo=UTC)
_EARLIEST = datetime(EARLIEST_YEAR, 1, 1, tzinfo=UTC)
_LATEST = datetime(LATEST_YEAR + 1, 1, 1, tzinfo=UTC)


class NotPlain(ValueError):
    """A value that is not plain data (or too large) and is left out."""


# ---------------------------------------------------------------- pickles, without unpickling

_SCALAR_OPS = {
    "NONE",
    "NEWTRUE",
    "NEWFALSE",
    "INT",
    "BININT",
    "BININT1",
    "BININT2",
    "LONG",
    "LONG1",
    "LONG4",
    "FLOAT",
    "BINFLOAT",
    "STRING",
    "BINSTRING",
    "SHORT_BINSTRING",
    "UNICODE",
    "BINUNICODE",
    "SHORT_BINUNICODE",
    "BINUNICODE8",
    "BINBYTES",
    "SHORT_BINBYTES",
    "BINBYTES8",
}
_SCALAR_VALUE = {"NONE": None, "NEWTRUE": True, "NEWFALSE": False}
_MARK = object()


def is_pickle(raw: bytes) -> bool:
    """True if ``raw`` parses as one complete pickle (opcodes only; nothing is executed)."""
    try:
        ops = list(pickletools.genops(raw))
    except Exception:  # genops raises ValueError and others on anything that is not a pickle
        return False
    return bool(ops) and ops[-1][0].name == "STOP" and ops[-1][2] == len(raw) - 1


def _memo_key(arg: object) -> int:
    """The memo index of a PUT/GET opcode (``genops`` decodes it as an int)."""
    if not isinstance(arg, int):
        raise NotPlain("malformed pickle")
    return arg


def plain_pickle(raw: bytes) -> Any:
    """The value of a pickle of plain data, computed from its opcodes without running the pickle VM.

    Raises :class:`NotPlain` for any pickle that names a global (class, function) or builds an object.
    """
    stack: list[Any] = []
    memo: dict[int, Any] = {}
    try:
        for op, arg, _ in pickletools.genops(raw):
            name = op.name
            if name in ("PROTO", "FRAME"):
                continue
            if name == "STOP":
                if len(stack) != 1:
                    raise NotPlain("malformed pickle")
                return stack[0]
            if name in _SCALAR_OPS:
                stack.append(_SCALAR_VALUE.get(name, arg))
            elif name == "MARK":
                stack.append(_MARK)
            elif name in ("EMPTY_DICT", "EMPTY_LIST", "EMPTY_TUPLE"):
                stack.append({} if name == "EMPTY_DICT" else [] if name == "EMPTY_LIST" else ())
            elif name in ("DICT", "LIST", "TUPLE", "SETITEMS", "APPENDS"):
                items = _pop_mark(stack)
                if name == "LIST":
                    stack.append(items)
                elif name == "TUPLE":
                    stack.append(tuple(items))
                elif name == "DICT":
                    stack.append(dict(zip(items[::2], items[1::2], strict=True)))
                elif name == "SETITEMS":
                    _target(stack, dict).update(zip(items[::2], items[1::2], strict=True))
                else:
                    _target(stack, list).extend(items)
            elif name in ("TUPLE1", "TUPLE2", "TUPLE3"):
                n = int(name[-1])
                items = stack[-n:]
                del stack[-n:]
                stack.append(tuple(items))
            elif name == "SETITEM":
                value, key = stack.pop(), stack.pop()
                _target(stack, dict)[key] = value
            elif name == "APPEND":
                value = stack.pop()
                _target(stack, list).append(value)
            elif name in ("PUT", "BINPUT", "LONG_BINPUT"):
                memo[_memo_key(arg)] = stack[-1]
            elif name == "MEMOIZE":
                memo[len(memo)] = stack[-1]
            elif name in ("GET", "BINGET", "LONG_BINGET"):
                stack.append(memo[_memo_key(arg)])
            elif name == "POP":
                stack.pop()
            else:
                raise NotPlain(f"pickle opcode {name} builds an object")
    except NotPlain:
        raise
    except Exception:  # malformed opcode arguments, unbalanced stack, unhashable key...
        raise NotPlain("malformed pickle") from None
    raise NotPlain("pickle without STOP")


def _pop_mark(stack: list[Any]) -> list[Any]:
    for i in range(len(stack) - 1, -1, -1):
        if stack[i] is _MARK:
            items = stack[i + 1 :]
            del stack[i:]
            return items
    raise NotPlain("pickle MARK missing")


def _target(stack: list[Any], kind: type) -> Any:
    if not stack or not isinstance(stack[-1], kind):
        raise NotPlain("malformed pickle")
    return stack[-1]


# ---------------------------------------------------------------- JSON-safe values


def json_value(value: Any, max_elements: int = MAX_ATTRIBUTE_ELEMENTS, max_bytes: int = 64 * 1024) -> JsonValue:
    """``value`` as JSON data: non-finite floats as text, tuples as lists, bytes decoded, at most
    ``max_elements`` values and ``max_bytes`` of JSON; pickled text decoded by :func:`plain_pickle`.

    Raises :class:`NotPlain` for anything else (objects, references, structures too large).
    """
    budget = [max_elements]
    result = _json(value, budget, depth=0)
    if len(json.dumps(result, allow_nan=False)) > max_bytes:
        raise NotPlain(f"more than {max_bytes} bytes as JSON")
    return result


def _json(value: Any, budget: list[int], depth: int) -> JsonValue:
    budget[0] -= 1
    if budget[0] < 0 or depth > 32:
        raise NotPlain("too many values")
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in "biufSU" or value.size > budget[0]:
            raise NotPlain(f"array of {value.dtype} {value.shape}")
        return _json(value.tolist(), budget, depth + 1)
    if isinstance(value, np.generic):
        value = value.item()
    if value is None or isinstance(value, bool | int):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else str(value)
    if isinstance(value, bytes | str):
        raw = value if isinstance(value, bytes) else value.encode("utf-8", "surrogatepass")
        if is_pickle(raw):
            return _json(plain_pickle(raw), budget, depth + 1)
        return raw.decode("utf-8", "replace") if isinstance(value, bytes) else value
    if isinstance(value, list | tuple):
        return [_json(v, budget, depth + 1) for v in value]
    if isinstance(value, dict):
        out: dict[str, JsonValue] = {}
        for k, v in value.items():
            if not isinstance(k, str | int | float | bool | bytes) or k is None:
                raise NotPlain("dictionary key is not text or a number")
            key = k.decode("utf-8", "replace") if isinstance(k, bytes) else str(k)
            out[key] = _json(v, budget, depth + 1)
        return out
    raise NotPlain(f"value of type {type(value).__name__}")


def attribute_name(name: str) -> str:
    """An attribute name as stored: printable, at most ``MAX_NAME_LENGTH`` characters."""
    return "".join(c for c in name if c.isprintable())[:MAX_NAME_LENGTH]


def json_safe(attributes: dict[str, Any], max_bytes: int = MAX_ATTRIBUTES_BYTES) -> dict[str, JsonValue]:
    """Attributes as JSON data (see :func:`json_value`), at most ``max_bytes`` as JSON in all; a value
    that is not plain data, or beyond the total, is left out."""
    out: dict[str, JsonValue] = {}
    total = 2
    for key, value in attributes.items():
        try:
            safe = json_value(value)
        except NotPlain:
            continue
        name = attribute_name(key)
        total += len(json.dumps({name: safe})) - 1
        if total > max_bytes:
            break
        out[name] = safe
    return out


# ---------------------------------------------------------------- recording start


def recorded_start(attributes: dict[str, Any]) -> datetime | None:
    """Recording start (UTC) from ``start_timestamp`` (POSIX seconds, FlightDataAccessor) or
    ``start_datetime`` (ISO 8601, naive = UTC, or POSIX seconds); ``None`` when neither is present.

    Raises ``FlightDataError`` for a value that is not a time within years 1900-9998.
    """
    for key in START_ATTRIBUTES:
        if key in attributes:
            start = _start(attributes[key])
            if start is None or not (_EARLIEST <= start < _LATEST):
                raise FlightDataError(
                    f"file attribute {key!r} must be POSIX seconds or ISO 8601 within years "
                    f"{EARLIEST_YEAR}-{LATEST_YEAR}, got {str(attributes[key])[:64]!r}"
                )
            return start
    return None


def _start(value: Any) -> datetime | None:
    if isinstance(value, bool):
        return None
    if isinstance(value, int | float):
        seconds = float(value)
    else:
        try:
            seconds = float(str(value))
        except ValueError:
            return _iso_start(str(value))
    if not math.isfinite(seconds) or not (
        (_EARLIEST - _EPOCH).total_seconds() <= seconds < (_LATEST - _EPOCH).total_seconds()
    ):
        return None
    return _EPOCH + timedelta(seconds=seconds)


def _iso_start(text: str) -> datetime | None:
    try:
        start = datetime.fromisoformat(text)
    except ValueError:
        return None
    if start.tzinfo is None:
        start = start.replace(tzinfo=UTC)
    if not (EARLIEST_YEAR <= start.year <= LATEST_YEAR):
        return None
    return start.astimezone(UTC)  # within 1900-9998 no time zone can overflow


# ---------------------------------------------------------------- tail number


def recorded_tail_numbers(attributes: dict[str, Any]) -> list[str]:
    """The registrations the file says it was recorded on, from its attributes as read: the ``tailmark``
    attribute, then the ``Tail Number`` of FlightDataAnalyzer's ``aircraft_info`` (empty when neither names
    one). Each is read on its own (:func:`json_value`), not from the size-capped :func:`json_safe` copy, so
    attributes ahead of it cannot push it out."""
    recorded = []
    for name, field in (("tailmark", None), ("aircraft_info", "Tail Number")):
        try:
            value = json_value(attributes[name]) if name in attributes else None
        except NotPlain:
            continue
        if field is not None:
            value = value.get(field) if isinstance(value, dict) else None
        if isinstance(value, str) and value.strip():
            recorded.append(value.strip())
    return recorded


def same_registration(recorded: str, registration: str) -> bool:
    """True if two spellings name one registration: case, Unicode form, spaces and hyphens aside
    (recorders often drop the hyphen: ``DAGLA`` is ``D-AGLA``)."""

    def key(text: str) -> str:
        return "".join(c for c in unicodedata.normalize("NFC", text).upper() if c not in " -")

    return key(recorded) == key(registration)
