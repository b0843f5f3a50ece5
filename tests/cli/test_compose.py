"""docker-compose.yml: a structure that matches the code (always), and valid Compose (when a compose CLI exists)."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from app.cli.main import cli
from app.config import Settings

ROOT = Path(__file__).resolve().parents[2]
COMPOSE_FILE = ROOT / "docker-compose.yml"


@pytest.fixture(scope="module")
def compose() -> dict:
    return yaml.safe_load(COMPOSE_FILE.read_text())


def test_services_and_their_order_of_start(compose: dict) -> None:
    services = compose["services"]
    assert set(services) == {"postgres", "redis", "migrate", "api", "worker", "flower"}
    for name in ("api", "worker"):
        assert services[name]["depends_on"]["migrate"]["condition"] == "service_completed_successfully"
        assert services[name]["depends_on"]["redis"]["condition"] == "service_healthy"
    assert services["migrate"]["depends_on"]["postgres"]["condition"] == "service_healthy"
    assert services["migrate"]["command"][:2] == ["gearlife", "migrate"]
    assert "--appendonly yes" in " ".join(services["redis"]["command"])


def test_environment_names_are_settings_fields(compose: dict) -> None:
    fields = {f"GEARLIFE_{name.upper()}" for name in Settings.model_fields}
    for name in ("api", "worker", "migrate", "flower"):
        env = compose["services"][name]["environment"]
        gearlife_vars = {k for k in env if k.startswith("GEARLIFE_")}
        assert gearlife_vars and gearlife_vars <= fields, gearlife_vars - fields
        assert env["GEARLIFE_DATABASE_URL"].startswith("postgresql+psycopg://")  # the driver we install
        assert env["GEARLIFE_REDIS_URL"] == "redis://:${REDIS_PASSWORD:?set REDIS_PASSWORD}@redis:6379/0"


def test_secrets_are_required_and_roles_separated(compose: dict) -> None:
    text = COMPOSE_FILE.read_text()
    for secret in ("POSTGRES_PASSWORD", "GEARLIFE_APP_DB_PASSWORD", "REDIS_PASSWORD"):
        assert f"${{{secret}:-" not in text and f"${{{secret}:?" in text, secret  # no silent default
    services = compose["services"]
    for name in ("api", "worker"):
        assert "//gearlife_app:" in services[name]["environment"]["GEARLIFE_DATABASE_URL"]  # owns nothing
    assert "//gearlife:" in services["migrate"]["environment"]["GEARLIFE_DATABASE_URL"]  # the owner migrates
    assert services["migrate"]["command"][-2:] == ["--grant-to", "gearlife_app"]
    assert "./deploy/postgres-init:/docker-entrypoint-initdb.d:ro" in services["postgres"]["volumes"]
    assert "CREATE ROLE gearlife_app" in (ROOT / "deploy/postgres-init/10-app-role.sh").read_text()
    assert "--requirepass" in " ".join(services["redis"]["command"])
    assert services["flower"]["profiles"] == ["monitoring"]
    assert "--basic-auth" in " ".join(services["flower"]["command"])
    published = [port for service in services.values() for port in service.get("ports", [])]
    assert published and all(port.startswith("127.0.0.1:") for port in published)  # TLS proxy in front


def test_commands_exist_in_the_cli(compose: dict) -> None:
    for name in ("worker", "migrate"):
        command = compose["services"][name]["command"]
        assert command[:2] == ["gearlife", name]
        help_text = CliRunner().invoke(cli, [name, "--help"], env={"COLUMNS": "200"}).output
        for option in (w for w in command[2:] if w.startswith("--")):
            assert option in help_text


def compose_cli() -> list[str] | None:
    docker = shutil.which("docker")
    if docker and subprocess.run([docker, "compose", "version"], capture_output=True).returncode == 0:
        return [docker, "compose"]
    legacy = shutil.which("docker-compose")
    return [legacy] if legacy else None


@pytest.mark.skipif(compose_cli() is None, reason="no docker compose plugin or docker-compose on this machine")
def test_compose_cli_accepts_the_file() -> None:
    done = subprocess.run(
        [*compose_cli(), "-f", str(COMPOSE_FILE), "config", "-q"],
        capture_output=True,
        text=True,
        timeout=60,
        env={**os.environ, "POSTGRES_PASSWORD": "test", "GEARLIFE_APP_DB_PASSWORD": "test", "REDIS_PASSWORD": "test"},
    )
    assert done.returncode == 0, done.stderr


@pytest.mark.skipif(
    not os.environ.get("GEARLIFE_TEST_DATABASE", "").startswith("postgresql"), reason="application roles are PostgreSQL"
)
def test_the_app_role_reads_and_writes_but_cannot_change_the_schema(settings, tenant) -> None:
    """What compose does: the owner migrates and grants (``gearlife migrate --grant-to``), the service runs
    as a role that owns nothing."""
    import secrets

    import sqlalchemy
    from sqlalchemy import make_url, text

    from app.db import make_engine

    owner = make_engine(settings.database_url)
    role = f"gearlife_app_{secrets.token_hex(3)}"
    with owner.begin() as conn:
        conn.execute(text(f"CREATE ROLE {role} LOGIN"))
    try:
        done = CliRunner().invoke(cli, ["migrate", "--grant-to", role])
        assert done.exit_code == 0, done.output
        app_engine = make_engine(make_url(settings.database_url).set(username=role).render_as_string(False))
        with app_engine.begin() as conn:
            assert conn.execute(text("SELECT count(*) FROM api_keys")).scalar() == 1
            conn.execute(text("INSERT INTO operators (name, created_at) VALUES ('via app role', now())"))
            conn.execute(text("UPDATE api_keys SET last_used_at = now()"))
        for ddl in ("DROP TABLE flights", "ALTER TABLE api_keys ADD COLUMN x int", "CREATE TABLE mine (x int)"):
            with pytest.raises(sqlalchemy.exc.ProgrammingError), app_engine.begin() as conn:
                conn.execute(text(ddl))
        app_engine.dispose()
    finally:
        with owner.begin() as conn:
            conn.execute(text(f"DROP OWNED BY {role}"))
            conn.execute(text(f"DROP ROLE {role}"))
        owner.dispose()
