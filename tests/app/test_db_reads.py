"""The read path's connections: a read route's session runs outside a transaction (PostgreSQL: autocommit, so no
``BEGIN`` and no ``ROLLBACK`` round trip), refuses writes, and is run again once on a connection the server closed;
pooled connections the server closed (a restart) are replaced at checkout without a ``SELECT 1`` per request, so
no request fails after PostgreSQL restarts."""

from __future__ import annotations

import typing
from concurrent.futures import ThreadPoolExecutor

import pytest
from sqlalchemy import insert, select, text
from sqlalchemy.exc import OperationalError


def in_transaction(session) -> bool:
    """Whether the session's database connection is inside a transaction (the driver's own view)."""
    driver = session.connection().connection.driver_connection
    if session.get_bind().dialect.name == "postgresql":
        import psycopg

        return driver.info.transaction_status != psycopg.pq.TransactionStatus.IDLE
    return driver.in_transaction


def test_a_read_runs_outside_a_transaction(settings) -> None:
    from app.auth.tables import Operator
    from app.db import run_in_session, run_read

    def read(session) -> bool:
        session.connection().execute(select(Operator.id)).all()
        return in_transaction(session)

    assert run_read(read) is False  # no BEGIN before the statement, nothing to roll back after it
    assert run_in_session(read) == (settings.database_url.startswith("postgresql"))  # a write session's, as before
    assert run_read(read) is False  # the connection returned by the write session is autocommit again for a read


def test_a_read_session_refuses_writes(settings) -> None:
    from app.auth.tables import Operator
    from app.db import run_in_session, run_read

    def add(session) -> None:
        session.add(Operator(name="never"))
        session.flush()

    with pytest.raises(RuntimeError, match="read-only"):
        run_read(add)
    with pytest.raises(RuntimeError, match="read-only"):
        run_read(lambda session: session.execute(insert(Operator).values(name="never")))
    assert run_in_session(lambda session: session.scalars(select(Operator.name)).all()) == []


def test_a_read_on_a_connection_the_server_closed_is_run_again(settings) -> None:
    from app.db import run_read

    calls = []

    def read(session, error):
        calls.append(1)
        if len(calls) == 1:
            raise error
        return session.connection().execute(text("SELECT 7")).scalar_one()

    lost = OperationalError("SELECT 1", {}, Exception("server closed the connection"), connection_invalidated=True)
    assert run_read(read, lost) == 7 and len(calls) == 2
    calls.clear()
    other = OperationalError("SELECT 1", {}, Exception("deadlock"))  # not a lost connection: not retried
    with pytest.raises(OperationalError):
        run_read(read, other)
    assert len(calls) == 1
    calls.clear()
    with pytest.raises(OperationalError):  # lost twice: the second error is raised
        run_read(lambda session: (calls.append(1), (_ for _ in ()).throw(lost)))
    assert len(calls) == 2


def test_no_request_fails_after_the_server_closed_every_pooled_connection(client, tenant, reconfigure) -> None:
    """What a PostgreSQL restart does to the pool: every backend sends its FATAL error and closes. The next requests,
    reads and writes, get new connections (fails with ``pool_pre_ping`` off and nothing in its place: 503s)."""
    from app.db import get_engine, make_engine

    if get_engine().dialect.name != "postgresql":
        pytest.skip("PostgreSQL backends")
    reconfigure(read_cache_ttl_s=0)  # every answer computed
    for n in range(3):
        client.post(
            "/v1/aircraft",
            json={"registration": f"D-ABR{n}", "msn": str(n), "aircraft_type": "A320"},
            headers=tenant.headers,
        ).raise_for_status()
    paths = ["/v1/fleet/gears", "/v1/aircraft", "/v1/components"] * 10

    def get_all() -> list[int]:
        with ThreadPoolExecutor(10) as pool:
            return list(pool.map(lambda path: client.get(path, headers=tenant.headers).status_code, paths))

    assert get_all() == [200] * len(paths)
    pooled = get_engine().pool.checkedin()
    assert pooled >= 2  # several pooled connections to lose
    admin = make_engine(get_engine().url.render_as_string(hide_password=False))
    try:
        with admin.connect() as connection:
            others = connection.execute(
                text("SELECT pid FROM pg_stat_activity WHERE datname = current_database() AND pid <> pg_backend_pid()")
            ).scalars()
            terminated = sum(
                connection.execute(text("SELECT pg_terminate_backend(:pid, 10000)"), {"pid": pid}).scalar_one()
                for pid in others.all()
            )
    finally:
        admin.dispose()
    assert terminated >= pooled
    written = client.post(  # a write first (not retried): the pooled connection it is given must be a live one
        "/v1/aircraft", json={"registration": "D-ABRX", "msn": "9", "aircraft_type": "A320"}, headers=tenant.headers
    )
    assert written.status_code == 201
    assert get_all() == [200] * len(paths)


