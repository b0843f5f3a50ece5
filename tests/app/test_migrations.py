"""The schema made by ``alembic upgrade head`` is exactly the ORM metadata (on the backend under test)."""

from __future__ import annotations

import pytest
from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from sqlalchemy import inspect


def test_orm_and_migrations_agree(settings):
    from app.db import get_engine
    from app.tables import metadata

    with get_engine().connect() as conn:
        diff = compare_metadata(MigrationContext.configure(conn, opts={"compare_type": True}), metadata)
    assert diff == []


def test_migrations_create_every_table(settings):
    from app.db import get_engine
    from app.tables import metadata

    assert set(inspect(get_engine()).get_table_names()) == set(metadata.tables) | {"alembic_version"}


def test_revisions_form_one_line():
    """One head and no branch: two revisions made in parallel on one parent would stop ``upgrade head``."""
    from alembic.script import ScriptDirectory

    from app.db import alembic_config

    script = ScriptDirectory.from_config(alembic_config("sqlite://"))
    assert len(script.get_heads()) == 1
    assert all(len(r.nextrev) <= 1 for r in script.walk_revisions())


def test_revision_downgrades_and_upgrades_cleanly(tmp_path):
    from alembic import command
    from sqlalchemy import create_engine

    from app.db import alembic_config, upgrade_database

    url = f"sqlite:///{tmp_path / 'roundtrip.db'}"
    upgrade_database(url)
    command.downgrade(alembic_config(url), "base")
    assert set(inspect(create_engine(url)).get_table_names()) == {"alembic_version"}
    upgrade_database(url)
    assert "log_card_entries" in inspect(create_engine(url)).get_table_names()


def test_check_constraints_are_in_the_migrated_schema(db_session, operator_factory):
    """Autogenerate does not compare check constraints, so prove the database enforces them."""
    import pytest
    from sqlalchemy.exc import IntegrityError

    from app.fleet.tables import Aircraft, Component, GearPosition

    operator = operator_factory()
    aircraft = Aircraft(operator_id=operator.id, registration="D-AGLA", msn="1", aircraft_type="A320")
    db_session.add(aircraft)
    db_session.commit()
    for row in (
        GearPosition(aircraft_id=aircraft.id, position="MLG-C"),
        Component(operator_id=operator.id, part_number="P", serial_number="S", life_limit_cycles=0),
        Component(
            operator_id=operator.id,
            part_number="P",
            serial_number="T",
            life_limit_cycles=10,
            cycles_since_new_at_induction=-1,
        ),
    ):
        db_session.add(row)
        with pytest.raises(IntegrityError):
            db_session.commit()
        db_session.rollback()


def test_timestamps_are_timezone_aware_utc_and_naive_ones_are_refused(db_session):
    from datetime import datetime, timedelta, timezone

    import pytest
    from sqlalchemy.exc import StatementError

    from app.auth.tables import Operator

    local = datetime(2024, 5, 1, 14, 0, tzinfo=timezone(timedelta(hours=2)))
    operator = Operator(name="tz", created_at=local)
    db_session.add(operator)
    db_session.commit()
    db_session.expire_all()
    stored = db_session.get(Operator, operator.id).created_at
    assert stored.utcoffset() == timedelta(0) and stored == local
    db_session.add(Operator(name="naive", created_at=datetime(2024, 5, 1, 12, 0)))
    with pytest.raises(StatementError, match="naive datetime"):
        db_session.commit()


