"""Re-solving a DPP cvxpy problem from its canonical data with Clarabel, skipping cvxpy's per-solve work.

Contract: ``CanonicalClarabel(problem, settings)`` canonicalises a DPP ``problem`` once
(``problem.get_problem_data("CLARABEL")``) and builds one ``clarabel.DefaultSolver``.
:meth:`solve` takes the Parameter values (or reads the Parameters' own), applies cvxpy's
own parameter-to-data tensors (the ParamConeProg's reduced tensors) to refresh only the
parameter-dependent part of Clarabel's q, A and b (the sparsity pattern is fixed by
canonicalisation, so Clarabel keeps its memory and symbolic factorisation), solves, and
returns the status and the requested variables' values and constraints' duals. The first
solve checks the refreshed data against ``ParamConeProg.apply_parameters``. Solves hand the
raw solution to cvxpy's own inversion (``problem.unpack_results``) until one has checked
that reading Clarabel's x and z at the variables' columns and the constraints' rows gives
exactly cvxpy's values; later solves read them there, so the problem's own Variables then
keep that solve's values: use what :meth:`solve` returns. ``problem.solve`` on the same problem stays available for
checking. Parameters with attributes (sign, PSD, sparsity, bounds) and a quadratic
objective matrix that depends on a Parameter are refused: their values would need cvxpy's
validation or another map. A solver failure is returned as its cvxpy status with no
values on the direct read (cvxpy's inversion, used until the check passes, raises
``SolverError`` as ``problem.solve`` does).

Why: for a small problem ``problem.solve`` spends most of its time in cvxpy, not in the
solver (validating values, re-applying the parameter map through generic sparse code,
rebuilding the solver's inputs). Clarabel is an interior-point method, so "warm start"
means reusing the solver object through ``update``, as cvxpy's own Clarabel interface does
with ``warm_start=True``; there are no iterates to warm-start.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

SOLVER = "CLARABEL"


def _depends_on_parameters(tensor) -> bool:
    """A (entries, n_params + 1) tensor whose columns other than the constant one hold entries."""
    tensor = sp.csc_array(tensor)
    return tensor.shape[1] > 1 and tensor[:, :-1].nnz > 0


class CanonicalClarabel:
    """One DPP problem, canonicalised once and re-solved through Clarabel's python API."""

    def __init__(self, problem, settings: dict | None = None):
        self.problem = problem
        self.settings = dict(settings or {})
        self._solver = None

    def _setup(self):
        import clarabel
        from cvxpy.reductions.solvers.conic_solvers.clarabel_conif import CLARABEL, dims_to_solver_cones

        for param in self.problem.parameters():
            if any(param.attributes.values()):
                raise ValueError(f"parameter {param.name()} has attributes; solve it with problem.solve")
        data, chain, inverse_data = self.problem.get_problem_data(SOLVER, enforce_dpp=True,
                                                                  solver_opts=self.settings)
        prog = data["param_prob"]
        self._chain, self._inverse_data, self._prog = chain, inverse_data, prog
        n_var = prog.x.size
        self._param_vec = np.zeros(prog.total_param_size + 1)
        self._param_vec[-1] = 1.0  # the constant column of cvxpy's parameter vector
        reduced_P = getattr(prog, "reduced_P", None)
        if reduced_P is not None and reduced_P.matrix_data is not None \
                and _depends_on_parameters(reduced_P.matrix_data):
            raise ValueError("the quadratic objective depends on a parameter; solve it with problem.solve")
        self._q_tensor = sp.csr_array(prog.q)  # (n_var + 1, n_params + 1): q and the offset d
        prog.reduced_A.cache()
        self._A_tensor = sp.csr_array(prog.reduced_A.reduced_mat)
        indices, indptr, shape = prog.reduced_A.problem_data_index
        # cvxpy keeps [A | b] as one CSC matrix: the first n_var columns are A, the last b.
        self._nnz_A = int(indptr[n_var])
        self._b_rows = np.asarray(indices[self._nnz_A:])
        self._b = np.zeros(int(shape[0]))
        self._update_q = _depends_on_parameters(self._q_tensor)
        self._fill_parameter_vector()
        q, A_values, b = self._refresh()
        A = sp.csc_array((A_values, indices[: self._nnz_A], indptr[: n_var + 1]), shape=(int(shape[0]), n_var))
        P = sp.triu(data["P"]).tocsc() if "P" in data else sp.csc_array((n_var, n_var))
        # One-time check of the tensor refresh against cvxpy's own apply_parameters
        # (Clarabel's convention is A x + s = b, hence the minus sign).
        q_ref, A_ref, b_ref = data["c"], sp.csc_array(data["A"]), data["b"]
        scale = max(abs(A_ref).max(), np.abs(b_ref).max(), np.abs(q_ref).max(), 1.0)
        if max(np.abs(q - q_ref).max(), np.abs(b - b_ref).max(), abs(A - A_ref).max()) > 1e-12 * scale:
            raise RuntimeError("canonical data refreshed from cvxpy's tensors differ from apply_parameters")
        settings = CLARABEL.parse_solver_opts(False, self.settings)
        self._solver = clarabel.DefaultSolver(P, q, A, b, dims_to_solver_cones(data["dims"]), settings)

    def _fill_parameter_vector(self):
        prog = self._prog
        for param in prog.parameters:
            value = param.value
            if value is None:
                raise ValueError(f"parameter {param.name()} has no value")
            col = prog.param_id_to_col[param.id]
            self._param_vec[col: col + param.size] = np.asarray(value).ravel(order="F")

    def _refresh(self):
        """(q, A's CSC values, b) for Clarabel at the current parameter vector; stores the offset."""
        qd = self._q_tensor @ self._param_vec
        self._offset = float(qd[-1])
        values = self._A_tensor @ self._param_vec
        self._b[self._b_rows] = values[self._nnz_A:]
        return qd[:-1], -values[: self._nnz_A], self._b

    def _direct_map(self, variables, constraints):
        """Where each variable sits in Clarabel's x and each constraint's dual in z, or None
        when a constraint is not found under its own id in the solver's inverse data."""
        solver_inverse = self._inverse_data[-1]
        inverse = getattr(solver_inverse, "inverse_data", solver_inverse)
        rows, start = {}, 0
        for con in list(inverse["eq_constr"]) + list(inverse["other_constr"]):
            rows[con.id] = slice(start, start + con.size)
            start += con.size
        if any(con.id not in rows for con in constraints):
            return None
        x_cols = {var: slice(self._prog.var_id_to_col[var.id], self._prog.var_id_to_col[var.id] + var.size)
                  for var in variables}
        return x_cols, {con: rows[con.id] for con in constraints}

    def solve(self, values: dict | None = None, variables=(), constraints=()):
        """Solve at ``values`` ({Parameter: array}, stored into the Parameters) or at the
        Parameters' current values. Returns (status, {variable: value}, {constraint: dual})
        for the given ``variables`` and ``constraints`` (values None when no solution).

        Until a solve has checked that reading x and z at the variables' columns and the
        constraints' rows gives exactly cvxpy's numbers, solves invert through
        ``problem.unpack_results`` (so the problem's own variables and duals are set);
        after that they read x and z directly."""
        from cvxpy import settings as cvxpy_settings
        from cvxpy.reductions.solvers.conic_solvers.clarabel_conif import CLARABEL

        if values is not None:
            for param, value in values.items():
                value = np.asarray(value, dtype=float)
                if value.shape != param.shape:
                    raise ValueError(f"{param.name()}: shape {value.shape}, expected {param.shape}")
                param.save_value(value)  # shape checked; no attributes to validate (see _setup)
        if self._solver is None:
            self._setup()
        else:
            self._fill_parameter_vector()
            q, A_values, b = self._refresh()
            if self._update_q:
                self._solver.update(q=q, A=A_values, b=b)
            else:
                self._solver.update(A=A_values, b=b)
        solution = self._solver.solve()
        direct = getattr(self, "_direct", None)
        if direct is not None and direct[0] == (tuple(variables), tuple(constraints)):
            status = CLARABEL.STATUS_MAP.get(str(solution.status), cvxpy_settings.SOLVER_ERROR)
            if status not in cvxpy_settings.SOLUTION_PRESENT:
                return status, {var: None for var in variables}, {con: None for con in constraints}
            x, z = np.asarray(solution.x), np.asarray(solution.z)
            x_cols, z_rows = direct[1]
            return (status, {var: x[x_cols[var]].reshape(var.shape, order="F") for var in variables},
                    {con: z[z_rows[con]].reshape(con.shape, order="F") for con in constraints})
        # The objective's constant term depends on the Parameters: refresh it before inverting.
        solver_inverse = self._inverse_data[-1]
        getattr(solver_inverse, "inverse_data", solver_inverse)[cvxpy_settings.OFFSET] = self._offset
        self.problem.unpack_results(solution, self._chain, self._inverse_data)
        primal = {var: var.value for var in variables}
        duals = {con: con.dual_value for con in constraints}
        # The direct read maps statuses itself, so it is not used with accept_unknown.
        if self.problem.status in cvxpy_settings.SOLUTION_PRESENT \
                and CLARABEL.ACCEPT_UNKNOWN not in self.settings:
            mapping = self._direct_map(variables, constraints)
            if mapping is not None:
                x, z = np.asarray(solution.x), np.asarray(solution.z)
                same = all(np.array_equal(x[mapping[0][var]].reshape(var.shape, order="F"), primal[var])
                           for var in variables) and \
                    all(np.array_equal(z[mapping[1][con]].reshape(con.shape, order="F"), duals[con])
                        for con in constraints)
                if same:
                    self._direct = ((tuple(variables), tuple(constraints)), mapping)
        return self.problem.status, primal, duals
