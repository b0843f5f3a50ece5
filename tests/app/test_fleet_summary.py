"""The fleet summary (``GET /v1/fleet/gears``): sorted by the figures including imputed damage, filtered by
status, and the read summaries the pipeline keeps at damage commit."""

from __future__ import annotations

from datetime import timedelta

import numpy as np
import pytest

from app.fatigue.service import IMPUTATION_SAMPLE
from tests.app.test_processing_fatigue import T0, Fleet


@pytest.fixture
def two_gears(client, tenant, settings, db_session):
    """D-AGLA's MLG-L strut, new when monitoring began, and D-AGLB's, inducted at 5,000 cycles (one cycle
    short of its life limit after three landings), three observed landings each; the other positions empty."""
    gears = {}
    for n, (registration, inducted, limit) in enumerate((("D-AGLA", 0, 60000), ("D-AGLB", 5000, 5002))):
        fleet = Fleet(db_session, tenant.operator_id, settings.resolved_storage_dir, registration)
        gear = fleet.component(f"S{n}", cycles_since_new_at_induction=inducted, life_limit_cycles=limit)
        fleet.entry(gear, "install", T0 - timedelta(days=1), 0)
        for i in range(3):
            fleet.landing(10 * n + i)
        fleet.sync(gear)
        gears[registration] = gear.id
    return gears


def fleet_page(client, tenant, **params):
    return client.get("/v1/fleet/gears", params=params, headers=tenant.headers).raise_for_status().json()


def test_the_fleet_sorts_by_the_fatigue_including_imputed_damage(client, tenant, two_gears) -> None:
    items = fleet_page(client, tenant, sort="fatigue_index_with_imputed")["items"]
    fitted = [g for g in items if g["component_id"] is not None]
    assert [g["component_id"] for g in items[:2]] == [two_gears["D-AGLB"], two_gears["D-AGLA"]]  # empty ones last
    assert all(g["component_id"] is None for g in items[2:]) and len(items) == 6
    new, used = fitted[1]["fatigue"], fitted[0]["fatigue"]
    assert new["coverage"]["imputed_damage"] == 0.0  # every cycle observed: nothing imputed, FI unchanged
    assert new["coverage"]["fatigue_index_with_imputed"] == pytest.approx(new["fatigue_index"], rel=1e-12)
    # eq. 8 in SQL (sortable) against the library's remaining_flight_cycles, which the observed figure comes from
    assert new["coverage"]["remaining_flight_cycles_with_imputed"] == pytest.approx(
        new["remaining_flight_cycles"], rel=1e-12
    )
    assert used["coverage"]["cycles_before_monitoring"] == 5000
    assert used["coverage"]["fatigue_index_with_imputed"] > used["fatigue_index"]
    ascending = fleet_page(client, tenant, sort="fatigue_index_with_imputed", order="asc")["items"]
    assert [g["component_id"] for g in ascending[:2]] == [two_gears["D-AGLA"], two_gears["D-AGLB"]]
    by_remaining = fleet_page(client, tenant, sort="remaining_flight_cycles_with_imputed", order="asc")["items"]
    assert [g["component_id"] for g in by_remaining[:2]] == [two_gears["D-AGLB"], two_gears["D-AGLA"]]
    remaining = [g["fatigue"]["coverage"]["remaining_flight_cycles_with_imputed"] for g in by_remaining[:2]]
    assert remaining == sorted(remaining)


