"""Database engine and sessions (SQLAlchemy 2). The schema is made only by Alembic migrations."""

from __future__ import annotations

import math
import select
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from datetime import UTC, datetime
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar, cast

import orjson
from sqlalchemy import Connection, CursorResult, DateTime, Dialect, Engine, MetaData, create_engine, event, make_url
from sqlalchemy.exc import DBAPIError, DisconnectionError
from sqlalchemy.orm import DeclarativeBase, Session, sessionmaker
from sqlalchemy.sql.dml import UpdateBase
from sqlalchemy.types import TypeDecorator

from app.config import get_settings
from app.read_cache import READ_ONLY, track_writes

if TYPE_CHECKING:
    from alembic.config import Config
    from sqlalchemy.engine.interfaces import DBAPIConnection
    from sqlalchemy.pool import ConnectionPoolEntry

T = TypeVar("T")

NAMING_CONVENTION = {
    "ix": "ix_%(column_0_label)s",
    "uq": "uq_%(table_name)s_%(column_0_N_name)s",
    "ck": "ck_%(table_name)s_%(constraint_name)s",
    "fk": "fk_%(table_name)s_%(column_0_name)s_%(referred_table_name)s",
    "pk": "pk_%(table_name)s",
}


def utcnow() -> datetime:
    """Current time, timezone-aware UTC."""
    return datetime.now(UTC)


class UTCDateTime(TypeDecorator[datetime]):
    """Timezone-aware UTC timestamp on every backend.

    Stored as ``TIMESTAMP WITH TIME ZONE`` (PostgreSQL) or naive UTC text (SQLite); naive
    datetimes are refused on the way in and results always come back aware in UTC.
    """

    impl = DateTime(timezone=True)
    cache_ok = True

    def process_bind_param(self, value: datetime | None, dialect: Dialect) -> datetime | None:
        if value is None:
            return None
        if value.tzinfo is None:
            raise ValueError("naive datetime refused: timestamps must be timezone-aware")
        value = value.astimezone(UTC)
        return value.replace(tzinfo=None) if dialect.name == "sqlite" else value

    def process_result_value(self, value: datetime | None, dialect: Dialect) -> datetime | None:
        if value is None:
            return None
        return value.replace(tzinfo=UTC) if value.tzinfo is None else value.astimezone(UTC)


def one_of(column: str, values: Iterable[str]) -> str:
    """SQL for a check constraint ``column IN (values)`` (a ``StrEnum`` gives its members' values)."""
    return f"{column} IN ({', '.join(repr(str(v)) for v in values)})"


class Base(DeclarativeBase):
    """Declarative base of every ORM table (``app/*/tables.py``)."""

    metadata = MetaData(naming_convention=NAMING_CONVENTION)


def pool_options() -> dict[str, Any]:
    """Connection-pool size, overflow and checkout timeout from the settings (see ``db_pool_size``)."""
    settings = get_settings()
    return {
        "pool_size": settings.db_pool_size,
        "max_overflow": settings.db_pool_size,
        "pool_timeout": settings.db_pool_timeout_s,
    }


def json_dumps(value: Any) -> str:
    """JSON text of a JSON column's value (orjson: the streaming rainflow state of every component is written at
    each flight). Refuses NaN and infinities as PostgreSQL does, on every backend (orjson would write null)."""
    text = orjson.dumps(value, option=orjson.OPT_NON_STR_KEYS).decode()
    if "null" in text and _has_non_finite(value):
        raise ValueError("JSON column value holds NaN or infinity")
    return text


def _has_non_finite(value: Any) -> bool:
    if isinstance(value, float):
        return not math.isfinite(value)
    if isinstance(value, dict):
        return any(_has_non_finite(v) for v in value.values())
    if isinstance(value, list | tuple):
        return any(_has_non_finite(v) for v in value)
    return False


