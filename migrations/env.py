"""Alembic environment: the URL comes from the Alembic config (set by ``app.db.alembic_config``) or Settings."""

from __future__ import annotations

from typing import Any

from alembic import context
from sqlalchemy import Connection, event

from app.config import get_settings
from app.db import UTCDateTime, make_engine
from app.tables import metadata

config = context.config


def render_item(type_: str, obj: Any, autogen_context: Any) -> str | bool:
    """Render the project's column types with plain SQLAlchemy types so revisions do not import ``app``."""
    if type_ == "type" and isinstance(obj, UTCDateTime):
        return "sa.DateTime(timezone=True)"
    return False


def database_url() -> str:
    return config.get_main_option("sqlalchemy.url") or get_settings().resolved_database_url


def run_migrations_offline() -> None:
    context.configure(
        url=database_url(), target_metadata=metadata, literal_binds=True, render_as_batch=True, render_item=render_item
    )
    with context.begin_transaction():
        context.run_migrations()


def run_migrations_online() -> None:
    engine = make_engine(database_url())
    sqlite = engine.dialect.name == "sqlite"
    try:
        with engine.connect() as connection:
            if sqlite:  # a batch rebuild drops the old table: with foreign keys on, that nulls or deletes referrers
                connection.exec_driver_sql("PRAGMA foreign_keys=OFF")
                connection.commit()  # end SQLAlchemy's autobegun transaction so Alembic's own one commits
                transactional_sqlite(connection)
            context.configure(
                connection=connection,
                target_metadata=metadata,
                render_as_batch=True,
                render_item=render_item,
                transactional_ddl=True,  # SQLite too (transactional_sqlite): every migration in one transaction
            )
            with context.begin_transaction():
                context.run_migrations()
                if sqlite:
                    check_foreign_keys(connection)
    finally:
        engine.dispose()


def transactional_sqlite(connection: Connection) -> None:
    """Make the migrations' transaction a real one on SQLite, DDL included: the driver (pysqlite) begins a
    transaction only before an INSERT, UPDATE or DELETE and runs DDL before that outside any, and Alembic commits
    each SQLite migration on its own; so :func:`check_foreign_keys` raised after everything was committed. Here the
    driver begins nothing and SQLAlchemy's begin sends ``BEGIN`` (the engine is this run's own)."""
    connection.connection.driver_connection.isolation_level = None  # type: ignore[union-attr]
    event.listen(connection, "begin", lambda conn: conn.exec_driver_sql("BEGIN"))


def check_foreign_keys(connection: Connection) -> None:
    """Refuse (roll back) a SQLite migration that left a row referring to a missing one."""
    violations = connection.exec_driver_sql("PRAGMA foreign_key_check").all()
    if violations:
        raise RuntimeError(f"migration left {len(violations)} dangling foreign keys, e.g. {tuple(violations[0])}")


if context.is_offline_mode():
    run_migrations_offline()
else:
    run_migrations_online()