def test_upgrade_backfills_the_read_summaries_of_existing_states(db_session, operator_factory, settings):
    """A database at 0008 whose state carries what 0007 left (summaries 0, no imputed rate) gets its
    hard-landing count at the upgrade, and a queued recompute that the re-dispatch sweep sends fills the rest."""
    from datetime import timedelta

    from alembic import command
    from sqlalchemy import select, text

    from app.db import alembic_config, get_sessionmaker, upgrade_database
    from app.fatigue.tables import ComponentFatigueState, ImputedDamageRate
    from app.processing.jobs import run_job
    from app.processing.redispatch import redispatch_stale_jobs
    from app.processing.service import RECOMPUTE_STEPS
    from app.processing.tables import RECOMPUTE_FATIGUE, ProcessingJob
    from app.processing.task_names import RECOMPUTE_FATIGUE_TASK, TASK_BY_KIND
    from tests.app.test_processing_fatigue import T0, Fleet

    fleet = Fleet(db_session, operator_factory().id, settings.resolved_storage_dir)
    operator_factory()  # an operator without fatigue states: no job for it
    gear = fleet.component("S1")
    fleet.entry(gear, "install", T0 - timedelta(days=1), 0)
    landings = [fleet.landing(i) for i in range(3)]
    landings[1].hard_landing = True
    fleet.entry(gear, "remove", T0 + timedelta(hours=5), 10)  # 10 cycles on the log card, 3 with data
    fleet.sync(gear)
    db_session.close()

    command.downgrade(alembic_config(settings.database_url), "0008")
    with get_sessionmaker()() as session:
        zeroed = "hard_landings = 0, log_card_cycles = 0, landings_without_data = 0"
        session.execute(text(f"UPDATE component_fatigue_states SET {zeroed}"))
        session.execute(text("DELETE FROM imputed_damage_rates"))
        session.commit()
    upgrade_database(settings.database_url)

    def state() -> ComponentFatigueState:
        with get_sessionmaker()() as session:
            where = ComponentFatigueState.component_id == gear.id
            return session.scalars(select(ComponentFatigueState).where(where)).one()

    upgraded = state()
    assert (upgraded.hard_landings, upgraded.log_card_cycles, upgraded.landings_without_data) == (1, 0, 0)
    with get_sessionmaker()() as session:
        jobs = session.scalars(select(ProcessingJob).where(ProcessingJob.kind == RECOMPUTE_FATIGUE)).all()
        assert [(j.operator_id, j.component_id, j.status, j.attempts, j.dispatched_at) for j in jobs] == [
            (fleet.operator_id, None, "queued", 0, None)
        ]

    sent: list[tuple[str, int]] = []

    def send(task: str, job_id: int) -> None:
        sent.append((task, job_id))
        assert run_job(get_sessionmaker(), RECOMPUTE_STEPS, job_id, "backfill-test") == "succeeded"

    assert redispatch_stale_jobs(get_sessionmaker(), TASK_BY_KIND, send, unsent_grace=timedelta(0)) == 1
    assert sent == [(RECOMPUTE_FATIGUE_TASK, jobs[0].id)]
    recomputed = state()
    assert (recomputed.hard_landings, recomputed.log_card_cycles, recomputed.landings_without_data) == (1, 10, 7)
    with get_sessionmaker()() as session:
        rate = session.scalars(select(ImputedDamageRate)).one()
        assert rate.landings == 3 and rate.damage_per_landing is not None and rate.damage_per_landing > 0


def test_streaming_state_upgrade_converts_json_and_npz_rows_exactly(db_session, operator_factory, settings):
    """A database at 0011 (state as JSON, checkpoints as ``.npz``) upgraded to 0012 holds the same residues and
    damage bit for bit in the packed form, carries on counting as in order, and downgrades back to 0011's forms."""
    import io
    import json
    from datetime import timedelta

    import numpy as np
    from alembic import command
    from sqlalchemy import select, text

    from app.db import alembic_config, get_sessionmaker, upgrade_database
    from app.fatigue.tables import ComponentFatigueState, DamageContribution
    from models.fatigue import unpack_streaming_state
    from tests.app.test_processing_fatigue import T0, Fleet, assert_state, offline

    fleet = Fleet(db_session, operator_factory().id, settings.resolved_storage_dir)
    gear = fleet.component("S1")
    fleet.entry(gear, "install", T0 - timedelta(days=1), 0)
    landings = [fleet.landing(i) for i in range(5)]
    fleet.sync(gear, recent_checkpoints=2)
    loads = [fleet.loads[landing.id] for landing in landings]
    db_session.close()

    command.downgrade(alembic_config(settings.database_url), "0011")
    with get_sessionmaker()() as session:  # 0011's forms, read with the stdlib and numpy only
        document, damage = session.execute(text("SELECT rainflow_state, damage FROM component_fatigue_states")).one()
        document = json.loads(document) if isinstance(document, str) else document
        damage = json.loads(damage) if isinstance(damage, str) else damage
        truth_state, truth_closed, _ = offline(loads)
        assert document == truth_state.to_json()
        np.testing.assert_allclose(damage, truth_closed, rtol=1e-12, atol=0)
        blobs = session.execute(
            text("SELECT sequence, checkpoint FROM damage_contributions WHERE checkpoint IS NOT NULL ORDER BY sequence")
        ).all()
        assert [sequence for sequence, _ in blobs] == [3, 4]  # the periodic (every 4th) and the 2 latest
        for sequence, blob in blobs:
            with np.load(io.BytesIO(blob), allow_pickle=False) as npz:
                prefix_state, _, _ = offline(loads[: sequence + 1])
                np.testing.assert_array_equal(npz["residue_values"], prefix_state.residue_values)
                np.testing.assert_array_equal(npz["offsets"], prefix_state.offsets)
    upgrade_database(settings.database_url)

    with get_sessionmaker()() as session:
        state = session.scalars(select(ComponentFatigueState)).one()
        assert_state(state, truth_state, truth_closed)
        for sequence, blob in session.execute(
            select(DamageContribution.sequence, DamageContribution.checkpoint).where(
                DamageContribution.checkpoint.is_not(None)
            )
        ):
            prefix_state, prefix_closed, _ = offline(loads[: sequence + 1])
            checkpoint_state, checkpoint_closed = unpack_streaming_state(blob)
            np.testing.assert_array_equal(checkpoint_state.residue_values, prefix_state.residue_values)
            np.testing.assert_allclose(checkpoint_closed, prefix_closed, rtol=1e-12, atol=0)
    # the converted state and checkpoints carry on: a landing in order, then one late by a place
    with get_sessionmaker()() as session:
        fleet.session = session
        gear = session.get_one(type(gear), gear.id)
        landings.append(fleet.landing(7))
        assert fleet.sync(gear, recent_checkpoints=2).replayed == 1  # from the converted state
        landings.append(fleet.landing(5))
        assert fleet.sync(gear, recent_checkpoints=2).replayed == 2  # 5 and 7, from the converted checkpoint 4
        in_order = [*loads, fleet.loads[landings[-1].id], fleet.loads[landings[-2].id]]
        truth_state, truth_closed, _ = offline(in_order)
        assert_state(session.scalars(select(ComponentFatigueState)).one(), truth_state, truth_closed)


