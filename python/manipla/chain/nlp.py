"""The seed's Ritz transcription (eq. 17–18) as one IPOPT problem.

Unknowns: the (N+3) × n B-spline control points C, bounded by the joint
limits (a B-spline stays in the convex hull of its control points, so the
whole path then respects them). Constraints: the end conditions, closure at
the interior knots, and the soft-minimum clearance ≥ margin at collocation
points. Objective: Gauss quadrature of the tracking error eᵀWe on every
interval plus a small ∫‖q''‖² term. Per-point CasADi Functions are mapped
over the points, so building the problem is cheap; everything that changes
between calls (ends, desired path, weights, margin) is a parameter or a
bound, so one solver object serves every plan of the same shape.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from .bspline import basis_matrix
from .clock import cpu_time
from .compiled import CompileError, compiled_solver
from .mechanism import SOFTMIN_SHARPNESS, Mechanism

# The modules whose code writes the NLP: their source is part of a compiled library's key.
FORMULATION_MODULES = ("nlp.py", "bspline.py")


@dataclass(frozen=True)
class Transcription:
    """The shape of the problem: what fixes the solver's structure."""

    intervals: int = 25
    quadrature: int = 3
    clearance_points: tuple[float, ...] = ()
    smoothness_weight: float = 6e-5
    max_iter: int = 500
    tol: float = 1e-9
    compiled: bool = False


@dataclass
class NLPSolution:
    control_points: np.ndarray
    objective: float
    iterations: int
    status: str
    success: bool
    cpu_time: float


def _sparse(matrix: np.ndarray) -> ca.DM:
    """A constant matrix without its structural zeros (keeps Jacobians sparse)."""
    return ca.sparsify(ca.DM(matrix))


