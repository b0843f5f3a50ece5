"""Damage accumulation per component (app.processing.fatigue) against an offline in-order computation.

Landings are stored directly (observation rows and load files, as the observer stage leaves them)
with synthetic axle-load histories; the truth is :meth:`FatigueModel.flight` streamed over the same
histories in touchdown order by this test, not by the code under test.
"""

from __future__ import annotations

import random
from datetime import UTC, datetime, timedelta

import numpy as np
import pytest
from sqlalchemy import func, select
from sqlalchemy.exc import IntegrityError

from app.fatigue.service import refresh_read_summaries
from app.fatigue.tables import ComponentFatigueState, DamageContribution, FatigueResult
from app.fleet.tables import Aircraft, Component, GearPosition, LogCardEntry
from app.flights.tables import Flight, FlightFile
from app.processing.engine import current_versions, fatigue_model, save_loads
from app.processing.fatigue import sync_component
from app.processing.tables import FlightObservation, ObservedGearLoads, ObservedLanding
from models.fatigue import landing_load_history, static_axle_load, unpack_streaming_state

T0 = datetime(2026, 1, 1, 6, 0, tzinfo=UTC)
GROSS_WEIGHT = 60_000.0


TOUCHDOWN_TIMES = np.linspace(0.0, 2.0, 400)  # s of touchdown_loads' samples from its start


def touchdown_loads(seed: int) -> np.ndarray:
    """A touchdown-like (n, 6) axle-load history: a spin-up/spring-back Fx, an Fz peak settling on the ground."""
    rng = np.random.default_rng(seed)
    t = TOUCHDOWN_TIMES
    peak = rng.uniform(150e3, 420e3)
    fz = peak * np.exp(-(((t - 0.15) / 0.08) ** 2)) + 250e3 * (1 - np.exp(-t / 0.2))
    fx = -0.5 * peak * np.sin(2 * np.pi * 6 * t) * np.exp(-t / 0.15)
    loads = np.zeros((t.size, 6))
    loads[:, 0], loads[:, 2] = fx, fz
    loads[:, 1] = rng.normal(0, 5e3, t.size)
    loads[:, 3] = 0.2 * loads[:, 1]
    return loads


