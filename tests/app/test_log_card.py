"""Log-card rules and cycles since new, through the API; expected numbers are worked out by hand."""

from __future__ import annotations

import threading

import pytest

COMPONENT = {"part_number": "201587001", "life_limit_cycles": 50000, "cycles_since_new_at_induction": 1200}


@pytest.fixture
def fleet(client, tenant):
    """Two aircraft and three components of one operator."""

    def post(path, body):
        response = client.post(path, json=body, headers=tenant.headers)
        assert response.status_code == 201, response.text
        return response.json()["id"]

    return {
        "A": post("/v1/aircraft", {"registration": "D-AGLA", "msn": "1", "aircraft_type": "A320"}),
        "B": post("/v1/aircraft", {"registration": "D-AGLB", "msn": "2", "aircraft_type": "A320"}),
        **{c: post("/v1/components", {**COMPONENT, "serial_number": c}) for c in ("C1", "C2", "C3")},
    }


@pytest.fixture
def record(client, tenant, fleet):
    """``record(component, event, aircraft, position, date, cycles, expected=201, **extra) -> body``."""

    def post(component, event, aircraft, position, date, cycles, expected=201, **extra):
        body = {
            "event": event,
            "aircraft_id": fleet[aircraft],
            "position": position,
            "performed_at": f"{date}T12:00:00Z",
            "aircraft_cycles": cycles,
            **extra,
        }
        response = client.post(f"/v1/components/{fleet[component]}/log-card", json=body, headers=tenant.headers)
        assert response.status_code == expected, response.text
        if expected >= 400:
            assert response.headers["content-type"] == "application/problem+json"
        return response.json()

    return post


def log_card(client, tenant, fleet, component):
    response = client.get(f"/v1/components/{fleet[component]}/log-card", headers=tenant.headers)
    assert response.status_code == 200
    return response.json()


def test_cycles_since_new_over_closed_and_open_installations(client, tenant, fleet, record):
    assert log_card(client, tenant, fleet, "C1")["cycles_since_new"] == 1200
    record("C1", "install", "A", "MLG-L", "2024-01-01", 5000)
    record("C1", "remove", "A", "MLG-L", "2024-06-01", 5800, reason="scheduled overhaul")
    record("C2", "install", "A", "MLG-L", "2024-06-01", 5800)  # same instant as the removal: a swap
    record("C1", "install", "B", "NLG", "2024-07-01", 100)
    card = log_card(client, tenant, fleet, "C1")
    # 1200 at induction + (5800 - 5000) on A; the open stint on B has no later reading yet
    assert card["cycles_since_new"] == 2000
    assert card["current_installation"]["aircraft_id"] == fleet["B"]
    assert card["current_installation"]["position"] == "NLG"
    fitted = client.get(f"/v1/aircraft/{fleet['A']}", headers=tenant.headers).json()["fitted"]
    assert [(f["position"], f["component_id"]) for f in fitted] == [("MLG-L", fleet["C2"])]
    record("C3", "install", "B", "MLG-R", "2024-09-01", 400)  # a later cycle reading of aircraft B
    card = log_card(client, tenant, fleet, "C1")
    assert card["cycles_since_new"] == 1200 + 800 + (400 - 100)
    assert card["cycles_as_of"].startswith("2024-09-01T12:00:00")
    assert card["remaining_cycles"] == 50000 - 2300
    assert [e["event"] for e in card["entries"]] == ["install", "remove", "install"]
    assert log_card(client, tenant, fleet, "C2")["cycles_since_new"] == 1200


def test_position_holds_one_component_at_a_time(client, tenant, fleet, record):
    record("C1", "install", "A", "MLG-L", "2024-01-01", 5000)
    problem = record("C2", "install", "A", "MLG-L", "2024-02-01", 5100, expected=409)
    assert "occupied" in problem["detail"]
    # also when the overlap is recorded after the fact, in the past
    record("C1", "remove", "A", "MLG-L", "2024-06-01", 5800)
    record("C2", "install", "A", "MLG-L", "2023-12-01", 4900, expected=409)
    record("C2", "install", "A", "MLG-R", "2024-02-01", 5100)


