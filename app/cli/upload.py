"""``gearlife upload DIR --aircraft REG``: an airline integration's bulk upload of QAR files over the HTTP API.

Every file is hashed (SHA-256) and sent as ``POST /v1/aircraft/{id}/flights``. A file the API has
accepted (new, 202, or already known, 200) is appended to a journal in the directory at once, so an
interrupted run resumes by skipping the files whose hash the journal holds for that API and
aircraft. Connection failures, timeouts, 429 and 5xx answers are retried with exponential backoff
(honouring ``Retry-After``); any other answer is final. Only ``httpx`` and ``tqdm`` are loaded.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import httpx

JOURNAL = ".gearlife-upload.jsonl"
#: recorder file suffixes uploaded by default (the API detects the format from the content)
QAR_PATTERNS = ("*.h5", "*.hdf5", "*.h5.gz", "*.hdf5.gz", "*.csv", "*.csv.gz", "*.parquet")
#: files ``gearlife synth`` writes beside its QAR files that are not flight data (the simulator's truth,
#: ``models.synth.dataset``): a folder it made is uploaded as it is
NOT_FLIGHT_DATA = ("*.truth.h5",)
RETRY_STATUS = frozenset({429, 500, 502, 503, 504})
MAX_RETRY_AFTER_S = 60.0


class UploadError(Exception):
    """The upload cannot start (unknown aircraft, refused key, unreachable API); the message says why."""


@dataclass(frozen=True)
class FileResult:
    """What became of one file: ``outcome`` accepted | duplicate | skipped | rejected | failed."""

    path: Path
    outcome: str
    flight_id: int | None = None
    reason: str = ""


def sha256_of(path: Path, chunk: int = 1 << 20) -> str:
    """Hex SHA-256 of a file's content, read in chunks."""
    digest = hashlib.sha256()
    with path.open("rb") as fh:
        while block := fh.read(chunk):
            digest.update(block)
    return digest.hexdigest()


def qar_files(directory: Path, patterns: tuple[str, ...] = QAR_PATTERNS) -> list[Path]:
    """Regular, non-hidden files of ``directory`` matching any of ``patterns`` (not :data:`NOT_FLIGHT_DATA`),
    sorted by name."""
    found = {p for pattern in patterns for p in directory.glob(pattern) if p.is_file() and not p.name.startswith(".")}
    return sorted(p for p in found if not any(p.match(skipped) for skipped in NOT_FLIGHT_DATA))


class Journal:
    """Append-only record (JSON lines) of the files an API accepted for an aircraft, keyed by SHA-256."""

    def __init__(self, path: Path, api: str, registration: str) -> None:
        self.path, self.api, self.registration = path, api, registration
        self.accepted: dict[str, int] = {}
        if path.exists():
            for line in path.read_text().splitlines():
                try:
                    entry = json.loads(line)
                except json.JSONDecodeError:
                    continue  # a line cut short by an interruption
                if entry.get("api") == api and entry.get("aircraft") == registration:
                    self.accepted[entry["sha256"]] = entry["flight_id"]

    def record(self, sha256: str, name: str, flight_id: int) -> None:
        entry = {"api": self.api, "aircraft": self.registration, "sha256": sha256, "file": name, "flight_id": flight_id}
        with self.path.open("a") as fh:
            fh.write(json.dumps(entry) + "\n")
        self.accepted[sha256] = flight_id


def problem_reason(response: httpx.Response) -> str:
    """``<status> <title>: <detail>`` from an RFC 9457 problem body (or the status line)."""
    try:
        body = response.json()
    except ValueError:
        body = {}
    if not isinstance(body, dict):
        body = {}
    title = body.get("title") or response.reason_phrase
    detail = body.get("detail")
    return f"{response.status_code} {title}" + (f": {detail}" if detail else "")


def _retry_delay(response: httpx.Response | None, attempt: int, backoff: float) -> float:
    delay = backoff * 2**attempt
    if response is not None and (after := response.headers.get("Retry-After", "")).isdigit():
        delay = max(delay, min(float(after), MAX_RETRY_AFTER_S))
    return delay


def send_with_retries(
    send: Callable[[], httpx.Response], retries: int, backoff: float, sleep: Callable[[float], None] = time.sleep
) -> httpx.Response:
    """``send()`` until it answers other than 429/5xx or ``retries`` retries are spent; the last answer,
    or the last transport error raised."""
    for attempt in range(retries + 1):
        try:
            response = send()
        except httpx.TransportError:
            if attempt == retries:
                raise
            sleep(_retry_delay(None, attempt, backoff))
            continue
        if response.status_code not in RETRY_STATUS or attempt == retries:
            return response
        sleep(_retry_delay(response, attempt, backoff))
    raise AssertionError("unreachable")  # pragma: no cover