class Fleet:
    """One aircraft, components and stored landings, written straight to the database."""

    def __init__(self, session, operator_id: int, storage_dir, registration: str = "D-AGLA") -> None:
        self.session, self.operator_id, self.storage_dir = session, operator_id, storage_dir
        self.aircraft = Aircraft(
            operator_id=operator_id,
            registration=registration,
            msn="1",
            aircraft_type="A320",
            gear_positions=[GearPosition(position=p) for p in ("NLG", "MLG-L", "MLG-R")],
        )
        session.add(self.aircraft)
        session.commit()
        self.positions = {p.position: p for p in self.aircraft.gear_positions}
        self.loads: dict[int, np.ndarray] = {}  # landing id -> MLG-L loads

    def component(
        self, serial: str, cycles_since_new_at_induction: int = 0, life_limit_cycles: int = 60000
    ) -> Component:
        component = Component(
            operator_id=self.operator_id,
            part_number="201-MLG",
            serial_number=serial,
            life_limit_cycles=life_limit_cycles,
            cycles_since_new_at_induction=cycles_since_new_at_induction,
        )
        self.session.add(component)
        self.session.commit()
        return component

    def entry(self, component: Component, event: str, at: datetime, cycles: int, supersedes=None) -> LogCardEntry:
        entry = LogCardEntry(
            component_id=component.id,
            event=event,
            aircraft_id=self.aircraft.id,
            gear_position_id=self.positions["MLG-L"].id,
            performed_at=at,
            aircraft_cycles=cycles,
            supersedes_id=supersedes.id if supersedes is not None else None,
        )
        self.session.add(entry)
        self.session.commit()
        return entry

    def flight(self, index: int) -> Flight:
        """A processed flight and its (content-free) file, not yet observed."""
        sha = f"{index:064x}"
        file = FlightFile(
            operator_id=self.operator_id, sha256=sha, size_bytes=1, detected_format="hdf5", storage_path=sha
        )
        self.session.add(file)
        self.session.flush()
        flight = Flight(
            operator_id=self.operator_id, aircraft_id=self.aircraft.id, flight_file_id=file.id, status="processed"
        )
        self.session.add(flight)
        self.session.flush()
        return flight

    def landing(self, index: int) -> ObservedLanding:
        """Landing ``index`` (touchdown T0 + index hours), stored as the observer stage would."""
        landing = self.observe(self.session, self.flight(index), index)
        self.session.commit()
        return landing

    def observe(self, session, flight: Flight, index: int) -> ObservedLanding:
        """The observation of ``flight`` with landing ``index``, added to ``session`` (flushed, not committed)."""
        versions = current_versions()
        observation = FlightObservation(
            flight_id=flight.id,
            observer_version=versions.observer_version,
            aircraft_sha256=versions.aircraft_sha256,
            channels_used=[],
            quality={},
        )
        session.add(observation)
        session.flush()
        landing = ObservedLanding(
            observation_id=observation.id,
            flight_id=flight.id,
            aircraft_id=self.aircraft.id,
            landing_index=0,
            touchdown_time_s=2.0,
            touchdown_at=T0 + timedelta(hours=index),
            bounced=False,
            sink_speed=1.0,
            normal_load_factor=1.2,
            gross_weight=GROSS_WEIGHT,
            hard_landing=False,
            hard_landing_checks=[],
        )
        session.add(landing)
        session.flush()
        loads = touchdown_loads(index)
        path, digest = save_loads(self.storage_dir, self.operator_id, loads)
        session.add(
            ObservedGearLoads(
                landing_id=landing.id,
                position="MLG-L",
                storage_path=path,
                sha256=digest,
                n_samples=len(loads),
                peaks={},
                time_path=save_loads(self.storage_dir, self.operator_id, 1.85 + TOUCHDOWN_TIMES)[0],
            )
        )
        session.flush()
        self.loads[landing.id] = loads
        return landing

    def sync(self, component: Component, recent_checkpoints: int = 0):
        """Sync and commit as :func:`app.processing.service.sync` does, at this test's checkpoint step (and
        by default no recent checkpoints, so a late landing replays from a periodic one)."""
        versions = current_versions()
        outcome = sync_component(
            self.session,
            component.id,
            versions,
            self.storage_dir,
            3.0,
            50,
            checkpoint_every=CHECKPOINT_EVERY,
            recent_checkpoints=recent_checkpoints,
        )
        refresh_read_summaries(self.session, [component.id], versions.model_version)
        self.session.commit()
        return outcome


def offline(landing_loads: list[np.ndarray]):
    """The truth: FatigueModel streamed over the histories in order (state, closed damage, assessment)."""
    model = fatigue_model()
    state, closed = model.new_state(), np.zeros(model.shape)
    for loads in landing_loads:
        step = model.flight(state, landing_load_history(loads, static_axle_load("MLG-L", GROSS_WEIGHT)))
        state, closed = step.state, closed + step.damage
    return state, closed, model.assess(closed, state, flight_cycles=len(landing_loads))


def stored(session, component: Component):
    where = ComponentFatigueState.component_id == component.id
    state = session.scalars(select(ComponentFatigueState).where(where)).one()
    return state, session.get(FatigueResult, state.result_id)


def assert_state(row: ComponentFatigueState, state_truth, closed_truth) -> None:
    """The stored streaming state is the offline one: residues exactly, closed damage to rounding."""
    state, closed = unpack_streaming_state(row.streaming_state)
    np.testing.assert_array_equal(state.offsets, state_truth.offsets)
    np.testing.assert_array_equal(state.residue_values, state_truth.residue_values)
    np.testing.assert_allclose(closed, closed_truth, rtol=1e-12, atol=0)