def test_downgrade_past_0005_and_0003_keeps_jobs_and_key_references(db_session, operator_factory, settings):
    """Downgrading a database with stored flights, jobs and log-card entries below 0003 keeps every API-key
    reference (SQLite's table rebuilds must not fire ``ON DELETE SET NULL``) and the flights' jobs (0005 renames
    them to its ``ingest`` kind after dropping the kind check, not before); upgrading again keeps them too."""
    from datetime import timedelta

    from alembic import command
    from sqlalchemy import text

    from app.auth.service import create_api_key
    from app.db import alembic_config, get_sessionmaker, upgrade_database
    from app.processing.tables import PROCESS_FLIGHT, ProcessingJob
    from tests.app.test_processing_fatigue import T0, Fleet

    operator = operator_factory()
    key_id = create_api_key(db_session, operator.id, ["upload"], "integration")[0].id
    fleet = Fleet(db_session, operator.id, settings.resolved_storage_dir)
    entry = fleet.entry(fleet.component("S1"), "install", T0 - timedelta(days=1), 0)
    flight = fleet.flight(0)
    db_session.add(ProcessingJob(flight_id=flight.id, kind=PROCESS_FLIGHT, status="succeeded", attempts=1))
    db_session.commit()
    db_session.execute(text("UPDATE flight_files SET uploaded_by_key_id = :k"), {"k": key_id})
    db_session.execute(text("UPDATE log_card_entries SET recorded_by_key_id = :k"), {"k": key_id})
    db_session.commit()
    db_session.close()

    def references() -> tuple[object, ...]:
        with get_sessionmaker()() as session:
            return (
                session.execute(text("SELECT uploaded_by_key_id FROM flight_files")).scalar_one(),
                session.execute(text(f"SELECT recorded_by_key_id FROM log_card_entries WHERE id={entry.id}")).scalar(),
                session.execute(text("SELECT flight_id, kind FROM processing_jobs")).one(),
            )

    command.downgrade(alembic_config(settings.database_url), "0002")
    assert references() == (key_id, key_id, (flight.id, "ingest"))
    upgrade_database(settings.database_url)
    assert references() == (key_id, key_id, (flight.id, PROCESS_FLIGHT))


def test_sqlite_migration_leaving_a_dangling_foreign_key_is_rolled_back(db_session, operator_factory, settings):
    """SQLite: the foreign-key check after the migrations refuses them and nothing of them stays (the revision and
    the schema as before). Alembic commits each SQLite migration on its own (no transactional DDL), so the check
    used to raise after they had all been committed."""
    from alembic import command
    from alembic.script import ScriptDirectory
    from sqlalchemy import inspect, text

    from app.db import alembic_config, get_engine

    if get_engine().dialect.name != "sqlite":
        pytest.skip("the check is SQLite's (PostgreSQL enforces foreign keys in its DDL)")
    config = alembic_config(settings.database_url)
    head = ScriptDirectory.from_config(config).get_current_head()
    from app.fleet.tables import Aircraft

    operator = operator_factory()
    db_session.add(Aircraft(operator_id=operator.id, registration="D-ADNG", msn="1", aircraft_type="A320"))
    db_session.commit()
    db_session.close()
    with get_engine().connect() as connection:  # an aircraft of a missing operator, as a faulty migration leaves it
        connection.exec_driver_sql("PRAGMA foreign_keys=OFF")
        connection.execute(text("UPDATE aircraft SET operator_id = operator_id + 1000"))
        connection.commit()
        connection.exec_driver_sql("PRAGMA foreign_keys=ON")
    columns = {c["name"] for c in inspect(get_engine()).get_columns("flight_files")}
    with pytest.raises(RuntimeError, match="dangling foreign keys"):
        command.downgrade(config, "-1")
    get_engine().dispose()
    with get_engine().connect() as connection:
        assert connection.exec_driver_sql("SELECT version_num FROM alembic_version").scalar_one() == head
    assert {c["name"] for c in inspect(get_engine()).get_columns("flight_files")} == columns
