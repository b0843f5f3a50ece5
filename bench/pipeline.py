"""Pipeline benchmark: flights per minute end to end, and endpoint latency with a large fleet stored.

1. Throughput: synthetic flights (``models.synth``, generated once into ``bench/results/pipeline-flights``)
   are uploaded over HTTP (the real app in-process) and processed by ``gearlife worker`` with 1 and 2
   worker processes (prefork concurrency) to ``processed``: observer, damage, results. Two warm-up
   flights per run first (numba compiles in each process), then the timed batch. Before it, the same
   flights run in this process (no Celery) with every stage of the worker's job timed: CPU of the job's
   thread and wall per flight (decode, observer, damage per component and inside it the fatigue model,
   loads files, checkpoints, life counters; claim, commit and heartbeats).
2. Latency: the database is seeded directly with ``--aircraft`` aircraft, two main-gear components
   each and ``--stored-flights`` processed flights (observation, landing, gear loads, damage rows),
   then ``--clients`` concurrent clients call the per-gear, per-component, fleet, history and flight
   endpoints of a uvicorn server. The same run at a tenth of the flights is the baseline: p99 should
   not grow with the number of flights.

Backends: PostgreSQL 127.0.0.1:5432 (a private database) + Redis 127.0.0.1:6379/14 when reachable,
else SQLite + the embedded Redis (``--backend`` forces one). ``GEARLIFE_BENCH_DATABASE`` (a PostgreSQL URL
the private database is created from) and ``GEARLIFE_BENCH_BROKER`` (a Redis URL, flushed) replace those
defaults, so engineers sharing a server do not share a Redis db. Prints a table and writes
``bench/results/pipeline.json``.

    .venv/bin/python bench/pipeline.py [--flights 16] [--aircraft 100] [--stored-flights 10000] [--clients 50]
"""

from __future__ import annotations

import argparse
import asyncio
import hashlib
import json
import os
import secrets
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from datetime import UTC, datetime, timedelta
from pathlib import Path

import httpx
from sqlalchemy import insert, select, text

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
    ("    checkpoint encode", "app.processing.fatigue", "encode_checkpoint"),
    ("    life counters", "app.processing.fatigue", "refresh_life_counters"),
    ("  read summaries", "app.processing.service", "refresh_read_summaries"),
    ("job: heartbeat beats (thread)", "app.processing.jobs", "beat"),
)


def stage_profile(paths: list[Path], postgres: bool) -> dict:
    """Per-flight time of each stage of the worker's job, run in this process (no Celery) on the uploaded
    flights in order after two warm-up flights: CPU of the job's thread and wall, ms per flight."""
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
            ids = upload(client, install_main_gears(client), paths)  # published; no worker consumes them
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
            outcomes = [total(sessions, steps, job, f"bench-{job}", INPUT_ERRORS) for job in jobs[2:]]
        finally:
            for owner, leaf, original in patched:
                setattr(owner, leaf, original)
    if any(outcome != "succeeded" for outcome in outcomes):
        raise RuntimeError(f"profiled jobs: {outcomes}")
    n = len(jobs) - 2
    order = ["job, whole (run_job)", "job: claim", "job: load inputs", "job: compute (outside a transaction)"]
    order += [name for name, *_ in PROFILED[1:3]] + ["job: record (in the closing transaction)"]
    order += [name for name, *_ in PROFILED[3:]]
    return {
        "flights": n,
        "stages_ms_per_flight": {
            name: {"cpu": 1e3 * clock.cpu[name] / n, "wall": 1e3 * clock.wall[name] / n}
            for name in order
            if name in clock.cpu
        },
    }


# ---------------------------------------------------------------- latency