def find_aircraft(client: httpx.Client, registration: str, retries: int, backoff: float) -> int:
    """Id of the operator's aircraft ``registration``; raises :class:`UploadError`."""
    try:
        response = send_with_retries(
            lambda: client.get("/v1/aircraft", params={"registration": registration}), retries, backoff
        )
    except httpx.TransportError as exc:
        raise UploadError(f"API at {client.base_url} not reachable: {exc}") from None
    if response.status_code != 200:
        raise UploadError(f"cannot look up aircraft {registration}: {problem_reason(response)}")
    items = response.json()["items"]
    if not items:
        raise UploadError(f"no aircraft {registration} for this API key's operator")
    return int(items[0]["id"])


def upload_file(
    client: httpx.Client, aircraft_id: int, path: Path, retries: int, backoff: float, sleep: Callable[[float], None]
) -> FileResult:
    """Upload one file: accepted (202), duplicate (200), rejected (other answers) or failed (no answer)."""

    def send() -> httpx.Response:
        with path.open("rb") as fh:
            return client.post(
                f"/v1/aircraft/{aircraft_id}/flights", files={"file": (path.name, fh, "application/octet-stream")}
            )

    try:
        response = send_with_retries(send, retries, backoff, sleep)
    except httpx.TransportError as exc:
        return FileResult(path, "failed", reason=f"no answer after {retries} retries: {exc!r}")
    if response.status_code in (200, 202):
        flight_id = int(response.json()["flight_id"])
        return FileResult(path, "accepted" if response.status_code == 202 else "duplicate", flight_id)
    outcome = "failed" if response.status_code in RETRY_STATUS else "rejected"
    return FileResult(path, outcome, reason=problem_reason(response))


def upload_directory(
    client: httpx.Client,
    directory: Path,
    registration: str,
    retries: int = 5,
    backoff: float = 0.5,
    sleep: Callable[[float], None] = time.sleep,
    progress: Callable[[Path, int], None] | None = None,
) -> Iterator[FileResult]:
    """Upload every QAR file of ``directory`` for aircraft ``registration`` through ``client`` (its
    ``base_url`` is the API, its headers carry the key); yields each file's result as it is known.

    ``progress(path, size)`` is called after each file. Files the journal holds are ``skipped``.
    """
    aircraft_id = find_aircraft(client, registration, retries, backoff)
    journal = Journal(directory / JOURNAL, str(client.base_url), registration)
    for path in qar_files(directory):
        digest = sha256_of(path)
        if digest in journal.accepted:
            result = FileResult(path, "skipped", journal.accepted[digest], "accepted in an earlier run")
        else:
            result = upload_file(client, aircraft_id, path, retries, backoff, sleep)
            if result.flight_id is not None:
                journal.record(digest, path.name, result.flight_id)
        if progress is not None:
            progress(path, path.stat().st_size)
        yield result


def run(
    directory: Path, registration: str, url: str, api_key: str, retries: int, backoff: float, timeout: float
) -> int:
    """The command: upload with a progress bar, one line per file, a summary; the exit code (0 when
    nothing was rejected or failed, 1 otherwise, 2 when the upload could not start)."""
    import typer
    from tqdm import tqdm

    from app.config import get_settings

    files = qar_files(directory)
    headers = {get_settings().api_key_header: api_key}
    counts = dict.fromkeys(("accepted", "duplicate", "skipped", "rejected", "failed"), 0)
    with (
        httpx.Client(base_url=url, headers=headers, timeout=timeout) as client,
        tqdm(
            total=sum(p.stat().st_size for p in files),
            unit="B",
            unit_scale=True,
            desc="upload",
            leave=False,
            disable=None,
        ) as bar,
    ):
        try:
            for result in upload_directory(
                client, directory, registration, retries, backoff, progress=lambda _, size: bar.update(size)
            ):
                counts[result.outcome] += 1
                flight = f" flight {result.flight_id}" if result.flight_id is not None else ""
                reason = f" ({result.reason})" if result.reason else ""
                bar.write(f"{result.outcome:9} {result.path.name}{flight}{reason}")
        except UploadError as exc:
            typer.echo(f"error: {exc}", err=True)
            return 2
    typer.echo(", ".join(f"{n} {what}" for what, n in counts.items()) + f" of {len(files)} files in {directory}")
    return 1 if counts["rejected"] or counts["failed"] else 0
