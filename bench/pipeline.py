"""Pipeline benchmark: flights per minute end to end, and the worker's job stage by stage.

1. Throughput: synthetic flights (``models.synth``, generated once into ``bench/results/pipeline-flights``)
   are uploaded over HTTP (the real app in-process) and processed by ``gearlife worker`` with 1 and 2
   worker processes (prefork concurrency) to ``processed``: observer, damage, results. Two warm-up
   flights per run first (numba compiles in each process), then the timed batch. Before it, the same
   flights run in this process (no Celery) with every stage of the worker's job timed: CPU of the job's
   thread and wall per flight (decode, observer, damage per component and inside it the fatigue model,
   loads files, streaming state unpack and pack, life counters; claim, commit and heartbeats), and the
   CPU per flight of every process involved: the uploads (this process), the job's process and the
   PostgreSQL backends serving each (from ``/proc``, when the server runs on this machine), with the
   flights per minute two fully busy cores could make at that CPU.

Endpoint latency with a large fleet stored is ``bench/api.py``'s.

Backends: PostgreSQL 127.0.0.1:5432 (a private database) + Redis 127.0.0.1:6379/14 when reachable,
else SQLite + the embedded Redis (``--backend`` forces one). ``GEARLIFE_BENCH_DATABASE`` (a PostgreSQL URL
the private database is created from) and ``GEARLIFE_BENCH_BROKER`` (a Redis URL, flushed) replace those
defaults, so engineers sharing a server do not share a Redis db. Prints a table and writes
``bench/results/pipeline.json``.

    .venv/bin/python bench/pipeline.py [--flights 16] [--workers 1 2] [--repeats 1] [--backend auto|postgres|sqlite]

``--repeats N`` runs the worker counts in turn N times (1, 2, 1, 2, ...) and prints every run and the median per
worker count: on a shared machine one run of a few seconds can be off by 1.5x.
"""

from __future__ import annotations

import argparse
import json
import os
import secrets
import statistics
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

from sqlalchemy import select, text

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
RESULTS = ROOT / "bench" / "results"
FLIGHTS_DIR = RESULTS / "pipeline-flights"
PG_SERVER = os.environ.get("GEARLIFE_BENCH_DATABASE", "postgresql+psycopg://postgres@127.0.0.1:5432/test")
REDIS_URL = os.environ.get("GEARLIFE_BENCH_BROKER", "redis://127.0.0.1:6379/14")
MAIN_GEAR = ("MLG-L", "MLG-R")


def reachable() -> bool:
    try:
        import redis
        from sqlalchemy import create_engine

        engine = create_engine(PG_SERVER, connect_args={"connect_timeout": 3})
        try:
            engine.connect().close()
        finally:
            engine.dispose()
        redis.Redis.from_url(REDIS_URL, socket_timeout=3).ping()
        return True
    except Exception:  # noqa: BLE001 - not reachable: fall back to the embedded backends
        return False


def clear_caches() -> None:
    """:func:`app.db.clear_caches`, imported late (the environment is set first)."""
    from app.db import clear_caches as clear

    clear()


@contextmanager
def environment(workdir: Path, postgres: bool):
    """A fresh migrated database and a broker; ``GEARLIFE_*`` set for this process and its children."""
    from app.db import make_engine, upgrade_database

    name = f"gearlife_bench_{secrets.token_hex(4)}"
    if postgres:
        admin = make_engine(PG_SERVER)
        with admin.connect().execution_options(isolation_level="AUTOCOMMIT") as conn:
            conn.execute(text(f'CREATE DATABASE "{name}"'))
        url = PG_SERVER.rsplit("/", 1)[0] + f"/{name}"
        import redis

        redis.Redis.from_url(REDIS_URL).flushdb()
        broker, embedded = REDIS_URL, None
    else:
        url = f"sqlite:///{workdir / 'bench.db'}"
        from app.broker import EmbeddedRedis

        embedded = EmbeddedRedis(Path(f"/tmp/gl-bench-{secrets.token_hex(3)}/redis.sock"), persist=False).start()
        broker = embedded.url
    env = {
        "GEARLIFE_DATA_DIR": str(workdir / "var"),
        "GEARLIFE_DATABASE_URL": url,
        "GEARLIFE_REDIS_URL": broker,
        "GEARLIFE_STORAGE_DIR": str(workdir / "var" / "files"),
        "GEARLIFE_LOG_FORMAT": "text",
    }
    os.environ.update(env)
    clear_caches()
    upgrade_database(url)
    from app.processing.queue import use_broker

    use_broker(broker)
    try:
        yield env
    finally:
        clear_caches()
        if embedded is not None:
            embedded.stop()
        if postgres:
            with admin.connect().execution_options(isolation_level="AUTOCOMMIT") as conn:
                conn.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
            admin.dispose()