@pytest.fixture
def fleet(db_session, operator_factory, settings) -> Fleet:
    return Fleet(db_session, operator_factory().id, settings.resolved_storage_dir)


CHECKPOINT_EVERY = 4  # small, to keep the replays short
N_LANDINGS = 3 * CHECKPOINT_EVERY - 1  # past checkpoints, so a late landing replays from one


def test_in_order_equals_offline_and_resync_changes_nothing(fleet: Fleet, db_session) -> None:
    gear = fleet.component("S1")
    fleet.entry(gear, "install", T0 - timedelta(days=1), 0)
    landings = []
    for i in range(N_LANDINGS):  # as flights arrive one by one, in order
        landings.append(fleet.landing(i))
        outcome = fleet.sync(gear)
        assert (outcome.kept, outcome.replayed) == (i, 1)
    assert outcome.flight_cycles == N_LANDINGS
    state_truth, closed_truth, truth = offline([fleet.loads[landing.id] for landing in landings])
    state, result = stored(db_session, gear)
    assert result.d_lg == pytest.approx(truth.gear_damage, rel=1e-12)
    assert result.fatigue_index == pytest.approx(truth.remaining.fatigue_index, rel=1e-12)
    assert result.governing_hot_spot == truth.governing_hot_spot
    assert result.governing_plane_deg == truth.governing_plane_deg
    assert result.flight_cycles == N_LANDINGS
    assert_state(state, state_truth, closed_truth)
    again = fleet.sync(gear)
    assert (again.kept, again.replayed) == (N_LANDINGS, 0)
    assert db_session.scalar(select(func.count()).select_from(DamageContribution)) == N_LANDINGS


def test_flights_arriving_in_any_order_give_the_in_order_result(fleet: Fleet, db_session) -> None:
    gear = fleet.component("S1")
    fleet.entry(gear, "install", T0 - timedelta(days=1), 0)
    order = list(range(N_LANDINGS))
    random.Random(7).shuffle(order)
    order.remove(N_LANDINGS - 2)
    order.append(N_LANDINGS - 2)  # the last to arrive lands after a checkpoint: replay from it
    replayed = []
    for index in order:
        fleet.landing(index)
        replayed.append(fleet.sync(gear).replayed)
    # from the checkpoint before its place, not from the first landing
    assert replayed[-1] == N_LANDINGS - (N_LANDINGS - 2) // CHECKPOINT_EVERY * CHECKPOINT_EVERY
    landings = db_session.scalars(select(ObservedLanding).order_by(ObservedLanding.touchdown_at)).all()
    state_truth, closed_truth, truth = offline([fleet.loads[landing.id] for landing in landings])
    state, result = stored(db_session, gear)
    assert result.d_lg == pytest.approx(truth.gear_damage, rel=1e-12)
    assert_state(state, state_truth, closed_truth)
    history = db_session.scalars(select(DamageContribution).order_by(DamageContribution.sequence)).all()
    assert [c.landing_id for c in history] == [landing.id for landing in landings]


