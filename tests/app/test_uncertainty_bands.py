"""Monte Carlo bands in the service (app.uncertainty): per component the order statistic of per-sample sums over
its counted landings, exactly once, and the band on the fatigue and flight views.

Landings are stored directly as the observer stage leaves them (``tests.app.test_processing_fatigue.Fleet``) and
their per-sample damages are made up by this test with common random numbers (one factor per sample shared by
every landing, times a landing's own scatter); the truth is this test's own sums, sorts and products.
"""

from __future__ import annotations

import threading
import time
from datetime import timedelta

import numpy as np
import pytest
from sqlalchemy import func, select

from app.fatigue.tables import DamageContribution, FatigueResult
from app.processing.engine import current_versions
from app.processing.tables import ObservedLanding
from app.uncertainty.service import band_config, refresh_component_bands
from app.uncertainty.tables import ComponentBand, LandingBand
from models.fatigue import remaining_flight_cycles
from models.observer import load_uncertainty_specification
from tests.app.test_processing_fatigue import T0, Fleet

SAMPLES = 5  # a band of 5 is min, median and max: the truth below sorts and picks


@pytest.fixture
def banded(reconfigure, settings):
    return reconfigure(uncertainty_samples=SAMPLES)


@pytest.fixture
def fleet(banded, db_session, tenant) -> Fleet:
    return Fleet(db_session, tenant.operator_id, banded.resolved_storage_dir)


def test_the_service_bands_draw_from_the_shipped_specification(banded):
    """Without ``GEARLIFE_UNCERTAINTY_SPECIFICATION`` the bands draw from the library's default (the version whose
    coverage models/observer/README.md reports, tests/models/observer/test_uncertainty.py) and name it."""
    shipped = load_uncertainty_specification()
    config = band_config(current_versions())
    assert config is not None and config.specification_path is None
    assert config.band_version.startswith(f"{shipped.name}-{shipped.version}+n{SAMPLES}+")


FACTORS = np.array([0.7, 1.3, 0.95, 1.1, 0.85])  # per sample, common to every landing (common random numbers)


def add_band(fleet: Fleet, landing: ObservedLanding, nominal: float, seed: int) -> np.ndarray:
    """A landing band of MLG-L with per-sample damage ``nominal * FACTORS * scatter``; returns the samples."""
    versions = current_versions()
    config = band_config(versions)
    assert config is not None
    scatter = np.random.default_rng(seed).uniform(0.7, 1.3, SAMPLES)
    damage = nominal * FACTORS * scatter
    fleet.session.add(
        LandingBand(
            landing_id=landing.id,
            flight_id=landing.flight_id,
            position="MLG-L",
            model_version=versions.model_version,
            band_version=config.band_version,
            samples=SAMPLES,
            failed_samples=0,
            nominal_damage=nominal,
            damage=damage.tolist(),
            peaks={"Fz": (1.0e5 * FACTORS).tolist()},
            peak_bands={"Fz": {"p5": 0.7e5, "p50": 0.95e5, "p95": 1.3e5}},
            damage_ratio_band={"p5": 0.7, "p50": 0.95, "p95": 1.3},
            cpu_s=1.0,
        )
    )
    fleet.session.commit()
    return damage


