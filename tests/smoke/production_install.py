"""Smoke test of a clean production install (``pip install -c constraints.txt .``, no test extras).

Run by ``./dev test`` with the interpreter of a throw-away virtual environment, from outside the
checkout, so everything is imported from the installed package: the worker's broker transport
imports, ``gearlife synth`` simulates a touchdown, ``gearlife serve`` starts (migrations, embedded Redis,
worker, API), observes the uploaded flight and reports a fatigue index for the component installed at MLG-L.
Exits non-zero with a message on the first failure.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx
import kombu.transport.redis  # noqa: F401 - needs `packaging`, which only the test extras used to pull in

import app
import worker.tasks  # noqa: F401

TIMEOUT_S = 180
REGISTRATION = "D-PROD"  # the aircraft the smoke flight is recorded on and uploaded for


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def gearlife(*args: str, env: dict[str, str]) -> str:
    done = subprocess.run(
        [str(Path(sys.executable).parent / "gearlife"), *args], env=env, capture_output=True, text=True
    )
    if done.returncode != 0:
        sys.exit(f"gearlife {' '.join(args)} failed:\n{done.stdout}{done.stderr}")
    return done.stdout.strip()


def qar_file(directory: Path, env: dict[str, str]) -> Path:
    """One simulated touchdown (50 Hz HDF5) written by the installed ``gearlife synth``."""
    gearlife(
        "synth",
        "--flights",
        "1",
        "--seed",
        "7",
        "--rate",
        "50",
        "--tail",
        REGISTRATION,
        "--out",
        str(directory),
        env=env,
    )
    (path,) = sorted(directory.glob("*.qar.h5"))
    return path


def main() -> None:
    installed = Path(app.__file__).resolve().parent
    if "site-packages" not in installed.parts:
        sys.exit(f"app imported from {installed}, not from an installed package")
    with tempfile.TemporaryDirectory(prefix="gearlife-prod-") as tmp:
        port = free_port()
        env = {k: v for k, v in os.environ.items() if not k.startswith("GEARLIFE_")}
        env.update(GEARLIFE_DATA_DIR=f"{tmp}/var", GEARLIFE_PORT=str(port), GEARLIFE_API_WORKERS="1")
        gearlife("migrate", env=env)
        gearlife("admin", "create-operator", "Smoke Air", env=env)
        key = gearlife("admin", "create-key", "Smoke Air", "-s", "read", "-s", "upload", "-s", "admin", env=env)
        log = open(f"{tmp}/serve.log", "w+b")  # noqa: SIM115 - read back on failure
        serve = subprocess.Popen(
            [str(Path(sys.executable).parent / "gearlife"), "serve"], env=env, stdout=log, stderr=subprocess.STDOUT
        )
        try:
            status = upload_and_wait(f"http://127.0.0.1:{port}", key, qar_file(Path(tmp) / "synth", env), serve)
        finally:
            serve.send_signal(signal.SIGTERM)
            code = serve.wait(60)
            log.seek(0)
            output = log.read().decode(errors="replace")
        if status != "fatigue index reported" or code != 0:
            sys.exit(f"production install: flight {status}, serve exited {code}\n{output[-4000:]}")
    print("production install: worker imports, serve starts, an uploaded touchdown gives a fatigue index")


def upload_and_wait(base: str, key: str, flight_file: Path, serve: subprocess.Popen[bytes]) -> str:
    """Upload ``flight_file`` for an aircraft with a component at MLG-L; the outcome in words."""
    deadline = time.monotonic() + TIMEOUT_S
    with httpx.Client(base_url=base, headers={"X-API-Key": key}, timeout=10) as api:
        while True:
            if serve.poll() is not None or time.monotonic() > deadline:
                return "not served"
            try:
                if api.get("/health/ready").status_code == 200:
                    break
            except httpx.HTTPError:
                pass
            time.sleep(0.3)
        aircraft = api.post("/v1/aircraft", json={"registration": REGISTRATION, "msn": "1", "aircraft_type": "A320"})
        aircraft_id = aircraft.raise_for_status().json()["id"]
        component = api.post(
            "/v1/components", json={"part_number": "201587001", "serial_number": "SMOKE-1", "life_limit_cycles": 60000}
        )
        component_id = component.raise_for_status().json()["id"]
        install = {"event": "install", "aircraft_id": aircraft_id, "position": "MLG-L", "aircraft_cycles": 0}
        install["performed_at"] = "2020-01-01T00:00:00Z"
        api.post(f"/v1/components/{component_id}/log-card", json=install).raise_for_status()
        with flight_file.open("rb") as fh:
            accepted = api.post(f"/v1/aircraft/{aircraft_id}/flights", files={"file": fh})
        status_url = accepted.raise_for_status().json()["status_url"]
        while time.monotonic() < deadline:
            flight = api.get(status_url).raise_for_status().json()
            status = flight["status"]
            if status == "failed":
                return f"failed: {flight.get('error')} {[job.get('error') for job in flight.get('jobs', [])]}"
            if status == "processed":
                fatigue = api.get(f"/v1/components/{component_id}/fatigue").raise_for_status().json()["fatigue"]
                index = (fatigue or {}).get("fatigue_index")
                return "fatigue index reported" if index and index > 0 else f"processed, fatigue {fatigue}"
            time.sleep(0.3)
    return "still processing"


if __name__ == "__main__":
    main()