@pytest.mark.parametrize("late_by", [1, 2, 3])
def test_a_landing_a_few_places_late_replays_from_a_recent_checkpoint(fleet: Fleet, db_session, late_by) -> None:
    """Two workers finishing out of order: the late landing replays itself and the ones after it only, the
    result equals in-order processing, and only the periodic and the most recent contributions keep a checkpoint."""
    recent = 3
    gear = fleet.component("S1")
    fleet.entry(gear, "install", T0 - timedelta(days=1), 0)
    late = N_LANDINGS - late_by
    replayed = []
    for index in [*range(late), *range(late + 1, N_LANDINGS), late]:
        fleet.landing(index)
        replayed.append(fleet.sync(gear, recent_checkpoints=recent).replayed)
    assert replayed[:-1] == [1] * (N_LANDINGS - 1)
    assert replayed[-1] == late_by  # itself and the landings after it, from the checkpoint just before it
    landings = db_session.scalars(select(ObservedLanding).order_by(ObservedLanding.touchdown_at)).all()
    state_truth, closed_truth, truth = offline([fleet.loads[landing.id] for landing in landings])
    state, result = stored(db_session, gear)
    assert result.d_lg == pytest.approx(truth.gear_damage, rel=1e-12)
    assert_state(state, state_truth, closed_truth)
    kept = db_session.scalars(
        select(DamageContribution.sequence)
        .where(DamageContribution.checkpoint.is_not(None))
        .order_by(DamageContribution.sequence)
    ).all()
    periodic = [s for s in range(N_LANDINGS) if (s + 1) % CHECKPOINT_EVERY == 0]
    assert kept == sorted({*periodic, *range(N_LANDINGS - recent, N_LANDINGS)})
    blob = db_session.scalar(select(DamageContribution.checkpoint).where(DamageContribution.sequence == late - 1))
    checkpoint_state, _ = unpack_streaming_state(blob)
    prefix_state, _, _ = offline([fleet.loads[landing.id] for landing in landings[:late]])
    np.testing.assert_array_equal(checkpoint_state.residue_values, prefix_state.residue_values)


def test_damage_follows_the_serial_number_through_a_swap_and_a_correction(fleet: Fleet, db_session) -> None:
    first, second = fleet.component("S1"), fleet.component("S2")
    fleet.entry(first, "install", T0 - timedelta(days=1), 0)
    landings = [fleet.landing(i) for i in range(6)]
    removal = fleet.entry(first, "remove", T0 + timedelta(hours=3, minutes=30), 4)
    install = fleet.entry(second, "install", T0 + timedelta(hours=3, minutes=30), 4)
    fleet.sync(first), fleet.sync(second)
    loads = [fleet.loads[landing.id] for landing in landings]
    assert stored(db_session, first)[1].d_lg == pytest.approx(offline(loads[:4])[2].gear_damage, rel=1e-12)
    assert stored(db_session, second)[1].d_lg == pytest.approx(offline(loads[4:])[2].gear_damage, rel=1e-12)
    # the swap was really done an hour earlier: both entries are corrected, landing 3 moves to S2
    fleet.entry(first, "remove", T0 + timedelta(hours=2, minutes=30), 3, supersedes=removal)
    fleet.entry(second, "install", T0 + timedelta(hours=2, minutes=30), 3, supersedes=install)
    fleet.sync(first), fleet.sync(second)
    assert stored(db_session, first)[1].flight_cycles == 3
    assert stored(db_session, first)[1].d_lg == pytest.approx(offline(loads[:3])[2].gear_damage, rel=1e-12)
    assert stored(db_session, second)[1].d_lg == pytest.approx(offline(loads[3:])[2].gear_damage, rel=1e-12)


def test_cycles_since_new_advance_with_processed_landings(fleet: Fleet, db_session) -> None:
    gear = fleet.component("S1")
    gear.cycles_since_new_at_induction = 1000
    db_session.commit()
    fleet.entry(gear, "install", T0 - timedelta(days=1), 250)
    for i in range(3):
        fleet.landing(i)
    fleet.sync(gear)
    state, result = stored(db_session, gear)
    assert state.cycles_since_new == 1003  # no cycle reading since the installation: three landings counted
    assert state.certified_life_remaining == 60000 - 1003
    assert state.governing_limit in ("fatigue", "certified_life")
    assert state.remaining_cycles == min(result.remaining_flight_cycles, 60000 - 1003)


def test_a_landing_is_counted_once_per_component_and_model_version(fleet: Fleet, db_session) -> None:
    gear = fleet.component("S1")
    fleet.entry(gear, "install", T0 - timedelta(days=1), 0)
    fleet.landing(0)
    fleet.sync(gear)
    row = db_session.scalars(select(DamageContribution)).one()
    copy = {c.name: getattr(row, c.name) for c in DamageContribution.__table__.columns if c.name != "id"}
    db_session.add(DamageContribution(**{**copy, "sequence": 1}))
    with pytest.raises(IntegrityError):
        db_session.commit()


