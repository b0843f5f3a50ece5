"""Parameter mappings per operator: stored documents, read as ``models.flight_data.ParameterMapping``."""

from __future__ import annotations

from typing import Any

from sqlalchemy.orm import Session

from app.mappings.tables import ParameterMappingDocument
from app.problems import Problem
from models.flight_data import FlightDataError, ParameterMapping
from models.flight_data.mapping import BUILTIN, mapping_from_dict


def operator_mapping(session: Session, operator_id: int) -> ParameterMapping:
    """The mapping the operator's files are read with (the built-in aliases when none is set)."""
    row = session.get(ParameterMappingDocument, operator_id)
    return BUILTIN if row is None else mapping_from_dict(row.document)


def get_document(session: Session, operator_id: int) -> ParameterMappingDocument | None:
    """The operator's stored mapping document, if any."""
    return session.get(ParameterMappingDocument, operator_id)


def put_document(session: Session, operator_id: int, document: dict[str, Any]) -> ParameterMappingDocument:
    """Store (replace) the operator's mapping after checking it reads (422 naming the problem otherwise).

    Flights already processed keep their results; a failed flight's stored file is read with the new
    mapping when it is processed again (``POST /v1/flights/{id}/reprocess``, or the file sent again)."""
    try:
        mapping_from_dict(document)
    except FlightDataError as exc:
        raise Problem(422, "Invalid parameter mapping", str(exc), "validation-error") from None
    row = session.get(ParameterMappingDocument, operator_id)
    if row is None:
        row = ParameterMappingDocument(operator_id=operator_id, document=document)
        session.add(row)
    else:
        row.document = document
    session.commit()
    session.refresh(row)
    return row
