"""``gearlife upload``: a folder of QAR files through a real API server, retried, resumed and reported."""

from __future__ import annotations

import shutil

import httpx
import pytest
from typer.testing import CliRunner

from app.cli.main import cli
from app.cli.upload import JOURNAL, upload_directory
from tests.e2e.helpers import qar_file, upload
from tests.live_server import free_port, live_server


@pytest.fixture
def live_api(settings):
    with live_server() as url:
        yield url


@pytest.fixture
def aircraft(client, tenant) -> str:
    body = {"registration": "D-AGLA", "msn": "5012", "aircraft_type": "A320-214"}
    client.post("/v1/aircraft", json=body, headers=tenant.headers).raise_for_status()
    return "D-AGLA"


def flights_total(client, tenant) -> int:
    return client.get("/v1/flights", headers=tenant.headers).raise_for_status().json()["total"]


def test_upload_reports_each_file_exits_non_zero_on_rejection_and_resumes(
    live_api, client, tenant, aircraft, tmp_path
) -> None:
    folder = tmp_path / "qar"
    folder.mkdir()
    first, second = qar_file(folder, seconds=10, seed=1), qar_file(folder, seconds=10, seed=2)
    shutil.copy(first, folder / "flight-1-again.h5")  # same content under another name: skipped by its hash
    (folder / "broken.csv").write_text("this is not a QAR file\n")
    (folder / "notes.txt").write_text("not a recorder file: never sent\n")
    (folder / "D-AGLA-00000.truth.h5").write_bytes(b"\x89HDF\r\n")  # gearlife synth's truth: never sent
    aircraft_id = client.get("/v1/aircraft", headers=tenant.headers).json()["items"][0]["id"]
    assert upload(client, tenant, aircraft_id, second).status_code == 202  # the API has it already
    runner = CliRunner()
    args = ["upload", str(folder), "--aircraft", "d-agla", "--api-key", tenant.key, "--url", live_api]

    result = runner.invoke(cli, args)
    assert result.exit_code == 1, result.output
    lines = {line.split()[1]: line for line in result.output.splitlines() if len(line.split()) >= 2}
    assert lines["flight-1-again.h5"].startswith("accepted")  # sorted first
    assert lines[first.name].startswith("skipped")
    assert lines[second.name].startswith("duplicate")
    assert lines["broken.csv"].startswith("rejected") and "(4" in lines["broken.csv"]  # status and the API's reason
    assert "notes.txt" not in result.output and "truth" not in result.output
    assert "1 accepted, 1 duplicate, 1 skipped, 1 rejected, 0 failed of 4 files" in result.output
    assert flights_total(client, tenant) == 2

    (folder / "broken.csv").unlink()
    again = runner.invoke(cli, args)
    assert again.exit_code == 0, again.output
    assert "0 accepted, 0 duplicate, 3 skipped, 0 rejected, 0 failed of 3 files" in again.output
    assert flights_total(client, tenant) == 2


def test_unknown_aircraft_or_unreachable_api_stops_before_any_file(live_api, tenant, tmp_path) -> None:
    qar_file(tmp_path, seconds=5)
    runner = CliRunner()
    base = ["upload", str(tmp_path), "--api-key", tenant.key, "--retries", "0"]
    result = runner.invoke(cli, [*base, "--aircraft", "D-NONE", "--url", live_api])
    assert result.exit_code == 2 and "no aircraft D-NONE" in result.output
    dead = f"http://127.0.0.1:{free_port()}"  # nobody listens there
    result = runner.invoke(cli, [*base, "--aircraft", "D-AGLA", "--url", dead])
    assert result.exit_code == 2 and "not reachable" in result.output
    assert not (tmp_path / JOURNAL).exists()


class Flaky(httpx.BaseTransport):
    """Fails the first uploads as scripted ("connect" or a status code), then passes requests on."""

    def __init__(self, inner: httpx.BaseTransport, script: list[object]) -> None:
        self.inner, self.script = inner, list(script)

    def handle_request(self, request: httpx.Request) -> httpx.Response:
        if request.method == "POST" and self.script:
            step = self.script.pop(0)
            if step == "connect":
                raise httpx.ConnectError("connection refused", request=request)
            request.read()
            return httpx.Response(int(step), headers={"Retry-After": "3"}, json={"title": "busy"})
        return self.inner.handle_request(request)


def flaky_client(client, tenant, script) -> httpx.Client:
    return httpx.Client(base_url=client.base_url, headers=tenant.headers, transport=Flaky(client._transport, script))


def test_transient_failures_are_retried_with_backoff_and_interruption_resumes(client, tenant, aircraft, tmp_path):
    for seed in range(3):
        qar_file(tmp_path, seconds=5, seed=seed)
    delays: list[float] = []
    flaky = flaky_client(client, tenant, ["connect", 503, "connect"])
    run = upload_directory(flaky, tmp_path, aircraft, retries=3, backoff=0.5, sleep=delays.append)
    first = next(run)  # then the run is interrupted
    run.close()
    assert first.outcome == "accepted" and first.flight_id is not None
    assert delays == [0.5, 3.0, 2.0]  # doubling from 0.5 s; the 503's Retry-After (3 s) is honoured
    assert flights_total(client, tenant) == 1

    results = list(upload_directory(flaky_client(client, tenant, []), tmp_path, aircraft, sleep=delays.append))
    assert [r.outcome for r in results] == ["skipped", "accepted", "accepted"]
    assert results[0].flight_id == first.flight_id
    assert flights_total(client, tenant) == 3

    qar_file(tmp_path, seconds=5, seed=9)
    down = flaky_client(client, tenant, ["connect"] * 3)
    (last,) = [
        r for r in upload_directory(down, tmp_path, aircraft, retries=2, sleep=delays.append) if r.outcome != "skipped"
    ]
    assert last.outcome == "failed" and "no answer after 2 retries" in last.reason
    overloaded = flaky_client(client, tenant, [503] * 3)
    (last,) = [
        r
        for r in upload_directory(overloaded, tmp_path, aircraft, retries=2, sleep=delays.append)
        if r.outcome != "skipped"
    ]
    assert last.outcome == "failed" and last.reason.startswith("503")