def test_entries_of_one_component_at_the_same_instant_are_a_conflict(client, tenant, fleet, record):
    record("C1", "install", "A", "MLG-L", "2024-01-01", 5000)
    problem = record("C1", "remove", "A", "MLG-L", "2024-01-01", 5000, expected=409)
    assert problem["type"].endswith("log-card-conflict") and "same time" in problem["detail"]
    record("C1", "install", "B", "NLG", "2024-01-01", 100, expected=409)
    assert [e["event"] for e in log_card(client, tenant, fleet, "C1")["entries"]] == ["install"]


def test_component_sits_in_one_place_at_a_time(client, tenant, fleet, record):
    record("C1", "install", "A", "MLG-L", "2024-01-01", 5000)
    problem = record("C1", "install", "B", "NLG", "2024-02-01", 100, expected=409)
    assert "still installed" in problem["detail"]
    record("C1", "install", "A", "MLG-L", "2024-02-01", 5100, expected=409)


def test_removal_needs_a_matching_earlier_installation(client, tenant, fleet, record):
    problem = record("C1", "remove", "A", "MLG-L", "2024-01-01", 5000, expected=409)
    assert "without a preceding installation" in problem["detail"]
    record("C1", "install", "A", "MLG-L", "2024-01-01", 5000)
    record("C1", "remove", "A", "MLG-L", "2023-12-01", 4000, expected=409)  # before the installation
    record("C1", "remove", "A", "MLG-R", "2024-06-01", 5800, expected=409)  # other position
    record("C1", "remove", "B", "MLG-L", "2024-06-01", 5800, expected=409)  # other aircraft
    record("C1", "remove", "A", "MLG-L", "2024-06-01", 4999, expected=409)  # fewer cycles
    record("C1", "remove", "A", "MLG-L", "2024-06-01", 5800)


def test_aircraft_cycles_never_decrease(client, tenant, fleet, record):
    record("C1", "install", "A", "MLG-L", "2024-01-01", 5000)
    problem = record("C2", "install", "A", "NLG", "2024-02-01", 4000, expected=409)
    assert "aircraft cycles" in problem["detail"]
    record("C2", "install", "A", "NLG", "2023-12-01", 4000)  # earlier and fewer: consistent


def test_correction_supersedes_and_is_never_an_edit(client, tenant, fleet, record):
    wrong = record("C1", "install", "A", "MLG-L", "2024-01-01", 5000)
    record("C1", "remove", "A", "MLG-L", "2024-06-01", 5800)
    fixed = record(
        "C1",
        "install",
        "A",
        "MLG-L",
        "2024-01-01",
        4900,
        supersedes_id=wrong["id"],
        reason="aircraft cycles mis-transcribed from the tech log",
    )
    assert fixed["supersedes_id"] == wrong["id"]
    card = log_card(client, tenant, fleet, "C1")
    assert card["cycles_since_new"] == 1200 + (5800 - 4900)
    by_id = {e["id"]: e for e in card["entries"]}
    assert by_id[wrong["id"]]["aircraft_cycles"] == 5000  # the wrong entry is kept, unchanged
    assert by_id[wrong["id"]]["superseded_by_id"] == fixed["id"]
    assert by_id[fixed["id"]]["superseded_by_id"] is None
    # an entry is superseded once; later corrections correct the correction
    record("C1", "install", "A", "MLG-L", "2024-01-01", 4800, supersedes_id=wrong["id"], expected=409)
    # a correction must itself satisfy the rules (this one would overlap the removal)
    record("C1", "install", "A", "MLG-L", "2024-07-01", 4900, supersedes_id=fixed["id"], expected=409)
    # and must correct an entry of the same component
    other = record("C2", "install", "B", "NLG", "2024-01-01", 10)
    record("C1", "install", "A", "MLG-L", "2024-01-01", 4900, supersedes_id=other["id"], expected=404)
    entries = client.get("/v1/log-card-entries", params={"component_id": fleet["C1"]}, headers=tenant.headers).json()
    assert entries["total"] == 3
    assert (
        client.get(f"/v1/log-card-entries/{wrong['id']}", headers=tenant.headers).json()["superseded_by_id"]
        == fixed["id"]
    )