def test_the_fleet_is_filtered_by_status(client, tenant, two_gears) -> None:
    def ids(**params):
        page = fleet_page(client, tenant, coming_due_remaining_cycles=0, **params)
        return [g["component_id"] for g in page["items"]], page["total"]

    new = fleet_page(client, tenant, registration="D-AGLA", position="MLG-L")["items"][0]["fatigue"]
    assert ids(status="exceeded") == ([two_gears["D-AGLB"]], 1)  # 5,003 cycles since new of 5,002
    assert ids(status="no_data") == ([None] * 4, 4)
    assert ids(status="ok", coming_due_fatigue_index=min(1.0, 2 * new["fatigue_index"])) == ([two_gears["D-AGLA"]], 1)
    assert ids(status="coming_due", coming_due_fatigue_index=new["fatigue_index"] / 2) == ([two_gears["D-AGLA"]], 1)
    assert ids(status="coming_due", coming_due_fatigue_index=min(1.0, 2 * new["fatigue_index"]))[1] == 0
    near_end = fleet_page(client, tenant, status="coming_due", coming_due_remaining_cycles=10**9)
    assert [g["component_id"] for g in near_end["items"]] == [two_gears["D-AGLA"]]  # by remaining cycles
    refused = client.get("/v1/fleet/gears", params={"status": "due"}, headers=tenant.headers)
    assert refused.status_code == 422


def test_the_imputed_rate_is_the_percentile_of_the_part_numbers_landings(client, tenant, two_gears) -> None:
    increments = []
    for component_id in two_gears.values():
        history = client.get(f"/v1/components/{component_id}/fatigue/history", headers=tenant.headers).json()
        increments += [p["damage_increment"] for p in history["items"]]
    assert len(increments) == 6 < IMPUTATION_SAMPLE
    for component_id in two_gears.values():
        coverage = client.get(f"/v1/components/{component_id}/fatigue", headers=tenant.headers).json()["fatigue"][
            "coverage"
        ]
        assert coverage["imputed_damage_per_landing"] == pytest.approx(np.percentile(increments, 95), rel=1e-12)
    gear = client.get(f"/v1/aircraft/{_aircraft(client, tenant, 'D-AGLB')}/gears/MLG-L/fatigue", headers=tenant.headers)
    assert gear.json()["fatigue"]["coverage"]["imputation"] == "P95 of 6 observed landings of P/N 201-MLG"


def _aircraft(client, tenant, registration: str) -> int:
    page = client.get("/v1/aircraft", params={"registration": registration}, headers=tenant.headers).json()
    return page["items"][0]["id"]


def test_a_cycle_reading_on_one_strut_reaches_the_other_struts_of_the_aircraft(
    client, tenant, settings, db_session
) -> None:
    from app.db import get_sessionmaker
    from app.processing.jobs import run_job
    from app.processing.service import RECOMPUTE_STEPS
    from tests.app.test_processing_api import recompute_jobs

    fleet = Fleet(db_session, tenant.operator_id, settings.resolved_storage_dir)
    left, right = fleet.component("L"), fleet.component("R")

    def log(component, event: str, position: str, at, cycles: int) -> None:
        entry = {"event": event, "aircraft_id": fleet.aircraft.id, "position": position, "aircraft_cycles": cycles}
        url = f"/v1/components/{component.id}/log-card"
        client.post(url, json={**entry, "performed_at": at.isoformat()}, headers=tenant.headers).raise_for_status()

    def run_recomputes() -> None:
        for job in recompute_jobs(db_session):
            if job.status == "queued":
                assert run_job(get_sessionmaker(), RECOMPUTE_STEPS, job.id, "t-1") == "succeeded"

    log(left, "install", "MLG-L", T0 - timedelta(days=1), 0)
    log(right, "install", "MLG-R", T0 - timedelta(days=1), 0)
    run_recomputes()
    log(left, "remove", "MLG-L", T0 + timedelta(hours=5), 10)  # the aircraft has flown 10 cycles: the right strut too
    assert {job.component_id for job in recompute_jobs(db_session) if job.status == "queued"} == {left.id, right.id}
    run_recomputes()
    body = client.get(f"/v1/components/{right.id}/fatigue", headers=tenant.headers).raise_for_status().json()
    assert body["fatigue"]["cycles_since_new"] == 10
    assert (body["fatigue"]["coverage"]["log_card_cycles"], body["fatigue"]["coverage"]["landings_without_data"]) == (
        10,
        10,
    )


