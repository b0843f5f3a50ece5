"""Field types shared by the API schemas: bounded ids and counters, timestamps, single-line text."""

from __future__ import annotations

import unicodedata
from collections.abc import Iterator
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Annotated, Any

from annotated_types import GroupedMetadata
from fastapi import Path, Query
from pydantic import AfterValidator, AwareDatetime, BeforeValidator, Field, StringConstraints

INT32_MAX = 2**31 - 1  # INTEGER columns on PostgreSQL
EARLIEST_YEAR = 1900  # no landing-gear record is older; also keeps UTC conversion clear of datetime.min
LATEST_YEAR = 9998  # keeps UTC conversion clear of datetime.max
#: Unicode categories refused in single-line text: controls (NUL is refused by PostgreSQL), invisible
#: format characters (zero-width space, BOM), line and paragraph separators
REFUSED_CATEGORIES = frozenset({"Cc", "Cf", "Zl", "Zp"})

#: a database id in a path (larger values are 422, never a database overflow)
PathId = Annotated[int, Path(ge=1, le=INT32_MAX)]
#: an optional database id as a query filter
QueryId = Annotated[int | None, Query(ge=1, le=INT32_MAX)]
#: a database id in a body
BodyId = Annotated[int, Field(ge=1, le=INT32_MAX)]
#: a cycle count (flight cycles), fits an INTEGER column
Cycles = Annotated[int, Field(ge=0, le=INT32_MAX)]


def _to_utc(timestamp: datetime) -> datetime:
    """The timestamp in UTC; years outside ``EARLIEST_YEAR..LATEST_YEAR`` are a validation error."""
    if not EARLIEST_YEAR <= timestamp.year <= LATEST_YEAR:
        raise ValueError(f"the year must lie between {EARLIEST_YEAR} and {LATEST_YEAR}")
    return timestamp.astimezone(UTC)


#: a timestamp that must carry a timezone; normalised to UTC
UTCTimestamp = Annotated[AwareDatetime, AfterValidator(_to_utc)]


def _nfc(value: object) -> object:
    """Text in Unicode normalisation form C (one spelling per character); other values unchanged."""
    return unicodedata.normalize("NFC", value) if isinstance(value, str) else value


def _nfc_upper(value: object) -> object:
    """Text upper-cased, then in normalisation form C; other values unchanged."""
    return _nfc(value.upper()) if isinstance(value, str) else value


def _without_refused_characters(text: str) -> str:
    if any(unicodedata.category(c) in REFUSED_CATEGORIES for c in text):
        raise ValueError("control, format and line-separator characters are not allowed")
    return text


REFUSED_CHARACTERS_TEXT = (
    "Refused characters: Unicode categories Cc (controls, NUL included), Cf (invisible format characters such as "
    "zero-width space and BOM), Zl and Zp (line and paragraph separators). NFC-normalised, surrounding spaces trimmed."
)


def _state_refused_characters(schema: dict[str, Any]) -> None:
    """JSON-schema hook: string schemas say which characters they refuse."""
    schema["description"] = f"{schema.get('description', '')} {REFUSED_CHARACTERS_TEXT}".strip()
    schema["x-refused-unicode-categories"] = sorted(REFUSED_CATEGORIES)


@dataclass(frozen=True)
class SingleLine(GroupedMetadata):
    """``Annotated[str, SingleLine(n)]``: NFC-normalised, trimmed text without control, format or
    line-separator characters, of ``min_length`` to ``max_length`` characters.

    ``upper_case`` folds case first, for identifiers that are case-insensitive. The field's ``description``
    goes here, not in ``Field()``, so the JSON schema states the refused characters after it.
    """

    max_length: int
    min_length: int = 1
    upper_case: bool = False
    description: str | None = None

    def __iter__(self) -> Iterator[object]:
        yield BeforeValidator(_nfc_upper if self.upper_case else _nfc)
        yield StringConstraints(strip_whitespace=True, min_length=self.min_length, max_length=self.max_length)
        yield AfterValidator(_without_refused_characters)
        yield Field(description=self.description, json_schema_extra=_state_refused_characters)


@dataclass(frozen=True)
class FreeText(GroupedMetadata):
    """``Annotated[str, FreeText(n)]``: multi-line text (tabs and newlines allowed, other control characters
    refused) of at most ``max_length`` characters, trimmed."""

    max_length: int

    def __iter__(self) -> Iterator[object]:
        yield StringConstraints(
            strip_whitespace=True, max_length=self.max_length, pattern=r"^[^\x00-\x08\x0b\x0c\x0e-\x1f\x7f]*$"
        )


#: an aircraft registration (ICAO registrations are case-insensitive: stored upper case)
Registration = Annotated[str, SingleLine(16, upper_case=True)]
#: an optional exact-match text filter in a query string (same character rules as body text)
TextFilter = Annotated[Annotated[str, SingleLine(200, min_length=0)] | None, Query()]
#: an optional registration filter, normalised like stored registrations
RegistrationFilter = Annotated[Registration | None, Query()]
