"""One physical landing uploaded in two files (the same recording compressed, or exported again in another
format) is charged once, whichever file arrives first; distinct landings a few minutes apart still count."""

from __future__ import annotations

from datetime import timedelta

import pytest

from tests.app.test_processing_fatigue import T0, Fleet, offline, stored


@pytest.fixture(name="fleet")
def fleet_fixture(db_session, operator_factory, settings) -> Fleet:
    return Fleet(db_session, operator_factory().id, settings.resolved_storage_dir)


def copy_of(fleet: Fleet, seed: int, touchdown_offset: timedelta):
    """Another file's observation of a landing: its own file hash and (slightly different) loads."""
    landing = fleet.landing(seed)
    landing.touchdown_at = T0 + touchdown_offset
    fleet.session.commit()
    return landing


@pytest.mark.parametrize("copy_first", [False, True])
def test_a_landing_recorded_in_two_files_is_counted_once(fleet: Fleet, db_session, copy_first: bool) -> None:
    gear = fleet.component("S1")
    fleet.entry(gear, "install", T0 - timedelta(days=1), 0)
    copy = copy_of(fleet, 100, timedelta(hours=1, milliseconds=20)) if copy_first else None
    originals = [fleet.landing(i) for i in range(3)]  # touchdowns T0, T0 + 1 h, T0 + 2 h
    if not copy_first:
        fleet.sync(gear)
        copy = copy_of(fleet, 100, timedelta(hours=1, milliseconds=20))
    outcome = fleet.sync(gear)
    assert copy is not None
    _, _, truth = offline([fleet.loads[landing.id] for landing in originals])
    state, result = stored(db_session, gear)
    assert outcome.flight_cycles == result.flight_cycles == 3
    assert result.d_lg == pytest.approx(truth.gear_damage, rel=1e-12)
    assert state.cycles_since_new == 3


def test_landings_minutes_apart_are_distinct(fleet: Fleet, db_session) -> None:
    gear = fleet.component("S1")
    fleet.entry(gear, "install", T0 - timedelta(days=1), 0)
    first = fleet.landing(0)
    circuit = copy_of(fleet, 1, timedelta(minutes=6))  # a touch-and-go circuit later
    fleet.sync(gear)
    _, _, truth = offline([fleet.loads[first.id], fleet.loads[circuit.id]])
    _, result = stored(db_session, gear)
    assert result.flight_cycles == 2
    assert result.d_lg == pytest.approx(truth.gear_damage, rel=1e-12)
