"""Aircraft, their gear positions, components and the append-only log card."""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import CheckConstraint, ForeignKey, String, Text, UniqueConstraint
from sqlalchemy.orm import Mapped, mapped_column, relationship

from app.db import Base, UTCDateTime, one_of, utcnow
from app.vocabulary import GearPositionName, LogCardEvent


class Aircraft(Base):
    """One airframe of an operator's fleet."""

    __tablename__ = "aircraft"
    __table_args__ = (UniqueConstraint("operator_id", "registration"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    operator_id: Mapped[int] = mapped_column(ForeignKey("operators.id", ondelete="CASCADE"), index=True)
    registration: Mapped[str] = mapped_column(String(16))
    msn: Mapped[str] = mapped_column(String(32))
    aircraft_type: Mapped[str] = mapped_column(String(64))
    created_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)

    gear_positions: Mapped[list[GearPosition]] = relationship(
        back_populates="aircraft", order_by="GearPosition.id", cascade="all, delete-orphan"
    )


class RegistrationChange(Base):
    """An aircraft's registration changed at ``effective_at`` from ``previous_registration`` to ``registration``
    (append-only): the files it recorded before then name the previous one."""

    __tablename__ = "aircraft_registration_changes"
    __table_args__ = (UniqueConstraint("aircraft_id", "effective_at"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    aircraft_id: Mapped[int] = mapped_column(ForeignKey("aircraft.id", ondelete="CASCADE"), index=True)
    previous_registration: Mapped[str] = mapped_column(String(16))
    registration: Mapped[str] = mapped_column(String(16))
    effective_at: Mapped[datetime] = mapped_column(UTCDateTime)
    recorded_by_key_id: Mapped[int | None] = mapped_column(ForeignKey("api_keys.id", ondelete="SET NULL"))
    recorded_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)


class GearPosition(Base):
    """A landing-gear position of an aircraft (``NLG``, ``MLG-L``, ``MLG-R``); created with the aircraft."""

    __tablename__ = "gear_positions"
    __table_args__ = (
        UniqueConstraint("aircraft_id", "position"),
        CheckConstraint(one_of("position", GearPositionName), name="position"),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    aircraft_id: Mapped[int] = mapped_column(ForeignKey("aircraft.id", ondelete="CASCADE"))
    position: Mapped[str] = mapped_column(String(8))

    aircraft: Mapped[Aircraft] = relationship(back_populates="gear_positions")


class Component(Base):
    """A life-limited landing-gear part, identified by part number and serial number."""

    __tablename__ = "components"
    __table_args__ = (
        UniqueConstraint("operator_id", "part_number", "serial_number"),
        CheckConstraint("life_limit_cycles > 0", name="life_limit_cycles_positive"),
        CheckConstraint("cycles_since_new_at_induction >= 0", name="csn_at_induction_non_negative"),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    operator_id: Mapped[int] = mapped_column(ForeignKey("operators.id", ondelete="CASCADE"), index=True)
    part_number: Mapped[str] = mapped_column(String(64))
    serial_number: Mapped[str] = mapped_column(String(64))
    description: Mapped[str] = mapped_column(String(200), default="")
    life_limit_cycles: Mapped[int]
    cycles_since_new_at_induction: Mapped[int] = mapped_column(default=0)
    gear_model: Mapped[str | None] = mapped_column(String(64))
    created_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)


class LogCardEntry(Base):
    """One install or remove event on a component's log card; never updated or deleted.

    A correction is a new entry whose ``supersedes_id`` names the entry it replaces; an entry
    can be superseded at most once (unique), and superseded entries no longer count.
    """

    __tablename__ = "log_card_entries"
    __table_args__ = (
        CheckConstraint(one_of("event", LogCardEvent), name="event"),
        CheckConstraint("aircraft_cycles >= 0", name="aircraft_cycles_non_negative"),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    component_id: Mapped[int] = mapped_column(ForeignKey("components.id", ondelete="CASCADE"), index=True)
    event: Mapped[str] = mapped_column(String(8))
    aircraft_id: Mapped[int] = mapped_column(ForeignKey("aircraft.id", ondelete="CASCADE"), index=True)
    gear_position_id: Mapped[int] = mapped_column(ForeignKey("gear_positions.id", ondelete="CASCADE"), index=True)
    performed_at: Mapped[datetime] = mapped_column(UTCDateTime)
    aircraft_cycles: Mapped[int]
    reason: Mapped[str] = mapped_column(Text, default="")
    release_certificate: Mapped[str] = mapped_column(String(100), default="")
    performed_by: Mapped[str] = mapped_column(String(200), default="")
    supersedes_id: Mapped[int | None] = mapped_column(ForeignKey("log_card_entries.id"), unique=True)
    recorded_by_key_id: Mapped[int | None] = mapped_column(ForeignKey("api_keys.id", ondelete="SET NULL"))
    recorded_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)

    gear_position: Mapped[GearPosition] = relationship(lazy="joined")

    @property
    def position(self) -> str:
        """Gear position name (``NLG``, ``MLG-L``, ``MLG-R``)."""
        return self.gear_position.position
