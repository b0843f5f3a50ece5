"""``gearlife serve``: migrates, runs embedded Redis, worker and API that process an upload; SIGINT stops them all."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import httpx

from app.config import Settings
from tests.e2e.helpers import demo_flight_records, qar_file, upload, wait_for_flight

ROOT = Path(__file__).resolve().parents[2]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def descendants(pid: int) -> set[int]:
    """Every live process below ``pid`` (from /proc)."""
    children: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        children.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    found, todo = set(), [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            found.add(child)
            todo.append(child)
    return found


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def wait_ready(url: str, process: subprocess.Popen[bytes], timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert process.poll() is None, f"serve exited early with {process.returncode}"
        try:
            if httpx.get(url, timeout=1).status_code == 200:
                return
        except httpx.HTTPError:
            pass
        time.sleep(0.2)
    raise AssertionError(f"{url} not ready within {timeout} s")


def process_one_upload(base_url: str, tenant, tmp_path: Path) -> dict[str, Any]:
    """Register an aircraft, upload a QAR file and wait until the served worker has processed (or failed) it."""
    with httpx.Client(base_url=base_url, headers=tenant.headers, timeout=10) as api:
        aircraft = api.post("/v1/aircraft", json={"registration": "D-AGLA", "msn": "1", "aircraft_type": "A320"})
        accepted = upload(api, tenant, aircraft.raise_for_status().json()["id"], qar_file(tmp_path))
        return wait_for_flight(api, tenant, accepted.raise_for_status().json()["flight_id"])


def worker_pid(serve_pid: int) -> int | None:
    """The supervised Celery worker's main process (a direct child of serve)."""
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            cmdline = (stat.parent / "cmdline").read_bytes()
        except OSError:
            continue
        if int(fields[1]) == serve_pid and b"app.cli.main\0worker" in cmdline and fields[0] != "Z":
            return int(stat.parent.name)
    return None


def start_serve(args: list[str], port: int, **popen: Any) -> subprocess.Popen[bytes]:
    return subprocess.Popen(
        args,
        cwd=ROOT,
        env={**os.environ, "GEARLIFE_PORT": str(port)},
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        **popen,
    )


def assert_worker_ran(flight: dict[str, Any]) -> None:
    """The served worker ran the flight's job: a two-parameter record is refused by the observer with its reason."""
    assert flight["status"] == "failed" and flight["error"].startswith("required channel(s) not recorded")


