"""QP backends for the whole-body controller, through qpsolvers, selectable by name.

Every backend solves

.. math::
    \\min_x \\tfrac12 x^\\top P x + q^\\top x \\quad\\text{s.t.}\\quad
    G x \\le h,\\ A x = b,\\ lb \\le x \\le ub

and returns ``x`` or ``None`` (infeasible, failed, or not finite). Tolerances are
set so that the solutions meet the constraints to 1e-8 (the controller checks
it anyway). ``benchmarks/wbc_tick.py`` measures them side by side; the default
is the fastest one measured there (DAQP).

The default backend calls DAQP's own ``daqp.solve`` with the very arrays that
qpsolvers' DAQP interface would build (box bounds first, then ``G x ≤ h``,
then ``A x = b``; same settings), written into buffers kept between calls:
the same solution, without qpsolvers' per-call layer (its ``Problem`` and
``Solution`` objects and fresh arrays cost about as much as the solve). The
other backends go through qpsolvers.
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
    if name == "daqp":
        return _safe(_daqp_direct(BACKENDS[name][1]), name)
    return _qpsolvers_backend(name)


def _qpsolvers_backend(name: str) -> QpFunction:
    """Backend ``name`` through qpsolvers' interface (for ``daqp``: the reference of the direct call)."""
    import qpsolvers

    _, settings, sparse = BACKENDS[name]
    import importlib

    # qpsolvers' own interface to this solver, on one persistent Problem whose fields are replaced
    # every tick (skips re-validating the same shapes 500 times a second).
    fun = getattr(importlib.import_module(f"qpsolvers.solvers.{name}_"), f"{name}_solve_problem")
    problem = qpsolvers.Problem(np.eye(1), np.zeros(1))
    if sparse:
        import scipy.sparse as sp

        def solve(P, q, G, h, A, b, lb, ub):  # noqa: N803 - QP notation
            problem.P, problem.q = sp.csc_matrix(P), q
            problem.G, problem.h = (None if G is None else sp.csc_matrix(G)), h
            problem.A, problem.b = (None if A is None else sp.csc_matrix(A)), b
            problem.lb, problem.ub = lb, ub
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                sol = fun(problem, **settings)
            return sol.x if sol.found else None

    else:

        def solve(P, q, G, h, A, b, lb, ub):  # noqa: N803 - QP notation
            problem.P, problem.q, problem.G, problem.h = P, q, G, h
            problem.A, problem.b, problem.lb, problem.ub = A, b, lb, ub
            sol = fun(problem, **settings)
            return sol.x if sol.found else None

    return _safe(solve, name)


def _safe(solve: QpFunction, name: str) -> QpFunction:
    """``solve`` that returns ``None`` instead of raising or returning a non-finite ``x``."""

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


def _daqp_direct(settings: dict) -> QpFunction:
    """DAQP's ``daqp.solve`` on the arrays qpsolvers' ``daqp_solve_problem`` builds, in reused buffers."""
    from ctypes import c_int

    import daqp

    primal_tol, dual_tol = settings["primal_tol"], settings["dual_tol"]
    if set(settings) != {"primal_tol", "dual_tol"}:
        raise WbcError(f"the direct DAQP call takes primal_tol and dual_tol only, got {sorted(settings)}")
    buffers: dict[tuple[int, int, int, int], tuple] = {}
    solve_qp = daqp.solve

    def solve(P, q, G, h, A, b, lb, ub):  # noqa: N803 - QP notation
        n = q.shape[0]
        mi = 0 if G is None else G.shape[0]
        me = 0 if A is None else A.shape[0]
        ms = ub.shape[0] if ub is not None else (lb.shape[0] if lb is not None else 0)
        key = (n, ms, mi, me)
        buf = buffers.get(key)
        if buf is None:
            m = ms + mi + me
            sense = np.zeros(m, dtype=c_int)
            sense[ms + mi :] = 5  # equality rows
            buf = buffers[key] = (np.empty((mi + me, n)), np.empty(m), np.full(m, -1e30), sense)
        a_tot, bupper, blower, sense = buf
        if ms:
            bupper[:ms] = 1e30 if ub is None else ub
            blower[:ms] = -1e30 if lb is None else lb
        if mi:
            a_tot[:mi] = G
            bupper[ms : ms + mi] = h
        if me:
            a_tot[mi:] = A
            bupper[ms + mi :] = b
        x, _, flag, _ = solve_qp(P, q, a_tot, bupper, blower, sense, primal_tol=primal_tol, dual_tol=dual_tol)
        return x if flag > 0 else None

    return solve


class DaqpProblem:
    """DAQP's arrays for one problem shape, kept between solves, with named views to write the data into.

    ``n`` variables with box bounds ``lb ≤ x ≤ ub``, ``mi`` rows ``G x ≤ h``, ``me`` rows ``A x = b``,
    laid out as qpsolvers' DAQP interface lays them out (so :meth:`solve` returns what the ``daqp``
    backend returns for the same data, bit for bit): write ``G``, ``h``, ``A``, ``b``, ``lb``, ``ub`` in
    place (they are views of the solver's input arrays), then call :meth:`solve` — no copy, no
    per-call allocation on this side. The control tick's solve; :func:`get_backend` is the general one.

    Args:
        n: number of variables.
        mi: inequality rows.
        me: equality rows.
    """

    def __init__(self, n: int, mi: int, me: int) -> None:
        from ctypes import c_int

        import daqp

        settings = BACKENDS["daqp"][1]
        self._primal_tol, self._dual_tol = settings["primal_tol"], settings["dual_tol"]
        self._solve = daqp.solve
        self.n, self.mi, self.me = n, mi, me
        m = n + mi + me
        self._a = np.zeros((mi + me, n))
        self._bupper = np.zeros(m)
        self._blower = np.full(m, -1e30)
        self._sense = np.zeros(m, dtype=c_int)
        self._sense[n + mi :] = 5  # equality rows
        self.G, self.A = self._a[:mi], self._a[mi:]
        self.ub, self.h, self.b = self._bupper[:n], self._bupper[n : n + mi], self._bupper[n + mi :]
        self.lb = self._blower[:n]

    def solve(self, P: np.ndarray, q: np.ndarray) -> np.ndarray | None:  # noqa: N803 - QP notation
        """``argmin ½ xᵀPx + qᵀx`` under the constraints written in the views, or ``None`` (no solution
        found, or DAQP raised). The result may be non-finite only if the data were."""
        try:
            x, _, flag, _ = self._solve(
                P,
                q,
                self._a,
                self._bupper,
                self._blower,
                self._sense,
                primal_tol=self._primal_tol,
                dual_tol=self._dual_tol,
            )
        except Exception:  # noqa: BLE001 - a solver failure is a failed solve
            return None
        return x if flag > 0 else None
