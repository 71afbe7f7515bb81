"""Read a complex FRF from a universal file (UFF) dataset 58, with pyuff.

A problem names the file and ``dataset N, point K`` (``N`` 0-based as in pyuff, ``K``
1-based).

pyuff opens files by name and reads them whole, so the file is first read here with
:func:`slides.files.read_bytes` (a regular file of at most
:data:`slides.files.MAX_DATA_BYTES`; a FIFO or ``/dev/zero`` is refused before pyuff
sees it) and pyuff reads a private copy of exactly those bytes.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from slides.errors import InputFileError, MeasurementDataError
from slides.files import MAX_DATA_BYTES, read_bytes
from slides.io.readers.csv_rows import check_coherence, first_true, scaled
from slides.model.measurements import FrfData

_UFF_FUNCTION_TYPES = {
    0: "general or unknown",
    1: "time response",
    2: "auto spectrum",
    3: "cross spectrum",
    4: "frequency response function",
    5: "transmissibility",
    6: "coherence",
    9: "power spectral density",
}
_UFF_FREQUENCY_TYPES = (0, 18)  # abscissa specific data type: 0 unknown, 18 frequency


@contextlib.contextmanager
def _private_copy(path: Path) -> Iterator[str]:
    """The path of a private copy of ``path`` (read with :func:`~slides.files.read_bytes`),
    removed afterwards."""
    raw = read_bytes(path, limit=MAX_DATA_BYTES, what="UFF file")
    try:
        tmp = tempfile.TemporaryDirectory(prefix="slides-uff-")
    except OSError as exc:  # no usable temporary folder
        raise InputFileError(
            f"cannot make a temporary folder for pyuff's copy ({exc})", source=str(path)
        ) from None
    with tmp as folder:
        copy = os.path.join(folder, "data.uff")
        try:
            with open(copy, "wb") as f:
                f.write(raw)
        except OSError as exc:  # the temporary folder is full
            raise InputFileError(
                f"cannot copy the file for pyuff into {folder} ({exc.strerror})",
                source=str(path),
            ) from None
        del raw
        yield copy


def _pyuff_message(exc: Exception, copy: str, path: Path) -> str:
    """pyuff's message with the private copy's name replaced by the file's."""
    return str(exc).replace(copy, str(path))


def _uff_dataset(
    uff, path: Path, copy: str, index: int, n: int, types, field: str, func: int
) -> dict:
    """Dataset ``index`` (named ``field``), a dataset 58 of function type ``func``."""
    if not 0 <= index < n:
        raise MeasurementDataError(
            f"{field} {index} does not exist: the file holds {n} dataset(s), indices 0-{n - 1}",
            source=str(path),
        )
    if int(types[index]) != 58:
        raise MeasurementDataError(
            f"dataset {index} is a type {int(types[index])} dataset; expected 58 "
            "(function at nodal DOF)",
            source=str(path),
        )
    try:
        d = uff.read_sets(index)
        have = int(d.get("func_type", 0))
        d["x"], d["data"]  # noqa: B018 -- pyuff left them out: not a readable dataset 58
    except Exception as exc:  # pyuff raises bare Exception
        raise MeasurementDataError(
            f"cannot read dataset {index} ({_pyuff_message(exc, copy, path)})", source=str(path)
        ) from None
    if have != func:
        raise MeasurementDataError(
            f"{field} {index} has function type {have} "
            f"({_UFF_FUNCTION_TYPES.get(have, 'other')}); expected {func} "
            f"({_UFF_FUNCTION_TYPES[func]})",
            source=str(path),
        )
    return d


def _uff_abscissa(path: Path, index: int, d: dict) -> np.ndarray:
    spec = int(d.get("abscissa_spec_data_type", 0) or 0)
    if spec not in _UFF_FREQUENCY_TYPES:
        raise MeasurementDataError(
            f"dataset {index}: abscissa specific data type is {spec}; expected 18 "
            "(frequency) or 0 (unknown)",
            source=str(path),
        )
    x = np.asarray(d["x"], dtype=float).ravel()
    with np.errstate(invalid="ignore"):
        finite, neg = np.isfinite(x), x < 0
        step = np.diff(x)
        back = np.concatenate([[False], ~(step > 0)])
    k = first_true(~finite | neg | back)
    if k is None:
        return x
    where = f"dataset {index}, point {k + 1}"
    if not finite[k]:
        raise MeasurementDataError(f"{where}: frequency is not finite", source=str(path))
    if neg[k]:
        raise MeasurementDataError(f"{where}: frequency {x[k]:g} is negative", source=str(path))
    word = "duplicate" if x[k] == x[k - 1] else "decreasing"
    raise MeasurementDataError(
        f"{where}: {word} frequency {x[k]:g} after {x[k - 1]:g}; expected strictly "
        "increasing frequencies",
        source=str(path),
    )