def test_log_card_entry_list_filters(client, tenant, fleet, record):
    record("C1", "install", "A", "MLG-L", "2024-01-01", 5000)
    record("C1", "remove", "A", "MLG-L", "2024-06-01", 5800)
    record("C2", "install", "B", "NLG", "2024-01-01", 10)
    get = lambda **params: client.get("/v1/log-card-entries", params=params, headers=tenant.headers).json()  # noqa: E731
    assert get()["total"] == 3
    assert get(aircraft_id=fleet["A"])["total"] == 2
    assert [e["event"] for e in get(event="remove")["items"]] == ["remove"]


@pytest.mark.parametrize(
    "change",
    [
        {"performed_at": "2024-01-01T12:00:00"},  # no timezone
        {"performed_at": "yesterday"},
        {"position": "MLG-C"},
        {"event": "repair"},
        {"aircraft_cycles": -1},
        {"aircraft_cycles": 2**31},
        {"aircraft_id": 2**40},
        {"reason": "x" * 2001},
    ],
)
def test_invalid_entries_are_422(client, tenant, fleet, change):
    body = {
        "event": "install",
        "aircraft_id": fleet["A"],
        "position": "NLG",
        "performed_at": "2024-01-01T12:00:00Z",
        "aircraft_cycles": 1,
        **change,
    }
    response = client.post(f"/v1/components/{fleet['C1']}/log-card", json=body, headers=tenant.headers)
    assert response.status_code == 422, response.text


def test_timestamps_in_other_zones_are_stored_as_utc(client, tenant, fleet, record):
    record("C1", "install", "A", "NLG", "2024-01-01", 1)
    body = {
        "event": "remove",
        "aircraft_id": fleet["A"],
        "position": "NLG",
        "performed_at": "2024-01-02T02:00:00+02:00",
        "aircraft_cycles": 3,
    }
    removal = client.post(f"/v1/components/{fleet['C1']}/log-card", json=body, headers=tenant.headers).json()
    utc = ("2024-01-02T00:00:00Z", "2024-01-02T00:00:00+00:00")
    assert removal["performed_at"] in utc
    stored = log_card(client, tenant, fleet, "C1")["entries"][1]
    assert stored["id"] == removal["id"] and stored["performed_at"] in utc


def test_log_card_writes_need_admin_scope(client, tenant_factory, fleet):
    reader = tenant_factory(scopes=("read", "upload"))
    body = {
        "event": "install",
        "aircraft_id": fleet["A"],
        "position": "NLG",
        "performed_at": "2024-01-01T12:00:00Z",
        "aircraft_cycles": 1,
    }
    assert client.post(f"/v1/components/{fleet['C1']}/log-card", json=body, headers=reader.headers).status_code == 403


