"""Shared fixtures: a migrated test database, a broker, Settings pointing at both, the app and tenants.

Backends come from the environment:

* ``GEARLIFE_TEST_DATABASE`` — ``sqlite`` (default: a fresh SQLite file per test, copied from one
  made by ``alembic upgrade head``) or a PostgreSQL URL (a private ``gearlife_test_<random>``
  database is created from it, migrated once, truncated after every test and dropped at the end);
* ``GEARLIFE_TEST_BROKER`` — ``embedded`` (default: the bundled redis-server in a tmp dir) or a
  Redis URL (only its db is flushed, before every test).
"""

from __future__ import annotations

import os
import secrets
import shutil
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
from sqlalchemy import make_url, text
from sqlalchemy.orm import Session

TEST_DATABASE = os.environ.get("GEARLIFE_TEST_DATABASE", "sqlite")
TEST_BROKER = os.environ.get("GEARLIFE_TEST_BROKER", "embedded")
ALL_SCOPES = ("read", "upload", "admin")


def clear_caches() -> None:
    """:func:`app.db.clear_caches`, imported late (the environment is set first)."""
    from app.db import clear_caches as clear

    clear()


# ---------------------------------------------------------------- database


class _SQLiteDatabase:
    """A migrated template file; every test gets its own copy."""

    def __init__(self, directory: Path) -> None:
        from app.db import upgrade_database

        self.template = directory / "template.db"
        upgrade_database(f"sqlite:///{self.template}")

    def url_for(self, test_dir: Path) -> str:
        path = test_dir / "gearlife-test.db"
        shutil.copyfile(self.template, path)
        return f"sqlite:///{path}"

    def reset(self) -> None:
        """Nothing to do: the next test gets a new file."""

    def close(self) -> None:
        """Nothing to do: pytest removes the tmp dir."""


class _PostgresDatabase:
    """A private database created from the server URL, migrated once, truncated after each test."""

    def __init__(self, server_url: str) -> None:
        from app.db import make_engine, upgrade_database

        server = make_url(server_url)
        self.name = f"gearlife_test_{secrets.token_hex(4)}"
        self.admin_engine = make_engine(server.render_as_string(hide_password=False))
        with self.admin_engine.connect().execution_options(isolation_level="AUTOCOMMIT") as conn:
            conn.execute(text(f'CREATE DATABASE "{self.name}"'))
        self.url = server.set(database=self.name).render_as_string(hide_password=False)
        upgrade_database(self.url)
        self.engine = make_engine(self.url)
        with self.engine.connect() as conn:
            tables = (
                conn.execute(
                    text(
                        "SELECT tablename FROM pg_tables "
                        "WHERE schemaname = current_schema() AND tablename <> 'alembic_version'"
                    )
                )
                .scalars()
                .all()
            )
        quoted = ", ".join(f'"{t}"' for t in tables)
        self.truncate = text(f"TRUNCATE TABLE {quoted} RESTART IDENTITY CASCADE")

    def url_for(self, test_dir: Path) -> str:
        return self.url

    def reset(self) -> None:
        with self.engine.begin() as conn:
            conn.execute(self.truncate)

    def close(self) -> None:
        self.engine.dispose()
        with self.admin_engine.connect().execution_options(isolation_level="AUTOCOMMIT") as conn:
            conn.execute(text(f'DROP DATABASE IF EXISTS "{self.name}" WITH (FORCE)'))
        self.admin_engine.dispose()


@pytest.fixture(scope="session")
def test_database(tmp_path_factory: pytest.TempPathFactory) -> Iterator[_SQLiteDatabase | _PostgresDatabase]:
    """The session's database backend (see module docstring)."""
    if TEST_DATABASE == "sqlite":
        backend: _SQLiteDatabase | _PostgresDatabase = _SQLiteDatabase(tmp_path_factory.mktemp("db"))
    elif TEST_DATABASE.startswith("postgresql"):
        backend = _PostgresDatabase(TEST_DATABASE)
    else:
        raise pytest.UsageError(f"GEARLIFE_TEST_DATABASE must be 'sqlite' or a postgresql URL, got {TEST_DATABASE!r}")
    yield backend
    backend.close()


@pytest.fixture
def database_url(test_database: _SQLiteDatabase | _PostgresDatabase, tmp_path: Path) -> Iterator[str]:
    """URL of a migrated, empty database private to this test."""
    yield test_database.url_for(tmp_path)
    clear_caches()
    test_database.reset()


# ---------------------------------------------------------------- broker


@pytest.fixture(scope="session")
def broker_url() -> Iterator[str]:
    """Broker URL for the session: an embedded redis-server, or ``GEARLIFE_TEST_BROKER``."""
    if TEST_BROKER == "embedded":
        from app.broker import EmbeddedRedis

        # unix socket paths are limited to ~107 bytes: keep it short, under the system tmp dir
        directory = Path(f"/tmp/gl-test-{secrets.token_hex(4)}")
        with EmbeddedRedis(directory / "redis.sock", persist=False) as server:
            yield server.url
        shutil.rmtree(directory, ignore_errors=True)
    elif TEST_BROKER.startswith(("redis://", "rediss://", "redis+socket://")):
        yield TEST_BROKER
    else:
        raise pytest.UsageError(f"GEARLIFE_TEST_BROKER must be 'embedded' or a Redis URL, got {TEST_BROKER!r}")