def api_key() -> tuple[int, str]:
    from app.auth.service import create_api_key, create_operator
    from app.db import get_sessionmaker

    with get_sessionmaker()() as session:
        operator = create_operator(session, f"bench-{secrets.token_hex(3)}")
        return operator.id, create_api_key(session, operator.id, ["read", "upload", "admin"], "bench")[1]


# ---------------------------------------------------------------- throughput


def synth_flights(count: int) -> list[Path]:
    """``count`` synthetic QAR files of one aircraft (generated once, reused by later runs)."""
    from models.synth import generate_dataset

    manifest = FLIGHTS_DIR / "manifest.json"
    if not manifest.exists() or len(json.loads(manifest.read_text())["flights"]) < count:
        print(f"generating {count} synthetic flights into {FLIGHTS_DIR} (once)")
        generate_dataset(FLIGHTS_DIR, count, seed=2026, rate=50.0, noise="white", tails=("D-AGLA",))
    entries = json.loads(manifest.read_text())["flights"][:count]
    return [FLIGHTS_DIR / e["files"]["qar_hdf5"]["name"] for e in entries]


def wait_processed(flight_ids: list[int], timeout: float) -> None:
    from app.db import get_sessionmaker
    from app.flights.tables import Flight

    deadline = time.monotonic() + timeout
    with get_sessionmaker()() as session:
        while True:
            statuses = session.scalars(select(Flight.status).where(Flight.id.in_(flight_ids))).all()
            if all(s in ("processed", "failed") for s in statuses) and len(statuses) == len(flight_ids):
                failed = statuses.count("failed")
                if failed:
                    raise RuntimeError(f"{failed} flights failed")
                return
            if time.monotonic() > deadline:
                raise TimeoutError(f"flights not processed within {timeout} s: {statuses}")
            session.expire_all()
            time.sleep(0.1)


def install_main_gears(client) -> int:  # noqa: ANN001 - a TestClient
    """An aircraft with a component installed at each main-gear position; returns the aircraft id."""
    aircraft = client.post("/v1/aircraft", json={"registration": "D-AGLA", "msn": "1", "aircraft_type": "A320"}).json()[
        "id"
    ]
    for position in MAIN_GEAR:
        component = client.post(
            "/v1/components",
            json={"part_number": "201", "serial_number": position, "life_limit_cycles": 60000},
        ).json()["id"]
        client.post(
            f"/v1/components/{component}/log-card",
            json={
                "event": "install",
                "aircraft_id": aircraft,
                "position": position,
                "performed_at": "2025-12-01T08:00:00+00:00",
                "aircraft_cycles": 0,
            },
        ).raise_for_status()
    return aircraft


def upload(client, aircraft: int, paths: list[Path]) -> list[int]:  # noqa: ANN001 - a TestClient
    """Upload the files in order; returns their flight ids."""
    ids = []
    for path in paths:
        with path.open("rb") as fh:
            response = client.post(
                f"/v1/aircraft/{aircraft}/flights", files={"file": (path.name, fh, "application/x-hdf5")}
            )
        ids.append(response.raise_for_status().json()["flight_id"])
    return ids


def throughput(paths: list[Path], workers: int, postgres: bool) -> dict:
    """Flights per minute with ``workers`` worker processes (after two warm-up flights)."""
    from fastapi.testclient import TestClient

    from app.cli.serve import worker_command
    from app.main import create_app

    with tempfile.TemporaryDirectory() as tmp, environment(Path(tmp), postgres):
        _, key = api_key()
        log = Path(tmp) / "worker.log"
        with log.open("wb") as sink:
            worker = subprocess.Popen(
                worker_command() + ["--concurrency", str(workers)],
                cwd=ROOT,
                env=os.environ.copy(),
                stdout=sink,
                stderr=subprocess.STDOUT,
            )
        try:
            with TestClient(create_app()) as client:
                client.headers["X-API-Key"] = key
                aircraft = install_main_gears(client)
                warm, timed = paths[:2], paths[2:]
                wait_processed(upload(client, aircraft, warm), timeout=600)
                start = time.perf_counter()
                wait_processed(upload(client, aircraft, timed), timeout=1800)
                elapsed = time.perf_counter() - start
        finally:
            worker.terminate()
            worker.wait(timeout=60)
    return {"workers": workers, "flights": len(timed), "seconds": elapsed, "flights_per_min": 60 * len(timed) / elapsed}


