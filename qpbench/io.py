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
import math
import os
import zipfile
from collections.abc import Mapping
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import scipy.io
import scipy.sparse

from .exceptions import ProblemError, ProblemFileError
from .qp import QP, Block, Metadata

KEYS = ("P", "q", "G", "h", "A", "b", "lb", "ub")
META_KEY = "qpbench"
#: Environment variable: the most array elements a problem file may declare (default 10 million,
#: 80 MB of floats), checked from the file's headers before anything is allocated.
MAX_ELEMENTS_VARIABLE = "QPBENCH_MAX_ELEMENTS"


def max_elements() -> int:
    """The most elements one array of a problem file may declare (``$QPBENCH_MAX_ELEMENTS``, default 1e7)."""
    try:
        return int(os.environ.get(MAX_ELEMENTS_VARIABLE, 10_000_000))
    except ValueError:
        raise ProblemFileError(
            f"${MAX_ELEMENTS_VARIABLE} must be a whole number, got {os.environ[MAX_ELEMENTS_VARIABLE]!r}"
        ) from None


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
    return json.dumps(
        {
            "eq_blocks": [asdict(b) for b in qp.eq_blocks],
            "ineq_blocks": [asdict(b) for b in qp.ineq_blocks],
            "box_name": qp.box_name,
            "box_equation": qp.box_equation,
            "metadata": asdict(qp.metadata),
        }
    )


def qp_from_arrays(arrays: Mapping[str, np.ndarray | None], meta: object, source: str) -> QP:
    """Rebuild a QP from stored arrays (``None`` or empty for absent parts) and its metadata.

    Raises
    ------
    ProblemFileError
        If ``P`` or ``q`` is missing, or the metadata is malformed (``source`` names the file).
    ProblemError
        If the arrays do not form a valid QP.
    """
    meta = _checked_meta(meta, source)
    arrays = {key: _present(key, arrays.get(key)) for key in KEYS}
    lb, ub = arrays["lb"], arrays["ub"]
    if lb is not None and ub is not None and np.all(np.isneginf(lb)) and np.all(np.isposinf(ub)):
        arrays["lb"] = arrays["ub"] = None  # an infinite box is no box (how qp_arrays writes "none")
    P, q = arrays["P"], arrays["q"]
    if P is None or q is None:
        key = "P" if P is None else "q"
        raise ProblemFileError(f"{source}: missing key '{key}' (expected qpsolvers keys {KEYS})")
    try:
        metadata = meta.get("metadata", {"problem_id": Path(source).stem})
        return QP(
            P,
            q,
            *(arrays[key] for key in ("G", "h", "A", "b", "lb", "ub")),
            eq_blocks=[Block(**b) for b in meta["eq_blocks"]] if "eq_blocks" in meta else None,
            ineq_blocks=[Block(**b) for b in meta["ineq_blocks"]] if "ineq_blocks" in meta else None,
            box_name=meta.get("box_name", "box"),
            box_equation=meta.get("box_equation", ""),
            metadata=Metadata(**metadata),
        )
    except (TypeError, ValueError) as error:
        raise ProblemFileError(f"{source}: bad '{META_KEY}' metadata ({error})") from None
    except ProblemError as error:
        raise ProblemError(error.field, f"{error.detail} (in {source})") from None


#: Types of the metadata fields a problem file may carry (JSON types).
META_TYPES = {
    "problem_id": (str,),
    "chapter": (int, type(None)),
    "scenario": (str,),
    "theta": (list, type(None)),
    "t": (int, float, type(None)),
    "equations": (list,),
    "description": (str,),
}
BLOCK_TYPES = {"name": (str,), "kind": (str,), "start": (int,), "stop": (int,), "equation": (str,)}


def _checked_meta(meta: object, source: str) -> dict:
    """``meta`` if it is a well-typed ``qpbench`` metadata object, else :class:`ProblemFileError` naming the field."""

    def bad(field: str, what: str) -> ProblemFileError:
        return ProblemFileError(f"{source}: bad '{META_KEY}' metadata: {field} {what}")

    if not isinstance(meta, dict):
        raise bad("(the whole)", f"is a JSON {type(meta).__name__}, expected an object")
    metadata = meta.get("metadata", {})
    if not isinstance(metadata, dict):
        raise bad("metadata", f"is a JSON {type(metadata).__name__}, expected an object")
    for field, value in metadata.items():
        types = META_TYPES.get(field)
        if types is None:
            raise bad(f"metadata.{field}", "is not a metadata field")
        if not isinstance(value, types) or isinstance(value, bool):
            raise bad(f"metadata.{field}", f"is {value!r}, expected {' or '.join(t.__name__ for t in types)}")
    for key in ("eq_blocks", "ineq_blocks"):
        blocks = meta.get(key, [])
        if not isinstance(blocks, list) or not all(isinstance(b, dict) for b in blocks):
            raise bad(key, "must be a list of objects")
        for block in blocks:
            for field, value in block.items():
                types = BLOCK_TYPES.get(field)
                if types is None or not isinstance(value, types) or isinstance(value, bool):
                    raise bad(f"{key}.{field}", f"is {value!r}")
    for key in ("box_name", "box_equation"):
        if not isinstance(meta.get(key, ""), str):
            raise bad(key, f"is {meta[key]!r}, expected a string")
    return meta


