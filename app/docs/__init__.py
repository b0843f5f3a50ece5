"""Interactive API documentation served from the package (no CDN) and the OpenAPI security scheme."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fastapi import FastAPI
from fastapi.openapi.docs import get_swagger_ui_html
from fastapi.responses import HTMLResponse
from fastapi.staticfiles import StaticFiles

from app.config import get_settings
from app.problems import problem_responses

SWAGGER_UI_DIR = Path(__file__).parent / "swagger-ui"
SWAGGER_UI_VERSION = "5.35.0"  # swagger-ui-dist, see swagger-ui/SOURCE.md
ASSETS = "/docs/assets"
SECURITY_SCHEME = "ApiKey"


def with_security(spec: dict[str, Any], header: str) -> dict[str, Any]:
    """``spec`` declaring the API-key header scheme, required by every ``/v1`` operation (so /docs offers
    Authorize), each of which may also answer 429 (the per-key rate limit)."""
    spec.setdefault("components", {})["securitySchemes"] = {
        SECURITY_SCHEME: {
            "type": "apiKey",
            "in": "header",
            "name": header,
            "description": "An API key gl_<prefix>_<secret> (gearlife admin create-key). Scopes: read, upload, admin.",
        }
    }
    throttled = problem_responses(429)[429]
    for path, operations in spec["paths"].items():
        if path.startswith("/v1/"):
            for operation in operations.values():
                operation["security"] = [{SECURITY_SCHEME: []}]
                operation["responses"].setdefault("429", throttled)
    return spec


def install_docs(app: FastAPI) -> None:
    """``/docs`` (Swagger UI from ``SWAGGER_UI_DIR``) and an ``openapi()`` that declares the key scheme.

    Build the app with ``docs_url=None, redoc_url=None`` (their pages load scripts from a CDN).
    """
    generate = app.openapi

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            app.openapi_schema = with_security(generate(), get_settings().api_key_header)
        return app.openapi_schema

    # FastAPI documents replacing app.openapi by assignment ("Extending OpenAPI"); mypy refuses assigning a method
    app.openapi = openapi  # type: ignore[method-assign]
    app.mount(ASSETS, StaticFiles(directory=SWAGGER_UI_DIR), name="swagger-ui")

    @app.get("/docs", include_in_schema=False)
    def docs() -> HTMLResponse:
        return get_swagger_ui_html(
            openapi_url=app.openapi_url or "/openapi.json",
            title=f"{app.title} API",
            swagger_js_url=f"{ASSETS}/swagger-ui-bundle.js",
            swagger_css_url=f"{ASSETS}/swagger-ui.css",
            swagger_favicon_url=f"{ASSETS}/favicon-32x32.png",
            swagger_ui_parameters={"persistAuthorization": False},
        )
