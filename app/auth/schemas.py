"""Request and response bodies of the API-key endpoints."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field

from app.fields import SingleLine, UTCTimestamp

Scope = Literal["read", "upload", "admin"]
KeyStatus = Literal["active", "revoked", "expired"]


class ApiKeyCreate(BaseModel):
    model_config = ConfigDict(extra="forbid")

    scopes: list[Scope] = Field(min_length=1, max_length=3, examples=[["read", "upload"]])
    label: Annotated[str, SingleLine(200, min_length=0)] = Field("", examples=["QAR upload integration"])
    expires_at: UTCTimestamp | None = Field(None, description="Refused from this instant on; null: never expires.")


class ApiKeyRotate(BaseModel):
    model_config = ConfigDict(extra="forbid")

    grace_seconds: int = Field(
        0, ge=0, le=30 * 86400, description="How long the old key keeps working (0: revoked at once)."
    )
    expires_at: UTCTimestamp | None = Field(None, description="Expiry of the new key; null: never expires.")


class ApiKeyRead(BaseModel):
    """An API key as listed: never its secret (only the sha256 is stored)."""

    model_config = ConfigDict(from_attributes=True)

    id: int
    label: str
    key_prefix: str = Field(description="The public part of the key: gl_<key_prefix>_<secret>.")
    scopes: list[str]
    status: KeyStatus
    created_at: datetime
    expires_at: datetime | None
    revoked_at: datetime | None
    last_used_at: datetime | None = Field(description="Last authenticated request (to within a minute).")


class ApiKeyCreated(ApiKeyRead):
    key: str = Field(description="The whole key, shown only in this response.")