def save_qp(qp: QP, path: str | Path) -> Path:
    """Write ``qp`` to ``path`` (``.npz`` appended if missing) and return the path."""
    path = _with_suffix(path, ".npz")
    arrays: dict[str, Any] = {**qp_arrays(qp), META_KEY: np.array(qp_meta(qp))}
    np.savez(path, **arrays)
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
    _check_npz_sizes(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {key: _optional(data, key) for key in KEYS}
            meta = json.loads(str(data[META_KEY])) if META_KEY in data.files else {}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError) as error:  # json errors are ValueErrors
        raise ProblemFileError(f"{path}: not a readable .npz file ({type(error).__name__}: {error})") from None
    return qp_from_arrays(arrays, meta, str(path))


def _check_npz_sizes(path: Path) -> None:
    """Refuse, from the zip directory and the ``.npy`` headers alone, a file that declares too much.

    Checked before any array is read: each member's uncompressed size and each array's declared
    shape against :func:`max_elements` (a 482-byte file can declare a 1e6 x 1e6 ``P``; a 3 MB
    zip can inflate to gigabytes). Object arrays are never unpickled: they read as absent
    (qpsolvers saves ``None`` so).
    """
    limit = max_elements()
    try:
        with zipfile.ZipFile(path) as archive:
            for info in archive.infolist():
                if info.file_size > 8 * limit + 4096:
                    raise ProblemFileError(
                        f"{path}: member '{info.filename}' inflates to {info.file_size} bytes, "
                        f"more than {limit} floats (${MAX_ELEMENTS_VARIABLE})"
                    )
                with archive.open(info) as stream:
                    version = np.lib.format.read_magic(stream)
                    read_header = (
                        np.lib.format.read_array_header_1_0
                        if version == (1, 0)
                        else np.lib.format.read_array_header_2_0
                    )
                    shape, _, dtype = read_header(stream)
                if not dtype.hasobject and math.prod(shape) > limit:  # object arrays are never read (no pickle)
                    raise ProblemFileError(
                        f"{path}: '{info.filename}' declares shape {shape}, more than {limit} "
                        f"elements (${MAX_ELEMENTS_VARIABLE})"
                    )
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as error:
        raise ProblemFileError(f"{path}: not a readable .npz file ({type(error).__name__}: {error})") from None


def save_mat(qp: QP, path: str | Path) -> Path:
    """Write ``qp`` as a MATLAB ``.mat`` file (``.mat`` appended if missing) and return the path."""
    path = _with_suffix(path, ".mat")
    scipy.io.savemat(path, {**qp_arrays(qp), META_KEY: qp_meta(qp)}, oned_as="column")
    return path


def load_mat(path: str | Path) -> QP:
    """Read a QP written by :func:`save_mat` (or any ``.mat`` with the qpsolvers keys), or a
    Maros-Meszaros problem in the public set's layout (:func:`from_maros_meszaros`).

    Raises
    ------
    ProblemFileError
        If the file is missing, not a ``.mat`` file, or lacks ``P``/``q``.
    """
    path = _existing(path)
    limit = max_elements()
    try:
        for name, shape, _ in scipy.io.whosmat(path):  # declared sizes, before anything is read
            if math.prod(shape) > limit:
                raise ProblemFileError(
                    f"{path}: '{name}' declares shape {shape}, more than {limit} elements (${MAX_ELEMENTS_VARIABLE})"
                )
        data = scipy.io.loadmat(path)
        if MAROS_MESZAROS_KEYS <= set(data) and "G" not in data:
            return from_maros_meszaros({key: data[key] for key in MAROS_MESZAROS_KEYS}, path.stem, str(path))
        arrays = {key: as_dense(data[key]) for key in KEYS if key in data}
        meta = json.loads(str(data[META_KEY][0])) if META_KEY in data else {}
    except (
        OSError,
        ValueError,
        TypeError,
        EOFError,
        IndexError,
        NotImplementedError,
        scipy.io.matlab.MatReadError,
    ) as error:
        raise ProblemFileError(f"{path}: not a readable .mat file ({type(error).__name__}: {error})") from None
    for key in ("q", "h", "b", "lb", "ub"):  # MATLAB vectors are columns
        if key in arrays:
            arrays[key] = arrays[key].reshape(-1)
    return qp_from_arrays(arrays, meta, str(path))


