"""Structured logs: one JSON object per line with time, level, logger, message, request and task ids.

``GEARLIFE_LOG_FORMAT=json`` (the default) or ``text``. :func:`configure_logging` is called by the
API app, the Celery worker (its ``setup_logging`` signal) and the CLI, and replaces the root handler
so uvicorn's and Celery's loggers come out in the same form.
"""

from __future__ import annotations

import logging
import sys
from datetime import UTC, datetime

import orjson

from app.observability import context

TEXT_FORMAT = "%(asctime)s %(levelname)s %(name)s: %(message)s"


class JsonFormatter(logging.Formatter):
    """A log record as one line of JSON; ``extra=`` fields are kept (as their repr when JSON has no form for them)."""

    _standard = set(vars(logging.makeLogRecord({}))) | {"message", "asctime", "taskName"}

    def format(self, record: logging.LogRecord) -> str:
        entry: dict[str, object] = {
            "time": datetime.fromtimestamp(record.created, UTC).isoformat(timespec="milliseconds"),
            "level": record.levelname,
            "logger": record.name,
            "message": record.getMessage(),
        }
        for key, var in (("request_id", context.request_id), ("task_id", context.task_id)):
            if (value := var.get()) is not None:
                entry[key] = value
        for key, value in vars(record).items():
            if key not in self._standard and key not in entry:
                entry[key] = value
        if record.exc_info:
            entry["exception"] = self.formatException(record.exc_info)
        # orjson (the access log writes a line per request): a value it cannot write is written as its repr
        return orjson.dumps(entry, default=repr, option=orjson.OPT_NON_STR_KEYS).decode()


def configure_logging(log_format: str = "json", level: int | str = logging.INFO) -> None:
    """Route every logger through one stderr handler in ``log_format`` (``json`` or ``text``)."""
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(JsonFormatter() if log_format == "json" else logging.Formatter(TEXT_FORMAT))
    root = logging.getLogger()
    root.handlers[:] = [handler]
    root.setLevel(level)
    for name in ("uvicorn", "uvicorn.error", "uvicorn.access", "celery"):
        logger = logging.getLogger(name)
        logger.handlers[:] = []
        logger.propagate = True
