"""Save and load QPs as ``.npz`` in qpsolvers' key layout (never with pickle), or as MATLAB ``.mat``.

Keys ``P, q, G, h, A, b, lb, ub`` are those of :meth:`qpsolvers.Problem.save`, so
:meth:`qpsolvers.Problem.load` (and qpbenchmark) read our files. An absent constraint set is
stored as an empty array (``G`` of shape ``(0, n)``) and an absent box as infinite bounds,
rather than qpsolvers' pickled ``None``; both read back as absent.
Blocks and metadata go in one extra key, ``qpbench``, holding a JSON string.

The ``.mat`` files (SciPy's :func:`scipy.io.savemat`, MATLAB 5 format) hold the same keys,
vectors as columns, so that in MATLAB ``s = load('ch4-random-00.mat');
x = quadprog(s.P, s.q, s.G, s.h, s.A, s.b, s.lb, s.ub)`` solves the problem (quadprog's
``A, b`` are our ``G, h`` and its ``Aeq, beq`` our ``A, b``).
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import asdict
from pathlib import Path

import numpy as np
import scipy.io

from .exceptions import ProblemError, ProblemFileError
from .qp import QP, Block, Metadata

KEYS = ("P", "q", "G", "h", "A", "b", "lb", "ub")
META_KEY = "qpbench"


def qp_arrays(qp: QP) -> dict[str, np.ndarray]:
    """The eight qpsolvers arrays of ``qp``, absent parts empty (``(0, n)``) or infinite (box)."""
    n = qp.n
    return {
        "P": qp.P,
        "q": qp.q,
        "G": qp.G if qp.G is not None else np.zeros((0, n)),
        "h": qp.h if qp.h is not None else np.zeros(0),
        "A": qp.A if qp.A is not None else np.zeros((0, n)),
        "b": qp.b if qp.b is not None else np.zeros(0),
        "lb": qp.lb if qp.lb is not None else np.full(n, -np.inf),
        "ub": qp.ub if qp.ub is not None else np.full(n, np.inf),
    }


def qp_meta(qp: QP) -> str:
    """Blocks, box name and metadata of ``qp`` as the JSON string stored under ``qpbench``."""
    return json.dumps({
        "eq_blocks": [asdict(b) for b in qp.eq_blocks],
        "ineq_blocks": [asdict(b) for b in qp.ineq_blocks],
        "box_name": qp.box_name,
        "box_equation": qp.box_equation,
        "metadata": asdict(qp.metadata),
    })


def qp_from_arrays(arrays: dict[str, np.ndarray | None], meta: dict, source: str) -> QP:
    """Rebuild a QP from stored arrays (``None`` or empty for absent parts) and its metadata.

    Raises
    ------
    ProblemFileError
        If ``P`` or ``q`` is missing, or the metadata is malformed (``source`` names the file).
    ProblemError
        If the arrays do not form a valid QP.
    """
    arrays = {key: _present(key, arrays.get(key)) for key in KEYS}
    lb, ub = arrays["lb"], arrays["ub"]
    if lb is not None and ub is not None and np.all(np.isneginf(lb)) and np.all(np.isposinf(ub)):
        arrays["lb"] = arrays["ub"] = None  # an infinite box is no box (how qp_arrays writes "none")
    for key in ("P", "q"):
        if arrays[key] is None:
            raise ProblemFileError(f"{source}: missing key '{key}' (expected qpsolvers keys {KEYS})")
    try:
        metadata = meta.get("metadata", {"problem_id": Path(source).stem})
        return QP(
            **arrays,
            eq_blocks=[Block(**b) for b in meta["eq_blocks"]] if "eq_blocks" in meta else None,
            ineq_blocks=[Block(**b) for b in meta["ineq_blocks"]] if "ineq_blocks" in meta else None,
            box_name=meta.get("box_name", "box"),
            box_equation=meta.get("box_equation", ""),
            metadata=Metadata(**metadata),
        )
    except TypeError as error:
        raise ProblemFileError(f"{source}: bad '{META_KEY}' metadata ({error})") from None
    except ProblemError as error:
        raise ProblemError(error.field, f"{error.detail} (in {source})") from None


def save_qp(qp: QP, path: str | Path) -> Path:
    """Write ``qp`` to ``path`` (``.npz`` appended if missing) and return the path."""
    path = _with_suffix(path, ".npz")
    np.savez(path, **qp_arrays(qp), **{META_KEY: np.array(qp_meta(qp))})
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
    path = _existing(path)
    try:
        data = np.load(path, allow_pickle=False)
    except (OSError, ValueError, zipfile.BadZipFile) as error:
        raise ProblemFileError(f"{path}: not a readable .npz file ({error})") from None
    with data:
        arrays = {key: _optional(data, key) for key in KEYS}
        meta = json.loads(str(data[META_KEY])) if META_KEY in data.files else {}
    return qp_from_arrays(arrays, meta, str(path))


def save_mat(qp: QP, path: str | Path) -> Path:
    """Write ``qp`` as a MATLAB ``.mat`` file (``.mat`` appended if missing) and return the path."""
    path = _with_suffix(path, ".mat")
    scipy.io.savemat(path, {**qp_arrays(qp), META_KEY: qp_meta(qp)}, oned_as="column")
    return path


def load_mat(path: str | Path) -> QP:
    """Read a QP written by :func:`save_mat` (or any ``.mat`` with the qpsolvers keys).

    Raises
    ------
    ProblemFileError
        If the file is missing, not a ``.mat`` file, or lacks ``P``/``q``.
    """
    path = _existing(path)
    try:
        data = scipy.io.loadmat(path)
    except (OSError, ValueError) as error:
        raise ProblemFileError(f"{path}: not a readable .mat file ({error})") from None
    arrays = {key: np.asarray(data[key], dtype=float) for key in KEYS if key in data}
    for key in ("q", "h", "b", "lb", "ub"):  # MATLAB vectors are columns
        if key in arrays:
            arrays[key] = arrays[key].reshape(-1)
    meta = json.loads(str(data[META_KEY][0])) if META_KEY in data else {}
    return qp_from_arrays(arrays, meta, str(path))


def _with_suffix(path: str | Path, suffix: str) -> Path:
    path = Path(path)
    if path.suffix != suffix:
        path = path.with_name(path.name + suffix)
    path.parent.mkdir(parents=True, exist_ok=True)
    return path


def _existing(path: str | Path) -> Path:
    path = Path(path)
    if not path.is_file():
        raise ProblemFileError(f"{path}: no such file")
    return path


def _present(key: str, value: np.ndarray | None) -> np.ndarray | None:
    """``None`` for an absent part: no value, an empty ``G``/``A`` (0 rows) or ``h``/``b``."""
    if value is None:
        return None
    if key in ("G", "A") and value.ndim == 2 and value.shape[0] == 0:
        return None
    if key in ("h", "b") and value.size == 0:
        return None
    return value


def _optional(data, key: str) -> np.ndarray | None:
    """Array under ``key``, or ``None`` if absent or pickled (qpsolvers' ``None``)."""
    if key not in data.files:
        return None
    try:
        return data[key]
    except ValueError:  # object array: qpsolvers saves None this way; we do not unpickle
        return None