def make_engine(url: str) -> Engine:
    """Engine for ``url`` with the configured pool and orjson for JSON columns; SQLite gets foreign keys on, WAL
    and a busy timeout for concurrent writers."""
    json_options: dict[str, Any] = {"json_serializer": json_dumps, "json_deserializer": orjson.loads}
    if url.startswith("sqlite"):
        database = make_url(url).database or ""
        on_disk = database not in ("", ":memory:")
        if on_disk:
            Path(database).parent.mkdir(parents=True, exist_ok=True)
        engine = create_engine(
            url,
            connect_args={"check_same_thread": False, "timeout": 30},
            **json_options,
            **(pool_options() if on_disk else {}),
        )

        @event.listens_for(engine, "connect")
        def _sqlite_pragmas(dbapi_connection: DBAPIConnection, _record: ConnectionPoolEntry) -> None:
            cursor = dbapi_connection.cursor()
            cursor.execute("PRAGMA foreign_keys=ON")
            cursor.execute("PRAGMA journal_mode=WAL")
            cursor.execute("PRAGMA busy_timeout=30000")
            cursor.close()

        return engine
    if make_url(url).get_dialect().driver != "psycopg":  # another driver: a ping at every checkout
        return create_engine(url, pool_pre_ping=True, **json_options, **pool_options())
    engine = create_engine(url, pool_recycle=POOL_RECYCLE_S, **json_options, **pool_options())
    event.listen(engine, "checkout", _refuse_closed_by_server)
    _keep_long_statement_conversions()
    return engine


#: psycopg keeps a query's conversion to PostgreSQL's numbered placeholders (a regular-expression pass over the
#: text) only for queries up to ``psycopg._queries.MAX_CACHED_STATEMENT_LENGTH`` long (4,096 characters); the
#: fatigue reads' statements are ~7 kB and were converted anew at every execution (0.15-0.35 ms CPU of a 1.5 ms
#: read). Statements the read path runs must stay within this (tests/app/test_db_reads.py)
PSYCOPG_CACHED_STATEMENT_LENGTH = 16384


def _keep_long_statement_conversions() -> None:
    """Raise psycopg's limit to :data:`PSYCOPG_CACHED_STATEMENT_LENGTH` (a module constant psycopg reads at each
    execution; its cache holds the latest 128 queries, so at most 2 MB; queries with more than 50 parameters, the
    bulk inserts, stay uncached)."""
    from psycopg import _queries

    _queries.MAX_CACHED_STATEMENT_LENGTH = max(_queries.MAX_CACHED_STATEMENT_LENGTH, PSYCOPG_CACHED_STATEMENT_LENGTH)


#: a pooled PostgreSQL connection older than this is replaced at its next checkout, s (one a firewall or NAT
#: dropped silently, without a FIN, is then never older than this; the read retry of :func:`run_read` covers the rest)
POOL_RECYCLE_S = 1800


def _refuse_closed_by_server(dbapi_connection: Any, _record: ConnectionPoolEntry, _proxy: object) -> None:
    """Pool checkout (PostgreSQL): refuse a connection the server has closed, so the pool opens a new one, without
    a round trip (in place of ``pool_pre_ping``, which cost every request a ``SELECT 1`` and the ``BEGIN`` before
    it). An idle connection's socket has nothing to read: a server that restarts or terminates the backend sends its
    FATAL error and closes, so the socket is readable (or already gone). A false alarm (an asynchronous notice)
    costs a reconnection, never an error."""
    pgconn = dbapi_connection.pgconn
    try:
        poller = select.poll()
        poller.register(pgconn.socket, select.POLLIN)
        closed = bool(poller.poll(0))
    except Exception:  # noqa: BLE001 - psycopg raises OperationalError once the connection is closed
        closed = True
    if closed:
        raise DisconnectionError("the server closed this connection")


@lru_cache
def get_engine() -> Engine:
    """Process-wide engine for the configured database (cached; tests clear it)."""
    return make_engine(get_settings().resolved_database_url)


@lru_cache
def get_sessionmaker() -> sessionmaker[Session]:
    """Session factory bound to :func:`get_engine`; a commit that wrote bumps the read cache's data version."""
    sessions = sessionmaker(bind=get_engine(), expire_on_commit=False)
    track_writes(sessions)
    return sessions


def clear_caches() -> None:
    """Forget the cached settings, engine (disposing its connections) and session factory, so the next
    use reads the environment again (tests and benchmarks that switch databases)."""
    if get_engine.cache_info().currsize:
        get_engine().dispose()
    get_settings.cache_clear()
    get_engine.cache_clear()
    get_read_engine.cache_clear()
    get_sessionmaker.cache_clear()


def run_in_session(function: Callable[..., T], *args: Any) -> T:
    """``function(session, *args)`` in a session of its own, closed (connection returned) before this returns."""
    with get_sessionmaker()() as session:
        return function(session, *args)


@lru_cache
def get_read_engine() -> Engine:
    """:func:`get_engine` for reads, on the same pool: PostgreSQL connections in autocommit while checked out, so a
    read is its statements alone (no ``BEGIN``, and nothing to roll back when the connection is returned: psycopg
    sends no ``ROLLBACK`` outside a transaction); each statement sees the data committed when it starts. SQLite's
    driver already runs a ``SELECT`` outside a transaction, so there it is the engine itself."""
    engine = get_engine()
    return engine if engine.dialect.name == "sqlite" else engine.execution_options(isolation_level="AUTOCOMMIT")