def test_log_card_landings_without_flight_data_are_charged_a_conservative_damage(
    client, tenant, settings, db_session
) -> None:
    fleet = Fleet(db_session, tenant.operator_id, settings.resolved_storage_dir)
    gear = fleet.component("S1")
    fleet.entry(gear, "install", T0 - timedelta(days=1), 0)
    for i in range(3):
        fleet.landing(i)
    fleet.entry(gear, "remove", T0 + timedelta(hours=5), 10)  # the log card counts 10 cycles, 3 have data
    fleet.sync(gear)
    body = client.get(f"/v1/components/{gear.id}/fatigue", headers=tenant.headers).raise_for_status().json()
    fatigue, coverage = body["fatigue"], body["fatigue"]["coverage"]
    history = client.get(f"/v1/components/{gear.id}/fatigue/history", headers=tenant.headers).json()["items"]
    per_landing = np.percentile([p["damage_increment"] for p in history], 95)
    assert (coverage["log_card_cycles"], coverage["landings_observed"], coverage["landings_without_data"]) == (10, 3, 7)
    assert coverage["imputed_damage_per_landing"] == pytest.approx(per_landing, rel=1e-12)
    assert coverage["imputed_damage"] == pytest.approx(7 * per_landing, rel=1e-12)
    assert coverage["fatigue_index_with_imputed"] == pytest.approx(3.0 * (fatigue["d_lg"] + 7 * per_landing))
    assert fatigue["cycles_since_new"] == 10 and fatigue["certified_life_remaining"] == 60000 - 10
    d_life, sf, rate = fatigue["d_lg"] + 7 * per_landing, 3.0, fatigue["damage_rate"]
    expected = (1 - sf * d_life) / (sf * rate) * 10 / d_life  # eq. 8 over all 10 cycles
    assert coverage["remaining_flight_cycles_with_imputed"] == pytest.approx(expected, rel=1e-12)


def test_cycles_before_monitoring_are_charged_an_imputed_damage(client, tenant, settings, db_session) -> None:
    fleet = Fleet(db_session, tenant.operator_id, settings.resolved_storage_dir)
    gear = fleet.component("S1", cycles_since_new_at_induction=2000)
    fleet.entry(gear, "install", T0 - timedelta(days=1), 0)
    for i in range(3):
        fleet.landing(i)
    fleet.sync(gear)
    fatigue = (
        client.get(f"/v1/components/{gear.id}/fatigue", headers=tenant.headers).raise_for_status().json()["fatigue"]
    )
    coverage = fatigue["coverage"]
    history = client.get(f"/v1/components/{gear.id}/fatigue/history", headers=tenant.headers).json()["items"]
    per_landing = np.percentile([p["damage_increment"] for p in history], 95)
    assert (coverage["cycles_before_monitoring"], coverage["landings_without_data"]) == (2000, 0)
    assert coverage["imputed_damage"] == pytest.approx(2000 * per_landing, rel=1e-12)
    d_life = fatigue["d_lg"] + 2000 * per_landing
    assert coverage["fatigue_index_with_imputed"] == pytest.approx(3.0 * d_life, rel=1e-12)
    expected = (1 - 3.0 * d_life) / (3.0 * fatigue["damage_rate"]) * 2003 / d_life
    assert coverage["remaining_flight_cycles_with_imputed"] == pytest.approx(expected, rel=1e-12)
    assert coverage["remaining_flight_cycles_with_imputed"] < fatigue["remaining_flight_cycles"]


def test_fleet_summary_and_history_flag_hard_landings(
    fleet: Fleet, db_session, client, api_key_factory, settings
) -> None:
    from app.auth.tables import Operator

    gear = fleet.component("S1")
    fleet.entry(gear, "install", T0 - timedelta(days=1), 0)
    landings = [fleet.landing(i) for i in range(3)]
    landings[1].hard_landing = True
    db_session.commit()
    fleet.sync(gear)
    headers = {settings.api_key_header: api_key_factory(db_session.get(Operator, fleet.operator_id))}
    gears = client.get("/v1/fleet/gears", headers=headers).raise_for_status().json()["items"]
    assert {g["position"]: g["hard_landings"] for g in gears} == {"MLG-L": 1, "MLG-R": 0, "NLG": 0}
    history = client.get(f"/v1/components/{gear.id}/fatigue/history", headers=headers).raise_for_status().json()
    assert [p["hard_landing"] for p in history["items"]] == [False, True, False]