def test_concurrent_installs_at_one_position_admit_exactly_one(settings, tenant, fleet):
    """Two writers race to fill the same position: the row locks serialise them, one wins."""
    from datetime import UTC, datetime

    from app.db import get_sessionmaker
    from app.fleet.schemas import LogCardEntryCreate
    from app.fleet.service import add_log_card_entry
    from app.problems import Problem

    barrier = threading.Barrier(2)
    outcomes: list[str] = []

    def install(component: str, day: int) -> None:
        data = LogCardEntryCreate(
            event="install",
            aircraft_id=fleet["A"],
            position="MLG-L",
            performed_at=datetime(2024, 1, day, tzinfo=UTC),
            aircraft_cycles=5000,
        )
        with get_sessionmaker()() as session:
            barrier.wait()
            try:
                add_log_card_entry(session, tenant.operator_id, fleet[component], data)
                outcomes.append("installed")
            except Problem as exc:
                outcomes.append(f"{exc.status}")

    threads = [threading.Thread(target=install, args=(c, d)) for c, d in (("C1", 1), ("C2", 1))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(outcomes) == ["409", "installed"]


def test_installation_in_force_attributes_a_time_to_the_fitted_component(settings, tenant, fleet, record, client):
    from datetime import UTC, datetime

    from app.db import get_sessionmaker
    from app.fleet.service import installation_in_force

    record("C1", "install", "A", "MLG-L", "2024-01-01", 5000)
    removal = record("C1", "remove", "A", "MLG-L", "2024-06-01", 5800)
    c2 = record("C2", "install", "A", "MLG-L", "2024-06-01", 5800)
    # correct the removal (same instant, more recent id) : the swap must still resolve to C2
    record("C1", "remove", "A", "MLG-L", "2024-06-01", 5800, supersedes_id=removal["id"], reason="certificate ref")
    position = client.get(f"/v1/aircraft/{fleet['A']}", headers=tenant.headers).json()["gear_positions"][1]
    assert position["position"] == "MLG-L"

    def fitted(day: str):
        with get_sessionmaker()() as session:
            entry = installation_in_force(session, position["id"], datetime.fromisoformat(day).replace(tzinfo=UTC))
            return entry.component_id if entry is not None else None

    assert fitted("2023-12-31T00:00:00") is None
    assert fitted("2024-03-01T00:00:00") == fleet["C1"]
    assert fitted("2024-06-01T12:00:00") == fleet["C2"] == c2["component_id"]
    assert fitted("2025-01-01T00:00:00") == fleet["C2"]
    record("C2", "remove", "A", "MLG-L", "2024-09-01", 6000)
    assert fitted("2024-10-01T00:00:00") is None


def test_entries_dated_in_the_future_are_refused(client, tenant, fleet):
    from datetime import timedelta

    from app.db import utcnow
    from app.fleet.schemas import CLOCK_SKEW

    def post(performed_at):
        body = {"event": "install", "aircraft_id": fleet["A"], "position": "NLG", "aircraft_cycles": 10}
        body["performed_at"] = performed_at.isoformat()
        return client.post(f"/v1/components/{fleet['C1']}/log-card", json=body, headers=tenant.headers)

    future = post(utcnow() + CLOCK_SKEW + timedelta(minutes=1))
    assert future.status_code == 422, future.text
    assert future.headers["content-type"] == "application/problem+json"
    assert "future" in future.text
    assert log_card(client, tenant, fleet, "C1")["entries"] == []
    assert post(utcnow() + CLOCK_SKEW / 2).status_code == 201  # within the clock-skew margin


def test_the_log_card_read_is_one_state_when_a_removal_commits_between_its_statements(
    db_session, operator_factory, settings
):
    """A removal committed (by another connection) just before the log card reads the aircraft's latest cycle
    reading: the answer is the state before it (fitted, cycles as of the installation) or after it (removed, cycles
    to the removal), never 'fitted, cycles counted to the removal' (what separate snapshots gave)."""
    from datetime import timedelta

    from sqlalchemy import event

    from app.db import get_read_engine, get_sessionmaker, run_read
    from app.fleet import service
    from app.fleet.tables import LogCardEntry
    from tests.app.test_processing_fatigue import T0, Fleet

    operator = operator_factory()
    fleet = Fleet(db_session, operator.id, settings.resolved_storage_dir)
    strut = fleet.component("S1")
    install = fleet.entry(strut, "install", T0, 100)
    committed = []

    def remove_first(_conn, _cursor, statement, *_args) -> None:
        if "ORDER BY log_card_entries.performed_at DESC" in statement and not committed:  # the latest reading
            committed.append(True)
            with get_sessionmaker()() as writer:
                writer.add(
                    LogCardEntry(
                        component_id=strut.id,
                        event="remove",
                        aircraft_id=fleet.aircraft.id,
                        gear_position_id=fleet.positions["MLG-L"].id,
                        performed_at=T0 + timedelta(days=30),
                        aircraft_cycles=300,
                    )
                )
                writer.commit()

    engine = get_read_engine()
    event.listen(engine, "before_cursor_execute", remove_first)
    try:
        card = run_read(service.get_log_card, operator.id, strut.id)
    finally:
        event.remove(engine, "before_cursor_execute", remove_first)
    assert committed
    fitted = {"aircraft_id": fleet.aircraft.id, "position": "MLG-L", "installed_at": T0, "install_entry_id": install.id}
    assert (card["current_installation"], card["cycles_since_new"]) in (
        (fitted, 0),
        (None, 200),
    ), card
    after = run_read(service.get_log_card, operator.id, strut.id)
    assert (after["current_installation"], after["cycles_since_new"]) == (None, 200)
