"""``gearlife`` command line: ``serve``, ``worker``, ``migrate``, ``admin``, ``demo``, ``synth``, ``observe``."""

from __future__ import annotations

import os
from datetime import datetime, timedelta
from enum import Enum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from app.auth.service import SCOPES, api_key_query, create_api_key, revoke_api_key, rotate_api_key
from app.auth.service import create_operator as create_operator_row
from app.auth.tables import ApiKey
from app.cli.lookup import find_api_key, find_operator
from app.cli.observe import observe
from app.cli.synth import synth
from app.config import get_settings
from app.db import get_sessionmaker, grant_app_role, upgrade_database, utcnow
from app.private_files import PRIVATE_UMASK
from app.problems import Problem

if TYPE_CHECKING:
    from sqlalchemy.orm import Session

#: the band worker's niceness: the Monte Carlo bands yield the cores to the primary path
BAND_WORKER_NICENESS = 10


class WorkerQueue(str, Enum):
    """Which queues a ``gearlife worker`` consumes."""

    primary = "primary"
    bands = "bands"
    all = "all"


cli = typer.Typer(no_args_is_help=True, add_completion=False, help="Landing-gear fatigue monitoring service.")
admin = typer.Typer(no_args_is_help=True, help="Operators and API keys (direct database access).")
cli.add_typer(admin, name="admin")


def _logging() -> None:
    from app.observability.logs import configure_logging

    configure_logging(get_settings().log_format)


@cli.command()
def serve(
    host: Annotated[str | None, typer.Option(help="API bind address [default: GEARLIFE_HOST].")] = None,
    port: Annotated[int | None, typer.Option(help="API port [default: GEARLIFE_PORT].")] = None,
    demo: Annotated[bool, typer.Option(help="Load the demo fleet once ready; stop everything if that fails.")] = False,
) -> None:
    """Migrate, then run the API, a Celery worker and (unless GEARLIFE_REDIS_URL is set) an embedded Redis,
    restarting any of them that dies."""
    from app.cli.serve import serve as run

    _logging()
    os.umask(PRIVATE_UMASK)  # data directory, database, Redis files: this user only (children inherit it)
    settings = get_settings()
    raise typer.Exit(run(settings, host or settings.host, port or settings.port, demo))


@cli.command()
def worker(
    concurrency: Annotated[
        int | None, typer.Option(help="Worker processes [default: GEARLIFE_WORKER_CONCURRENCY].")
    ] = None,
    pool: Annotated[str, typer.Option(help="Celery pool: prefork or solo.")] = "prefork",
    loglevel: Annotated[str, typer.Option(help="Celery log level.")] = "INFO",
    queue: Annotated[
        WorkerQueue,
        typer.Option(
            help="primary: processing and recomputes; bands: the Monte Carlo bands, one process at nice 10 "
            "(low priority: the primary path never waits for it); all: both."
        ),
    ] = WorkerQueue.primary,
) -> None:
    """Run a Celery worker on the gearlife queues (re-dispatches stale queued jobs at start and periodically).

    The worker loads its tasks (``worker.tasks``) by name when it starts: ``app`` never imports ``worker``.
    """
    from app.processing.queue import celery_app
    from app.processing.task_names import BAND_QUEUE, PRIMARY_QUEUE

    os.umask(PRIVATE_UMASK)
    concurrency = concurrency or get_settings().worker_concurrency
    if queue is WorkerQueue.bands:
        os.nice(BAND_WORKER_NICENESS)
        concurrency = 1
    queues = {WorkerQueue.primary: [PRIMARY_QUEUE], WorkerQueue.bands: [BAND_QUEUE]}.get(
        queue, [PRIMARY_QUEUE, BAND_QUEUE]
    )
    celery_app.worker_main(
        [
            "worker",
            f"--loglevel={loglevel}",
            f"--pool={pool}",
            f"--concurrency={concurrency}",
            f"--queues={','.join(queues)}",
            "--without-mingle",
            "--without-gossip",
        ]
    )


@cli.command()
def migrate(
    grant_to: Annotated[
        str | None,
        typer.Option(help="PostgreSQL role the service connects as: granted read/write on every table (not DDL)."),
    ] = None,
) -> None:
    """Bring the database schema to the latest revision (alembic upgrade head); run it as the schema owner."""
    os.umask(PRIVATE_UMASK)
    url = get_settings().resolved_database_url
    upgrade_database(url)
    if grant_to:
        grant_app_role(url, grant_to)
    typer.echo("database is at head" + (f"; {grant_to} may read and write it" if grant_to else ""))


@admin.command("create-operator")
def create_operator(name: Annotated[str, typer.Argument(help="Operator (tenant) name, unique.")]) -> None:
    """Create an operator; prints its id."""
    with get_sessionmaker()() as session:
        try:
            operator = create_operator_row(session, name)
        except Problem as problem:
            typer.echo(problem.detail, err=True)
            raise typer.Exit(1) from None
        typer.echo(operator.id)


ExpiresInDays = Annotated[
    float | None, typer.Option(min=0.0, help="The key stops working this many days from now [default: never].")
]


def _expiry(days: float | None) -> datetime | None:
    return utcnow() + timedelta(days=days) if days is not None else None


