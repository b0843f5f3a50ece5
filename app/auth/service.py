"""Operators and API keys: creation, authentication of a presented key, and the key life cycle
(list, revoke, rotate, expire, last-used time)."""

from __future__ import annotations

import hashlib
import hmac
import secrets
import threading
from collections.abc import Iterable
from dataclasses import dataclass
from datetime import datetime, timedelta

from sqlalchemy import Select, select, update
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from app.auth.tables import ApiKey, Operator
from app.db import get_sessionmaker, utcnow
from app.problems import Problem
from app.tenancy import get_owned

SCOPES = ("read", "upload", "admin")
KEY_SCHEME = "gl"
#: ``last_used_at`` is written at most once per key per this interval (not on every request)
LAST_USED_RESOLUTION = timedelta(minutes=1)


@dataclass(frozen=True)
class Principal:
    """Who is calling: the operator (tenant) and the key used."""

    operator_id: int
    key_id: int
    scopes: frozenset[str]
    #: the key's public, random prefix: names its counters in a Redis that several installations may share
    key_prefix: str = ""


def create_operator(session: Session, name: str) -> Operator:
    """Create and commit a tenant; a duplicate name is a 409 problem."""
    operator = Operator(name=name)
    session.add(operator)
    try:
        session.commit()
    except IntegrityError:
        session.rollback()
        raise Problem(409, "Operator exists", f"an operator named {name!r} already exists", "conflict") from None
    return operator


def hash_key(key: str) -> str:
    """sha256 hex digest of a whole API key (what is stored)."""
    return hashlib.sha256(key.encode()).hexdigest()


def create_api_key(
    session: Session, operator_id: int, scopes: Iterable[str], label: str = "", expires_at: datetime | None = None
) -> tuple[ApiKey, str]:
    """Create and commit a key ``gl_<prefix>_<secret>``; returns the row and the plaintext (shown once)."""
    scopes = sorted(set(scopes))
    unknown = set(scopes) - set(SCOPES)
    if unknown or not scopes:
        raise ValueError(f"scopes must be a non-empty subset of {SCOPES}, got {scopes}")
    if session.get(Operator, operator_id) is None:
        raise LookupError(f"no operator {operator_id}")
    prefix = secrets.token_hex(6)
    plaintext = f"{KEY_SCHEME}_{prefix}_{secrets.token_urlsafe(32)}"
    key = ApiKey(
        operator_id=operator_id,
        label=label,
        key_prefix=prefix,
        key_hash=hash_key(plaintext),
        scopes=scopes,
        expires_at=expires_at,
    )
    session.add(key)
    session.commit()
    return key, plaintext


def authenticate(session: Session, presented: str) -> ApiKey | None:
    """The live key matching ``presented``, or None (unknown, malformed, revoked, expired)."""
    scheme, _, rest = presented.partition("_")
    prefix, _, secret = rest.partition("_")
    if scheme != KEY_SCHEME or not prefix or not secret:
        return None
    key = session.scalars(select(ApiKey).where(ApiKey.key_prefix == prefix)).one_or_none()
    if key is None or key.status != "active":
        return None
    return key if hmac.compare_digest(key.key_hash, hash_key(presented)) else None


class _RecentKeys:
    """Keys this process authenticated in the last ``PRINCIPAL_CACHE`` (by the sha256 of the whole key),
    so a client's burst costs one database look-up; never past a key's expiry. A revocation takes
    effect at once in the process that made it and within ``PRINCIPAL_CACHE`` in every other one."""

    MAX_ENTRIES = 10_000

    def __init__(self) -> None:
        self._entries: dict[str, tuple[datetime, Principal]] = {}
        #: keys forgotten so far: a look-up that read its key before a revocation does not remember it after
        self.forgotten = 0
        self._lock = threading.Lock()

    def get(self, digest: str) -> Principal | None:
        entry = self._entries.get(digest)
        if entry is None or entry[0] <= utcnow():
            return None
        return entry[1]

    def put(self, digest: str, principal: Principal, until: datetime, forgotten: int) -> None:
        """Remember ``principal`` unless a key was forgotten since :attr:`forgotten` was ``forgotten`` (read before
        the look-up: the key read may have been revoked since)."""
        with self._lock:
            if self.forgotten != forgotten:
                return
            if len(self._entries) >= self.MAX_ENTRIES:
                self._entries.clear()
            self._entries[digest] = (until, principal)

    def forget(self, digest: str) -> None:
        with self._lock:
            self._entries.pop(digest, None)
            self.forgotten += 1


