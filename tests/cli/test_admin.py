"""``gearlife admin``: the operator and key it creates work against the API, with the scopes asked for."""

from __future__ import annotations

from typer.testing import CliRunner

from app.cli.main import cli

runner = CliRunner()


def invoke(*args: str) -> str:
    result = runner.invoke(cli, list(args))
    assert result.exit_code == 0, result.output
    return result.stdout.strip()


def test_created_key_authenticates_with_its_scopes(settings, client) -> None:
    operator_id = invoke("admin", "create-operator", "Acme Air")
    assert operator_id.isdigit()
    reader = invoke("admin", "create-key", "Acme Air", "--scope", "read", "--label", "ops")
    admin = invoke("admin", "create-key", operator_id, "-s", "admin", "-s", "read")
    assert reader.startswith("gl_") and reader != admin

    header = settings.api_key_header
    assert client.get("/v1/aircraft", headers={header: reader}).status_code == 200
    aircraft = {"registration": "D-ACME", "msn": "1", "aircraft_type": "A320"}
    assert client.post("/v1/aircraft", json=aircraft, headers={header: reader}).status_code == 403
    assert client.post("/v1/aircraft", json=aircraft, headers={header: admin}).status_code == 201
    assert client.get("/v1/aircraft", headers={header: "gl_nope_nope"}).status_code == 401


def test_admin_errors_are_reported(settings) -> None:
    invoke("admin", "create-operator", "Acme Air")
    duplicate = runner.invoke(cli, ["admin", "create-operator", "Acme Air"])
    assert duplicate.exit_code == 1 and "already exists" in duplicate.output
    unknown = runner.invoke(cli, ["admin", "create-key", "Nobody", "--scope", "read"])
    assert unknown.exit_code == 1 and "no operator 'Nobody'" in unknown.output
    bad_scope = runner.invoke(cli, ["admin", "create-key", "Acme Air", "--scope", "write"])
    assert bad_scope.exit_code == 2 and "unknown scope" in bad_scope.output


def test_keys_are_listed_revoked_rotated_and_expire(settings, client) -> None:
    header = settings.api_key_header
    invoke("admin", "create-operator", "Acme Air")
    leaked = invoke("admin", "create-key", "Acme Air", "-s", "read", "--label", "leaked")
    short = invoke("admin", "create-key", "Acme Air", "-s", "read", "--expires-in-days", "0")
    assert client.get("/v1/aircraft", headers={header: leaked}).status_code == 200
    assert client.get("/v1/aircraft", headers={header: short}).status_code == 401  # expired at once

    listing = invoke("admin", "list-keys", "Acme Air").splitlines()
    rows = {line.split("\t")[1]: line.split("\t") for line in listing[1:]}
    leaked_prefix = leaked.split("_")[1]
    assert rows[leaked_prefix][3] == "active" and rows[leaked_prefix][6] != "-"  # last used just now
    assert rows[short.split("_")[1]][3] == "expired"

    rotated = invoke("admin", "rotate-key", leaked, "--grace-minutes", "5")
    assert client.get("/v1/aircraft", headers={header: rotated}).status_code == 200
    assert client.get("/v1/aircraft", headers={header: leaked}).status_code == 200  # still in its grace
    assert "revoked" in invoke("admin", "revoke-key", leaked_prefix)
    assert client.get("/v1/aircraft", headers={header: leaked}).status_code == 401
    again = runner.invoke(cli, ["admin", "rotate-key", leaked_prefix])
    assert again.exit_code == 1 and "revoked" in again.output
    assert runner.invoke(cli, ["admin", "revoke-key", "nosuchkey"]).exit_code == 1
