"""The computed read views (fatigue per component and per gear, the fleet page, the FI history, the log card and the
aircraft list) build their JSON from database rows without the response models: each body is exactly what its
documented model makes of it, its figures are the stored rows', and a write shows in the next read (the read cache
on), through a late landing, a swap and a log-card correction."""

from __future__ import annotations

from datetime import timedelta

import pytest
from pydantic import BaseModel
from sqlalchemy import select

from app.fatigue.schemas import ComponentFatigue, FatigueHistoryPoint, GearFatigue
from app.fatigue.tables import ComponentFatigueState, DamageContribution, FatigueResult
from app.fleet.schemas import AircraftRead, LogCardRead
from app.fleet.tables import LogCardEntry
from app.pagination import Page
from tests.app.test_processing_fatigue import T0, Fleet


def read(client, tenant, url: str, model: type[BaseModel]) -> dict:
    """The body of ``GET url``, checked to be exactly what ``model`` makes of it (no field missing, added or of
    another type)."""
    response = client.get(url, headers=tenant.headers)
    assert response.status_code == 200, response.text
    assert response.headers["content-type"] == "application/json"
    body = response.json()
    assert model.model_validate(body).model_dump(mode="json") == body
    return body


def stored(session, component_id: int) -> FatigueResult:
    session.expire_all()
    state = session.scalars(select(ComponentFatigueState).where(ComponentFatigueState.component_id == component_id))
    return session.get_one(FatigueResult, state.one().result_id)


def check_views(client, tenant, session, fleet: Fleet, fitted_id: int, removed_id: int) -> None:
    """Every view of the fleet against the stored rows: ``fitted_id`` at MLG-L now, ``removed_id`` fitted nowhere."""
    gear = read(client, tenant, f"/v1/aircraft/{fleet.aircraft.id}/gears/MLG-L/fatigue", GearFatigue)
    fitted = read(client, tenant, f"/v1/components/{fitted_id}/fatigue", ComponentFatigue)
    removed = read(client, tenant, f"/v1/components/{removed_id}/fatigue", ComponentFatigue)
    assert fitted["installed"] == {"aircraft_id": fleet.aircraft.id, "registration": "D-AGLA", "position": "MLG-L"}
    assert removed["installed"] is None
    assert gear["component_id"] == fitted_id and gear["fatigue"] == fitted["fatigue"]
    for view in (fitted, removed):
        result = stored(session, view["component_id"])
        counted = result.flight_cycles > 0  # before the first landing the figures are null
        assert view["fatigue"]["flight_cycles"] == result.flight_cycles
        assert view["fatigue"]["d_lg"] == (result.d_lg if counted else None)
        assert view["fatigue"]["fatigue_index"] == (result.fatigue_index if counted else None)
        assert view["fatigue"]["computed_at"] == result.computed_at.isoformat().replace("+00:00", "Z")
    empty = read(client, tenant, f"/v1/aircraft/{fleet.aircraft.id}/gears/NLG/fatigue", GearFatigue)
    assert (empty["component_id"], empty["fatigue"], empty["hard_landings"]) == (None, None, 0)

    page = read(client, tenant, "/v1/fleet/gears?sort=fatigue_index_with_imputed", Page[GearFatigue])
    assert [g["position"] for g in page["items"]] == ["MLG-L", "NLG", "MLG-R"]  # sorted, empty ones last
    assert page["items"][0] == gear and page["total"] == 3 and page["next"] is None
    first = client.get("/v1/fleet/gears?limit=1&position=MLG-L&min_fatigue_index=0", headers=tenant.headers)
    assert first.json()["items"] == [gear] and first.json()["total"] == 1 and "Link" not in first.headers
    paged = client.get("/v1/fleet/gears?limit=1&status=no_data", headers=tenant.headers)  # the two empty ones
    assert [g["position"] for g in paged.json()["items"]] == ["NLG"] and paged.json()["total"] == 2
    assert paged.json()["next"] == "/v1/fleet/gears?status=no_data&limit=1&offset=1"
    assert paged.headers["Link"] == '</v1/fleet/gears?status=no_data&limit=1&offset=1>; rel="next"'
    last = client.get(paged.json()["next"], headers=tenant.headers).json()
    assert [g["position"] for g in last["items"]] == ["MLG-R"] and last["next"] is None
    # totals counted without the fatigue rows (no filter on them) and with them agree
    by_aircraft = client.get(f"/v1/fleet/gears?aircraft_id={fleet.aircraft.id}&limit=2", headers=tenant.headers)
    assert [g["position"] for g in by_aircraft.json()["items"]] == ["MLG-L", "NLG"]
    assert by_aircraft.json()["total"] == 3 and "Link" in by_aircraft.headers
    limit = gear["fatigue"]["governing_limit"]
    for query, total in (("position=NLG", 1), ("registration=D-AGLZ", 0), (f"governing_limit={limit}", 1)):
        assert client.get(f"/v1/fleet/gears?{query}", headers=tenant.headers).json()["total"] == total, query

    history = read(client, tenant, f"/v1/components/{fitted_id}/fatigue/history?limit=2", Page[FatigueHistoryPoint])
    rows = session.scalars(
        select(DamageContribution).where(DamageContribution.component_id == fitted_id).order_by("sequence")
    ).all()
    assert history["total"] == len(rows) == fitted["fatigue"]["flight_cycles"]
    assert [(p["flight_cycles"], p["flight_id"], p["d_lg"]) for p in history["items"]] == [
        (r.sequence + 1, r.flight_id, r.d_lg) for r in rows[:2]
    ]

    for component_id, installed in ((fitted_id, True), (removed_id, False)):
        card = read(client, tenant, f"/v1/components/{component_id}/log-card", LogCardRead)
        entries = session.scalars(
            select(LogCardEntry)
            .where(LogCardEntry.component_id == component_id)
            .order_by(LogCardEntry.performed_at, LogCardEntry.id)
        ).all()
        successors = {e.supersedes_id: e.id for e in session.scalars(select(LogCardEntry)) if e.supersedes_id}
        assert [(e["id"], e["superseded_by_id"], e["position"]) for e in card["entries"]] == [
            (e.id, successors.get(e.id), e.position) for e in entries
        ]
        assert (card["current_installation"] is not None) == installed and card["component"]["id"] == component_id
        assert card["remaining_cycles"] == card["component"]["life_limit_cycles"] - card["cycles_since_new"]

    aircraft = read(client, tenant, "/v1/aircraft", Page[AircraftRead])
    assert [a["id"] for a in aircraft["items"]] == [fleet.aircraft.id]
    assert [p["position"] for p in aircraft["items"][0]["gear_positions"]] == ["NLG", "MLG-L", "MLG-R"]