@admin.command("create-key")
def create_key(
    operator: Annotated[str, typer.Argument(help="Operator name or id.")],
    scope: Annotated[list[str], typer.Option("--scope", "-s", help=f"Repeatable; one of {', '.join(SCOPES)}.")],
    label: Annotated[str, typer.Option(help="Free text to recognise the key by.")] = "",
    expires_in_days: ExpiresInDays = None,
) -> None:
    """Create an API key for an operator; prints the key (shown only this once)."""
    unknown = sorted(set(scope) - set(SCOPES))
    if unknown:
        raise typer.BadParameter(f"unknown scope(s) {unknown}; choose from {list(SCOPES)}", param_hint="--scope")
    with get_sessionmaker()() as session:
        found = find_operator(session, operator)
        if found is None:
            typer.echo(f"no operator {operator!r}", err=True)
            raise typer.Exit(1)
        typer.echo(create_api_key(session, found.id, scope, label, _expiry(expires_in_days))[1])


def _when(value: datetime | None) -> str:
    return value.isoformat(timespec="seconds") if value else "-"


@admin.command("list-keys")
def list_keys(operator: Annotated[str, typer.Argument(help="Operator name or id.")]) -> None:
    """The operator's API keys: id, prefix, scopes, status, created, expires, last used, label."""
    with get_sessionmaker()() as session:
        found = find_operator(session, operator)
        if found is None:
            typer.echo(f"no operator {operator!r}", err=True)
            raise typer.Exit(1)
        typer.echo("id\tprefix\tscopes\tstatus\tcreated\texpires\tlast_used\tlabel")
        for key in session.scalars(api_key_query(found.id)):
            row = (key.id, key.key_prefix, ",".join(key.scopes), key.status, _when(key.created_at))
            typer.echo("\t".join(map(str, (*row, _when(key.expires_at), _when(key.last_used_at), key.label))))


def _key(session: Session, key: str) -> ApiKey:
    found = find_api_key(session, key)
    if found is None:
        typer.echo(f"no API key {key!r}", err=True)
        raise typer.Exit(1)
    return found


KeyArgument = Annotated[str, typer.Argument(help="Key id, prefix or the whole key.")]


@admin.command("revoke-key")
def revoke_key(key: KeyArgument) -> None:
    """Revoke an API key at once."""
    with get_sessionmaker()() as session:
        found = _key(session, key)
        revoked = revoke_api_key(session, found.operator_id, found.id)
        typer.echo(f"API key {revoked.id} ({revoked.key_prefix}) revoked at {_when(revoked.revoked_at)}")


@admin.command("rotate-key")
def rotate_key(
    key: KeyArgument,
    grace_minutes: Annotated[float, typer.Option(min=0.0, help="How long the old key keeps working.")] = 0.0,
    expires_in_days: ExpiresInDays = None,
) -> None:
    """Replace an API key by a new one with the same scopes and label; prints the new key (shown only once)."""
    with get_sessionmaker()() as session:
        found = _key(session, key)
        try:
            _, plaintext = rotate_api_key(
                session, found.operator_id, found.id, timedelta(minutes=grace_minutes), _expiry(expires_in_days)
            )
        except Problem as problem:
            typer.echo(problem.detail, err=True)
            raise typer.Exit(1) from None
        typer.echo(plaintext)


@cli.command()
def demo(
    url: Annotated[str | None, typer.Option(help="API base URL [default: http://GEARLIFE_HOST:GEARLIFE_PORT].")] = None,
) -> None:
    """Load a demo fleet through the running API (idempotent: a second run adds nothing)."""
    from app.cli.demo import run_demo

    _logging()
    os.umask(PRIVATE_UMASK)
    settings = get_settings()
    run_demo(settings, url or f"http://{settings.host}:{settings.port}")


cli.command()(synth)
cli.command()(observe)


@cli.command()
def upload(
    directory: Annotated[Path, typer.Argument(exists=True, file_okay=False, help="Folder of QAR files.")],
    aircraft: Annotated[str, typer.Option(help="Registration of the aircraft that recorded them, e.g. D-AGLA.")],
    api_key: Annotated[str, typer.Option(envvar="GEARLIFE_API_KEY", help="API key with read and upload scopes.")],
    url: Annotated[
        str | None,
        typer.Option(envvar="GEARLIFE_API_URL", help="API base URL (default http://GEARLIFE_HOST:GEARLIFE_PORT)."),
    ] = None,
    retries: Annotated[int, typer.Option(min=0, help="Retries per request on no answer, 429 or 5xx.")] = 5,
    backoff: Annotated[float, typer.Option(min=0, help="First retry delay, s (doubles each retry).")] = 0.5,
    timeout: Annotated[float, typer.Option(min=1, help="Per-request timeout, s.")] = 300.0,
) -> None:
    """Upload a folder of QAR files for one aircraft (resumable: files accepted before are skipped by SHA-256);
    lists accepted, duplicate and rejected files; exit code 1 if any was rejected or failed."""
    from app.cli.upload import run

    settings = get_settings()
    raise typer.Exit(
        run(directory, aircraft, url or f"http://{settings.host}:{settings.port}", api_key, retries, backoff, timeout)
    )


if __name__ == "__main__":
    cli()
