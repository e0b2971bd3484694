"""Synthetic systems with the structure of the Euler state-space UVLM wake (2.2.43-2.2.45).

Used by the tests and benchmarks of the reduction methods where the real linear UVLM is not
needed: the same sparsity, the same Jordan-chain dynamics and the same per-column layout,
at any size, in milliseconds.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .systems import SparseStateSpace


def wake_like_system(n_columns: int = 22, n_rows: int = 100, dt: float = 0.1, n_inputs: int = 3,
                     n_outputs: int = 6, coupling: float = 0.05, seed: int = 0) -> tuple[SparseStateSpace, list[np.ndarray]]:
    """A continuous-time system shaped like the Euler UVLM wake model (2.2.45).

    States ``x[j*n_rows + i]`` = wake ring ``i`` rows behind trailing-edge panel ``j``
    (column by column, as :func:`symaero.geometry.wake.prescribed_wake` orders them). Each
    column is the Euler form of the wake shift (2.2.43), ``dot(x_i) = (x_(i-1) - x_i)/dt``,
    fed at its first ring by the trailing-edge circulation

        Gamma_TE,j = sum_m b_jm u_m - coupling sum_k sum_i a^|j-k| (1+i)^-2 x_(k,i)

    (inputs, plus the weak feedback of all wake rings on the TE circulation that
    ``-T_P A^-1 B`` carries, decaying downstream and across the span). Outputs are
    "strip loads" ``y_l = sum_j sum_i w_lj (1+i)^-2 x_(j,i) + (D u)_l`` with weights
    concentrated around station ``l``. Input patterns: uniform, linear and cosine spanwise
    (like heave, roll and a bending shape).

    Returns
    -------
    (SparseStateSpace, list of index arrays)
        The system (sparse ``A``) and its wake-column partition.
    """
    rng = np.random.default_rng(seed)
    nc, nr = n_columns, n_rows
    n = nc * nr
    eta = (np.arange(nc) + 0.5) / nc
    idx = np.arange(n).reshape(nc, nr)
    decay = 1.0 / (1.0 + np.arange(nr)) ** 2
    # wake shift (2.2.43) in Euler form: -x_i/dt on the diagonal, +x_(i-1)/dt below it
    rows = [idx.ravel(), idx[:, 1:].ravel()]
    cols = [idx.ravel(), idx[:, :-1].ravel()]
    vals = [np.full(n, -1.0 / dt), np.full(nc * (nr - 1), 1.0 / dt)]
    # TE feedback: dense first-ring rows, like -T_P A^-1 B
    span = 0.6 ** np.abs(np.arange(nc)[:, None] - np.arange(nc)[None, :])
    fb = -coupling * span[:, :, None] * decay[None, None, :]  # (j, k, i)
    rr, kk, ii = np.meshgrid(np.arange(nc), np.arange(nc), np.arange(nr), indexing="ij")
    rows.append(idx[rr, 0].ravel())
    cols.append(idx[kk, ii].ravel())
    vals.append(fb.ravel() / dt)
    A = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))
    patterns = [np.ones(nc), 2 * eta - 1, np.cos(np.pi * eta)]
    patterns += [rng.standard_normal(nc) for _ in range(max(0, n_inputs - 3))]
    Bte = np.column_stack(patterns[:n_inputs])  # (nc, p)
    B = sp.csr_matrix((n, n_inputs))
    B = sp.lil_matrix((n, n_inputs))
    B[idx[:, 0], :] = Bte / dt
    stations = (np.arange(n_outputs) + 0.5) / n_outputs
    w = np.exp(-((eta[None, :] - stations[:, None]) / 0.15) ** 2)  # (q, nc)
    C = sp.csr_matrix((w[:, :, None] * decay[None, None, :]).reshape(n_outputs, n))
    D = 0.1 * rng.standard_normal((n_outputs, n_inputs))
    names_in = ["heave", "roll", "bending"] + [f"u{m}" for m in range(3, n_inputs)]
    sys = SparseStateSpace(A.tocsr(), B.tocsr(), C, D, inputs=names_in[:n_inputs],
                           outputs=[f"strip_L{l}" for l in range(n_outputs)],
                           states=[f"gamma_w_{j}_{i}" for j in range(nc) for i in range(n_rows)], name="wake_like")
    return sys, [idx[j] for j in range(nc)]