def seed(operator_id: int, aircraft_count: int, flights: int) -> dict[str, list[int]]:
    """Aircraft, two installed main-gear components each, and ``flights`` processed flights spread over them."""
    from app.db import get_sessionmaker
    from app.fatigue.tables import ComponentFatigueState, DamageContribution, FatigueResult
    from app.fleet.tables import Aircraft, Component, GearPosition, LogCardEntry
    from app.flights.tables import Flight, FlightFile
    from app.processing.engine import current_versions
    from app.processing.tables import FlightObservation, ObservedGearLoads, ObservedLanding

    versions = current_versions()
    t0 = datetime(2026, 1, 1, tzinfo=UTC)
    per_aircraft = flights // aircraft_count
    with get_sessionmaker()() as session:
        aircraft = [
            Aircraft(
                operator_id=operator_id,
                registration=f"D-B{i:03d}",
                msn=str(i),
                aircraft_type="A320",
                gear_positions=[GearPosition(position=p) for p in ("NLG", *MAIN_GEAR)],
            )
            for i in range(aircraft_count)
        ]
        session.add_all(aircraft)
        session.flush()
        components, entries = {}, []
        for a in aircraft:
            for p in a.gear_positions[1:]:
                c = Component(operator_id=operator_id, part_number="201", serial_number=f"{a.id}-{p.position}",
                              life_limit_cycles=60000)  # fmt: skip
                session.add(c)
                session.flush()
                components[(a.id, p.position)] = c.id
                entries.append(
                    LogCardEntry(
                        component_id=c.id,
                        event="install",
                        aircraft_id=a.id,
                        gear_position_id=p.id,
                        performed_at=t0 - timedelta(days=30),
                        aircraft_cycles=0,
                    )  # fmt: skip
                )
        session.add_all(entries)
        session.flush()
        entry_of = {(e.aircraft_id, e.gear_position_id): e.id for e in entries}
        position_id = {(a.id, p.position): p.id for a in aircraft for p in a.gear_positions}
        flight_ids = []
        for a in aircraft:
            n = per_aircraft
            shas = [hashlib.sha256(f"{a.id}-{k}".encode()).hexdigest() for k in range(n)]
            files = (
                session.execute(
                    insert(FlightFile).returning(FlightFile.id),
                    [
                        dict(
                            operator_id=operator_id,
                            sha256=s,
                            size_bytes=1,
                            detected_format="hdf5",
                            storage_path=s,
                            original_filename="",
                            content_type="",
                            received_at=t0,
                        )
                        for s in shas
                    ],  # fmt: skip
                )
                .scalars()
                .all()
            )
            ids = (
                session.execute(
                    insert(Flight).returning(Flight.id),
                    [
                        dict(
                            operator_id=operator_id,
                            aircraft_id=a.id,
                            flight_file_id=f,
                            status="processed",
                            created_at=t0,
                            updated_at=t0,
                        )
                        for f in files
                    ],  # fmt: skip
                )
                .scalars()
                .all()
            )
            flight_ids += ids
            observations = (
                session.execute(
                    insert(FlightObservation).returning(FlightObservation.id),
                    [
                        dict(
                            flight_id=f,
                            observer_version=versions.observer_version,
                            aircraft_sha256=versions.aircraft_sha256,
                            channels_used=[],
                            quality={},
                            created_at=t0,
                        )
                        for f in ids
                    ],  # fmt: skip
                )
                .scalars()
                .all()
            )
            landings = (
                session.execute(
                    insert(ObservedLanding).returning(ObservedLanding.id),
                    [
                        dict(
                            observation_id=o,
                            flight_id=f,
                            aircraft_id=a.id,
                            landing_index=0,
                            touchdown_time_s=2.0,
                            touchdown_at=t0 + timedelta(hours=k),
                            bounced=False,
                            sink_speed=1.0,
                            normal_load_factor=1.2,
                            gross_weight=60000.0,
                            hard_landing=False,
                            hard_landing_checks=[],
                        )
                        for k, (o, f) in enumerate(zip(observations, ids))
                    ],  # fmt: skip
                )
                .scalars()
                .all()
            )
            session.execute(
                insert(ObservedGearLoads),
                [
                    dict(
                        landing_id=landing,
                        position=p,
                        storage_path="x",
                        sha256="0" * 64,
                        n_samples=3000,
                        peaks={"Fz": {"value": 3e5, "time_s": 2.1}},
                    )
                    for landing in landings
                    for p in MAIN_GEAR
                ],  # fmt: skip
            )
            for p in MAIN_GEAR:
                c = components[(a.id, p)]
                session.execute(
                    insert(DamageContribution),
                    [
                        dict(
                            component_id=c,
                            model_version=versions.model_version,
                            sequence=k,
                            landing_id=landing,
                            flight_id=f,
                            log_card_entry_id=entry_of[(a.id, position_id[(a.id, p)])],
                            position=p,
                            touchdown_at=t0 + timedelta(hours=k),
                            closed_damage_max=1e-7,
                            damage_increment=1e-7,
                            d_lg=1e-7 * (k + 1),
                            fatigue_index=3e-7 * (k + 1),
                            checkpoint=None,
                            created_at=t0,
                        )
                        for k, (landing, f) in enumerate(zip(landings, ids))
                    ],  # fmt: skip
                )
                result = FatigueResult(component_id=c, model_version=versions.model_version, flight_cycles=n,
                                       d_lg=1e-7 * n, fatigue_index=3e-7 * n, scatter_factor=3.0, damage_rate=1.0,
                                       remaining_useful_life=0.3, remaining_flight_cycles=1e6, coverage={},
                                       provenance=versions.as_json())  # fmt: skip
                session.add(result)
                session.flush()
                session.add(ComponentFatigueState(component_id=c, model_version=versions.model_version,
                                                  rainflow_state={}, damage=[], flights_counted=n, result_id=result.id,
                                                  cycles_since_new=n, certified_life_remaining=60000 - n,
                                                  remaining_cycles=60000.0 - n, governing_limit="certified_life"))  # fmt: skip
        session.commit()
        return {"aircraft": [a.id for a in aircraft], "components": list(components.values()), "flights": flight_ids}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


