"""QP backends for the whole-body controller, through qpsolvers, selectable by name.

Every backend solves

.. math::
    \\min_x \\tfrac12 x^\\top P x + q^\\top x \\quad\\text{s.t.}\\quad
    G x \\le h,\\ A x = b,\\ lb \\le x \\le ub

and returns ``x`` or ``None`` (infeasible, failed, or not finite). Tolerances are
set so that the solutions meet the constraints to 1e-8 (the controller checks
it anyway). ``benchmarks/wbc_tick.py`` measures them side by side; the default
is the fastest one measured there (DAQP).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable

import numpy as np

from wbc.errors import WbcError

#: backend name -> (qpsolvers function name, keyword settings, wants sparse matrices)
BACKENDS: dict[str, tuple[str, dict, bool]] = {
    "daqp": ("daqp_solve_qp", {"primal_tol": 1e-11, "dual_tol": 1e-11}, False),
    "quadprog": ("quadprog_solve_qp", {}, False),
    "proxqp": ("proxqp_solve_qp", {"eps_abs": 1e-11, "eps_rel": 0.0, "backend": "dense"}, False),
    "osqp": (
        "osqp_solve_qp",
        {"eps_abs": 1e-11, "eps_rel": 1e-11, "polish": True, "max_iter": 20000, "verbose": False},
        True,
    ),
}
#: the fastest backend measured by benchmarks/wbc_tick.py that meets 1e-8
DEFAULT_SOLVER = "daqp"


def available() -> list[str]:
    """Backends whose solver package is installed."""
    import qpsolvers

    return [name for name in BACKENDS if name in qpsolvers.available_solvers]


QpFunction = Callable[..., "np.ndarray | None"]


def get_backend(name: str) -> QpFunction:
    """The solve function of backend ``name``: ``f(P, q, G, h, A, b, lb, ub) -> x | None``.

    Raises:
        WbcError: unknown name, or its solver package is not installed (the
            message says how to install it).
    """
    if name not in BACKENDS:
        raise WbcError(f"unknown QP solver {name!r}; choose one of {sorted(BACKENDS)}")
    import qpsolvers

    if name not in qpsolvers.available_solvers:
        raise WbcError(
            f"QP solver {name!r} is not installed; install it with `pip install qpsolvers[{name}]` "
            f"or choose one of {available()}"
        )
    fname, settings, sparse = BACKENDS[name]
    fun = getattr(qpsolvers, fname)
    if sparse:
        import scipy.sparse as sp

        def solve(P, q, G, h, A, b, lb, ub):  # noqa: N803 - QP notation
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                return fun(
                    sp.csc_matrix(P),
                    q,
                    None if G is None else sp.csc_matrix(G),
                    h,
                    None if A is None else sp.csc_matrix(A),
                    b,
                    lb,
                    ub,
                    **settings,
                )

    else:

        def solve(P, q, G, h, A, b, lb, ub):  # noqa: N803 - QP notation
            return fun(P, q, G, h, A, b, lb, ub, **settings)

    def safe(P, q, G, h, A, b, lb, ub):  # noqa: N803 - QP notation
        try:
            x = solve(P, q, G, h, A, b, lb, ub)
        except Exception:  # noqa: BLE001 - a backend failure is a failed solve, never an exception in the loop
            return None
        if x is None or not all(map(math.isfinite, x.tolist())):
            return None
        return x

    safe.__name__ = f"solve_{name}"
    return safe
