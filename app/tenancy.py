"""Tenant scoping shared by every domain: an operator only ever sees its own rows."""

from __future__ import annotations

from typing import Any, Protocol, TypeVar, TypeVarTuple

from sqlalchemy import Select
from sqlalchemy.orm import Session

from app.problems import Problem


class Owned(Protocol):
    """A row that belongs to one operator."""

    @property
    def operator_id(self) -> int: ...


T = TypeVar("T", bound=Owned)
Ts = TypeVarTuple("Ts")


def not_found(kind: str, id_: int) -> Problem:
    """The 404 problem for a missing (or another operator's) resource: never 403, nothing leaks."""
    return Problem(404, "Not Found", f"no {kind} {id_}", "not-found")


def get_owned(session: Session, table: type[T], operator_id: int, id_: int, kind: str) -> T:
    """Row ``id_`` of ``table`` if it belongs to ``operator_id``, else the 404 problem."""
    row = session.get(table, id_)
    if row is None or row.operator_id != operator_id:
        raise not_found(kind, id_)
    return row


def where_equal(stmt: Select[*Ts], *filters: tuple[Any, object | None]) -> Select[*Ts]:
    """``stmt`` narrowed by ``column == value`` for each (column, value) whose value is not None."""
    for column, value in filters:
        if value is not None:
            stmt = stmt.where(column == value)
    return stmt
