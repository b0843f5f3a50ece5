"""Receive a multipart upload straight from the request stream into a temp file, hashing as it goes.

The body is never held in memory: each chunk is parsed by python-multipart's streaming parser,
written to ``<storage>/tmp/`` and fed to sha256. The size limit is enforced while receiving.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import AsyncIterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, BinaryIO

from python_multipart.multipart import MultipartParseError, MultipartParser, MultipartState, parse_options_header

from app.problems import Problem

if TYPE_CHECKING:
    from python_multipart.multipart import MultipartCallbacks

FILE_FIELD = "file"
HEAD_BYTES = 64  # enough for format detection
MULTIPART_OVERHEAD_BYTES = 64 * 1024  # boundaries, part headers and small form fields around the file


@dataclass(frozen=True)
class StagedFile:
    """An uploaded file, complete in a temp file: its digest, size, head and client-declared metadata."""

    path: Path
    sha256: str
    size_bytes: int
    head: bytes
    original_filename: str
    content_type: str


def _too_large(limit: int) -> Problem:
    return Problem(
        413,
        "Content Too Large",
        f"the file exceeds the upload limit of {limit} bytes",
        "upload-too-large",
        max_upload_bytes=limit,
    )


def _text(value: bytes, max_length: int = 255) -> str:
    """Header text as a printable string (control characters dropped), bounded length."""
    return "".join(c for c in value.decode("utf-8", "replace") if c.isprintable())[:max_length]


class _FilePartSink:
    """MultipartParser callbacks: the part named ``file`` goes to ``out``; other parts are skipped."""

    def __init__(self, out: BinaryIO, limit: int) -> None:
        self.out, self.limit = out, limit
        self.digest = hashlib.sha256()
        self.size = 0
        self.head = b""
        self.filename = ""
        self.content_type = ""
        self.found = False
        self._headers: dict[bytes, bytes] = {}
        self._field = b""
        self._value = b""
        self._writing = False
        self.done = False  # the file part has ended

    def callbacks(self) -> MultipartCallbacks:
        return {
            "on_part_begin": self._part_begin,
            "on_header_field": self._header_field,
            "on_header_value": self._header_value,
            "on_header_end": self._header_end,
            "on_headers_finished": self._headers_finished,
            "on_part_data": self._part_data,
            "on_part_end": self._part_end,
        }

    def _part_begin(self) -> None:
        self._headers, self._field, self._value = {}, b"", b""

    def _header_field(self, data: bytes, start: int, end: int) -> None:
        self._field += data[start:end]

    def _header_value(self, data: bytes, start: int, end: int) -> None:
        self._value += data[start:end]

    def _header_end(self) -> None:
        self._headers[self._field.strip().lower()] = self._value.strip()
        self._field, self._value = b"", b""

    def _headers_finished(self) -> None:
        _, options = parse_options_header(self._headers.get(b"content-disposition", b""))
        self._writing = not self.done and options.get(b"name") == FILE_FIELD.encode()
        if self._writing:
            self.found = True
            self.filename = _text(options.get(b"filename", b""))
            self.content_type = _text(self._headers.get(b"content-type", b""))

    def _part_data(self, data: bytes, start: int, end: int) -> None:
        if not self._writing:
            return
        chunk = data[start:end]
        self.size += len(chunk)
        if self.size > self.limit:
            raise _too_large(self.limit)
        if len(self.head) < HEAD_BYTES:
            self.head += chunk[: HEAD_BYTES - len(self.head)]
        self.digest.update(chunk)
        self.out.write(chunk)

    def _part_end(self) -> None:
        if self._writing:
            self._writing, self.done = False, True


def multipart_boundary(content_type: str | None) -> bytes:
    """Boundary of a ``multipart/form-data`` content type (415 for anything else)."""
    media_type, options = parse_options_header(content_type or "")
    boundary = options.get(b"boundary")
    if media_type != b"multipart/form-data" or not boundary:
        raise Problem(
            415,
            "Unsupported Media Type",
            f"upload the file as multipart/form-data with a {FILE_FIELD!r} part",
            "unsupported-media-type",
        )
    return boundary


async def stage_upload(
    chunks: AsyncIterator[bytes], content_type: str | None, content_length: str | None, directory: Path, limit: int
) -> StagedFile:
    """Stream a multipart body into a temp file under ``directory``; the caller owns (moves or deletes) it.

    413 if the file part exceeds ``limit`` bytes (checked from ``Content-Length`` up front when
    given, and while receiving), 415 if not multipart, 400 if the body is cut short (the file part
    or the closing boundary missing), 422 without a ``file`` part.
    """
    boundary = multipart_boundary(content_type)
    body_limit = limit + MULTIPART_OVERHEAD_BYTES
    if content_length is not None and content_length.isdigit() and int(content_length) > body_limit:
        raise _too_large(limit)
    directory.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(dir=directory, prefix="upload-", suffix=".part")
    path = Path(name)
    try:
        with os.fdopen(fd, "wb") as out:
            sink = _FilePartSink(out, limit)
            parser = MultipartParser(boundary, sink.callbacks())
            received = 0
            async for chunk in chunks:
                received += len(chunk)
                if received > body_limit:
                    raise _too_large(limit)
                parser.write(chunk)
            parser.finalize()
            if sink.found and not (sink.done and parser.state == MultipartState.END):
                raise MultipartParseError("the body ends before the file part and its closing boundary")
    except MultipartParseError as exc:
        path.unlink(missing_ok=True)
        raise Problem(400, "Malformed multipart body", str(exc), "malformed-multipart") from None
    except BaseException:
        path.unlink(missing_ok=True)
        raise
    if not sink.found:
        path.unlink(missing_ok=True)
        raise Problem(422, "No file", f"the multipart body has no {FILE_FIELD!r} part", "validation-error")
    return StagedFile(path, sink.digest.hexdigest(), sink.size, sink.head, sink.filename, sink.content_type)