def truth(nominal: list[float], samples: list[np.ndarray]) -> tuple[float, float, float]:
    """min, median, max over samples of sum(samples) / sum(nominal)."""
    q = np.sort(np.sum(samples, axis=0) / np.sum(nominal))
    return float(q[0]), float(q[SAMPLES // 2]), float(q[-1])


def refresh(fleet: Fleet, *components) -> None:
    refresh_component_bands(fleet.session, [c.id for c in components], current_versions())
    fleet.session.commit()


def band_row(fleet: Fleet, component) -> ComponentBand:
    return fleet.session.scalars(select(ComponentBand).where(ComponentBand.component_id == component.id)).one()


def test_component_band_is_the_order_statistic_of_per_sample_sums(fleet: Fleet) -> None:
    gear = fleet.component("S1")
    fleet.entry(gear, "install", T0 - timedelta(days=1), 0)
    nominal, samples = [], []
    for index in range(4):
        landing = fleet.landing(index)
        nominal.append(1e-6 * (index + 1))
        samples.append(add_band(fleet, landing, nominal[-1], seed=index))
    fleet.sync(gear)
    refresh(fleet, gear)
    row = band_row(fleet, gear)
    assert (row.ratio_p5, row.ratio_p50, row.ratio_p95) == pytest.approx(truth(nominal, samples), rel=1e-12)
    assert (row.samples, row.landings_covered, row.landings_counted) == (SAMPLES, 4, 4)
    # not a sum of per-landing quantiles, which is wider
    quantile_sum = sum(np.max(s) for s in samples) / sum(nominal)
    assert row.ratio_p95 < quantile_sum
    before = (row.ratio_p5, row.ratio_p50, row.ratio_p95, row.damage_ratios)
    refresh(fleet, gear)  # a repeated refresh (a duplicated band job) changes nothing
    fleet.session.expire_all()
    row = band_row(fleet, gear)
    assert (row.ratio_p5, row.ratio_p50, row.ratio_p95, row.damage_ratios) == before
    assert fleet.session.scalar(select(func.count(ComponentBand.id))) == 1


def test_band_counts_the_components_landings_once_through_a_duplicate_and_a_swap(fleet: Fleet) -> None:
    first, second = fleet.component("S1"), fleet.component("S2")
    fleet.entry(first, "install", T0 - timedelta(days=1), 0)
    nominal: dict[int, float] = {}
    samples: dict[int, np.ndarray] = {}
    landings = []
    for index in range(4):
        landings.append(fleet.landing(index))
        nominal[index] = 2e-6 + 1e-7 * index
        samples[index] = add_band(fleet, landings[-1], nominal[index], seed=10 + index)
    # the same landing recorded in a second file (another hash, 1 s later): counted once, its band too
    copy = fleet.landing(100)
    copy.touchdown_at = landings[1].touchdown_at + timedelta(seconds=1)
    fleet.session.commit()
    add_band(fleet, copy, 50 * nominal[1], seed=99)
    fleet.sync(first)
    refresh(fleet, first)
    assert (band_row(fleet, first).ratio_p5, band_row(fleet, first).ratio_p95) == pytest.approx(
        truth(list(nominal.values()), list(samples.values()))[::2]
    )
    # S1 removed and S2 installed between landings 1 and 2: each band follows its own landings
    swap_at = T0 + timedelta(hours=1, minutes=30)
    fleet.entry(first, "remove", swap_at, 2)
    fleet.entry(second, "install", swap_at, 2)
    fleet.sync(first)
    fleet.sync(second)
    refresh(fleet, first, second)
    fleet.session.expire_all()
    for component, indices in ((first, [0, 1]), (second, [2, 3])):
        row = band_row(fleet, component)
        expected = truth([nominal[i] for i in indices], [samples[i] for i in indices])
        assert (row.ratio_p5, row.ratio_p50, row.ratio_p95) == pytest.approx(expected, rel=1e-12)
        assert (row.landings_covered, row.landings_counted) == (2, 2)


def test_fatigue_views_carry_the_band_and_its_coverage(fleet: Fleet, client, tenant, reconfigure) -> None:
    gear = fleet.component("S1")
    fleet.entry(gear, "install", T0 - timedelta(days=1), 0)
    nominal, samples = [], []
    for index in range(3):
        landing = fleet.landing(index)
        if index < 2:  # the last landing has no band yet
            nominal.append(1e-6)
            samples.append(add_band(fleet, landing, nominal[-1], seed=20 + index))
    fleet.sync(gear)
    refresh(fleet, gear)
    q5, q50, q95 = truth(nominal, samples)
    result = fleet.session.scalars(select(FatigueResult).where(FatigueResult.component_id == gear.id)).one()
    body = client.get(f"/v1/components/{gear.id}/fatigue", headers=tenant.headers).raise_for_status().json()
    band = body["fatigue"]["band"]
    d_lg = body["fatigue"]["d_lg"]
    assert [band["d_lg"][k] for k in ("p5", "p50", "p95")] == pytest.approx([d_lg * q5, d_lg * q50, d_lg * q95])
    assert band["fatigue_index"]["p95"] == pytest.approx(3.0 * d_lg * q95)
    low = remaining_flight_cycles(d_lg * q95, 3, 3.0, result.damage_rate).remaining_flight_cycles
    assert band["remaining_flight_cycles"]["p5"] == pytest.approx(low)
    assert band["remaining_flight_cycles"]["p5"] < body["fatigue"]["remaining_flight_cycles"]
    assert (band["landings_covered"], band["landings_counted"]) == (2, 3)
    assert band["coverage"] == pytest.approx(2 / 3)
    assert band["samples"] == SAMPLES and band["nominal_coverage"] == pytest.approx(4 / 6)
    assert band["model_version"] == current_versions().model_version
    # every cycle has data: the whole-life band is the band
    assert band["fatigue_index_with_imputed"] == band["fatigue_index"]
    assert band["remaining_flight_cycles_with_imputed"] == band["remaining_flight_cycles"]
    gear_view = client.get(
        f"/v1/aircraft/{fleet.aircraft.id}/gears/MLG-L/fatigue", headers=tenant.headers
    ).raise_for_status()
    assert gear_view.json()["fatigue"]["band"] == band
    fleet_view = client.get("/v1/fleet/gears", headers=tenant.headers).raise_for_status().json()
    assert [g["fatigue"]["band"] for g in fleet_view["items"] if g["component_id"] == gear.id] == [band]
    # the flight view: the landing's band, its increment scaled by the landing's damage-ratio band
    flight_id = fleet.session.scalar(select(DamageContribution.flight_id).where(DamageContribution.sequence == 0))
    detail = client.get(f"/v1/flights/{flight_id}", headers=tenant.headers).raise_for_status().json()
    gear_band = detail["processing"]["landings"][0]["gears"][0]["band"]
    increment = detail["processing"]["landings"][0]["gears"][0]["damage_increment"]
    assert gear_band["peaks"]["Fz"] == {"p5": 0.7e5, "p50": 0.95e5, "p95": 1.3e5}
    assert gear_band["damage_increment"]["p95"] == pytest.approx(1.3 * increment)
    assert gear_band["damage"]["p5"] == pytest.approx(0.7 * nominal[0])
    # bands off: null everywhere, nothing computed at read time
    reconfigure(uncertainty_samples=0)
    off = client.get(f"/v1/components/{gear.id}/fatigue", headers=tenant.headers).raise_for_status().json()
    assert off["fatigue"]["band"] is None
    detail = client.get(f"/v1/flights/{flight_id}", headers=tenant.headers).raise_for_status().json()
    assert detail["processing"]["landings"][0]["gears"][0]["band"] is None


def test_the_whole_life_band_adds_the_imputed_damage_of_the_cycles_without_data(fleet: Fleet, client, tenant) -> None:
    gear = fleet.component("S1", cycles_since_new_at_induction=20)
    fleet.entry(gear, "install", T0 - timedelta(days=1), 0)
    nominal, samples = [], []
    for index in range(3):
        nominal.append(1e-6 * (1 + index))
        samples.append(add_band(fleet, fleet.landing(index), nominal[-1], seed=40 + index))
    fleet.entry(gear, "remove", T0 + timedelta(hours=5), 10)  # 10 cycles on the log card, 3 with data
    fleet.sync(gear)
    refresh(fleet, gear)
    body = client.get(f"/v1/components/{gear.id}/fatigue", headers=tenant.headers).raise_for_status().json()
    fatigue = body["fatigue"]
    band, coverage = fatigue["band"], fatigue["coverage"]
    imputed = coverage["imputed_damage"]
    assert coverage["landings_without_data"] + coverage["cycles_before_monitoring"] == 27 and imputed > 0
    q = truth(nominal, samples)
    whole_life = [fatigue["d_lg"] * k + imputed for k in q]
    with_imputed = band["fatigue_index_with_imputed"]
    assert [with_imputed[k] for k in ("p5", "p50", "p95")] == pytest.approx([3.0 * d for d in whole_life], rel=1e-12)
    assert with_imputed["p50"] > band["fatigue_index"]["p50"]
    rate = fatigue["damage_rate"]
    low = remaining_flight_cycles(whole_life[2], 3 + 27, 3.0, rate).remaining_flight_cycles  # eq. 8 over 30 cycles
    assert band["remaining_flight_cycles_with_imputed"]["p5"] == pytest.approx(low, rel=1e-12)
    # the nominal whole-life figures lie inside the whole-life band
    assert with_imputed["p5"] <= coverage["fatigue_index_with_imputed"] <= with_imputed["p95"]


def test_a_component_without_band_rows_has_a_null_band(fleet: Fleet, client, tenant) -> None:
    gear = fleet.component("S1")
    fleet.entry(gear, "install", T0 - timedelta(days=1), 0)
    fleet.landing(0)
    fleet.sync(gear)
    refresh(fleet, gear)  # a band row with no usable sample: no band to show
    assert band_row(fleet, gear).ratio_p50 is None
    body = client.get(f"/v1/components/{gear.id}/fatigue", headers=tenant.headers).raise_for_status().json()
    assert body["fatigue"]["band"] is None
    assert (
        client.get("/v1/components/0/fatigue", headers=tenant.headers)
        .headers["content-type"]
        .startswith("application/problem+json")
    )


def recompute_elsewhere(fleet: Fleet, components) -> None:
    """The recompute of ``components`` run and committed by another connection (a thread), as a worker would."""
    from app.db import get_sessionmaker
    from app.processing.jobs import Claim
    from app.processing.service import record_recompute

    def recompute() -> None:
        with get_sessionmaker()() as other:
            record_recompute(other, Claim(0, None, None, fleet.operator_id, 1), [c.id for c in components])
            other.commit()

    thread = threading.Thread(target=recompute)
    thread.start()
    thread.join(30)


def band_record(landing: ObservedLanding):
    """What ``compute_band`` gives for MLG-L of ``landing`` (5 samples), for a band job's record step."""
    from app.uncertainty import service as bands

    return bands.GearBandRecord(
        key=bands.GearKey(landing.id, 0, "MLG-L"),
        samples=5,
        failed_samples=0,
        nominal_damage=1e-6,
        damage=[1e-6 * f for f in (0.7, 1.3, 0.95, 1.1, 0.85)],
        peaks={"Fz": [1e5] * 5},
        peak_bands={"Fz": {"p5": 1e5, "p50": 1e5, "p95": 1e5}},
        damage_ratio_band={"p5": 0.7, "p50": 0.95, "p95": 1.3},
        cpu_s=1.0,
    )


def test_a_band_job_racing_a_swap_recompute_leaves_the_new_components_band_complete(
    db_session, operator_factory, settings, reconfigure, monkeypatch
):
    from app.db import get_sessionmaker
    from app.processing.engine import current_versions
    from app.processing.jobs import Claim
    from app.uncertainty import service as bands
    from app.uncertainty.tables import ComponentBand
    from tests.app.test_processing_fatigue import T0, Fleet

    """The recompute of a swap commits between the band job's insert and its locks (forced): the job reads the
    flight's components again once locked, so the new component's band counts the job's landing band."""
    if db_session.bind.dialect.name != "postgresql":
        pytest.skip("row locks: PostgreSQL (SQLite serialises the writers)")
    reconfigure(uncertainty_samples=5)
    fleet = Fleet(db_session, operator_factory().id, settings.resolved_storage_dir)
    first, second = fleet.component("S1"), fleet.component("S2")
    fleet.entry(first, "install", T0 - timedelta(days=1), 0)
    landings = [fleet.landing(i) for i in range(4)]
    for i in range(3):
        add_band(fleet, landings[i], 1e-6, seed=i)
    fleet.sync(first)
    refresh(fleet, first)
    record = band_record(landings[3])  # landing 3's band job: its record step

    # meanwhile a swap between landings 2 and 3 is entered and its recompute runs and commits
    swap_at = T0 + timedelta(hours=2, minutes=30)
    fleet.entry(first, "remove", swap_at, 3)
    fleet.entry(second, "install", swap_at, 3)
    real_lock = bands.lock_components
    raced = []

    def lock_after_the_recompute(session, ids):
        if not raced:
            raced.append(ids)
            recompute_elsewhere(fleet, [first, second])
        real_lock(session, ids)

    monkeypatch.setattr(bands, "lock_components", lock_after_the_recompute)
    with get_sessionmaker()() as session:
        bands.record_band(session, Claim(0, landings[3].flight_id, None, None, 1), [record])
        session.commit()
    monkeypatch.setattr(bands, "lock_components", real_lock)

    def band(component):
        with get_sessionmaker()() as session:
            row = session.scalars(select(ComponentBand).where(ComponentBand.component_id == component.id)).one()
            return row.landings_covered, row.landings_counted, row.ratio_p50

    stored = band(second)
    with get_sessionmaker()() as session:  # the truth: the same function run now
        bands.refresh_component_bands(session, [second.id], current_versions())
        session.commit()
    assert stored == band(second)


def test_a_band_job_that_finds_a_lower_component_after_locking_takes_its_locks_again_in_order(
    db_session, operator_factory, settings, reconfigure, monkeypatch
):
    """The swap's recompute moves the band job's landing to a component of lower id after the job has locked the
    old one, while another writer holds the new one and waits for the old one: the job gives its lock back and
    takes both in id order, so neither deadlocks (before, PostgreSQL aborted one of the two)."""
    from app.db import get_sessionmaker
    from app.processing.fatigue import lock_components
    from app.processing.jobs import Claim
    from app.uncertainty import service as bands

    if db_session.bind.dialect.name != "postgresql":
        pytest.skip("row locks: PostgreSQL (SQLite serialises the writers)")
    reconfigure(uncertainty_samples=5)
    fleet = Fleet(db_session, operator_factory().id, settings.resolved_storage_dir)
    second, first = fleet.component("S2"), fleet.component("S1")  # the component swapped in has the lower id
    fleet.entry(first, "install", T0 - timedelta(days=1), 0)
    landings = [fleet.landing(i) for i in range(4)]
    fleet.sync(first)
    swap_at = T0 + timedelta(hours=2, minutes=30)
    fleet.entry(first, "remove", swap_at, 3)
    fleet.entry(second, "install", swap_at, 3)
    real_lock = bands.lock_components
    calls: list[list[int]] = []
    other_writer: list[str] = []
    holding_second = threading.Event()

    def writer() -> None:  # holds the new component, then wants the old one
        try:
            with get_sessionmaker()() as other:
                lock_components(other, [second.id])
                holding_second.set()
                lock_components(other, [first.id])
                other.commit()
            other_writer.append("committed")
        except Exception as exc:  # noqa: BLE001 - the outcome is what the test checks
            other_writer.append(type(exc).__name__)

    def lock_then_race(session, ids):
        calls.append(list(ids))
        if len(calls) == 1:  # the recompute of the swap commits before the job's first lock ...
            recompute_elsewhere(fleet, [first, second])
            real_lock(session, ids)
            racer = threading.Thread(target=writer, daemon=True)  # ... and the other writer starts after it
            racer.start()
            assert holding_second.wait(10)
            time.sleep(0.3)  # let it block on the old component's lock
            return
        real_lock(session, ids)

    monkeypatch.setattr(bands, "lock_components", lock_then_race)
    with get_sessionmaker()() as session:
        bands.record_band(session, Claim(0, landings[3].flight_id, None, None, 1), [band_record(landings[3])])
        session.commit()
    deadline = time.monotonic() + 10
    while not other_writer and time.monotonic() < deadline:
        time.sleep(0.05)
    assert other_writer == ["committed"]
    assert calls[:2] == [[first.id], sorted([first.id, second.id])]  # given back, then taken again in order
