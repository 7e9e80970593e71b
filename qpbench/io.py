"""Save and load QPs as ``.npz`` in qpsolvers' key layout, never with pickle.

Keys ``P, q, G, h, A, b, lb, ub`` are those of :meth:`qpsolvers.Problem.save`, so
:meth:`qpsolvers.Problem.load` (and qpbenchmark) read our files. An absent constraint set is
stored as an empty array (``G`` of shape ``(0, n)``) and an absent box as infinite bounds,
rather than qpsolvers' pickled ``None``; both read back as absent.
Blocks and metadata go in one extra key, ``qpbench``, holding a JSON string.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import asdict
from pathlib import Path

import numpy as np

from .exceptions import ProblemError, ProblemFileError
from .qp import QP, Block, Metadata

KEYS = ("P", "q", "G", "h", "A", "b", "lb", "ub")
META_KEY = "qpbench"


def save_qp(qp: QP, path: str | Path) -> Path:
    """Write ``qp`` to ``path`` (``.npz`` appended if missing) and return the path."""
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_name(path.name + ".npz")
    n = qp.n
    arrays = {
        "P": qp.P,
        "q": qp.q,
        "G": qp.G if qp.G is not None else np.zeros((0, n)),
        "h": qp.h if qp.h is not None else np.zeros(0),
        "A": qp.A if qp.A is not None else np.zeros((0, n)),
        "b": qp.b if qp.b is not None else np.zeros(0),
        "lb": qp.lb if qp.lb is not None else np.full(n, -np.inf),
        "ub": qp.ub if qp.ub is not None else np.full(n, np.inf),
    }
    meta = {
        "eq_blocks": [asdict(b) for b in qp.eq_blocks],
        "ineq_blocks": [asdict(b) for b in qp.ineq_blocks],
        "box_name": qp.box_name,
        "box_equation": qp.box_equation,
        "metadata": asdict(qp.metadata),
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(path, **arrays, **{META_KEY: np.array(json.dumps(meta))})
    return path


def load_qp(path: str | Path) -> QP:
    """Read a QP written by :func:`save_qp` or by :meth:`qpsolvers.Problem.save`.

    Raises
    ------
    ProblemFileError
        If the file is missing, is not an ``.npz`` or lacks ``P``/``q``.
    ProblemError
        If the arrays do not form a valid QP.
    """
    path = Path(path)
    if not path.is_file():
        raise ProblemFileError(f"{path}: no such file")
    try:
        data = np.load(path, allow_pickle=False)
    except (OSError, ValueError, zipfile.BadZipFile) as error:
        raise ProblemFileError(f"{path}: not a readable .npz file ({error})") from None
    with data:
        arrays = {key: _optional(data, key) for key in KEYS}
        meta = json.loads(str(data[META_KEY])) if META_KEY in data.files else {}
    lb, ub = arrays["lb"], arrays["ub"]
    if lb is not None and ub is not None and np.all(np.isneginf(lb)) and np.all(np.isposinf(ub)):
        arrays["lb"] = arrays["ub"] = None  # an infinite box is no box (how save_qp writes "none")
    for key in ("P", "q"):
        if arrays[key] is None:
            raise ProblemFileError(f"{path}: missing key '{key}' (expected qpsolvers keys {KEYS})")
    try:
        metadata = meta.get("metadata", {"problem_id": path.stem})
        return QP(
            **arrays,
            eq_blocks=[Block(**b) for b in meta["eq_blocks"]] if "eq_blocks" in meta else None,
            ineq_blocks=[Block(**b) for b in meta["ineq_blocks"]] if "ineq_blocks" in meta else None,
            box_name=meta.get("box_name", "box"),
            box_equation=meta.get("box_equation", ""),
            metadata=Metadata(**metadata),
        )
    except TypeError as error:
        raise ProblemFileError(f"{path}: bad '{META_KEY}' metadata ({error})") from None
    except ProblemError as error:
        raise ProblemError(error.field, f"{error.detail} (in {path})") from None


def _optional(data, key: str) -> np.ndarray | None:
    """Array under ``key``, or ``None`` if absent or pickled (qpsolvers' ``None``)."""
    if key not in data.files:
        return None
    try:
        value = data[key]
    except ValueError:  # object array: qpsolvers saves None this way; we do not unpickle
        return None
    if key in ("G", "A") and value.ndim == 2 and value.shape[0] == 0:
        return None
    if key in ("h", "b") and value.size == 0:
        return None
    return value
