"""Control histories from a file: ``symaero simulate --input control-history --history FILE.csv``.

A history is a CSV table with a header row ``t,<control>,<control>...``: times in s (strictly
increasing, from 0), and for each named control its deflection *increment* from the trim in deg.
Between rows the deflection is linear, after the last row it is held, before the first it is the
first row's value. ``symaero worst-case --over rudder --out DIR`` writes its optimum in this form
(``DIR/rudder_history.csv``), so the returned input is simulated by ``symaero simulate`` as any other
input case (the piecewise-linear node values of :func:`.parameterised.rudder_input`).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from ..data_files import DataFileError


@dataclass(frozen=True)
class ControlHistory:
    """Piecewise-linear control increments: ``times`` (n,) s, ``names`` of the controls, ``values_deg``
    (n, len(names)) increments from the trim in deg."""

    times: np.ndarray
    names: tuple[str, ...]
    values_deg: np.ndarray
    source: str = ""

    @classmethod
    def read_csv(cls, path: str | Path) -> "ControlHistory":
        """Read and check a history file (the errors name the file, the row and the column)."""
        where = str(path)
        try:
            with open(path, newline="") as fh:
                rows = [r for r in csv.reader(fh) if r and any(c.strip() for c in r)]
        except OSError as exc:
            raise DataFileError(f"{where}: cannot read the control history ({exc.strerror or exc})") from None
        except (UnicodeDecodeError, csv.Error) as exc:
            raise DataFileError(f"{where}: not a CSV text file ({exc})") from None
        if len(rows) < 2:
            raise DataFileError(f"{where}: a control history needs a header 't,<control>,...' and at least one row")
        header = [c.strip() for c in rows[0]]
        if header[0] != "t" or len(header) < 2:
            raise DataFileError(f"{where}: the header must be 't,<control>,...' (got '{','.join(header)}')")
        names = tuple(header[1:])
        if len(set(names)) != len(names) or any(not n for n in names):
            raise DataFileError(f"{where}: the control columns must be named, each once (got {', '.join(names)})")
        data = np.zeros((len(rows) - 1, len(header)))
        for i, r in enumerate(rows[1:], start=2):
            if len(r) != len(header):
                raise DataFileError(f"{where}, row {i}: {len(r)} values, the header has {len(header)}")
            for j, c in enumerate(r):
                try:
                    v = float(c)
                except ValueError:
                    raise DataFileError(f"{where}, row {i}, column '{header[j]}': '{c.strip()}' is not a number") from None
                if not math.isfinite(v):
                    raise DataFileError(f"{where}, row {i}, column '{header[j]}': {c.strip()} is not finite")
                data[i - 2, j] = v
        t = data[:, 0]
        if t[0] < 0 or np.any(np.diff(t) <= 0):
            raise DataFileError(f"{where}: the times (column 't') must start at 0 s or later and increase strictly")
        return cls(t, names, data[:, 1:], where)

    def write_csv(self, path: str | Path) -> None:
        """Write the table (no atomicity here: callers pass a temporary of :func:`symaero.outputs.write_atomic`)."""
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["t", *self.names])
            for t, row in zip(self.times, self.values_deg):
                w.writerow([repr(float(t)), *(repr(float(v)) for v in row)])

    def check_controls(self, control_names: list[str]) -> None:
        missing = [n for n in self.names if n not in control_names]
        if missing:
            raise DataFileError(f"{self.source or 'control history'}: the model has no control "
                             f"{', '.join(missing)} (it has: {', '.join(control_names)})")

    def increments(self, t, ops=np):
        """Increments in rad of :attr:`names` at ``t``: an array (nt, len(names)) for numpy times,
        a CasADi column for a symbolic scalar ``t`` (linear interpolant, held outside the table)."""
        V = np.deg2rad(self.values_deg)
        if ops is np:
            tt = np.asarray(t, float).ravel()
            return np.column_stack([np.interp(tt, self.times, V[:, j]) for j in range(V.shape[1])])
        if self.times.size == 1:
            return ca.DM(V[0])
        cols = []
        for j in range(V.shape[1]):
            # linear interpolant; casadi extrapolates linearly, so clamp t to hold the end values
            f = ca.interpolant(f"history_{j}", "linear", [self.times.tolist()], V[:, j].tolist())
            cols.append(f(ca.fmin(ca.fmax(t, float(self.times[0])), float(self.times[-1]))))
        return ca.vertcat(*cols)


__all__ = ["ControlHistory"]