#: how long an authenticated key is remembered per process
PRINCIPAL_CACHE = timedelta(seconds=2)
recent_keys = _RecentKeys()


def remembered_principal(presented: str) -> Principal | None:
    """The principal of ``presented`` if this process authenticated it within :data:`PRINCIPAL_CACHE` (no I/O:
    the event loop asks this first, and goes to a thread for :func:`principal_for` only when it is None)."""
    return recent_keys.get(hash_key(presented))


def principal_for(presented: str) -> Principal | None:
    """Authenticate ``presented`` against the database, in a short session of its own (closed before any request
    body is read), remember it in :data:`recent_keys` and note the use (``last_used_at``, at most once per
    ``LAST_USED_RESOLUTION``)."""
    digest = hash_key(presented)
    forgotten = recent_keys.forgotten  # before the read: a revocation meanwhile keeps the key from being remembered
    with get_sessionmaker()() as session:
        key = authenticate(session, presented)
        if key is None:
            return None
        principal = Principal(key.operator_id, key.id, frozenset(key.scopes), key.key_prefix)
        now = utcnow()
        recent_keys.put(
            digest, principal, min(now + PRINCIPAL_CACHE, key.expires_at or now + PRINCIPAL_CACHE), forgotten
        )
        if key.last_used_at is None or now - key.last_used_at >= LAST_USED_RESOLUTION:
            session.execute(update(ApiKey).where(ApiKey.id == key.id).values(last_used_at=now))
            session.commit()
    return principal


def api_key_query(operator_id: int) -> Select[ApiKey]:
    """The operator's keys (revoked and expired included), oldest first."""
    return select(ApiKey).where(ApiKey.operator_id == operator_id).order_by(ApiKey.id)


def get_api_key(session: Session, operator_id: int, key_id: int) -> ApiKey:
    """One of the operator's keys (404 otherwise)."""
    return get_owned(session, ApiKey, operator_id, key_id, "API key")


def revoke_api_key(session: Session, operator_id: int, key_id: int) -> ApiKey:
    """Revoke a key now (idempotent: an already revoked key keeps its revocation time)."""
    key = get_api_key(session, operator_id, key_id)
    if key.revoked_at is None:
        key.revoked_at = utcnow()
        session.commit()
    recent_keys.forget(key.key_hash)
    return key


def rotate_api_key(
    session: Session,
    operator_id: int,
    key_id: int,
    grace: timedelta = timedelta(0),
    expires_at: datetime | None = None,
) -> tuple[ApiKey, str]:
    """A new key with the old one's scopes and label; the old key stops working after ``grace``
    (revoked at once when zero). 409 for a key that no longer works."""
    old = get_api_key(session, operator_id, key_id)
    if old.status != "active":
        raise Problem(409, "Conflict", f"API key {key_id} is {old.status}; create a new one", "conflict")
    now = utcnow()
    if grace > timedelta(0):
        old.expires_at = min(old.expires_at, now + grace) if old.expires_at else now + grace
    else:
        old.revoked_at = now
    rotated = create_api_key(session, operator_id, old.scopes, old.label, expires_at)  # commits the old key's end
    recent_keys.forget(old.key_hash)  # after the commit: a look-up before it read the old key as it was
    return rotated
