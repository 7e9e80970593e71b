"""Numba's cache of qpbench's kernels is dropped whole when a kernel's source changes."""

from __future__ import annotations

import importlib
from pathlib import Path

import qpbench
from qpbench.kernel_cache import STAMP, kernel_files, refresh_kernel_cache


def test_the_cache_is_dropped_when_a_kernel_changes_and_kept_otherwise(tmp_path):
    (tmp_path / "loops.py").write_text("from numba import njit\n\n\n@njit(cache=True)\ndef f(x):\n    return x\n")
    (tmp_path / "caller.py").write_text("@njit\ndef g(x):\n    return f(x)\n")
    (tmp_path / "plain.py").write_text("def h():\n    return '@njit'\n")
    cache = tmp_path / "__pycache__"
    cache.mkdir()

    def cached_files(*names: str) -> list[Path]:
        files = [cache / name for name in names]
        for path in files:
            path.write_bytes(b"compiled")
        return files

    assert kernel_files(tmp_path) == sorted([(tmp_path / "caller.py").resolve(), (tmp_path / "loops.py").resolve()])
    stale = cached_files("loops.f-4.py311.nbi", "loops.f-4.py311.nbc", "caller.g-1.py311.nbi")
    assert refresh_kernel_cache(tmp_path)  # no record yet: what is there may be stale
    assert not any(path.exists() for path in stale) and (cache / STAMP).exists()
    kept = cached_files("loops.f-4.py311.nbi", "caller.g-1.py311.nbi")
    assert not refresh_kernel_cache(tmp_path)  # nothing changed
    assert all(path.exists() for path in kept)
    (tmp_path / "plain.py").write_text("def h():\n    return 1\n")
    assert not refresh_kernel_cache(tmp_path)  # not a kernel's file
    (tmp_path / "loops.py").write_text("from numba import njit\n\n\n@njit(cache=True)\ndef f(x):\n    return 2 * x\n")
    assert refresh_kernel_cache(tmp_path)  # a callee changed: the caller's cache goes too
    assert not any(path.exists() for path in kept)


def test_qpbench_records_its_kernels_sources():
    root = Path(qpbench.__file__).parent
    names = {path.name for path in kernel_files(root)}
    assert {"kkt.py", "kernels.py", "compiled.py", "array_forms.py", "saddle.py", "tick.py", "batch.py"} <= names
    importlib.import_module("qpbench.kkt")  # its kernels are declared with qpbench.kernel_cache.njit

    assert (root / "__pycache__" / STAMP).exists()  # written when the first kernel was declared
    assert not refresh_kernel_cache()  # and current