def test_serve_supervises_its_children_and_stops_cleanly(settings: Settings, tenant, monkeypatch, tmp_path) -> None:
    import redis

    monkeypatch.delenv("GEARLIFE_REDIS_URL")  # serve starts its own embedded Redis
    embedded = Settings()
    assert embedded.uses_embedded_redis
    port = free_port()
    serve = start_serve([sys.executable, "-m", "app.cli.main", "serve", "--port", str(port)], port)
    base = f"http://127.0.0.1:{port}"
    try:
        wait_ready(f"{base}/health/ready", serve)
        tree = descendants(serve.pid)
        commands = {Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ") for pid in tree}
        assert any(b"redis-server" in c for c in commands)
        assert any(b"uvicorn" in c for c in commands)

        # kill -9 the worker: it is restarted, the API answers all along, the new worker processes an upload
        crashed = worker_pid(serve.pid)
        assert crashed is not None
        os.kill(crashed, signal.SIGKILL)
        deadline = time.monotonic() + 30
        while worker_pid(serve.pid) in (None, crashed):
            assert httpx.get(f"{base}/health/live", timeout=2).status_code == 200
            assert time.monotonic() < deadline, "the worker was not restarted"
            time.sleep(0.1)
        assert serve.poll() is None
        assert_worker_ran(process_one_upload(base, tenant, tmp_path))
        tree |= descendants(serve.pid)

        # the embedded Redis is private: 0700 directory, 0600 files, a password required
        redis_dir = embedded.embedded_redis_dir
        assert (redis_dir.stat().st_mode & 0o777) == 0o700
        assert (embedded.embedded_redis_password_file.stat().st_mode & 0o777) == 0o600
        assert all(p.stat().st_mode & 0o077 == 0 for p in embedded.data_dir.rglob("*") if not p.is_socket())
        anonymous = redis.Redis(unix_socket_path=str(embedded.embedded_redis_socket))
        try:
            anonymous.ping()
            raise AssertionError("the embedded Redis answered without its password")
        except redis.AuthenticationError:
            pass
        # Ctrl-C, then an impatient burst of them and a SIGTERM: the shutdown must not wedge. (A handler
        # taking a lock, threading.Event.set, once deadlocked a manual run; this burst does not reliably
        # reproduce that race, the lock-free StopRequest is what rules it out.)
        for _ in range(300):
            serve.send_signal(signal.SIGINT)
        serve.send_signal(signal.SIGTERM)
        output = serve.communicate(timeout=60)[0].decode()
    finally:
        if serve.poll() is None:
            serve.kill()
    assert serve.returncode == 0, output
    assert "restarting worker" in output
    assert not [pid for pid in tree if alive(pid)], output
    assert not embedded.embedded_redis_socket.exists()


def test_dev_serve_stops_everything_when_the_demo_load_fails(settings: Settings, monkeypatch) -> None:
    monkeypatch.delenv("GEARLIFE_REDIS_URL")
    monkeypatch.setenv("GEARLIFE_MAX_UPLOAD_BYTES", "1000")  # every demo upload is refused (413)
    demo_flight_records(settings.data_dir)
    port = free_port()
    serve = start_serve([str(ROOT / "dev"), "serve"], port)
    seen: set[int] = set()
    try:
        deadline = time.monotonic() + 120
        while serve.poll() is None and time.monotonic() < deadline:
            seen |= descendants(serve.pid)
            time.sleep(0.2)
        output = serve.communicate(timeout=60)[0].decode()
    finally:
        if serve.poll() is None:
            serve.kill()
    assert serve.returncode == 1, output
    assert "demo load failed" in output
    assert len(seen) >= 3, output  # Redis, worker and API were running
    assert not [pid for pid in seen if alive(pid)], output


def test_backgrounded_dev_serve_stops_on_sigint(settings: Settings, monkeypatch) -> None:
    monkeypatch.delenv("GEARLIFE_REDIS_URL")
    demo_flight_records(settings.data_dir)
    port = free_port()
    # a shell's `./dev serve &` (no job control) starts it with SIGINT ignored
    serve = start_serve(
        [str(ROOT / "dev"), "serve"], port, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN)
    )
    try:
        assert serve.stdout is not None
        lines = []
        for raw in serve.stdout:
            lines.append(raw.decode())
            if "gearlife is running" in lines[-1]:
                break
        assert any("demo API key" in line for line in [*lines, serve.stdout.readline().decode()]), "".join(lines)
        tree = descendants(serve.pid)
        serve.send_signal(signal.SIGINT)
        output = "".join(lines) + serve.communicate(timeout=60)[0].decode()
    finally:
        if serve.poll() is None:
            serve.kill()
    assert serve.returncode == 0, output
    assert not [pid for pid in tree if alive(pid)], output
    assert (settings.data_dir / "demo-api-key").stat().st_mode & 0o777 == 0o600


def test_a_child_that_keeps_dying_is_restarted_after_1_s_doubling_to_30_s_reset_after_a_minute(monkeypatch) -> None:
    """The README's restart schedule, on :class:`app.cli.serve.Supervised` with a scripted child and clock."""
    from app.cli import serve

    class Child:
        def __init__(self) -> None:
            self.returncode: int | None = None

        def poll(self) -> int | None:
            return self.returncode

    children: list[Child] = []

    def start() -> Child:
        children.append(Child())
        return children[-1]

    now = [1000.0]
    monkeypatch.setattr(serve.time, "monotonic", lambda: now[0])
    monkeypatch.setattr(serve, "kill_group", lambda process: None)
    supervised = serve.Supervised("worker", start)
    supervised.start()

    def crash_and_restart() -> float:
        """Let the child die at once; the delay until it is started again, s."""
        children[-1].returncode = 1
        supervised.check(now[0])
        died_at, started = now[0], len(children)
        while len(children) == started:
            now[0] += 0.25
            supervised.check(now[0])
        return now[0] - died_at

    assert [crash_and_restart() for _ in range(7)] == [1.0, 2.0, 4.0, 8.0, 16.0, 30.0, 30.0]
    now[0] += serve.STABLE_AFTER_S  # a minute of running resets the backoff
    supervised.check(now[0])
    assert crash_and_restart() == 1.0