async def hammer(base: str, key: str, paths: list[str], clients: int, requests_per_path: int) -> dict[str, list[float]]:
    """``clients`` concurrent clients, each request timed (s), per endpoint template."""
    latencies: dict[str, list[float]] = {}
    queue: asyncio.Queue[tuple[str, str]] = asyncio.Queue()
    for _ in range(requests_per_path):
        for template, url in paths:
            queue.put_nowait((template, url))

    async def client_loop(client: httpx.AsyncClient) -> None:
        while not queue.empty():
            template, url = queue.get_nowait()
            start = time.perf_counter()
            for attempt in range(3):  # a kept-alive connection the server just closed: counted, sent again
                try:
                    response = await client.get(url)
                    break
                except httpx.TransportError:
                    latencies.setdefault("transport errors (retried)", []).append(0.0)
                    if attempt == 2:
                        raise
            elapsed = time.perf_counter() - start
            if response.status_code != 200:  # counted (and kept in the percentiles: a client waited for it)
                latencies.setdefault(f"HTTP {response.status_code}", []).append(elapsed)
            latencies.setdefault(template, []).append(elapsed)

    limits = httpx.Limits(max_connections=clients)
    async with httpx.AsyncClient(base_url=base, headers={"X-API-Key": key}, limits=limits, timeout=60) as client:
        await asyncio.gather(*(client_loop(client) for _ in range(clients)))
    return latencies