@pytest.fixture
def fleet(db_session, tenant, settings) -> Fleet:
    return Fleet(db_session, tenant.operator_id, settings.resolved_storage_dir)


def test_the_read_views_follow_a_late_landing_a_swap_and_a_correction(client, tenant, db_session, fleet) -> None:
    first, second = fleet.component("S1"), fleet.component("S2", cycles_since_new_at_induction=300)
    fleet.entry(first, "install", T0 - timedelta(days=1), 0)
    for i in (0, 1, 3):
        fleet.landing(i)
    fleet.sync(first), fleet.sync(second)
    check_views(client, tenant, db_session, fleet, first.id, second.id)  # read cache on: kept answers from here

    fleet.landing(2)  # late: before landing 3
    fleet.sync(first)
    assert read(client, tenant, f"/v1/components/{first.id}/fatigue", ComponentFatigue)["fatigue"]["flight_cycles"] == 4
    check_views(client, tenant, db_session, fleet, first.id, second.id)

    removal = fleet.entry(first, "remove", T0 + timedelta(hours=2, minutes=30), 3)
    install = fleet.entry(second, "install", T0 + timedelta(hours=2, minutes=30), 3)
    fleet.sync(first), fleet.sync(second)
    check_views(client, tenant, db_session, fleet, second.id, first.id)
    assert stored(db_session, second.id).flight_cycles == 1  # landing 3

    # the swap was really done an hour earlier: both entries corrected, landing 2 moves to S2
    fleet.entry(first, "remove", T0 + timedelta(hours=1, minutes=30), 2, supersedes=removal)
    fleet.entry(second, "install", T0 + timedelta(hours=1, minutes=30), 2, supersedes=install)
    fleet.sync(first), fleet.sync(second)
    fatigue = read(client, tenant, f"/v1/components/{second.id}/fatigue", ComponentFatigue)["fatigue"]
    assert fatigue["flight_cycles"] == 2 and fatigue["coverage"]["cycles_before_monitoring"] == 300
    check_views(client, tenant, db_session, fleet, second.id, first.id)


def test_the_read_views_keep_tenants_apart(client, tenant, other_tenant, db_session, fleet) -> None:
    gear = fleet.component("S1")
    fleet.entry(gear, "install", T0 - timedelta(days=1), 0)
    fleet.landing(0)
    fleet.sync(gear)
    for url in (
        f"/v1/components/{gear.id}/fatigue",
        f"/v1/components/{gear.id}/fatigue/history",
        f"/v1/components/{gear.id}/log-card",
        f"/v1/aircraft/{fleet.aircraft.id}/gears/MLG-L/fatigue",
    ):
        assert client.get(url, headers=tenant.headers).status_code == 200
        refused = client.get(url, headers=other_tenant.headers)
        assert refused.status_code == 404 and refused.headers["content-type"] == "application/problem+json"
    for url in ("/v1/fleet/gears", "/v1/aircraft"):
        assert client.get(url, headers=other_tenant.headers).json()["items"] == []