def gauss_points(intervals: int, order: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre nodes and weights of every interval of [0, 1]."""
    x, w = np.polynomial.legendre.leggauss(order)
    starts = np.arange(intervals) / intervals
    s = (starts[:, None] + (x[None, :] + 1) / (2 * intervals)).ravel()
    return s, np.tile(w / (2 * intervals), intervals)


def clearance_grid(intervals: int, per_interval: int) -> np.ndarray:
    """Knots plus per_interval − 1 evenly spaced points inside each interval."""
    return np.linspace(0.0, 1.0, intervals * per_interval + 1)


def key_parts(m: Mechanism, t: Transcription) -> list[str | bytes]:
    """What the generated C depends on, cheap to compute: the mechanism's functions in the NLP and
    the helpers compiled beside them (serialised: kinematics, bases, grasps, spheres, obstacles), the
    transcription's structural fields (not the solver options, which are given when the library is
    loaded), the source of the modules that write the formulation, and NumPy's version (quadrature
    nodes, bases)."""
    here = Path(__file__).parent
    return [
        *(fn.serialize() for fn in (m.closure_fn, m.tracking_fn, m.soft_clearance_fn)),
        *(fn.serialize() for fn in m.helper_functions()),
        repr((t.intervals, t.quadrature, tuple(float(c) for c in t.clearance_points), float(t.smoothness_weight))),
        *((here / name).read_bytes() for name in FORMULATION_MODULES),
        f"numpy {np.__version__}",
    ]


def _soft_clearance_hessian(m: Mechanism) -> ca.Function:
    """(q, μ) ↦ the upper triangle of ∇²(Σₒ μₒ sₒ(q)), sₒ = −ln Σⱼ exp(−k dⱼ)/k the soft minima, written out.

    With the soft-min weights wⱼ = softmax(−k d)ⱼ (their sum 1) and gradients ∇dⱼ:
    ∇²sₒ = Σⱼ wⱼ ∇²dⱼ − k (Σⱼ wⱼ ∇dⱼ∇dⱼᵀ − ∇sₒ∇sₒᵀ), ∇sₒ = Σⱼ wⱼ ∇dⱼ. The first sum is the
    Hessian of one weighted sum of the distances, its weights held fixed: the same exact Hessian
    as AD of the log-sum-exp in about 30 % fewer operations. The two parts are functions of
    their own (so each is a C function of its own, of about half the size: the compiler's time
    grows faster than a function's length).
    """
    q = ca.SX.sym("q", m.nq)
    mu = ca.SX.sym("mu", len(m.obstacles))
    d = m.clearances_fn(q)  # every sphere against each obstacle in turn
    spheres = m.n_spheres
    J = ca.jacobian(d, q)
    weights, outer = [], ca.SX(m.nq, m.nq)
    for o in range(len(m.obstacles)):
        rows = slice(o * spheres, (o + 1) * spheres)
        shifted = ca.exp(-SOFTMIN_SHARPNESS * (d[rows] - ca.mmin(d[rows])))
        w = shifted / ca.sum1(shifted)
        Jo = J[rows, :]
        grad = ca.mtimes(Jo.T, w)
        outer -= SOFTMIN_SHARPNESS * mu[o] * (ca.mtimes(Jo.T, w * Jo) - ca.mtimes(grad, grad.T))
        weights.append(mu[o] * w)
    weighted = ca.Function("clearance_point_weights", [q, mu], [ca.vertcat(*weights), ca.triu(outer)])
    lam = ca.SX.sym("lam", d.shape[0])
    fixed = ca.Function("clearance_point_fixed_hess", [q, lam], [ca.triu(ca.hessian(ca.dot(lam, d), q)[0])])
    qm, mum = ca.MX.sym("q", m.nq), ca.MX.sym("mu", len(m.obstacles))
    w_mx, outer_mx = weighted(qm, mum)
    return ca.Function("clearance_point_hess", [qm, mum], [fixed(qm, w_mx) + outer_mx])


class RitzNLP:
    """One IPOPT solver for a mechanism and a transcription.

    The joint values at every evaluation point are unknowns of their own,
    tied to the control points by linear equations (q_i = B_i C). Each
    nonlinear function then touches one point's n joints, so the Hessian of
    the Lagrangian is block-diagonal plus nothing, and IPOPT's iterations
    stay cheap.
    """

    def __init__(self, mechanism: Mechanism, shape: Transcription):
        started = cpu_time()
        self.mechanism, self.shape = mechanism, shape
        N, n = shape.intervals, mechanism.nq
        self.quad_s, self.quad_w = gauss_points(N, shape.quadrature)
        knots = np.linspace(0, 1, N + 1)
        extra = np.setdiff1d(np.asarray(shape.clearance_points, dtype=float), knots)
        # Evaluation points: quadrature nodes, knots, extra clearance points.
        self.points = np.concatenate([self.quad_s, knots, extra])
        G, K = self.quad_s.size, knots.size
        P = self.points.size
        n_obst = len(mechanism.obstacles)

        c = ca.MX.sym("c", (N + 3) * n)
        qp = ca.MX.sym("q", n, P)
        C = ca.reshape(c, N + 3, n)
        p_Rd, p_pd, p_W = ca.MX.sym("Rd", 3, 3 * G), ca.MX.sym("pd", 3, G), ca.MX.sym("W", 6)
        track = mechanism.tracking_fn.map(G)(qp[:, :G], p_Rd, p_pd, ca.repmat(p_W, 1, G))
        f = ca.mtimes(track, ca.DM(self.quad_w))
        s2, w2 = gauss_points(N, 2)
        B2 = basis_matrix(s2, N, 2)
        Hs = B2.T @ (w2[:, None] * B2)
        f += shape.smoothness_weight * ca.sum1(ca.sum2(C * ca.mtimes(_sparse(Hs), C)))

        link = ca.vec(qp.T - ca.mtimes(_sparse(basis_matrix(self.points, N)), C))
        ends = ca.vec(ca.mtimes(_sparse(basis_matrix(np.array([0.0, 1.0]), N)), C).T)
        closure = ca.vec(mechanism.closure_fn.map(K - 2)(qp[:, G + 1 : G + K - 1]))
        g = [link, ends, closure]
        self.n_link = link.shape[0]
        self.n_eq = sum(gi.shape[0] for gi in g)
        if n_obst:
            g.append(ca.vec(mechanism.soft_clearance_fn.map(P)(qp)))
        self.n_ineq = P * n_obst
        self.n_c = (N + 3) * n
        p = ca.vertcat(ca.vec(p_Rd), ca.vec(p_pd), p_W)
        x = ca.vertcat(c, ca.vec(qp))
        options: dict[str, bool | int | float | str] = {
            "print_time": False,
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "ipopt.tol": shape.tol,
            "ipopt.constr_viol_tol": 1e-10,
            "ipopt.max_iter": shape.max_iter,
            "ipopt.mu_strategy": "adaptive",
        }
        g_all = ca.vertcat(*g)
        problem = {"x": x, "f": f, "g": g_all, "p": p}
        self.problem = problem  # the symbolic NLP (its derivatives are checked against CasADi's in the tests)

        def build() -> ca.Function:
            """The interpreted solver, with the assembled derivatives (a library has its own)."""
            jac_g, hess_lag = self._derivatives(x, p, qp, g_all, (link, ends), Hs, (G, K, P))
            return ca.nlpsol("ritz", "ipopt", problem, {**options, "jac_g": jac_g, "hess_lag": hess_lag})

        self.compiled, self.compile_note = False, ""
        if shape.compiled:
            try:  # the interpreted solver is built only when no library of this shape is cached
                self.solver, library, cached = compiled_solver(
                    self.key_parts(),
                    build,
                    options,
                    helpers=mechanism.helper_functions(),
                )
                mechanism.use_compiled(library)
                self.compiled = True
                self.compile_note = f"{'cached' if cached else 'compiled'} {library.name}"
            except CompileError as exc:
                self.compile_note = f"interpreted: {exc}"
        if not self.compiled:
            self.solver = build()
        self.setup_time = cpu_time() - started

    def key_parts(self) -> list[str | bytes]:
        return key_parts(self.mechanism, self.shape)

    def _derivatives(self, x, p, qp, g, linear, Hs: np.ndarray, sizes: tuple[int, int, int]):
        """The constraint Jacobian and the Lagrangian's Hessian (upper triangle), assembled from
        per-point derivatives taken symbolically on each point's own function (SX), mapped.

        The same exact derivatives as CasADi's automatic ones of the whole NLP, evaluated more
        cheaply: a point's clearance Jacobian in reverse mode (two rows) instead of ten forward
        directions, and its Hessian blocks without the Map's colouring. The link and end equations
        are linear (a constant Jacobian, no Hessian); the smoothness term's Hessian is constant.
        """
        m, shape = self.mechanism, self.shape
        n, n_c = m.nq, self.n_c
        G, K, P = sizes
        q = ca.SX.sym("q", n)
        point_jacobians, point_hessians = [], []  # (mapped blocks, their pattern, first point, count)
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", g.shape[0])
        # closure at the interior knots: rows after the link and end equations
        first_closure = sum(e.shape[0] for e in linear)
        lam_closure = ca.reshape(lam_g[first_closure : self.n_eq], m.n_closure, K - 2)
        h = m.closure_fn(q)
        lam = ca.SX.sym("lam", m.n_closure)
        jh = ca.Function("closure_point_jac", [q], [ca.jacobian(h, q)])
        hh = ca.Function("closure_point_hess", [q, lam], [ca.triu(ca.hessian(ca.dot(lam, h), q)[0])])
        knots = qp[:, G + 1 : G + K - 1]
        point_jacobians.append((jh.map(K - 2)(knots), jh.sparsity_out(0), G + 1, K - 2))
        point_hessians.append((hh.map(K - 2)(knots, lam_closure), hh.sparsity_out(0), G + 1, K - 2))
        # tracking at the quadrature points, weighted by σ·w_g
        Rd, pd, W, scale = ca.SX.sym("Rd", 3, 3), ca.SX.sym("pd", 3), ca.SX.sym("W", 6), ca.SX.sym("scale")
        track = m.tracking_fn(q, Rd, pd, W)
        ht = ca.Function("tracking_point_hess", [q, Rd, pd, W, scale], [ca.triu(ca.hessian(scale * track, q)[0])])
        n_par = 9 * G
        p_Rd, p_pd, p_W = ca.reshape(p[:n_par], 3, 3 * G), ca.reshape(p[n_par : n_par + 3 * G], 3, G), p[-6:]
        weights = lam_f * ca.DM(self.quad_w).T
        blocks = ht.map(G)(qp[:, :G], p_Rd, p_pd, ca.repmat(p_W, 1, G), weights)
        point_hessians.append((blocks, ht.sparsity_out(0), 0, G))
        # soft clearance at every point
        n_obst = len(m.obstacles)
        if n_obst:
            soft = m.soft_clearance_fn(q)
            jc = ca.Function("clearance_point_jac", [q], [ca.jacobian(soft, q)])
            hc = _soft_clearance_hessian(m)
            lam_clear = ca.reshape(lam_g[self.n_eq :], n_obst, P)
            point_jacobians.append((jc.map(P)(qp), jc.sparsity_out(0), 0, P))
            point_hessians.append((hc.map(P)(qp, lam_clear), hc.sparsity_out(0), 0, P))

        lin = ca.vertcat(*linear)
        J_linear = ca.Function("linear_jac", [x], [ca.jacobian(lin, x)])(np.zeros(x.shape[0]))
        rows = [ca.MX(J_linear)]
        for blocks, pattern, first, count in point_jacobians:
            diagonal = ca.sparsity_cast(blocks, ca.diagcat(*[pattern] * count))
            before, after = n_c + first * n, (P - first - count) * n
            rows.append(ca.horzcat(ca.MX(diagonal.shape[0], before), diagonal, ca.MX(diagonal.shape[0], after)))
        jac_g = ca.Function("nlp_jac_g", [x, p], [g, ca.vertcat(*rows)], ["x", "p"], ["g", "jac_g_x"])

        H_q = ca.MX(n * P, n * P)
        for blocks, pattern, first, count in point_hessians:
            diagonal = ca.sparsity_cast(blocks, ca.diagcat(*[pattern] * count))
            H_q += ca.diagcat(
                ca.MX(first * n, first * n), diagonal, ca.MX((P - first - count) * n, (P - first - count) * n)
            )
        H_c = ca.triu(_sparse(np.kron(np.eye(n), 2 * shape.smoothness_weight * Hs)))
        hess = ca.diagcat(lam_f * ca.MX(H_c), H_q)
        hess_lag = ca.Function(
            "nlp_hess_l", [x, p, lam_f, lam_g], [hess], ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"]
        )
        return jac_g, hess_lag

    def solve(
        self,
        C0: np.ndarray,
        q_start: np.ndarray,
        q_goal: np.ndarray,
        desired: list[np.ndarray],
        W: np.ndarray,
        margin: float,
    ) -> NLPSolution:
        """desired: 4×4 object poses at the quadrature points (self.quad_s)."""
        m, N = self.mechanism, self.shape.intervals
        Rd = np.hstack([T[:3, :3] for T in desired])
        pd = np.stack([T[:3, 3] for T in desired], axis=1)
        p = np.concatenate([Rd.ravel(order="F"), pd.ravel(order="F"), W])
        lbg = np.concatenate(
            [
                np.zeros(self.n_link),
                q_start,
                q_goal,
                np.zeros(self.n_eq - self.n_link - 2 * m.nq),
                np.full(self.n_ineq, margin),
            ]
        )
        ubg = np.concatenate([lbg[: self.n_eq], np.full(self.n_ineq, np.inf)])
        P = self.points.size
        lbx = np.concatenate([np.tile(m.lower, (N + 3, 1)).ravel(order="F"), np.tile(m.lower, P)])
        ubx = np.concatenate([np.tile(m.upper, (N + 3, 1)).ravel(order="F"), np.tile(m.upper, P)])
        C0 = np.asarray(C0, dtype=float)
        Q0 = basis_matrix(self.points, N) @ C0
        x0 = np.clip(np.concatenate([C0.ravel(order="F"), Q0.ravel()]), lbx, ubx)
        started = cpu_time()
        out = self.solver(x0=x0, p=p, lbg=lbg, ubg=ubg, lbx=lbx, ubx=ubx)
        cpu = cpu_time() - started
        stats = self.solver.stats()
        C = np.asarray(out["x"])[: self.n_c].reshape(N + 3, m.nq, order="F")
        return NLPSolution(
            C, float(out["f"]), int(stats["iter_count"]), stats["return_status"], bool(stats["success"]), cpu
        )