def run_read(function: Callable[..., T], *args: Any) -> T:
    """``function(session, *args)`` for a read-only request: a session of :func:`get_read_engine` (a write through
    the session raises; SQL run on its connection is not checked), closed before this returns; run once more on a
    new connection when the first one turns out to have been closed by the server (PostgreSQL restarted between the
    checkout's check and the statement)."""
    for attempt in (1, 2):
        with get_sessionmaker()(bind=get_read_engine(), info={READ_ONLY: True}) as session:
            try:
                return function(session, *args)
            except DBAPIError as error:
                if attempt == 2 or not error.connection_invalidated:
                    raise
    raise AssertionError("unreachable")


@contextmanager
def one_snapshot(session: Session) -> Iterator[Connection]:
    """The session's connection, the statements run on it inside this block seeing one snapshot of the data: a read
    assembled from several statements (a log card and the aircraft's cycle reading) then never mixes the states
    before and after a commit that lands between them. Outside a transaction (a :func:`run_read` session; SQLite
    before its first write) it begins one (PostgreSQL ``REPEATABLE READ READ ONLY``) and commits it at the end
    (a ``COMMIT``, not a ``ROLLBACK``, so psycopg keeps its prepared statements); inside the caller's transaction it
    leaves that alone."""
    connection = session.connection()
    driver = connection.connection.driver_connection
    if connection.dialect.name == "postgresql":
        import psycopg

        status = driver.info.transaction_status  # type: ignore[union-attr]
        idle = driver.autocommit and status == psycopg.pq.TransactionStatus.IDLE  # type: ignore[union-attr]
        begin = "BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY"
    else:
        idle, begin = not driver.in_transaction, "BEGIN"  # type: ignore[union-attr]
    if not idle:
        yield connection
        return
    connection.exec_driver_sql(begin)
    try:
        yield connection
    except DBAPIError:
        raise  # the session's close rolls the connection back (or drops it): run_read's retry sees this error
    except BaseException:
        connection.exec_driver_sql("COMMIT")  # a refusal (404): the read ends as a read that answered
        raise
    connection.exec_driver_sql("COMMIT")


def rows_matched(session: Session, statement: UpdateBase) -> int:
    """Execute an UPDATE or DELETE without RETURNING and give the number of rows it matched.

    ``Session.execute`` returns a ``CursorResult`` for these statements, but SQLAlchemy 2.1 types it as a
    plain ``Result`` (sqlalchemy/sqlalchemy#9185), so the cast states what the ORM returns."""
    return cast("CursorResult[Any]", session.execute(statement)).rowcount


def get_session() -> Iterator[Session]:
    """FastAPI dependency: one session per request, closed afterwards."""
    with get_sessionmaker()() as session:
        yield session


def alembic_config(database_url: str | None = None) -> Config:
    """Alembic configuration for the bundled ``migrations`` package (no ``alembic.ini`` needed)."""
    from alembic.config import Config

    import migrations

    config = Config()
    config.set_main_option("script_location", str(Path(migrations.__file__).parent))
    config.set_main_option("sqlalchemy.url", (database_url or get_settings().resolved_database_url).replace("%", "%%"))
    return config


def upgrade_database(database_url: str | None = None) -> None:
    """Bring the database to the latest schema (``alembic upgrade head``); the only way the schema is made."""
    from alembic import command

    command.upgrade(alembic_config(database_url), "head")


def grant_app_role(database_url: str, role: str) -> None:
    """PostgreSQL: let ``role`` (the service's non-owner login) read and write every table and use every
    sequence of the schema, and nothing more (it cannot create, alter or drop). Run as the owner after
    each migration, so tables a migration adds are covered too."""
    from sqlalchemy import text

    engine = make_engine(database_url)
    try:
        if engine.dialect.name != "postgresql":
            raise ValueError("a separate application role needs PostgreSQL")
        quoted = engine.dialect.identifier_preparer.quote(role)
        with engine.begin() as conn:
            conn.execute(text(f"GRANT USAGE ON SCHEMA public TO {quoted}"))
            conn.execute(text(f"GRANT SELECT, INSERT, UPDATE, DELETE ON ALL TABLES IN SCHEMA public TO {quoted}"))
            conn.execute(text(f"GRANT USAGE, SELECT ON ALL SEQUENCES IN SCHEMA public TO {quoted}"))
    finally:
        engine.dispose()