def read_frf_uff(
    path: str | Path,
    *,
    dataset: int,
    coherence_dataset: int | None = None,
    scale: float = 1.0,
) -> FrfData:
    """Read a complex FRF from a universal file (UFF) dataset 58 with pyuff.

    The dataset must be function type 4 (frequency response function) with complex
    ordinates; its abscissa (``x``) is taken as frequency [Hz]. The file's own unit
    exponents are not interpreted: ``scale`` (from the manifest's unit) converts the
    values to SI. A coherence may come from another dataset 58 of function type 6
    with the same abscissa.

    Parameters
    ----------
    path : str or Path
        The ``.uff`` / ``.unv`` file.
    dataset : int
        0-based index of the FRF among all datasets of the file (pyuff's ``setn``).
    coherence_dataset : int, optional
        0-based index of a coherence dataset (function type 6).
    scale : float
        Factor from the file's FRF unit to SI [-].

    Returns
    -------
    FrfData
        Frequencies [Hz], complex ``h`` in SI, coherence or None; ``source`` is
        ``"<path>#dataset <N>"``.

    Raises
    ------
    MeasurementDataError
        Unreadable file, index out of range, wrong dataset or function type, real
        data, non-finite values, non-increasing frequencies, coherence outside [0, 1]
        (naming ``dataset N, point K``, K 1-based).
    """
    p = Path(path)
    with _private_copy(p) as copy:
        return _read_uff(p, copy, dataset, coherence_dataset, scale)


def _read_uff(
    p: Path, copy: str, dataset: int, coherence_dataset: int | None, scale: float
) -> FrfData:
    import pyuff

    try:
        uff = pyuff.UFF(copy)
        n = int(uff.get_n_sets())
        types = uff.get_set_types()
    except Exception as exc:  # pyuff raises bare Exception
        raise MeasurementDataError(
            f"not a readable UFF file ({_pyuff_message(exc, copy, p)})", source=str(p)
        ) from None
    if n == 0:
        raise MeasurementDataError("no UFF datasets found in the file", source=str(p))
    d = _uff_dataset(uff, p, copy, dataset, n, types, "dataset", 4)
    x = _uff_abscissa(p, dataset, d)
    data = np.asarray(d["data"])
    if not np.iscomplexobj(data):
        raise MeasurementDataError(
            f"dataset {dataset} holds real values; an FRF needs complex values", source=str(p)
        )
    data = data.ravel()
    if data.shape != x.shape:
        raise MeasurementDataError(
            f"dataset {dataset}: {data.size} values but {x.size} frequencies", source=str(p)
        )
    if data.size == 0:
        raise MeasurementDataError(f"dataset {dataset} holds no values", source=str(p))
    bad = np.flatnonzero(~np.isfinite(data))
    if bad.size:
        raise MeasurementDataError(
            f"dataset {dataset}, point {bad[0] + 1}: value is not finite", source=str(p)
        )
    h = scaled(data, scale, lambda k: f"dataset {dataset}, point {k + 1}", str(p))
    coh = None
    if coherence_dataset is not None:
        c = _uff_dataset(uff, p, copy, coherence_dataset, n, types, "coherence_dataset", 6)
        cx = _uff_abscissa(p, coherence_dataset, c)
        if cx.shape != x.shape or not np.allclose(cx, x, rtol=1e-6, atol=0.0):
            raise MeasurementDataError(
                f"coherence_dataset {coherence_dataset} has other frequencies than dataset "
                f"{dataset}",
                source=str(p),
            )
        coh = np.real(np.asarray(c["data"])).astype(float).ravel()
        if coh.shape != x.shape:
            raise MeasurementDataError(
                f"coherence_dataset {coherence_dataset}: {coh.size} values but {x.size} "
                "frequencies",
                source=str(p),
            )
        check_coherence(p, coh, lambda k: f"dataset {coherence_dataset}, point {k + 1}")
    return FrfData(frequency=x, h=h, coherence=coh, source=f"{p}#dataset {dataset}")