def latency(aircraft_count: int, stored_flights: int, clients: int, requests: int, postgres: bool) -> dict:
    """Endpoint latency percentiles (ms) under ``clients`` concurrent clients with the fleet seeded."""
    import random

    from app.cli.serve import api_command

    with tempfile.TemporaryDirectory() as tmp, environment(Path(tmp), postgres):
        operator_id, key = api_key()
        start = time.perf_counter()
        ids = seed(operator_id, aircraft_count, stored_flights)
        seeded_s = time.perf_counter() - start
        port = free_port()
        env = {**os.environ, "PROMETHEUS_MULTIPROC_DIR": str(Path(tmp) / "metrics")}
        (Path(tmp) / "metrics").mkdir()
        server_log = RESULTS / "pipeline-api.log"
        with server_log.open("wb") as sink:
            server = subprocess.Popen(
                api_command("127.0.0.1", port, 2), cwd=ROOT, env=env, stdout=sink, stderr=subprocess.STDOUT
            )
        try:
            base = f"http://127.0.0.1:{port}"
            deadline = time.monotonic() + 60
            while True:
                try:
                    if httpx.get(f"{base}/health/live", timeout=1).status_code == 200:
                        break
                except httpx.HTTPError:
                    pass
                if time.monotonic() > deadline:
                    raise TimeoutError("API did not start")
                time.sleep(0.2)
            rng = random.Random(1)
            paths = []
            for _ in range(5):
                a, c, f = rng.choice(ids["aircraft"]), rng.choice(ids["components"]), rng.choice(ids["flights"])
                paths += [
                    ("GET /v1/aircraft/{id}/gears/{position}/fatigue", f"/v1/aircraft/{a}/gears/MLG-L/fatigue"),
                    ("GET /v1/components/{id}/fatigue", f"/v1/components/{c}/fatigue"),
                    ("GET /v1/components/{id}/fatigue/history", f"/v1/components/{c}/fatigue/history?limit=50"),
                    ("GET /v1/fleet/gears", "/v1/fleet/gears?limit=50"),
                    ("GET /v1/fleet/gears (sorted, filtered)", "/v1/fleet/gears?sort=remaining_cycles&order=asc&position=MLG-R&limit=20"),
                    ("GET /v1/flights/{id}", f"/v1/flights/{f}"),
                ]  # fmt: skip
            asyncio.run(hammer(base, key, paths[:6], clients, 5))  # warm-up
            latencies = asyncio.run(hammer(base, key, paths, clients, max(1, requests // len(paths))))
        finally:
            server.terminate()
            server.wait(timeout=30)
    table = {}
    errors = len(latencies.pop("transport errors (retried)", []))
    failures = {k: len(latencies.pop(k)) for k in [k for k in latencies if k.startswith("HTTP ")]}
    for template, values in latencies.items():
        ms = sorted(v * 1000 for v in values)
        table[template] = {
            "n": len(ms),
            "p50_ms": statistics.median(ms),
            "p99_ms": ms[min(len(ms) - 1, int(0.99 * len(ms)))],
        }
    return {
        "aircraft": aircraft_count,
        "flights": len(ids["flights"]),
        "seed_s": seeded_s,
        "transport_errors_retried": errors,
        "non_200_responses": failures,
        "endpoints": table,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--flights", type=int, default=16, help="synthetic flights per throughput run (2 warm up)")
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--aircraft", type=int, default=100)
    parser.add_argument("--stored-flights", type=int, default=10_000)
    parser.add_argument("--clients", type=int, default=50)
    parser.add_argument("--requests", type=int, default=3000, help="timed requests per latency run")
    parser.add_argument("--skip-throughput", action="store_true")
    parser.add_argument("--skip-latency", action="store_true")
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

    if not args.skip_throughput:
        paths = synth_flights(args.flights)
        runs = [throughput(paths, n, postgres) for n in args.workers]
        results["throughput"] = runs
        print(f"\nthroughput, end to end (upload -> observer -> damage -> results), {backend}")
        print(f"{'workers':>8} {'flights':>8} {'seconds':>9} {'flights/min':>12} {'vs 1 worker':>12}")
        for run in runs:
            ratio = run["flights_per_min"] / runs[0]["flights_per_min"]
            print(
                f"{run['workers']:>8} {run['flights']:>8} {run['seconds']:>9.1f} {run['flights_per_min']:>12.1f} {ratio:>11.2f}x"
            )

    if not args.skip_latency:
        baseline = latency(args.aircraft, args.stored_flights // 10, args.clients, args.requests, postgres)
        full = latency(args.aircraft, args.stored_flights, args.clients, args.requests, postgres)
        results["latency"] = {"baseline": baseline, "full": full}
        print(f"\nendpoint latency, {args.clients} concurrent clients, {args.aircraft} aircraft, {backend}")
        print(f"{'endpoint':<48} {'p50 ms':>8} {'p99 ms':>8} | {'p50 ms':>8} {'p99 ms':>8} {'p99 ratio':>10}")
        print(f"{'':<48} {baseline['flights']:>8} flights     | {full['flights']:>8} flights")
        for run in (baseline, full):
            if run["non_200_responses"] or run["transport_errors_retried"]:
                print(f"  {run['flights']} flights: non-200 {run['non_200_responses']}, "
                      f"transport errors retried {run['transport_errors_retried']}")  # fmt: skip
        for template, row in full["endpoints"].items():
            base = baseline["endpoints"][template]
            print(
                f"{template:<48} {base['p50_ms']:>8.1f} {base['p99_ms']:>8.1f} | {row['p50_ms']:>8.1f} "
                f"{row['p99_ms']:>8.1f} {row['p99_ms'] / base['p99_ms']:>9.2f}x"
            )
    out = RESULTS / "pipeline.json"
    out.write_text(json.dumps(results, indent=2, default=str) + "\n")
    print(f"\nwrote {out}")


if __name__ == "__main__":
    main()
