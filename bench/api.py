"""HTTP API load benchmark: p50/p99 latency and throughput at 1, 10 and 50 concurrent clients on a fleet of
``AIRCRAFT`` aircraft, measured with ``FLIGHTS`` (1,000 then 10,000) flights stored, to show the cost of a read does
not grow with the flights.

Run: ``.venv/bin/python bench/api.py [seconds-per-cell]`` from the repository root. Starts a private API
(``GEARLIFE_API_WORKERS`` uvicorn processes, default one per core, as ``gearlife serve`` runs it) on SQLite and an
embedded Redis in a temp dir, or on ``GEARLIFE_DATABASE_URL``/``GEARLIFE_REDIS_URL`` when set (the database is
emptied first: give it a scratch one). The rate limit stays on (set far above the load) so its Redis round trip is
part of every request. The fleet is written straight to the app's tables (aircraft, components, log cards, flight
files, flights, observations, landings, damage rows, state and assessment per component, as the pipeline leaves
them, with made-up damage figures), then :func:`app.fatigue.service.refresh_read_summaries` runs as at a damage
commit. Endpoints: ``GET /v1/aircraft``, ``GET /v1/components/{id}/log-card``, the per-component and per-gear
fatigue, the FI history (first page), the fleet summary sorted by the fatigue index including imputed damage, the
per-component fatigue of all 200 struts in turn (reads the read cache seldom answers: app/read_cache.py keeps an
answer per key and URL for ``GEARLIFE_READ_CACHE_TTL_S``, so the single-URL rows are mostly kept answers), and
``GET /health/live`` as the baseline (no database, no key): the machine is shared, so each endpoint's p99 is also given as a ratio to the
baseline's at the same clients in the same run, and each figure at 10,000 flights as a ratio to 1,000; the CPU
time per request of each endpoint, the app called in the bench's own process, is the figure least disturbed by
the machine's load; it is given with the read cache off (every answer computed) and on (as served).
Goal (issues 7 and 10): p99 <= 50 ms at 50 clients, not growing with the flights. Prints a table and writes
``bench/results/api.json``.

The load generator is a small keep-alive HTTP/1.1 client on asyncio streams on uvloop, one process (a full HTTP
client would spend more CPU than the server on this 2-core machine); it shares the cores with the server, so the
figures are a lower bound on what the server alone would do. Each cell reports the CPU per request of the load
generator, of the API processes and (PostgreSQL) of the database backends serving them, read from ``/proc``: how
the shared cores were spent. Loopback only, bounded in time.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import platform
import signal
import socket
import subprocess
import sys
import tempfile
import time
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import psutil
import uvloop

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

RESULTS = ROOT / "bench" / "results" / "api.json"
CLIENTS = (1, 10, 50)
FLIGHTS = (1_000, 10_000)
P99_GOAL_MS = 50.0
AIRCRAFT = 100
HEADER = "X-API-Key"
BASELINE = "GET /health/live"
T0 = datetime(2025, 12, 1, 8, 0, tzinfo=UTC)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


async def client_loop(
    port: int, requests: list[bytes], until: float, latencies: list[float], errors: list[int]
) -> None:
    """One keep-alive connection sending ``requests`` in turn, back to back, until ``until`` (at least once)."""
    reader, writer = await asyncio.open_connection("127.0.0.1", port)
    try:
        sent = 0
        while not sent or time.perf_counter() < until:
            start = time.perf_counter()
            writer.write(requests[sent % len(requests)])
            sent += 1
            head = await reader.readuntil(b"\r\n\r\n")
            status = int(head[9:12])
            length = next(
                int(line.split(b":", 1)[1])
                for line in head.split(b"\r\n")
                if line.lower().startswith(b"content-length")
            )
            await reader.readexactly(length)
            latencies.append(time.perf_counter() - start)
            if status != 200:
                errors.append(status)
    finally:
        writer.close()


def process_cpu_s(pids: list[int]) -> dict[int, float]:
    """User + system CPU seconds of each live process of ``pids`` so far (its own, not its children's)."""
    seconds = {}
    for pid in pids:
        try:
            times = psutil.Process(pid).cpu_times()
        except psutil.Error:  # gone (a pooled connection closed, a worker restarted)
            continue
        seconds[pid] = times.user + times.system
    return seconds


class ServerCpu:
    """CPU time of the API's processes (the uvicorn parent and its workers) and, on PostgreSQL, of the database's
    backends serving the API (every backend connected to the bench's database but this reader's), read from
    ``/proc`` around a cell: the server's share of the shared cores, apart from the load generator's."""

    def __init__(self, api_pid: int, database_url: str | None) -> None:
        self.api_pid = api_pid
        self.engine = None
        if database_url is not None:
            from app.db import make_engine

            self.engine = make_engine(database_url)

    def _pids(self) -> tuple[list[int], list[int]]:
        parent = psutil.Process(self.api_pid)
        api = [self.api_pid, *(child.pid for child in parent.children(recursive=True))]
        backends: list[int] = []
        if self.engine is not None:
            from sqlalchemy import text

            with self.engine.connect() as connection:
                backends = list(
                    connection.execute(
                        text(
                            "SELECT pid FROM pg_stat_activity WHERE datname = current_database() "
                            "AND pid <> pg_backend_pid()"
                        )
                    ).scalars()
                )
        return api, backends

    def sample(self) -> tuple[dict[int, float], dict[int, float]]:
        api, backends = self._pids()
        return process_cpu_s(api), process_cpu_s(backends)

    @staticmethod
    def spent(before: dict[int, float], after: dict[int, float]) -> float:
        """CPU seconds between two samples (a process started between them counts from zero)."""
        return sum(seconds - before.get(pid, 0.0) for pid, seconds in after.items())

    def close(self) -> None:
        if self.engine is not None:
            self.engine.dispose()


def measure(
    port: int, paths: list[str], key: str, clients: int, seconds: float, server: ServerCpu | None = None
) -> dict[str, float]:
    """Latency and throughput of ``clients`` connections each sending GETs of ``paths`` in turn (each client
    starting at its own place) for ``seconds``; with ``server``, the CPU per request of the load generator (this
    process), the API processes and the database backends."""
    requests = [f"GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\n{HEADER}: {key}\r\n\r\n".encode() for path in paths]
    latencies: list[float] = []
    errors: list[int] = []

    async def run() -> float:
        start = time.perf_counter()
        until = start + seconds
        offsets = (n * len(requests) // clients for n in range(clients))
        await asyncio.gather(
            *(client_loop(port, requests[o:] + requests[:o], until, latencies, errors) for o in offsets)
        )
        return time.perf_counter() - start

    before = server.sample() if server is not None else None
    client_started = time.process_time()
    elapsed = uvloop.run(run())  # the event loop the server runs on too
    client_s = time.process_time() - client_started
    after = server.sample() if server is not None else None
    ms = np.array(latencies) * 1000
    cell = {
        "requests": len(ms),
        "errors": len(errors),
        "p50_ms": float(np.percentile(ms, 50)),
        "p99_ms": float(np.percentile(ms, 99)),
        "throughput_rps": len(ms) / elapsed,
        "client_cpu_ms_per_request": client_s / len(ms) * 1000,
    }
    if before is not None and after is not None:
        cell["api_cpu_ms_per_request"] = ServerCpu.spent(before[0], after[0]) / len(ms) * 1000
        cell["db_cpu_ms_per_request"] = ServerCpu.spent(before[1], after[1]) / len(ms) * 1000
    return cell


def pairs(session: Any, statement: Any) -> dict[Any, Any]:
    """The two-column rows of ``statement`` as a dict."""
    return {key: value for key, value in session.execute(statement)}


def seed_fleet(operator_id: int) -> dict[str, Any]:
    """``AIRCRAFT`` aircraft, a main-gear strut installed at each MLG position (inducted with some cycles, so
    imputed damage counts), no flights yet. Returns the ids the flights and endpoints need."""
    from sqlalchemy import insert, select

    from app.db import get_sessionmaker
    from app.fleet.tables import Aircraft, Component, GearPosition, LogCardEntry

    with get_sessionmaker()() as session:
        aircraft = [
            Aircraft(
                operator_id=operator_id,
                registration=f"D-B{n:03d}",
                msn=str(n),
                aircraft_type="A320",
                gear_positions=[GearPosition(position=p) for p in ("NLG", "MLG-L", "MLG-R")],
            )
            for n in range(AIRCRAFT)
        ]
        session.add_all(aircraft)
        session.flush()
        components = [
            {
                "operator_id": operator_id,
                "part_number": "201587001",
                "serial_number": f"B-{n}-{side}",
                "description": "",
                "life_limit_cycles": 60000,
                "cycles_since_new_at_induction": 100 * n,
            }
            for n in range(AIRCRAFT)
            for side in ("L", "R")
        ]
        session.execute(insert(Component), components)
        component_ids = session.scalars(
            select(Component.id).where(Component.operator_id == operator_id).order_by(Component.id)
        ).all()
        gears = []  # (aircraft id, position, gear position id, component id)
        for n, a in enumerate(aircraft):
            mains = [p for p in a.gear_positions if p.position != "NLG"]
            for p, component_id in zip(sorted(mains, key=lambda p: p.position), component_ids[2 * n : 2 * n + 2]):
                gears.append((a.id, p.position, p.id, component_id))
        session.execute(
            insert(LogCardEntry),
            [
                {
                    "component_id": component_id,
                    "event": "install",
                    "aircraft_id": aircraft_id,
                    "gear_position_id": position_id,
                    "performed_at": T0,
                    "aircraft_cycles": 0,
                    "reason": "",
                    "release_certificate": "",
                    "performed_by": "",
                }
                for aircraft_id, _, position_id, component_id in gears
            ],
        )
        entries = pairs(
            session,
            select(LogCardEntry.component_id, LogCardEntry.id).where(LogCardEntry.component_id.in_(component_ids)),
        )
        session.commit()
    return {"gears": gears, "entries": entries}


def seed_flights(operator_id: int, fleet: dict[str, Any], first: int, last: int) -> None:
    """Flights ``first`` .. ``last - 1`` of the fleet (round robin over the aircraft), each with its file, observation,
    one landing (one in 50 hard) and a damage row per main-gear strut; then each strut's state and assessment and
    the read summaries, as a damage commit leaves them."""
    from sqlalchemy import func, insert, select

    from app.db import get_sessionmaker
    from app.fatigue.service import refresh_read_summaries
    from app.fatigue.tables import ComponentFatigueState, DamageContribution, FatigueResult
    from app.fleet.service import component_stints
    from app.flights.tables import Flight, FlightFile
    from app.processing.engine import current_versions
    from app.processing.fatigue import refresh_life_counters
    from app.processing.tables import FlightObservation, ObservedLanding

    versions = current_versions()
    rng = np.random.default_rng(first)
    by_aircraft: dict[int, list[tuple[str, int]]] = {}
    for aircraft_id, position, _, component_id in fleet["gears"]:
        by_aircraft.setdefault(aircraft_id, []).append((position, component_id))
    aircraft_ids = sorted(by_aircraft)
    with get_sessionmaker()() as session:
        for start in range(first, last, 2000):  # in batches: bounded memory, ids read back per batch
            numbers = range(start, min(last, start + 2000))
            session.execute(
                insert(FlightFile),
                [
                    {
                        "operator_id": operator_id,
                        "sha256": f"{i:064x}",
                        "size_bytes": 1,
                        "original_filename": "",
                        "content_type": "",
                        "detected_format": "hdf5",
                        "storage_path": f"{i:064x}",
                    }
                    for i in numbers
                ],
            )
            files = dict(
                session.execute(
                    select(FlightFile.sha256, FlightFile.id).where(
                        FlightFile.operator_id == operator_id, FlightFile.sha256.in_([f"{i:064x}" for i in numbers])
                    )
                ).all()
            )
            session.execute(
                insert(Flight),
                [
                    {
                        "operator_id": operator_id,
                        "aircraft_id": aircraft_ids[i % AIRCRAFT],
                        "flight_file_id": files[f"{i:064x}"],
                        "status": "processed",
                    }
                    for i in numbers
                ],
            )
            flights = pairs(
                session, select(Flight.flight_file_id, Flight.id).where(Flight.flight_file_id.in_(files.values()))
            )
            flight_of = {i: flights[files[f"{i:064x}"]] for i in numbers}
            session.execute(
                insert(FlightObservation),
                [
                    {
                        "flight_id": flight_of[i],
                        "observer_version": versions.observer_version,
                        "aircraft_sha256": versions.aircraft_sha256,
                        "channels_used": [],
                        "quality": {},
                    }
                    for i in numbers
                ],
            )
            observations = pairs(
                session,
                select(FlightObservation.flight_id, FlightObservation.id).where(
                    FlightObservation.flight_id.in_(flight_of.values())
                ),
            )
            touchdown = {i: T0 + timedelta(hours=i // AIRCRAFT, minutes=i % AIRCRAFT) for i in numbers}
            session.execute(
                insert(ObservedLanding),
                [
                    {
                        "observation_id": observations[flight_of[i]],
                        "flight_id": flight_of[i],
                        "aircraft_id": aircraft_ids[i % AIRCRAFT],
                        "landing_index": 0,
                        "touchdown_time_s": 2.0,
                        "touchdown_at": touchdown[i],
                        "bounced": False,
                        "sink_speed": 1.0,
                        "normal_load_factor": 1.2,
                        "gross_weight": 60000.0,
                        "hard_landing": i % 50 == 0,
                        "hard_landing_checks": [],
                    }
                    for i in numbers
                ],
            )
            landings = pairs(
                session,
                select(ObservedLanding.flight_id, ObservedLanding.id).where(
                    ObservedLanding.flight_id.in_(flight_of.values())
                ),
            )
            rows = []
            for i in numbers:
                sequence = i // AIRCRAFT  # each aircraft's i-th flight is its struts' i-th landing
                for position, component_id in by_aircraft[aircraft_ids[i % AIRCRAFT]]:
                    increment = float(rng.lognormal(np.log(2e-6), 0.5))
                    rows.append(
                        {
                            "component_id": component_id,
                            "model_version": versions.model_version,
                            "sequence": sequence,
                            "landing_id": landings[flight_of[i]],
                            "flight_id": flight_of[i],
                            "log_card_entry_id": fleet["entries"][component_id],
                            "position": position,
                            "touchdown_at": touchdown[i],
                            "closed_damage_max": increment,
                            "damage_increment": increment,
                            "d_lg": increment * (sequence + 1),
                            "fatigue_index": 3 * increment * (sequence + 1),
                        }
                    )
            session.execute(insert(DamageContribution), rows)
        component_ids = [component_id for *_, component_id in fleet["gears"]]
        totals = dict(
            session.execute(
                select(DamageContribution.component_id, func.sum(DamageContribution.damage_increment))
                .where(DamageContribution.component_id.in_(component_ids))
                .group_by(DamageContribution.component_id)
            ).all()
        )
        n = last // AIRCRAFT
        states = {s.component_id: s for s in session.scalars(select(ComponentFatigueState)).all()}
        for component_id in component_ids:
            d_lg = float(totals[component_id])
            result = FatigueResult(
                component_id=component_id,
                model_version=versions.model_version,
                flight_cycles=n,
                d_lg=d_lg,
                fatigue_index=3 * d_lg,
                scatter_factor=3.0,
                damage_rate=1.0,
                remaining_useful_life=1 - 3 * d_lg,
                remaining_flight_cycles=(1 - 3 * d_lg) / (3 * d_lg) * n,
                remaining_reason=None,
                governing_hot_spot="axle-1",
                governing_plane_deg=30.0,
                coverage={"landings_observed": n},
                provenance=versions.as_json(),
            )
            session.add(result)
            session.flush()
            state = states.get(component_id) or ComponentFatigueState(
                component_id=component_id, model_version=versions.model_version, streaming_state=b""
            )
            state.flights_counted, state.result_id = n, result.id
            session.add(state)
            refresh_life_counters(session, state, result, component_stints(session, component_id))
        session.flush()
        refresh_read_summaries(session, component_ids, versions.model_version)
        session.commit()
        if session.get_bind().dialect.name == "postgresql":  # planner statistics, as autovacuum keeps them
            session.connection().exec_driver_sql("ANALYZE")
            session.commit()


#: the per-component fatigue of every strut in turn (each client starting at its own): reads that a kept answer
#: seldom serves, so the cost of computing one under load
DISTINCT = "GET /v1/components/{id}/fatigue, 200 struts in turn"


def endpoints(fleet: dict[str, Any]) -> dict[str, list[str]]:
    aircraft_id, position, _, component_id = fleet["gears"][len(fleet["gears"]) // 2]
    return {
        BASELINE: ["/health/live"],
        "GET /v1/aircraft": ["/v1/aircraft"],
        "GET /v1/components/{id}/log-card": [f"/v1/components/{component_id}/log-card"],
        "GET /v1/components/{id}/fatigue": [f"/v1/components/{component_id}/fatigue"],
        "GET /v1/aircraft/{id}/gears/{position}/fatigue": [f"/v1/aircraft/{aircraft_id}/gears/{position}/fatigue"],
        "GET /v1/components/{id}/fatigue/history": [f"/v1/components/{component_id}/fatigue/history"],
        "GET /v1/fleet/gears?sort=fatigue_index_with_imputed": ["/v1/fleet/gears?sort=fatigue_index_with_imputed"],
        DISTINCT: [f"/v1/components/{gear[3]}/fatigue" for gear in fleet["gears"]],
    }


def cpu_per_request(paths: dict[str, list[str]], key: str, requests: int = 100) -> dict[str, dict[str, float]]:
    """CPU time (ms) per request of each endpoint, one client, the app called in this process (no HTTP server, no
    load generator): far less sensitive to the machine's load than latency. It includes SQLite's work (in-process)
    but not PostgreSQL's (its own processes). ``computed``: the read cache off, every answer computed; ``kept``:
    the cache on, as served (a repeated path is the kept answer; the paths of :data:`DISTINCT` are each read once)."""
    from app.config import get_settings
    from app.main import create_app

    app = create_app()

    async def call(path: str) -> None:
        route, _, query = path.partition("?")
        scope = {
            "type": "http",
            "asgi": {"version": "3.0"},
            "http_version": "1.1",
            "method": "GET",
            "scheme": "http",
            "path": route,
            "raw_path": route.encode(),
            "root_path": "",
            "query_string": query.encode(),
            "headers": [(b"host", b"127.0.0.1"), (HEADER.lower().encode(), key.encode())],
            "client": ("127.0.0.1", 1),
            "server": ("127.0.0.1", 80),
        }
        status: list[int] = []

        async def receive() -> dict[str, Any]:
            return {"type": "http.request", "body": b"", "more_body": False}

        async def send(message: dict[str, Any]) -> None:
            if message["type"] == "http.response.start":
                status.append(message["status"])

        await app(scope, receive, send)
        if status != [200]:
            raise SystemExit(f"{path}: {status}")

    async def run() -> dict[str, dict[str, float]]:
        cpu: dict[str, dict[str, float]] = {}
        configured = os.environ.get("GEARLIFE_READ_CACHE_TTL_S")
        async with app.router.lifespan_context(app):
            for mode, ttl in (("computed", "0"), ("kept", configured or "1")):
                os.environ["GEARLIFE_READ_CACHE_TTL_S"] = ttl
                get_settings.cache_clear()
                cpu[mode] = {}
                for name, urls in paths.items():
                    for n in range(10):  # warm: statement caches, the key remembered
                        await call(urls[(len(urls) // 2 + n) % len(urls)])
                    started = time.process_time()
                    for n in range(requests):
                        await call(urls[n % len(urls)])
                    cpu[mode][name] = (time.process_time() - started) / requests * 1000
        if configured is None:
            os.environ.pop("GEARLIFE_READ_CACHE_TTL_S")
        else:
            os.environ["GEARLIFE_READ_CACHE_TTL_S"] = configured
        get_settings.cache_clear()
        return cpu

    return asyncio.run(run())


def start_api(env: dict[str, str], port: int, workers: int) -> subprocess.Popen[bytes]:
    from app.cli.serve import api_command

    process = subprocess.Popen(  # its own process group: a failed start is killed with its worker processes
        api_command("127.0.0.1", port, workers),
        cwd=ROOT,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    deadline = time.monotonic() + 180  # a start-up takes ~30 s on this machine at load 12
    while time.monotonic() < deadline:
        try:
            if httpx.get(f"http://127.0.0.1:{port}/health/ready", timeout=2).status_code == 200:
                return process
        except httpx.HTTPError:
            pass
        time.sleep(0.3)
    os.killpg(process.pid, signal.SIGKILL)  # the uvicorn parent and the workers it forked
    process.wait()
    raise SystemExit("the API did not become ready")


def empty_database(url: str) -> None:
    """Drop every table of a scratch database (``GEARLIFE_DATABASE_URL`` given), so the run starts from a new schema."""
    from sqlalchemy import MetaData

    from app.db import make_engine

    engine = make_engine(url)
    try:
        metadata = MetaData()
        metadata.reflect(engine)
        metadata.drop_all(engine)
        with engine.begin() as conn:
            conn.exec_driver_sql("DROP TABLE IF EXISTS alembic_version")
    finally:
        engine.dispose()


def load_average() -> float:
    return os.getloadavg()[0]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "seconds",
        nargs="?",
        type=float,
        default=3.0,
        help="seconds of load per cell (endpoint x clients x flights; default %(default)s)",
    )
    seconds = parser.parse_args().seconds
    from app.broker import EmbeddedRedis
    from app.config import Settings

    settings = Settings()
    workers = settings.api_workers
    rows: list[dict[str, Any]] = []
    seed_s: dict[int, float] = {}
    cpu_ms: dict[int, dict[str, dict[str, float]]] = {}
    with tempfile.TemporaryDirectory(prefix="gl-bench-") as tmp:
        env = {**os.environ, "GEARLIFE_DATA_DIR": f"{tmp}/var", "GEARLIFE_RATE_LIMIT_PER_MINUTE": str(10**9)}
        redis = None
        if "GEARLIFE_REDIS_URL" not in os.environ:
            redis = EmbeddedRedis(Path(tmp) / "r" / "redis.sock", persist=False).start()
            env["GEARLIFE_REDIS_URL"] = redis.url
        os.environ.update(env)
        from app.auth.service import create_api_key, create_operator
        from app.db import clear_caches, get_sessionmaker, upgrade_database

        clear_caches()
        url = Settings().resolved_database_url
        if "GEARLIFE_DATABASE_URL" in os.environ:
            empty_database(url)
        upgrade_database(url)
        with get_sessionmaker()() as session:
            operator = create_operator(session, f"bench-{os.getpid()}")
            operator_id = operator.id
            key = create_api_key(session, operator_id, ["read"], "bench")[1]
        fleet = seed_fleet(operator_id)
        paths = endpoints(fleet)
        stored = 0
        try:
            for flights in FLIGHTS:
                started = time.perf_counter()
                seed_flights(operator_id, fleet, stored, flights)
                seed_s[flights], stored = time.perf_counter() - started, flights
                cpu_ms[flights] = cpu_per_request(paths, key)
                port = free_port()
                api = start_api(env, port, workers)
                server = ServerCpu(api.pid, None if url.startswith("sqlite") else url)
                try:
                    for name, path in paths.items():
                        measure(port, path, key, 10, 0.5)  # warm up every process
                        for clients in CLIENTS:
                            load = load_average()
                            cell = measure(port, path, key, clients, seconds, server)
                            rows.append(
                                {"flights": flights, "endpoint": name, "clients": clients, "load_1min": load, **cell}
                            )
                finally:
                    server.close()
                    api.send_signal(signal.SIGTERM)
                    api.wait(30)
        finally:
            if redis:
                redis.stop()
    cells = {(r["flights"], r["endpoint"], r["clients"]): r for r in rows}
    for r in rows:
        r["p99_vs_baseline"] = r["p99_ms"] / cells[(r["flights"], BASELINE, r["clients"])]["p99_ms"]
        if r["flights"] != FLIGHTS[0]:
            first = cells[(FLIGHTS[0], r["endpoint"], r["clients"])]
            r["p99_vs_fewer_flights"] = r["p99_ms"] / first["p99_ms"]
            r["p50_vs_fewer_flights"] = r["p50_ms"] / first["p50_ms"]
    print(
        f"{AIRCRAFT} aircraft, {2 * AIRCRAFT} struts, {workers} API processes, DB pool {settings.db_pool_size}; "
        f"seeding: " + ", ".join(f"{n} flights {t:.0f} s" for n, t in seed_s.items())
    )
    print(
        f"{'flights':>7} {'endpoint':<52} {'clients':>7} {'load':>5} {'req':>6} {'err':>4} {'p50 ms':>7} {'p99 ms':>7} "
        f"{'req/s':>6} {'p99/base':>8} {'p99/1k':>6} {'CPU ms/req client api db':>24}  goal p99<={P99_GOAL_MS:g} ms at 50"
    )
    for r in rows:
        verdict = ("PASS" if r["p99_ms"] <= P99_GOAL_MS else "NOT MET") if r["clients"] == 50 else ""
        if verdict and r["endpoint"] not in (BASELINE, DISTINCT):  # one URL repeated: the read cache answers it
            verdict += " (kept answers)"
        elif verdict and r["endpoint"] == DISTINCT:
            verdict += " (computed)"
        growth = f"{r['p99_vs_fewer_flights']:6.2f}" if "p99_vs_fewer_flights" in r else f"{'':6}"
        print(
            f"{r['flights']:>7} {r['endpoint']:<52} {r['clients']:>7} {r['load_1min']:>5.1f} {r['requests']:>6} "
            f"{r['errors']:>4} {r['p50_ms']:>7.1f} {r['p99_ms']:>7.1f} {r['throughput_rps']:>6.0f} "
            f"{r['p99_vs_baseline']:>8.2f} {growth} {r['client_cpu_ms_per_request']:>10.2f} "
            f"{r['api_cpu_ms_per_request']:>6.2f} {r['db_cpu_ms_per_request']:>6.2f}  {verdict}"
        )
    print(
        f"\nCPU ms per request, in-process, one client ({'SQLite included' if url.startswith('sqlite') else 'PostgreSQL not included'}); "
        "computed: read cache off; kept: as served (repeated reads are the kept answer)"
    )
    print(
        f"{'endpoint':<52} "
        + " ".join(f"{m} {n:>6}" for m in ("computed", "kept") for n in FLIGHTS)
        + " 10k/1k computed"
    )
    for name in paths:
        row = [cpu_ms[n][m][name] for m in ("computed", "kept") for n in FLIGHTS]
        print(
            f"{name:<52} "
            + " ".join(f"{v:>{len(m) + 7}.2f}" for v, m in zip(row, ("computed",) * 2 + ("kept",) * 2))
            + f" {row[1] / row[0]:>15.2f}"
        )
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(
        json.dumps(
            {
                "when": datetime.now(UTC).isoformat(timespec="seconds"),
                "machine": {"cpus": os.cpu_count(), "python": platform.python_version()},
                "seconds_per_cell": seconds,
                "aircraft": AIRCRAFT,
                "api_processes": workers,
                "db_pool_size": settings.db_pool_size,
                "seeding_s": seed_s,
                "cpu_ms_per_request": cpu_ms,
                "database": "sqlite" if url.startswith("sqlite") else "postgresql",
                "p99_goal_ms_at_50_clients": P99_GOAL_MS,
                "rows": rows,
            },
            indent=2,
        )
    )
    print(f"wrote {RESULTS.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
