"""JSON answers of reads whose body the service built itself from database rows as plain JSON values.

FastAPI would validate such a body against the route's response model again and serialise it with the standard
library's ``json``: for the fleet page that is most of its CPU. :func:`json_response` serialises it with orjson
instead (timestamps in UTC as ``...Z``, as pydantic writes them); the route still declares its response model, so the
OpenAPI document is unchanged, and the tests check every such body against that model.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import orjson
from starlette.responses import Response


def json_response(body: Any, headers: Mapping[str, str] | None = None) -> Response:
    """A 200 ``application/json`` answer of ``body`` (dicts, lists, str, int, float, None, aware datetimes)."""
    return Response(orjson.dumps(body, option=orjson.OPT_UTC_Z), media_type="application/json", headers=headers)
