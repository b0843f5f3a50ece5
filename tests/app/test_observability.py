"""Operations: /metrics (requests, latency, backlog, tasks; several processes added up), request ids, JSON logs."""

from __future__ import annotations

import json
import logging
import os
import subprocess
import sys
import threading

from celery import Celery
from prometheus_client import REGISTRY
from prometheus_client.parser import text_string_to_metric_families

from app.observability import context
from app.observability.logs import JsonFormatter
from tests.e2e.helpers import qar_file, upload


def scrape(client) -> dict[tuple[str, tuple], float]:
    response = client.get("/metrics")
    assert response.status_code == 200 and response.headers["content-type"].startswith("text/plain")
    return {
        (s.name, tuple(sorted(s.labels.items()))): s.value
        for family in text_string_to_metric_families(response.text)
        for s in family.samples
    }


def sample(values, name, **labels) -> float:
    return values.get((name, tuple(sorted(labels.items()))), 0.0)


def test_requests_are_counted_by_route_template_and_status(client, tenant):
    before = scrape(client)
    for _ in range(3):
        assert client.get("/v1/aircraft", headers=tenant.headers).status_code == 200
    assert client.get("/v1/aircraft").status_code == 401
    assert client.get("/v1/aircraft/987654", headers=tenant.headers).status_code == 404
    after = scrape(client)

    def delta(name, **labels):
        return sample(after, name, **labels) - sample(before, name, **labels)

    total = "gearlife_http_requests_total"
    assert delta(total, method="GET", route="/v1/aircraft", status="200") == 3
    assert delta(total, method="GET", route="/v1/aircraft/{aircraft_id}", status="404") == 1
    assert sum(v for (n, labels), v in after.items() if n == total and ("status", "401") in labels) >= 1
    count = "gearlife_http_request_duration_seconds_count"
    assert delta(count, method="GET", route="/v1/aircraft") == 3


def test_request_id_is_echoed_or_made(client):
    assert client.get("/health/live", headers={"X-Request-ID": "abc-123"}).headers["X-Request-ID"] == "abc-123"
    made = client.get("/health/live", headers={"X-Request-ID": "no spaces please"}).headers["X-Request-ID"]
    assert len(made) == 32 and made != client.get("/health/live").headers["X-Request-ID"]


def test_backlog_queue_depth_and_processing_lag(client, tenant, tmp_path, settings):
    from app.processing.queue import celery_app, use_broker

    previous = celery_app.conf.broker_url
    use_broker(settings.broker_url)  # publish where the collector looks (the app's Celery URL is fixed at import)
    try:
        check_backlog(client, tenant, tmp_path)
    finally:
        use_broker(previous)


def check_backlog(client, tenant, tmp_path) -> None:
    idle = scrape(client)
    assert sample(idle, "gearlife_processing_lag_seconds") == 0.0
    body = {"registration": "D-AGLA", "msn": "5012", "aircraft_type": "A320-214"}
    aircraft_id = client.post("/v1/aircraft", json=body, headers=tenant.headers).json()["id"]
    assert upload(client, tenant, aircraft_id, qar_file(tmp_path, seconds=5)).status_code == 202  # no worker runs
    busy = scrape(client)
    assert sample(busy, "gearlife_processing_jobs", kind="process_flight", status="queued") == 1
    assert sample(busy, "gearlife_processing_jobs", kind="uncertainty_band", status="queued") == 0  # bands off
    assert sample(busy, "gearlife_processing_lag_seconds") > 0
    assert sample(busy, "gearlife_broker_queue_length", queue="gearlife") >= 1  # the published task message waits
    assert sample(busy, "gearlife_broker_queue_length", queue="gearlife-bands") == 0


def test_task_durations_and_outcomes_from_celery_signals():
    app = Celery("metrics-test", broker="memory://")
    app.conf.task_always_eager = True
    seen: list[str | None] = []

    @app.task(name="test.ok")
    def ok() -> None:
        seen.append(context.task_id.get())

    @app.task(name="test.boom")
    def boom() -> None:
        raise ValueError("no")

    def value(name: str, **labels: str) -> float:
        return REGISTRY.get_sample_value(name, labels) or 0.0

    before = value("gearlife_tasks_total", task="test.boom", state="failure")
    ok.apply(task_id="task-1")
    boom.apply()
    assert seen == ["task-1"] and context.task_id.get() is None  # the id is set only while the task runs
    assert value("gearlife_tasks_total", task="test.ok", state="success") >= 1
    assert value("gearlife_tasks_total", task="test.boom", state="failure") == before + 1
    assert value("gearlife_task_duration_seconds_count", task="test.ok") >= 1


RECORD_IN_CHILD = """
import sys
from app.observability.metrics import HTTP_REQUESTS
HTTP_REQUESTS.labels("GET", "/probe", "200").inc(int(sys.argv[1]))
"""


def test_several_processes_add_up_in_multiprocess_mode(tmp_path, settings):
    (tmp_path / "metrics").mkdir()
    env = {**os.environ, "PROMETHEUS_MULTIPROC_DIR": str(tmp_path / "metrics")}
    for n in (2, 5):
        subprocess.run([sys.executable, "-c", RECORD_IN_CHILD, str(n)], env=env, check=True, timeout=60)
    read = "from app.observability.metrics import metrics_response; print(metrics_response()[0].decode())"
    out = subprocess.run([sys.executable, "-c", read], env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    values = {
        (s.name, tuple(sorted(s.labels.items()))): s.value
        for family in text_string_to_metric_families(out.stdout)
        for s in family.samples
    }
    assert sample(values, "gearlife_http_requests_total", method="GET", route="/probe", status="200") == 7


def test_json_log_lines_carry_request_and_task_ids():
    formatter = JsonFormatter()
    token = context.request_id.set("req-1")
    try:
        record = logging.makeLogRecord({"name": "gearlife.x", "levelname": "INFO", "msg": "hello %s", "args": ("you",)})
        record.duration_ms = 1.5
        record.thing = threading.Lock()  # no JSON form: written as its repr
        line = json.loads(formatter.format(record))
    finally:
        context.request_id.reset(token)
    assert line["message"] == "hello you" and line["request_id"] == "req-1" and line["duration_ms"] == 1.5
    assert line["level"] == "INFO" and line["logger"] == "gearlife.x" and "task_id" not in line
    assert line["thing"].startswith("<unlocked _thread.lock object")
    try:
        raise RuntimeError("boom")
    except RuntimeError:
        record = logging.LogRecord("w", logging.ERROR, __file__, 1, "failed", (), sys.exc_info())
    assert "RuntimeError: boom" in json.loads(formatter.format(record))["exception"]