def test_psycopg_keeps_the_conversion_of_every_read_statement(settings) -> None:
    """psycopg converts a statement's placeholders anew at every execution when the statement is longer than its
    cache limit (4,096 by default): the fatigue reads' statements are longer, so the engine raises the limit, and
    every statement of the read views must stay within it (fails when one grows past it)."""
    from psycopg import _queries
    from sqlalchemy.dialects.postgresql import psycopg

    from app.db import PSYCOPG_CACHED_STATEMENT_LENGTH, get_engine
    from app.fatigue import service
    from app.fleet import service as fleet

    dialect = psycopg.dialect()
    statements = [service.component_statement(), service.gear_query(frozenset({"aircraft_id", "position"}))]
    for sort in typing.get_args(service.SortKey):
        for status in (None, *typing.get_args(service.GearStatus)):
            query = service.gear_page_query(
                frozenset(service.GEAR_FILTERS), min_fatigue_index=True, status=status, sort=sort, descending=True
            )
            statements += [query.page, query.count]
    statements += [service.HISTORY.page, fleet.LOG_CARD_ENTRIES, fleet.OWNED_COMPONENT]
    lengths = [len(str(statement.compile(dialect=dialect))) for statement in statements]
    assert max(lengths) > 4096  # why the limit is raised
    assert max(lengths) <= PSYCOPG_CACHED_STATEMENT_LENGTH
    if get_engine().dialect.name == "postgresql":
        assert _queries.MAX_CACHED_STATEMENT_LENGTH >= PSYCOPG_CACHED_STATEMENT_LENGTH


def test_read_statements_get_prepared_across_requests(settings, tenant) -> None:
    """psycopg prepares a statement on a connection after five executions, but forgets the count at each ROLLBACK:
    reads in a transaction each (rolled back on return) never got a statement prepared, so PostgreSQL planned the
    7 kB fatigue statement at every read. Reads in autocommit get it prepared (fails with run_in_session)."""
    from app.db import get_engine, run_in_session, run_read
    from app.fatigue import service
    from app.problems import Problem

    if get_engine().dialect.name != "postgresql":
        pytest.skip("PostgreSQL prepared statements")

    def read(session) -> int:
        try:
            service.component_fatigue(session, tenant.operator_id, 1)
        except Problem:  # no such component: the statement ran all the same
            pass
        prepared = text(  # the fatigue statement (joins imputed_damage_rates), not this query
            "SELECT count(*) FROM pg_prepared_statements "
            "WHERE strpos(statement, 'imputed_damage_rates') > 0 AND strpos(statement, 'pg_prepared_statements') = 0"
        )
        return session.connection().execute(prepared).scalar_one()

    assert max(run_in_session(read) for _ in range(30)) == 0  # the transactional path: never prepared
    assert max(run_read(read) for _ in range(30)) >= 1


def test_a_page_total_and_its_rows_are_of_one_state(db_session, operator_factory) -> None:
    """An aircraft committed (by another connection) between a page's count and its rows: the total counts the
    rows the page shows (before, the rows saw it and the total did not: 3 items of 'total 2')."""
    from sqlalchemy import event
    from starlette.requests import Request

    from app.db import get_read_engine, get_sessionmaker, run_read
    from app.fleet.service import aircraft_query
    from app.fleet.tables import Aircraft
    from app.pagination import PageParams, page_of

    operator = operator_factory()
    for registration in ("D-AAAA", "D-AAAB"):
        db_session.add(Aircraft(operator_id=operator.id, registration=registration, msn="1", aircraft_type="A320"))
    db_session.commit()
    committed = []

    def add_first(_conn, _cursor, statement, *_args) -> None:
        if "LIMIT" in statement and not committed:  # the page's rows, after its count
            committed.append(True)
            with get_sessionmaker()() as writer:
                writer.add(Aircraft(operator_id=operator.id, registration="D-AAAC", msn="1", aircraft_type="A320"))
                writer.commit()

    request = Request({"type": "http", "method": "GET", "path": "/v1/aircraft", "query_string": b"", "headers": []})
    values = {"operator_id": operator.id, "registration": None, "aircraft_type": None}
    engine = get_read_engine()
    event.listen(engine, "before_cursor_execute", add_first)
    try:
        body, _ = run_read(page_of, aircraft_query(), values, PageParams(limit=50, offset=0), request, dict)
    finally:
        event.remove(engine, "before_cursor_execute", add_first)
    assert committed
    assert body["total"] == len(body["items"]) == 2, body
