"""Machine and package versions recorded with every run."""

from __future__ import annotations

import functools
import os
import platform
import subprocess
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path

PACKAGES = (
    "qpbench",
    "numpy",
    "scipy",
    "pin",
    "qpsolvers",
    "qpbenchmark",
    "cvxpy",
    "clarabel",
    "daqp",
    "highspy",
    "osqp",
    "piqp",
    "proxsuite",
    "qpalm",
    "quadprog",
    "scs",
    "pandas",
    "pyarrow",
)


@functools.cache
def cpu_model() -> str:
    """This machine's CPU model, recorded with each timed row (a cluster's rows come from several
    machines): ``model name`` of ``/proc/cpuinfo`` on Linux (no probe, no subprocess: it runs in
    Dask's worker processes too), else :func:`platform.processor`."""
    try:
        for line in Path("/proc/cpuinfo").read_text(encoding="utf-8", errors="replace").splitlines():
            key, _, value = line.partition(":")
            if key.strip() == "model name" and value.strip():
                return value.strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def _cpu() -> str:
    try:
        import cpuinfo

        return str(cpuinfo.get_cpu_info().get("brand_raw", platform.processor()))
    except Exception:  # noqa: BLE001 - py-cpuinfo probes the machine and may fail; the name is optional
        return platform.processor() or "unknown"


def _commit() -> str:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            timeout=5,
            cwd=Path(__file__).resolve().parent,
        )
        return out.stdout.strip() if out.returncode == 0 else "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def describe_environment() -> dict:
    """Machine (CPU, cores, OS, Python), package versions and the qpbench commit."""
    versions: dict[str, str | None] = {}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return {
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "cpu": _cpu(),
        "cores": os.cpu_count(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "commit": _commit(),
        "packages": versions,
    }
