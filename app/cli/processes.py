"""Child processes that never outlive the process that started them."""

from __future__ import annotations

import ctypes
import signal
import subprocess
import sys
from collections.abc import Mapping, Sequence
from typing import Any

_PR_SET_PDEATHSIG = 1
#: resolved in the parent, so the forked child only makes the call (no dynamic loading after fork)
_prctl = ctypes.CDLL(None, use_errno=True).prctl if sys.platform.startswith("linux") else None


def die_with_parent() -> None:
    """``preexec_fn``: ask Linux to SIGTERM this child when its parent dies (even by SIGKILL)."""
    if _prctl is not None:
        _prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


def start_child(args: Sequence[str], env: Mapping[str, str] | None = None, **popen: Any) -> subprocess.Popen[bytes]:
    """Start ``args`` in its own session (a terminal's Ctrl-C reaches only the parent, which stops
    its children in order) and tied to the parent's life."""
    return subprocess.Popen(
        list(args),
        env=dict(env) if env is not None else None,
        start_new_session=True,
        preexec_fn=die_with_parent,
        **popen,
    )


def stop_child(process: subprocess.Popen[bytes], timeout: float = 30.0) -> int:
    """SIGTERM, wait up to ``timeout`` s, then SIGKILL; returns the exit code."""
    if process.poll() is None:
        process.terminate()
        try:
            process.wait(timeout)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
    return process.returncode