def test_a_strut_past_its_certified_life_is_exceeded_before_any_landing_is_counted(
    client, tenant, settings, db_session
) -> None:
    """Certified life does not need flight data: a strut inducted past its life limit, no landing observed yet,
    is ``exceeded``, not ``no_data`` (the dashboard's rule is the same)."""
    fleet = Fleet(db_session, tenant.operator_id, settings.resolved_storage_dir, "D-AGLC")
    strut = fleet.component("S9", cycles_since_new_at_induction=6000, life_limit_cycles=5000)
    fleet.entry(strut, "install", T0 - timedelta(days=1), 0)
    fleet.sync(strut)
    gear = fleet_page(client, tenant, registration="D-AGLC", position="MLG-L")["items"][0]
    assert gear["fatigue"]["certified_life_remaining"] <= 0 and gear["fatigue"]["fatigue_index"] is None
    exceeded = fleet_page(client, tenant, status="exceeded")["items"]
    assert [g["component_id"] for g in exceeded] == [strut.id]
    assert strut.id not in [g["component_id"] for g in fleet_page(client, tenant, status="no_data")["items"]]


@pytest.fixture
def three_gears(client, tenant, settings, db_session):
    """Three aircraft of two types, each with an MLG-L strut: (registration, inducted at, life limit, landings by
    their load seeds) such that the sort keys order them differently: D-AGLA (0, 10**9, two heavy landings: the
    highest FI, its fatigue life governs), D-AGLB (5000, 5010, four light ones: certified life nearly spent),
    D-AGLC (100, 10**8, one light one)."""
    for n, (registration, inducted, limit, seeds) in enumerate(
        (("D-AGLA", 0, 10**9, (4, 10)), ("D-AGLB", 5000, 5010, (3, 11, 25, 32)), ("D-AGLC", 100, 10**8, (34,)))
    ):
        fleet = Fleet(db_session, tenant.operator_id, settings.resolved_storage_dir, registration)
        fleet.aircraft.aircraft_type = "A321" if registration == "D-AGLC" else "A320"
        gear = fleet.component(f"S{n}", cycles_since_new_at_induction=inducted, life_limit_cycles=limit)
        fleet.entry(gear, "install", T0 - timedelta(days=1), 0)
        for seed in seeds:
            fleet.landing(seed)
        fleet.sync(gear)


@pytest.mark.parametrize(
    "sort",
    ["fatigue_index", "remaining_cycles", "remaining_flight_cycles", "certified_life_remaining", "flight_cycles"],
)
def test_the_fleet_sorts_by_each_figure_both_ways_with_empty_positions_last(client, tenant, three_gears, sort) -> None:
    for order in ("asc", "desc"):
        items = fleet_page(client, tenant, sort=sort, order=order, limit=200)["items"]
        assert len(items) == 9  # three positions of three aircraft
        values = [None if g["fatigue"] is None else g["fatigue"][sort] for g in items]
        assert values[3:] == [None] * 6, values  # NLG and MLG-R are empty: nulls last
        assert values[:3] == sorted(values[:3], reverse=order == "desc"), (order, values)
        assert len(set(values[:3])) == 3


def test_the_fleet_is_filtered_by_type_governing_limit_and_fatigue_index(client, tenant, three_gears) -> None:
    def registrations(**params) -> list[str]:
        items = fleet_page(client, tenant, position="MLG-L", sort="registration", order="asc", **params)["items"]
        return [g["registration"] for g in items]

    assert registrations(aircraft_type="A321") == ["D-AGLC"]
    assert registrations(aircraft_type="A320") == ["D-AGLA", "D-AGLB"]
    every = fleet_page(client, tenant, position="MLG-L", limit=200)["items"]
    by_limit = {g["registration"]: g["fatigue"]["governing_limit"] for g in every}
    for limit in ("fatigue", "certified_life"):
        assert registrations(governing_limit=limit) == sorted(r for r, v in by_limit.items() if v == limit)
    assert (by_limit["D-AGLA"], by_limit["D-AGLB"]) == ("fatigue", "certified_life")
    indices = sorted(g["fatigue"]["fatigue_index"] for g in every)
    assert registrations(min_fatigue_index=indices[1]) == sorted(
        g["registration"] for g in every if g["fatigue"]["fatigue_index"] >= indices[1]
    )
    assert len(registrations(min_fatigue_index=indices[1])) == 2
