"""The kernels' on-disk cache follows every source change of the library, not only the kernel's own file."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import models.compiled
from models.compiled import source_digest
from models.gear import kernels as gear_kernels


def test_digest_changes_with_any_source_file(tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "sub" / "b.py").write_text("y = 2\n")
    (tmp_path / "notes.txt").write_text("not source\n")
    before = source_digest(tmp_path)
    (tmp_path / "notes.txt").write_text("still not source\n")
    assert source_digest(tmp_path) == before
    (tmp_path / "sub" / "b.py").write_text("y = 3\n")
    assert source_digest(tmp_path) != before


def test_library_kernels_are_cached_under_the_source_digest() -> None:
    directory = models.compiled.cache_directory()
    assert directory is not None
    assert directory.name == source_digest()[:16]
    assert str(gear_kernels.fiala._cache._cache_path).startswith(str(directory))


CALLEE = "from pkg.compiled import kernel\n\n\n@kernel()\ndef f(x):\n    return x + {increment}\n"
CALLER = "from pkg.a import f\nfrom pkg.compiled import kernel\n\n\n@kernel()\ndef g(x):\n    return f(x) * 1.0\n"


def test_a_kernel_calling_another_files_kernel_sees_its_change(tmp_path: Path) -> None:
    """numba alone keeps the caller's cached machine code with the old callee inlined (the stale-cache bug)."""
    package = tmp_path / "pkg"
    package.mkdir()
    (package / "__init__.py").write_text("")
    shutil.copy(models.compiled.__file__, package / "compiled.py")
    (package / "b.py").write_text(CALLER)
    environment = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"), "PYTHONPATH": str(tmp_path)}
    script = textwrap.dedent("from pkg.b import g\nprint(g(3.0))")

    def run() -> float:
        out = subprocess.run(
            [sys.executable, "-c", script], env=environment, cwd=tmp_path, capture_output=True, text=True, check=True
        )
        return float(out.stdout)

    (package / "a.py").write_text(CALLEE.format(increment=1))
    assert run() == 4.0
    assert run() == 4.0  # from the cache
    (package / "a.py").write_text(CALLEE.format(increment=100))
    assert run() == 103.0