class StageClock:
    """CPU (this thread) and wall time spent in named stages, inclusive of the stages they call."""

    def __init__(self) -> None:
        self.cpu: dict[str, float] = {}
        self.wall: dict[str, float] = {}

    def timed(self, name: str, function):  # noqa: ANN001, ANN201 - wraps any callable
        def run(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
            cpu, wall = time.thread_time(), time.perf_counter()
            try:
                return function(*args, **kwargs)
            finally:
                self.cpu[name] = self.cpu.get(name, 0.0) + time.thread_time() - cpu
                self.wall[name] = self.wall.get(name, 0.0) + time.perf_counter() - wall

        return run


#: (stage, module, attribute) wrapped by :func:`stage_profile`; indented names are inside the one above
PROFILED = (
    ("job: claim", "app.processing.jobs", "claim_job"),
    ("  decode file", "app.processing.observation", "read_flight_file"),
    ("  observer (+ loads files written)", "app.processing.observation", "observe_flight"),
    ("  record observation", "app.processing.service", "record_observation"),
    ("  damage: sync per component", "app.processing.service", "sync_component"),
    ("    fatigue model: flight", "models.fatigue.chain", "FatigueModel.flight"),
    ("    fatigue model: assess", "models.fatigue.chain", "FatigueModel.assess"),
    ("    loads files read", "app.processing.fatigue", "read_loads"),
    ("    streaming state unpack", "app.processing.fatigue", "unpack_streaming_state"),
    ("    streaming state pack", "app.processing.fatigue", "pack_streaming_state"),
    ("    life counters", "app.processing.fatigue", "refresh_life_counters"),
    ("  read summaries", "app.processing.service", "refresh_read_summaries"),
    ("job: heartbeat beats (thread)", "app.processing.jobs", "beat"),
)


def backend_cpu() -> dict[int, float] | None:
    """CPU seconds used so far by each PostgreSQL backend serving the bench database (by pid), read from
    ``/proc``; None on SQLite or when the server's processes are not on this machine."""
    from app.db import get_engine

    engine = get_engine()
    if engine.dialect.name != "postgresql":
        return None
    with engine.connect() as conn:
        pids = conn.execute(text("SELECT pid FROM pg_stat_activity WHERE datname = current_database()")).scalars()
        used = {}
        for pid in pids.all():
            try:
                fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                return None
            used[pid] = (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")  # utime + stime
    return used


def backend_cpu_since(before: dict[int, float] | None) -> float | None:
    """CPU seconds the database's backends used since ``before`` (a backend that closed in between is missed)."""
    after = backend_cpu()
    if before is None or after is None:
        return None
    return sum(cpu - before.get(pid, 0.0) for pid, cpu in after.items())


def stage_profile(paths: list[Path], postgres: bool) -> dict:
    """Per-flight time of each stage of the worker's job, run in this process (no Celery) on the uploaded
    flights in order after two warm-up flights: CPU of the job's thread and wall, ms per flight; and the CPU
    per flight of the uploads (this process) and of the PostgreSQL backends serving the uploads and the jobs."""
    import importlib
    from dataclasses import replace

    from fastapi.testclient import TestClient

    from app.db import get_sessionmaker
    from app.main import create_app
    from app.processing.jobs import run_job
    from app.processing.observation import INPUT_ERRORS
    from app.processing.service import PROCESS_FLIGHT_STEPS, flight_job

    with tempfile.TemporaryDirectory() as tmp, environment(Path(tmp), postgres):
        _, key = api_key()
        with TestClient(create_app()) as client:
            client.headers["X-API-Key"] = key
            aircraft = install_main_gears(client)
            database, cpu = backend_cpu(), time.process_time()
            ids = upload(client, aircraft, paths)  # published; no worker consumes them
            upload_cpu, upload_database = time.process_time() - cpu, backend_cpu_since(database)
        sessions = get_sessionmaker()
        with sessions() as session:
            jobs = [flight_job(session, flight_id).id for flight_id in ids]
        clock = StageClock()
        steps = replace(
            PROCESS_FLIGHT_STEPS,
            load=clock.timed("job: load inputs", PROCESS_FLIGHT_STEPS.load),
            compute=clock.timed("job: compute (outside a transaction)", PROCESS_FLIGHT_STEPS.compute),
            record=clock.timed("job: record (in the closing transaction)", PROCESS_FLIGHT_STEPS.record),
        )
        for job in jobs[:2]:  # warm-up: numba, caches
            run_job(sessions, PROCESS_FLIGHT_STEPS, job, f"bench-{job}", INPUT_ERRORS)
        patched = []
        for name, module_name, attribute in PROFILED:
            owner = importlib.import_module(module_name)
            *path, leaf = attribute.split(".")
            for part in path:
                owner = getattr(owner, part)
            if hasattr(owner, leaf):
                patched.append((owner, leaf, getattr(owner, leaf)))
                setattr(owner, leaf, clock.timed(name, getattr(owner, leaf)))
        try:
            total = clock.timed("job, whole (run_job)", run_job)
            database, cpu = backend_cpu(), time.process_time()
            outcomes = [total(sessions, steps, job, f"bench-{job}", INPUT_ERRORS) for job in jobs[2:]]
            job_cpu, job_database = time.process_time() - cpu, backend_cpu_since(database)
        finally:
            for owner, leaf, original in patched:
                setattr(owner, leaf, original)
    if any(outcome != "succeeded" for outcome in outcomes):
        raise RuntimeError(f"profiled jobs: {outcomes}")
    n = len(jobs) - 2
    order = ["job, whole (run_job)", "job: claim", "job: load inputs", "job: compute (outside a transaction)"]
    order += [name for name, *_ in PROFILED[1:3]] + ["job: record (in the closing transaction)"]
    order += [name for name, *_ in PROFILED[3:]]
    processes = {
        "upload (API, this process)": upload_cpu / len(ids),
        "PostgreSQL for the uploads": None if upload_database is None else upload_database / len(ids),
        "job (worker process, all threads)": job_cpu / n,
        "PostgreSQL for the jobs": None if job_database is None else job_database / n,
    }
    return {
        "flights": n,
        "stages_ms_per_flight": {
            name: {"cpu": 1e3 * clock.cpu[name] / n, "wall": 1e3 * clock.wall[name] / n}
            for name in order
            if name in clock.cpu
        },
        "process_cpu_ms_per_flight": {name: None if v is None else 1e3 * v for name, v in processes.items()},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--flights", type=int, default=16, help="synthetic flights per throughput run (2 warm up)")
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--repeats", type=int, default=1, help="throughput runs per worker count, in turn")
    parser.add_argument("--skip-throughput", action="store_true")
    parser.add_argument("--skip-profile", action="store_true", help="no per-stage profile of the worker's job")
    parser.add_argument("--backend", choices=("auto", "postgres", "sqlite"), default="auto")
    args = parser.parse_args()
    postgres = args.backend == "postgres" or (args.backend == "auto" and reachable())
    backend = "PostgreSQL + Redis" if postgres else "SQLite + embedded Redis"
    results: dict = {"backend": backend, "cpu_count": os.cpu_count()}
    RESULTS.mkdir(parents=True, exist_ok=True)

    if not args.skip_profile:
        profile = stage_profile(synth_flights(args.flights), postgres)
        results["stage_profile"] = profile
        print(f"\nworker stages, in process (no Celery), {profile['flights']} flights in order, {backend}")
        print(f"{'stage (ms per flight)':<46} {'cpu':>8} {'wall':>8}")
        for name, ms in profile["stages_ms_per_flight"].items():
            print(f"{name:<46} {ms['cpu']:>8.1f} {ms['wall']:>8.1f}")
        print(f"\n{'CPU per flight by process (ms)':<46} {'cpu':>8}")
        for name, ms in profile["process_cpu_ms_per_flight"].items():
            print(f"{name:<46} {'n/a' if ms is None else f'{ms:.1f}':>8}")
        known = [ms for ms in profile["process_cpu_ms_per_flight"].values() if ms is not None]
        print(f"{'all of these':<46} {sum(known):>8.1f}  (2 cores: at most {2 * 60e3 / sum(known):.0f} flights/min)")

    if not args.skip_throughput:
        paths = synth_flights(args.flights)
        runs = []
        for repeat in range(args.repeats):
            for n in args.workers:
                runs.append({"repeat": repeat, "load_average": os.getloadavg(), **throughput(paths, n, postgres)})
        results["throughput"] = runs
        medians = {n: statistics.median(r["flights_per_min"] for r in runs if r["workers"] == n) for n in args.workers}
        results["median_flights_per_min"] = medians
        print(f"\nthroughput, end to end (upload -> observer -> damage -> results), {backend}")
        print(f"{'workers':>8} {'flights':>8} {'seconds':>9} {'flights/min':>12} {'vs first':>9} {'load':>6}")
        for run in runs:
            first = next(r for r in runs if r["repeat"] == run["repeat"])  # the same round's first worker count
            ratio = run["flights_per_min"] / first["flights_per_min"]
            print(
                f"{run['workers']:>8} {run['flights']:>8} {run['seconds']:>9.1f} {run['flights_per_min']:>12.1f}"
                f" {ratio:>8.2f}x {run['load_average'][0]:>6.1f}"
            )
        if args.repeats > 1:
            print("median flights/min: " + ", ".join(f"{n} worker(s) {m:.1f}" for n, m in medians.items()))

    out = RESULTS / "pipeline.json"
    out.write_text(json.dumps(results, indent=2, default=str) + "\n")
    print(f"\nwrote {out}")


if __name__ == "__main__":
    main()