#: The keys of a Maros-Meszaros ``.mat`` file (``min 1/2 x'Px + q'x + r  s.t.  l <= A x <= u``).
MAROS_MESZAROS_KEYS = frozenset({"P", "q", "A", "l", "u", "n", "m"})

#: The Maros-Meszaros files' infinity: a bound past it is none.
MAROS_MESZAROS_INFINITY = 9e19

#: Bounds closer than this make an equality row (qpbenchmark's test of ``u - l``).
EQUAL_BOUNDS = 1e-10


def from_maros_meszaros(data: Mapping[str, object], name: str, source: str) -> QP:
    """The QP of a Maros-Meszaros problem, converted as qpbenchmark's Maros-Meszaros test set does.

    The public files (``sif2mat.m`` of proxqp_benchmark) hold ``P, q, r, A, l, u, n, m`` with
    ``A = [C; I]`` (the last ``n`` rows are the box) and 1e20 for infinity. Rows of ``C`` whose
    bounds agree to 1e-10 become equalities ``C_i x = u_i``; the others the inequalities
    ``C x <= u`` and ``-C x <= -l``, without the rows whose bound is infinite. The constant ``r``
    does not change the minimizer and is not kept (objectives differ from the file's by ``r``).

    Raises
    ------
    ProblemFileError
        If the arrays are not in that layout (the message names the field).
    """
    P, q, A = as_dense(data["P"]), as_dense(data["q"]).reshape(-1), as_dense(data["A"])
    l, u = as_dense(data["l"]).reshape(-1), as_dense(data["u"]).reshape(-1)
    n, m = int(as_dense(data["n"]).reshape(-1)[0]), int(as_dense(data["m"]).reshape(-1)[0])
    if A.shape != (m, n) or l.shape != (m,) or u.shape != (m,) or m < n:
        raise ProblemFileError(
            f"{source}: 'A' is {A.shape}, 'l' {l.shape}, 'u' {u.shape}: expected A of (m, n) = ({m}, {n}) "
            "ending in the identity of the box, l and u of (m,) (the Maros-Meszaros layout)"
        )
    l = np.where(l < -MAROS_MESZAROS_INFINITY, -np.inf, l)
    u = np.where(u > MAROS_MESZAROS_INFINITY, np.inf, u)
    C, l_c, u_c, lb, ub = A[:-n], l[:-n], u[:-n], l[-n:], u[-n:]
    equal = u_c - l_c < EQUAL_BOUNDS
    G = np.vstack([C[~equal], -C[~equal]])
    h = np.concatenate([u_c[~equal], -l_c[~equal]])
    finite = h < np.inf
    arrays = {"P": P, "q": q, "G": G[finite], "h": h[finite], "A": C[equal], "b": u_c[equal], "lb": lb, "ub": ub}
    description = f"Maros-Meszaros {name} (n = {n}, {int(equal.sum())} equalities, {int(finite.sum())} inequalities)"
    return qp_from_arrays(arrays, {"metadata": {"problem_id": name, "description": description}}, source)


def as_dense(value: object) -> np.ndarray:
    """A ``.mat`` file's array (sparse ones included: the Maros-Meszaros matrices) as a dense float array."""
    if scipy.sparse.issparse(value):
        return np.asarray(value.toarray(), dtype=float)  # type: ignore[attr-defined]
    return np.asarray(value, dtype=float)


def _with_suffix(path: str | Path, suffix: str) -> Path:
    path = Path(path)
    if path.suffix != suffix:
        path = path.with_name(path.name + suffix)
    path.parent.mkdir(parents=True, exist_ok=True)
    return path


def _existing(path: str | Path) -> Path:
    path = Path(path)
    try:
        str(path).encode("utf-8")
    except UnicodeEncodeError:
        raise ProblemFileError(
            f"{str(path).encode('utf-8', 'surrogateescape')!r}: the file name is not valid UTF-8"
        ) from None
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
