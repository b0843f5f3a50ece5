"""Limit/offset pagination for list endpoints: a ``Page`` body with ``next`` and an RFC 8288 ``Link`` header."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Annotated, Any, Generic, TypeVar, TypeVarTuple

from fastapi import Depends, Query, Request, Response
from pydantic import BaseModel
from sqlalchemy import Row, RowMapping, Select, bindparam, func, select
from sqlalchemy.orm import Session

from app.config import get_settings
from app.db import one_snapshot
from app.fields import INT32_MAX
from app.responses import json_response

Item = TypeVar("Item", bound=BaseModel)
Ts = TypeVarTuple("Ts")

MAX_LIMIT = 200


class Page(BaseModel, Generic[Item]):
    """One page of a list: ``next`` is the URL of the following page (relative unless a public base URL is
    configured), or null on the last one."""

    items: list[Item]
    total: int
    limit: int
    offset: int
    next: str | None


@dataclass(frozen=True)
class PageParams:
    limit: int
    offset: int


async def page_params(  # a coroutine (no I/O): no thread hop
    limit: Annotated[int, Query(ge=1, le=MAX_LIMIT, description="Page size.")] = 50,
    offset: Annotated[int, Query(ge=0, le=INT32_MAX, description="Items to skip.")] = 0,
) -> PageParams:
    return PageParams(limit, offset)


Pagination = Annotated[PageParams, Depends(page_params)]


def page_url(request: Request, limit: int, offset: int) -> str:
    """The request's URL for another page: relative (path and query), or under ``public_base_url`` when set.

    Never built from the client's ``Host`` header, which an attacker controls.
    """
    url = request.url.include_query_params(limit=limit, offset=offset)
    relative = f"{url.path}?{url.query}"
    base = get_settings().public_base_url
    return base.rstrip("/") + relative if base else relative


def next_page_url(request: Request, params: PageParams, returned: int, total: int) -> str | None:
    """The URL of the page after one of ``returned`` items out of ``total`` (None: it was the last)."""
    if params.offset + returned < total:
        return page_url(request, params.limit, params.offset + params.limit)
    return None


def paginate(
    session: Session,
    statement: Select[*Ts],
    params: PageParams,
    request: Request,
    response: Response,
    schema: type[Item],
    build: Callable[[Row[*Ts]], Item] | None = None,
) -> Page[Item]:
    """Run ``statement`` (already filtered and ordered) for one page; sets ``Link: <…>; rel="next"``.

    Items are ``schema.model_validate`` of the first column, or ``build(row)`` of whole rows.
    """
    total = session.scalar(select(func.count()).select_from(statement.order_by(None).subquery())) or 0
    page = statement.limit(params.limit).offset(params.offset)
    if build is not None:
        items = [build(row) for row in session.execute(page).all()]
    else:
        items = [schema.model_validate(row) for row in session.scalars(page).all()]
    next_url = next_page_url(request, params, len(items), total)
    if next_url is not None:
        response.headers["Link"] = f'<{next_url}>; rel="next"'
    # Page[schema] is built at run time (pydantic validates and documents the items as ``schema``); mypy
    # reads a subscript as a static type and refuses the variable, so this one ignore stays.
    return Page[schema](  # type: ignore[valid-type]
        items=items, total=total, limit=params.limit, offset=params.offset, next=next_url
    )


@dataclass(frozen=True)
class PagedQuery:
    """A list statement with bind parameters (filtered and ordered), its count and its page (``:limit``,
    ``:offset``), built once (:func:`page_response` runs them)."""

    count: Select[int]
    page: Select[*tuple[Any, ...]]

    @classmethod
    def of(cls, statement: Select[*tuple[Any, ...]], counted: Select[*tuple[Any, ...]] | None = None) -> PagedQuery:
        """The pages of ``statement``; its total counts the rows of ``counted`` (a cheaper select of as many rows
        under the same bind parameters; default: ``statement`` itself)."""
        counted = statement if counted is None else counted
        return cls(
            select(func.count()).select_from(counted.order_by(None).subquery()),
            statement.limit(bindparam("limit")).offset(bindparam("offset")),
        )


def page_of(
    session: Session,
    query: PagedQuery,
    values: Mapping[str, Any],
    params: PageParams,
    request: Request,
    build: Callable[[RowMapping], dict[str, Any]],
) -> tuple[dict[str, Any], dict[str, str] | None]:
    """One page of ``query`` run with ``values``: the :class:`Page` body of ``build(row)`` items (JSON values, see
    :func:`app.responses.json_response`) and its headers, ``Link: <…>; rel="next"`` as :func:`paginate` sets it."""
    with one_snapshot(session) as connection:  # the total and the rows of one state
        total = connection.execute(query.count, values).scalar_one()
        rows = connection.execute(query.page, {**values, "limit": params.limit, "offset": params.offset}).mappings()
        items = [build(row) for row in rows]
    next_url = next_page_url(request, params, len(items), total)
    body = {"items": items, "total": total, "limit": params.limit, "offset": params.offset, "next": next_url}
    return body, {"Link": f'<{next_url}>; rel="next"'} if next_url is not None else None


def page_response(
    session: Session,
    query: PagedQuery,
    values: Mapping[str, Any],
    params: PageParams,
    request: Request,
    build: Callable[[RowMapping], dict[str, Any]],
) -> Response:
    """:func:`page_of` as the JSON answer."""
    return json_response(*page_of(session, query, values, params, request, build))