def test_two_syncs_racing_on_one_component_give_the_in_order_result(fleet: Fleet, db_session) -> None:
    """Two workers each recording a landing of the same component at once: the row lock serialises them."""
    import threading

    from app.db import get_sessionmaker

    gear = fleet.component("S1")
    fleet.entry(gear, "install", T0 - timedelta(days=1), 0)
    landings = [fleet.landing(i) for i in range(2)]
    errors: list[BaseException] = []

    def worker() -> None:
        try:
            with get_sessionmaker()() as session:
                sync_component(session, gear.id, current_versions(), fleet.storage_dir, 3.0, 50)
                session.commit()
        except BaseException as exc:  # reported below
            errors.append(exc)

    threads = [threading.Thread(target=worker) for _ in range(2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(timeout=120)
    assert errors == []
    db_session.expire_all()
    _, _, truth = offline([fleet.loads[landing.id] for landing in landings])
    state, result = stored(db_session, gear)
    assert (state.flights_counted, result.d_lg) == (2, pytest.approx(truth.gear_damage, rel=1e-12))
    assert db_session.scalar(select(func.count()).select_from(DamageContribution)) == 2


def test_every_landing_of_a_file_is_a_flight_cycle_with_its_hard_landing_checks(fleet: Fleet, db_session) -> None:
    from app.processing.hard_landing import HardLandingCriteria
    from app.processing.observation import GearLoadsRecord, LandingRecord, ObservationRecord, record_observation

    gear = fleet.component("S1")
    fleet.entry(gear, "install", T0 - timedelta(days=1), 0)
    first = fleet.landing(0)
    # the next file holds a gentle touch-and-go (peak Fz below the 427.6 kN limit load) and a hard final landing
    loads = [0.5 * touchdown_loads(10), touchdown_loads(11)]
    records = []
    for index, (sink_speed, history) in enumerate(zip((1.2, 3.4), loads)):
        path, digest = save_loads(fleet.storage_dir, fleet.operator_id, history)
        times, _ = save_loads(fleet.storage_dir, fleet.operator_id, 600.0 * (index + 1) - 0.15 + TOUCHDOWN_TIMES)
        peaks = {"Fz": {"value": float(history[:, 2].max()), "time_s": 1.0}}
        records.append(
            LandingRecord(
                index,
                600.0 * (index + 1),
                index == 1,
                sink_speed,
                1.3,
                GROSS_WEIGHT,
                [GearLoadsRecord("MLG-L", path, digest, len(history), peaks, times)],
            )  # fmt: skip
        )
    record_observation(
        db_session,
        fleet.flight(1).id,
        fleet.aircraft.id,
        T0 + timedelta(days=1),
        ObservationRecord([], {}, records),
        current_versions(),
        HardLandingCriteria(),
    )
    db_session.commit()
    stored_landings = db_session.scalars(
        select(ObservedLanding).where(ObservedLanding.touchdown_at > T0 + timedelta(hours=12))
    ).all()
    assert [landing.hard_landing for landing in stored_landings] == [False, True]  # sink 3.4 m/s, bounced
    checks = {c["criterion"]: c for c in stored_landings[1].hard_landing_checks}
    assert checks["sink_speed"] == {"criterion": "sink_speed", "value": 3.4, "threshold": 3.05, "unit": "m/s",
                                    "exceeded": True}  # fmt: skip
    assert checks["bounced"]["exceeded"] and not checks["normal_load_factor"]["exceeded"]
    gentle = {c["criterion"]: c["exceeded"] for c in stored_landings[0].hard_landing_checks}
    assert gentle == dict.fromkeys(("normal_load_factor", "sink_speed", "peak_vertical_load_MLG-L", "bounced"), False)
    assert fleet.sync(gear).flight_cycles == 3  # one flight cycle per landing
    _, _, truth = offline([fleet.loads[first.id], *loads])
    assert stored(db_session, gear)[1].d_lg == pytest.approx(truth.gear_damage, rel=1e-12)


def test_a_swap_committed_while_a_flight_is_recorded_moves_its_landing_to_the_new_component(
    fleet: Fleet, db_session, monkeypatch
) -> None:
    """The worker reads which component was fitted at a landing's touchdown in the transaction that counts the
    landing. A swap committed meanwhile, with the recomputes it queues run at once (before the flight's commit),
    must not leave the landing counted on neither component (on PostgreSQL the flight's record and the log-card
    writer serialise on the aircraft's row lock; SQLite serialises every writer anyway)."""
    import threading

    from app.db import get_sessionmaker
    from app.fleet.schemas import LogCardEntryCreate
    from app.fleet.service import add_log_card_entry
    from app.processing import service
    from app.processing.jobs import Claim
    from app.processing.observation import FlightOutcome
    from models.flight_data.summary import FlightSummary

    old, new = fleet.component("S1"), fleet.component("S2")
    fleet.entry(old, "install", T0 - timedelta(days=1), 0)
    first = fleet.landing(0)
    fleet.sync(old)
    flight = fleet.flight(1)
    db_session.commit()
    read, release = threading.Event(), threading.Event()
    components_of_landings = service.components_of_landings

    def components_then_hold(session, aircraft_id, landings):
        components = components_of_landings(session, aircraft_id, landings)
        read.set()
        release.wait(30)
        return components

    def record_observation(session, flight_id, *_args):  # as the observer stage would: the landing at T0 + 1 h
        return session.get_one(
            FlightObservation, fleet.observe(session, session.get_one(Flight, flight_id), 1).observation_id
        )

    monkeypatch.setattr(service, "components_of_landings", components_then_hold)
    monkeypatch.setattr(service, "record_observation", record_observation)
    summary = FlightSummary([], {}, 10.0, T0 + timedelta(hours=1), {}, [])
    claim = Claim(job_id=0, flight_id=flight.id, component_id=None, operator_id=fleet.operator_id, attempt=1)
    errors: list[BaseException] = []

    def record() -> None:  # the worker's record of the flight
        try:
            with get_sessionmaker()() as session:
                service.record_flight(session, claim, FlightOutcome(summary, observation=object()))
                session.commit()
        except BaseException as exc:  # reported below
            errors.append(exc)

    def swap() -> None:  # the API's two log-card entries, then the recompute jobs they queue
        try:
            with get_sessionmaker()() as session:
                at = T0 + timedelta(minutes=30)
                for component, event in ((old, "remove"), (new, "install")):
                    data = LogCardEntryCreate(
                        event=event, aircraft_id=fleet.aircraft.id, position="MLG-L", performed_at=at, aircraft_cycles=1
                    )
                    add_log_card_entry(session, fleet.operator_id, component.id, data)
                service.sync(session, {old.id, new.id}, current_versions())
                session.commit()
        except BaseException as exc:  # reported below
            errors.append(exc)

    recording = threading.Thread(target=record)
    recording.start()
    assert read.wait(60)
    swapping = threading.Thread(target=swap)
    swapping.start()
    swapping.join(5)  # unserialised, the swap and its recomputes commit here, before the flight's record does
    release.set()
    recording.join(120)
    swapping.join(120)
    assert errors == []
    db_session.expire_all()
    second = db_session.scalars(select(ObservedLanding.id).where(ObservedLanding.flight_id == flight.id)).one()
    counted = dict(db_session.execute(select(DamageContribution.landing_id, DamageContribution.component_id)).all())
    assert counted == {first.id: old.id, second: new.id}
