"""Reading numpy data files safely: never unpickle, say what is wrong with the file.

``np.load`` of a text file or of an archive with object arrays fails with a message that
suggests ``allow_pickle=True`` - loading a pickle runs arbitrary code, so symaero never does,
and the user is told instead which file and which array is not numeric data. Every data file
a model or an option names (``[structure].file``, ``[integral].aero_database``, mode shapes)
is read through :func:`read_npz` / :func:`read_npy`; they are opened read-only.
"""

from __future__ import annotations

import os
import zipfile
from pathlib import Path

import numpy as np

from .errors import SymaeroError

NPZ_MAGIC = (b"PK\x03\x04", b"PK\x05\x06")
NPY_MAGIC = b"\x93NUMPY"


class DataFileError(SymaeroError):
    """A data file is missing, not a numpy file or CSV table, or holds non-numeric (pickled) data (exit 2)."""

    exit_code = 2


def _head(path: Path, n: int) -> bytes:
    try:
        with open(path, "rb") as f:
            return f.read(n)
    except OSError as exc:
        raise DataFileError(f"{path}: cannot read ({exc.strerror or exc})") from None


def _pickled(key: str) -> str:
    return (f"array '{key}' holds Python objects (a pickle), not numbers; symaero reads numeric arrays only "
            "and never unpickles data (it could run code): save it with numeric dtypes")


def read_npz(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """All arrays of a ``.npz`` archive, without unpickling.

    Raises
    ------
    DataFileError
        The file is missing, not a zip archive of ``.npy`` arrays, or an array is an object
        (pickled) array; the message names the file and the array.
    """
    p = Path(path)
    if not p.is_file():
        raise DataFileError(f"{p}: no such file")
    head = _head(p, 6)
    if not head.startswith(NPZ_MAGIC):
        kind = "a single .npy array" if head.startswith(NPY_MAGIC) else "not a numpy archive (text or other data)"
        raise DataFileError(f"{p}: expected a .npz archive (numpy.savez), the file is {kind}")
    out: dict[str, np.ndarray] = {}
    try:
        with np.load(p, allow_pickle=False) as f:
            for key in f.files:
                try:
                    out[key] = f[key]
                except ValueError:
                    raise DataFileError(f"{p}: {_pickled(key)}") from None
    except (OSError, zipfile.BadZipFile, EOFError) as exc:
        raise DataFileError(f"{p}: damaged .npz archive ({exc})") from None
    except ValueError as exc:
        raise DataFileError(f"{p}: not a valid .npz archive ({str(exc).split('.')[0]})") from None
    return out


def read_npy(path: str | os.PathLike) -> np.ndarray:
    """One array from a ``.npy`` file, without unpickling (errors as :func:`read_npz`)."""
    p = Path(path)
    if not p.is_file():
        raise DataFileError(f"{p}: no such file")
    if not _head(p, 6).startswith(NPY_MAGIC):
        raise DataFileError(f"{p}: expected a .npy array file (numpy.save), the file is not one")
    try:
        return np.load(p, allow_pickle=False)
    except ValueError:
        raise DataFileError(f"{p}: {_pickled(p.stem)}") from None
    except (OSError, EOFError) as exc:
        raise DataFileError(f"{p}: damaged .npy file ({exc})") from None