# ---------------------------------------------------------------- settings, sessions, app


@pytest.fixture
def reconfigure(monkeypatch: pytest.MonkeyPatch) -> Callable[..., object]:
    """``reconfigure(max_upload_bytes=1000)`` sets ``GEARLIFE_*`` env vars, clears caches, returns new Settings."""
    from app.config import get_settings

    def apply(**values: object):
        for name, value in values.items():
            monkeypatch.setenv(f"GEARLIFE_{name.upper()}", str(value))
        clear_caches()
        return get_settings()

    return apply


@pytest.fixture
def settings(tmp_path: Path, database_url: str, broker_url: str, reconfigure: Callable[..., object]):
    """Settings for this test: its own database, broker (flushed), data and storage dirs.

    Set through ``GEARLIFE_*`` environment variables, so child processes see the same configuration.
    """
    from app.broker import broker_client

    broker_client(broker_url).flushdb()
    return reconfigure(
        data_dir=tmp_path / "var",
        database_url=database_url,
        redis_url=broker_url,
        storage_dir=tmp_path / "var" / "flight_files",
    )


@pytest.fixture
def db_session(settings) -> Iterator[Session]:
    """A session on the test database (closed afterwards)."""
    from app.db import get_sessionmaker

    with get_sessionmaker()() as session:
        yield session


@pytest.fixture
def client(settings):
    """A TestClient on a fresh ``create_app()``."""
    from fastapi.testclient import TestClient

    from app.main import create_app

    with TestClient(create_app(), raise_server_exceptions=False) as test_client:
        yield test_client


# ---------------------------------------------------------------- tenants


@pytest.fixture
def operator_factory(db_session: Session) -> Callable[..., object]:
    """``operator_factory(name=None) -> Operator`` (committed)."""
    from app.auth.service import create_operator

    def make(name: str | None = None):
        return create_operator(db_session, name or f"operator-{secrets.token_hex(3)}")

    return make


@pytest.fixture
def api_key_factory(db_session: Session) -> Callable[..., str]:
    """``api_key_factory(operator, scopes=("read", "upload", "admin")) -> plaintext key`` (committed)."""
    from app.auth.service import create_api_key

    def make(operator, scopes: tuple[str, ...] = ALL_SCOPES, label: str = "test") -> str:
        return create_api_key(db_session, operator.id, list(scopes), label)[1]

    return make


@dataclass(frozen=True)
class Tenant:
    """An operator and one of its API keys, ready to send."""

    operator_id: int
    key: str
    header: str

    @property
    def headers(self) -> dict[str, str]:
        return {self.header: self.key}


@pytest.fixture
def tenant_factory(settings, operator_factory, api_key_factory) -> Callable[..., Tenant]:
    """``tenant_factory(scopes=ALL_SCOPES, name=None) -> Tenant`` (a new operator with one key)."""

    def make(scopes: tuple[str, ...] = ALL_SCOPES, name: str | None = None) -> Tenant:
        operator = operator_factory(name)
        return Tenant(operator.id, api_key_factory(operator, scopes), settings.api_key_header)

    return make


@pytest.fixture
def tenant(tenant_factory: Callable[..., Tenant]) -> Tenant:
    """An operator whose key has every scope."""
    return tenant_factory()


@pytest.fixture
def other_tenant(tenant_factory: Callable[..., Tenant]) -> Tenant:
    """A second, unrelated operator whose key has every scope."""
    return tenant_factory()


# ---------------------------------------------------------------- compiled kernels


@pytest.fixture(scope="session")
def compiled_kernels() -> None:
    """The library's numba kernels compiled into their disk cache once, in this process, before a worker process
    starts: a worker would otherwise compile them inside its first job (about a minute on a cold cache at the
    machine's load, more than a test waits for a flight), and two workers would compile them at once. Observes
    one synthetic touchdown and counts its damage: the kernels and signatures a flight job runs."""
    from models.fatigue import FatigueModel, HotSpotSet
    from models.gear import load_gear_definition, simulate_touchdown
    from models.observer import ObserverOptions, load_aircraft_definition, observe
    from models.synth import draw_scenarios, load_sensor_suite
    from models.synth.dataset import record_flight

    definition = load_gear_definition()
    scenario = draw_scenarios(1, seed=11)[0]
    flight, _ = record_flight(
        simulate_touchdown(scenario, definition),
        scenario,
        load_sensor_suite(),
        definition.cg_from_datum(0.25),
        rate=50.0,
    )
    loads = observe(
        flight, load_aircraft_definition(), ObserverOptions(ambient_temperature=scenario.ambient_temperature)
    )
    model = FatigueModel(HotSpotSet.load())
    model.flight(model.new_state(), next(iter(loads.landings[0].gears.values())).axle_load)
