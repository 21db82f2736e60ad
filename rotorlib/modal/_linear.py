"""Eigenproblems of the linear rotor model at a constant spin speed.

At a spin speed Ω [rad/s] the linearised model is  M q̈ + (C + Ω G) q̇ + K q = 0  (physical DOFs,
6 per node). With q = x e^{λt} this is the quadratic eigenproblem (λ² M + λ (C + Ω G) + K) x = 0,
solved in its first-order (state-space) form

    A z = λ B z,   z = (x, λx),   A = [[0, I], [−K, −(C + Ω G)]],   B = [[I, 0], [0, M]]

(with M⁻¹ applied when M is positive definite, giving a standard problem). Only G depends on Ω and
it only acts on the bending rotations θx, θy, so whenever M, K, C (and G) have no entries between
the lateral (u, v, θx, θy), axial (w) and torsional (θz) DOFs the problem splits into three
independent blocks; the axial and torsional blocks are then solved once for all speeds.

Small blocks are solved densely (LAPACK ``geev``/``ggev`` through scipy.linalg.eig: all modes);
large ones by shift-invert Arnoldi (scipy.sparse.linalg.eigs) near a small negative real shift,
which returns the modes of smallest |λ|. Over a sweep of speeds a large block is solved by ARPACK
once and then continued (`_BandedQEP`): each eigenpair is predicted from the solved speeds and
converged by Newton's method on the full Q(λ) = λ² M + λ (C + Ω G) + K (banded LU), accepted only
when every pair converged with a small backward error, the pairs are distinct, and the continued
set is still the one nearest the shift; otherwise ARPACK solves that speed afresh.
Blocks without damping and gyroscopic term and with symmetric M, K (axial, torsional) solve the
symmetric pencil K x = μ M x, λ² = −μ instead: ``eigh`` when dense, shift-invert Lanczos
(``eigsh``) when sparse.

Modes kept: oscillatory ones (Im λ > 0), without the rigid-body modes (|λ| below
``rigid_tol`` times a frequency scale of the block, sqrt(max K_ii / M_ii)). A degenerate pair
(isotropic rotor, e.g. at rest) is rotated inside its eigenspace into its forward and backward
circular whirls, so that whirl labels and mode tracking are well defined there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..fem import assemble
from ..model import DOF_PER_NODE, Rotor

GROUPS = {"lateral": (0, 1, 3, 4), "axial": (2,), "torsional": (5,)}
KINDS = ("lateral", "axial", "torsional")

DENSE_MAX = 200        # largest block (in physical DOFs) solved densely
RIGID_TOL = 1e-6       # |λ| below RIGID_TOL · ω_scale: a rigid-body mode
DEGENERATE_RTOL = 1e-7  # relative distance of eigenvalues treated as one degenerate eigenvalue
TIE_RTOL = 1e-10       # relative difference of Im λ treated as equal frequencies (order: see _frequency_order)
WHIRL_NONE = 1e-4      # |whirl ratio| below this: planar motion, whirl "none"
KIND_FRACTION = 0.9    # energy fraction of a DOF group that names a mode's kind
SPARSE_SHIFT = -0.7310  # rad/s, the shift of the sparse solver (not an eigenvalue of any sensible model)
# Continuation of the sparse solver from speed to speed (see _BandedQEP and _Block._continue):
CONT_TOL = 1e-13       # backward error (Tisseur 2000, Frobenius norms) of an accepted continued eigenpair
CONT_STEP = 1e-8       # last Newton correction |Δλ|/|λ| of a converged pair: its error is then ~ (Δλ)²
CONT_MAXIT = 8         # Newton steps at one speed before the continuation gives up (ARPACK then)
CONT_CHORD = 1e-3      # a chord step certifies a pair when its first Newton step was below this × its gap
CONT_SLOPE = 2.0       # |dλ/dΩ| bound for modes outside the continued set: undamped, dω/dΩ ≤ Ip/Id ≤ 2
CONT_SPARE = 8         # extra ARPACK values at a seed: spares, and the nearest value left out of the set
CONT_MARGIN = 0.05     # values up to (1 + CONT_MARGIN) × the k-th distance from the shift are continued too
CONT_RIGID = 10.0      # no continuation with a mode below CONT_RIGID · rigid limit (multiple zero roots)
CONT_BAND = 48         # widest half-bandwidth of the banded Newton solves
CONT_HISTORY = 6       # solved speeds kept per continuation path (the 3 nearest predict the next)
BLOCK_MAC_MIN = 200    # models up to this many DOFs compute the MAC in one full product
DENSE_OPS_MAX = 48     # blocks up to this many DOFs keep dense M, K for the mode properties


_ZGEEV, _ZGETRF, _ZGETRS = la.get_lapack_funcs(("geev", "getrf", "getrs"), dtype=complex)
_ZGBTRF, _ZGBTRS = la.get_lapack_funcs(("gbtrf", "gbtrs"), dtype=complex)


@lru_cache(maxsize=16)
def _start(n: int) -> np.ndarray:
    rng = np.random.default_rng(12345)
    v = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    v.setflags(write=False)
    return v


def _START_VECTOR(n):
    """A fixed pseudo-random start vector of inverse iteration (deterministic results)."""
    return _start(n).copy()


@dataclass
class Modes:
    """The oscillatory modes of a rotor at one speed: eigenvalues and displacement eigenvectors."""

    eigenvalue: np.ndarray   # (m,) complex, Im > 0, sorted by Im
    vectors: np.ndarray      # (n_dof, m) complex, full physical DOFs, unit mass norm
    block: np.ndarray        # (m,) int, index of the block that produced the mode

    @property
    def frequency_hz(self) -> np.ndarray:
        return self.eigenvalue.imag / (2.0 * math.pi)

    @property
    def damping_ratio(self) -> np.ndarray:
        return -self.eigenvalue.real / np.abs(self.eigenvalue)

    def take(self, idx) -> "Modes":
        idx = np.asarray(idx, dtype=int)
        return Modes(self.eigenvalue[idx], self.vectors[:, idx], self.block[idx])

    def __len__(self) -> int:
        return len(self.eigenvalue)


def _frequency_order(lam, by_damping=True):
    """Indices sorting eigenvalues by Im λ; equal frequencies (to TIE_RTOL) keep their given order.

    Such ties are exact in theory (degenerate pairs; the pair ±α + iω of an undamped rotor on
    cross-coupled bearings at rest): their order must not depend on the last bits of the solver.
    With `by_damping`, tied values of different Re λ come the more damped first.
    """
    order = np.argsort(lam.imag, kind="stable")
    tie = np.abs(np.diff(lam.imag[order])) <= TIE_RTOL * np.abs(lam[order][1:])
    if tie.any():
        edges = np.flatnonzero(np.diff(np.concatenate([[0], tie.astype(int), [0]])))
        for a, b in zip(edges[::2], edges[1::2] + 1):         # a tie group: sorted positions a..b-1
            idx = np.sort(order[a:b])
            re = lam.real[idx]
            if by_damping and np.ptp(re) > TIE_RTOL * np.abs(lam[idx]).max():
                idx = idx[np.argsort(re, kind="stable")]
            order[a:b] = idx
    return order


def _frobenius(a) -> float:
    """Frobenius norm of a sparse matrix."""
    return float(np.sqrt(np.sum(np.abs(a.data) ** 2))) if a.nnz else 0.0


class _BandedQEP:
    """Q(λ) = λ² M + λ (C + Ω G) + K of a sparse block in LAPACK band storage, for batched Newton steps.

    The matrices of a rotor block are banded in node order (elements join neighbouring nodes,
    bearings and disks act on one node), so Q(λ) of many eigenvalues at once is one
    block-diagonal band matrix: one ``gbtrf``/``gbtrs`` call factors and solves all of them.
    """

    def __init__(self, M, K, C, G):
        self.M, self.K, self.C, self.G = (a.tocsr() for a in (M, K, C, G))
        self.m = M.shape[0]
        pattern = (abs(self.M) + abs(self.K) + abs(self.C) + abs(self.G)).tocoo()
        off = pattern.row - pattern.col
        self.kl = int(max(off.max(), 0)) if pattern.nnz else 0
        self.ku = int(max(-off.min(), 0)) if pattern.nnz else 0
        self.ldab = 2 * self.kl + self.ku + 1
        self.usable = max(self.kl, self.ku) <= CONT_BAND and self.m > 0
        self._nM, self._nK = _frobenius(self.M), _frobenius(self.K)
        if self.usable:
            # Q(λ) of q eigenvalues is one product (q, 3) @ (3, m ldab) of the coefficients
            # (λ², λ, 1) with the bands of (M, D, K), laid out as gbtrf reads them: far cheaper
            # than forming the bands element by element.
            self._mck = np.stack([self._band(a) for a in (self.M, self.C, self.K)])
            self._g = self._band(self.G)

    def _band(self, a):
        """LAPACK band storage (ldab, m) of a, transposed and flattened: entry (i, j) at j ldab + kl + ku + i − j."""
        coo = a.tocoo()
        out = np.zeros((self.m, self.ldab), dtype=complex)
        out[coo.col, self.kl + self.ku + coo.row - coo.col] = coo.data   # first kl rows: LU fill-in
        return out.reshape(-1)

    def _residual(self, D, nD, lam, X):
        """Backward errors [1] of the columns of X, Frobenius norms (Tisseur 2000)."""
        R = self.K @ X + lam * (D @ X) + lam * lam * (self.M @ X)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.linalg.norm(R, axis=0) / ((np.abs(lam) ** 2 * self._nM + np.abs(lam) * nD + self._nK)
                                                * np.linalg.norm(X, axis=0))

    def _chord(self, D, lam, X, U, step, act, stack, lu, piv, gap, real):
        """One chord step for the columns `act` with the LU of the columns `stack`: returns those still to do.

        With Q(λ₀) factored and (λ₁, x₁) from the Newton step: [z, w] = Q(λ₀)⁻¹ [Q(λ₁) x₁, Q'(λ₁) x₁],
        Δλ = −u^H z / u^H w, x₂ = x₁ − z − Δλ w (so that u^H x₂ = 1), λ₂ = λ₁ + Δλ.
        """
        m = self.m
        la1, X1 = lam[act], X[:, act]
        MX, DX = self.M @ X1, D @ X1
        pos = np.searchsorted(stack, act)
        B = np.zeros((2, len(stack), m), dtype=complex)
        B[0, pos] = (self.K @ X1 + la1 * DX + la1 * la1 * MX).T          # Q(λ₁) x₁
        B[1, pos] = (2.0 * la1 * MX + DX).T                              # Q'(λ₁) x₁
        sol, _ = _ZGBTRS(lu, self.kl, self.ku, B.reshape(2, -1).T, piv, overwrite_b=1)
        Z = sol[:, 0].reshape(len(stack), m)[pos].T
        W = sol[:, 1].reshape(len(stack), m)[pos].T
        Ua = U[:, act]
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            dl = -np.sum(Ua * Z, axis=0) / np.sum(Ua * W, axis=0)
            la2 = la1 + dl
            X2 = X1 - Z - dl * W
        if real is not None:
            r = real[act]
            la2[r], X2[:, r] = la2[r].real, X2[:, r].real
        fine = np.isfinite(la2) & np.all(np.isfinite(X2), axis=0)
        done = fine & (np.abs(dl) <= CONT_STEP * np.abs(la2)) & (step[act] <= CONT_CHORD * gap[act])
        # Taken: certified, or at least a smaller correction than the Newton step (contracting).
        take = done | (fine & (np.abs(dl) < step[act]))
        c = act[take]
        lam[c], X[:, c] = la2[take], X2[:, take]
        step[act[done]] = np.abs(dl[done])
        return act[~done]

    def backward_error(self, omega, lam, X):
        """Backward errors ‖Q(λ)x‖ / ((|λ|² ‖M‖ + |λ| ‖D‖ + ‖K‖) ‖x‖) of the columns [1]."""
        D = self.C + omega * self.G if omega else self.C
        return self._residual(D, _frobenius(D), np.asarray(lam), np.asarray(X))

    def newton(self, omega, lam, X, real=None, gap=None, maxit=CONT_MAXIT):
        """Newton's method on Q(λ) x = 0, u^H x = 1 for every column (Ruhe 1973): (λ, X, backward errors).

        Step: Q(λ) y = Q'(λ) x, λ ← λ − 1/(u^H y), x ← y/(u^H y), with u the start vector over its
        squared norm; quadratic convergence to a simple eigenvalue. A column is done once its last
        correction is below CONT_STEP |λ|; its backward error (returned; inf when not done) is then
        checked by the caller. The normwise backward error alone is no test of convergence here:
        with the stiff rotational DOFs in the norms, a pair at 1e-13 was still 3e-7 off.
        After every step, a chord step (the same LU, Q(λ₀) for Q(λ₁); Kelley 2003, §5.4)
        contracts by about |λ₁ − λ₀| / gap: a column whose step was below CONT_CHORD × `gap`
        (distance to the nearest other eigenvalue [1/s]) and whose chord correction is below
        CONT_STEP |λ| is done without another LU. `real`: columns that are real eigenvalues of a
        real problem (kept real).
        """
        kl, ku, m, ld = self.kl, self.ku, self.m, self.ldab
        bands = self._mck
        if omega:
            bands = bands.copy()
            bands[1] += omega * self._g
        D = self.C + omega * self.G if omega else self.C
        lam = np.array(lam, dtype=complex)
        X = np.array(X, dtype=complex)
        U = X.conj() / np.maximum(np.sum(np.abs(X) ** 2, axis=0), 1e-300)
        step = np.full(len(lam), np.inf)
        act = np.arange(len(lam))
        for _ in range(maxit):
            la_, Xa = lam[act], X[:, act]
            MX, DX = self.M @ Xa, D @ Xa
            q = len(act)
            F = np.stack([la_ * la_, la_, np.ones(q)], axis=1) @ bands      # (q, m ldab): Q(λ) bands
            # Q'(λ) x between the complex GEMM and the LU, on purpose: OpenBLAS's AVX-512 complex
            # GEMM leaves the vector registers' upper halves dirty and LAPACK's band LU right
            # after it ran 4x slower (measured); any NumPy ufunc in between resets that state.
            rhs = np.ascontiguousarray((2.0 * la_ * MX + DX).T).reshape(-1)
            lu, piv, _ = _ZGBTRF(F.reshape(q * m, ld).T, kl, ku, overwrite_ab=1)
            y, _ = _ZGBTRS(lu, kl, ku, rhs, piv, overwrite_b=1)
            Y = y.reshape(q, m).T
            s = np.sum(U[:, act] * Y, axis=0)
            with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
                lam[act] = la_ - 1.0 / s
                X[:, act] = Y / s
                step[act] = np.abs(lam[act] - la_)
            if real is not None:
                r = act[real[act]]
                lam[r] = lam[r].real
                X[:, r] = X[:, r].real
            # Done: a small last step. Dropped: non-finite (a singular Q(λ), λ exact to the last bit).
            ok = np.isfinite(lam[act]) & np.all(np.isfinite(X[:, act]), axis=0)
            step[act[~ok]] = np.inf
            stack = act                     # the columns of this LU, in order
            act = act[ok & ~(step[act] <= CONT_STEP * np.abs(lam[act]))]
            if gap is not None and len(act):
                act = self._chord(D, lam, X, U, step, act, stack, lu, piv, gap, real)
            if len(act) == 0:
                break
        eta = np.full(len(lam), np.inf)
        done = step <= CONT_STEP * np.abs(lam)
        if done.any():
            eta[done] = self._residual(D, _frobenius(D), lam[done], X[:, done])
        return lam, X, eta


def _gaps(lam, real_problem):
    """Distance of every value to the nearest other eigenvalue of the set (with the conjugates of a real problem)."""
    if len(lam) == 0:
        return np.zeros(0)
    pts = np.concatenate([lam, lam.conj()]) if real_problem else lam
    d = np.abs(lam[:, None] - pts[None, :])
    i = np.arange(len(lam))
    d[i, i] = np.inf
    if real_problem:
        d[i, len(lam) + i] = np.where(lam.imag == 0, np.inf, d[i, len(lam) + i])   # a real value is its own conjugate
    return d.min(axis=1)


def _extrapolate(omega, points):
    """Lagrange polynomial through the (Ω_i, λ_i) evaluated at omega: the predicted eigenvalues."""
    out = np.zeros_like(points[0][1])
    for i, (oi, li) in enumerate(points):
        w = 1.0
        for j, (oj, _) in enumerate(points):
            if j != i:
                w *= (omega - oj) / (oi - oj)
        out = out + w * li
    return out


class _Block:
    """One independent part of the eigenproblem (a set of DOFs with its M, K, C, G).

    An isotropic lateral block (x–z and y–z planes with equal matrices, cross terms of the form
    X_yx = −X_xy) is solved in the complex coordinates z = (u + i v, θy − i θx) of one plane:
    M_c z'' + (C_c + Ω G_c) z' + K_c z = 0 with X_c = X_xx − i X_xy, half the size of the real
    problem. Its eigenvalues with Im λ > 0 are forward whirls, those with Im λ < 0 backward ones
    (the real system's eigenvalue is then conj(λ)).
    """

    def __init__(self, name, dofs, M, K, C, G, *, dense_max, rigid_tol, complex_planes=True):
        self.name = name
        self.dofs = np.asarray(dofs, dtype=int)
        self.n = len(self.dofs)
        self.M, self.K, self.C, self.G = M, K, C, G
        self.gyroscopic = G.nnz > 0 and np.abs(G.data).max() > 0.0
        dm = M.diagonal()
        dk = K.diagonal()
        ok = dm > 0
        ratios = dk[ok] / dm[ok] if ok.any() else np.array([1.0])
        self.omega_scale = math.sqrt(max(float(ratios.max()), 1e-300))
        self.rigid_limit = rigid_tol * self.omega_scale
        self._cache = None
        self._Mn = M.toarray() if self.n <= DENSE_OPS_MAX else M.tocsr()
        self.planes = _plane_split(M, K, C, G, self.dofs) if (complex_planes and name == "lateral") else None
        if self.planes is not None:
            mats = self.planes["matrices"]
        else:
            mats = (M, K, C, G)
        self._mats = mats
        self.m = mats[0].shape[0]     # size of the solved second-order system
        self.dense = self.n <= dense_max
        self._Mmax = max(float(np.abs(M.data).max()) if M.nnz else 0.0, 1e-300)
        self._qep = None            # banded Q(λ) of a sparse gyroscopic block, for the continuation
        # Continuations by k: seed, bound and solved speeds (_solve_sparse). State kept between
        # solves: a LinearModel is not meant for concurrent use from several threads.
        self._paths = {}
        self._real = not any(np.iscomplexobj(a.data) for a in mats)
        # No damping, no gyroscopic term, real symmetric M and K: K x = μ M x with λ² = −μ.
        self._symmetric_pencil = (self._real and not self.gyroscopic and not np.any(mats[2].data)
                                  and _sparse_symmetric(mats[0]) and _sparse_symmetric(mats[1]))
        if self.dense:
            self._prepare_dense()
        elif self.gyroscopic:
            qep = _BandedQEP(*mats)
            self._qep = qep if qep.usable else None

    @property
    def formulation(self) -> str:
        return "complex plane coordinates" if self.planes is not None else "real"

    @property
    def solver(self) -> str:
        """The eigensolver of this block, in words."""
        if self.dense:
            return "dense, symmetric pencil K x = mu M x" if self._conservative else "dense"
        if self._symmetric_pencil:
            return "shift-invert Lanczos on K x = mu M x"
        if self._qep is not None:
            return ("shift-invert Arnoldi at the first speed, then Newton continuation on the banded "
                    "Q(lambda) (ARPACK again where a check fails)")
        return "shift-invert Arnoldi"

    # -- dense ----------------------------------------------------------------------------------
    def _prepare_dense(self):
        Md, Kd, Cd, Gd = (a.toarray() for a in self._mats)
        self._Kd, self._Cd, self._Gd, self._Md = Kd, Cd, Gd, Md
        self._standard = False
        try:
            factor = la.cho_factor(Md, check_finite=False)
            d = np.abs(np.diag(factor[0]))
            # Positive definite and not nearly singular: the standard form is safe.
            if np.all(d > 0) and (d.min() / d.max()) ** 2 > 1e-12:
                self._standard = True
                self._MiK = la.cho_solve(factor, Kd, check_finite=False)
                self._MiC = la.cho_solve(factor, Cd, check_finite=False)
                self._MiG = la.cho_solve(factor, Gd, check_finite=False)
        except la.LinAlgError:
            pass
        # No damping, no gyroscopic term, symmetric M > 0 and K: λ² = −μ with K x = μ M x, a
        # symmetric-definite pencil (eigh: half the size and a fraction of the work of eig).
        self._conservative = (self._standard and not self.gyroscopic and not np.any(Cd)
                              and not np.iscomplexobj(Kd) and not np.iscomplexobj(Md)
                              and _symmetric(Kd) and _symmetric(Md))

    def _solve_dense(self, omega):
        n = self.m
        if self._conservative:
            mu, V = la.eigh(self._Kd, self._Md, check_finite=False)
            # Roots of λ² = −μ: i √μ (oscillatory) for μ > 0, √(−μ) for μ < 0 (unstable, not oscillatory).
            lam = np.where(mu > 0, 1j * np.sqrt(np.abs(mu)), np.sqrt(np.abs(mu)) + 0j)
            return lam, V.astype(complex)
        dtype = np.result_type(self._Md, self._Kd, self._Cd, self._Gd)
        if self._standard:
            A = np.zeros((2 * n, 2 * n), dtype=dtype)
            A[:n, n:] = np.eye(n)
            A[n:, :n] = -self._MiK
            A[n:, n:] = -(self._MiC + omega * self._MiG) if omega else -self._MiC
            lam, V = la.eig(A, check_finite=False, overwrite_a=True)
        else:
            A = np.zeros((2 * n, 2 * n), dtype=dtype)
            B = np.zeros((2 * n, 2 * n), dtype=dtype)
            A[:n, n:] = np.eye(n)
            A[n:, :n] = -self._Kd
            A[n:, n:] = -(self._Cd + omega * self._Gd)
            B[:n, :n] = np.eye(n)
            B[n:, n:] = self._Md
            with np.errstate(divide="ignore", invalid="ignore"):
                lam, V = la.eig(A, B, check_finite=False, overwrite_a=True, overwrite_b=True)
        return lam, V[:n]

    def _solve_selected(self, omega, n_want):
        """Complex plane problem: all eigenvalues, eigenvectors of the lowest n_want by inverse iteration.

        Eigenvalues only (LAPACK without vectors) cost half of a full decomposition; each wanted
        vector is then the null vector of Q(λ) = λ² M + λ (C + Ω G) + K, found by two steps of
        inverse iteration with an LU of the (small) m × m matrix Q(λ). Falls back to the full
        decomposition when two wanted eigenvalues coincide (a degenerate eigenspace).
        """
        n = self.m
        A = np.zeros((2 * n, 2 * n), dtype=complex)
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -self._MiK
        A[n:, n:] = -(self._MiC + omega * self._MiG) if omega else -self._MiC
        w, _, _, info = _ZGEEV(A, compute_vl=0, compute_vr=0, overwrite_a=1)
        if info != 0:
            lam_all, X = self._solve_dense(omega)
            finite = np.isfinite(lam_all)
            return _expand_planes(lam_all[finite], X[:, finite], self.planes)
        lam = w[np.isfinite(w)]
        lam_r = np.where(lam.imag >= 0, lam, lam.conj())
        ok = (lam_r.imag > 0) & (np.abs(lam_r) > self.rigid_limit)
        lam = lam[ok]
        lam = lam[np.argsort(np.abs(lam.imag), kind="stable")][:n_want]
        if len(lam) > 1:
            d = np.abs(lam[:, None] - lam[None, :])
            np.fill_diagonal(d, np.inf)
            if np.any(d <= DEGENERATE_RTOL * np.abs(lam)[:, None]):
                lam_all, X = self._solve_dense(omega)
                finite = np.isfinite(lam_all)
                return _expand_planes(lam_all[finite], X[:, finite], self.planes)
        D = self._Cd + omega * self._Gd if omega else self._Cd
        X = np.empty((n, len(lam)), dtype=complex)
        b = _START_VECTOR(n)
        Md, Kd = self._Md, self._Kd
        for j, l in enumerate(lam):
            lu, piv, info = _ZGETRF((l * l) * Md + l * D + Kd, overwrite_a=1)
            if info != 0:      # exactly singular (λ exact to the last bit): perturb λ
                lu, piv, info = _ZGETRF((l * l) * (1 + 1e-14) * Md + l * D + Kd, overwrite_a=1)
            x, _ = _ZGETRS(lu, piv, b)
            x /= np.linalg.norm(x)
            x, _ = _ZGETRS(lu, piv, x)
            X[:, j] = x / np.linalg.norm(x)
        return _expand_planes(lam, X, self.planes)

    # -- sparse ---------------------------------------------------------------------------------
    def _arpack(self, omega, k, n_want):
        """The k eigenvalues nearest SPARSE_SHIFT by shift-invert Arnoldi: (λ, X)."""
        n = self.m
        M, K, C, G = self._mats
        D = C + omega * G if omega else C
        eye = sp.identity(n, format="csc")
        A = sp.bmat([[None, eye], [-K, -D]], format="csc")
        B = sp.bmat([[eye, None], [None, M]], format="csc")
        lu = spla.splu((A - SPARSE_SHIFT * B).tocsc())
        dtype = np.result_type(A.dtype, B.dtype)
        op = spla.LinearOperator((2 * n, 2 * n), matvec=lambda z: lu.solve(np.asarray(B @ z, dtype=dtype)),
                                 dtype=dtype)
        try:
            nu, V = spla.eigs(op, k=k, which="LM", tol=1e-12)
        except spla.ArpackNoConvergence as exc:
            # ARPACK may stop at its iteration limit with all (or enough) Ritz pairs converged to the
            # tolerance (seen on 3846 DOF: "48/48 eigenvectors converged"): keep the converged pairs
            nu, V = exc.eigenvalues, exc.eigenvectors
            if nu is None or len(nu) < min(k, 2 * n_want):
                raise
        lam = SPARSE_SHIFT + 1.0 / nu
        return lam, V[:n]

    def _eigsh(self, k):
        """The k values λ = ±i √μ nearest SPARSE_SHIFT of a symmetric pencil K x = μ M x: (λ, X).

        |i √μ − σ|² = σ² + μ grows with μ: the k nearest are the (k + 1) // 2 smallest μ, found by
        shift-invert Lanczos (scipy.sparse.linalg.eigsh) at μ = −σ² (K + σ² M is positive
        definite even with rigid-body modes).
        """
        M, K = self._mats[0], self._mats[1]
        nev = min((k + 1) // 2, self.m - 1)
        mu, X = spla.eigsh(K.tocsc(), k=nev, M=M.tocsc(), sigma=-SPARSE_SHIFT ** 2, which="LM", tol=1e-12)
        lam = np.where(mu > 0, 1j * np.sqrt(np.abs(mu)), np.sqrt(np.abs(mu)) + 0j)
        return lam, X.astype(complex)

    def _solve_sparse(self, omega, n_want):
        """The k = 2 n_want + 12 eigenvalues nearest SPARSE_SHIFT (only Im λ ≥ 0 when continued, real problem)."""
        # Real problems: conjugate pairs; complex plane problems: forward and backward separately.
        k = min(2 * n_want + 12, 2 * self.m - 2)
        if k in self._paths:
            out = self._continue(omega, k)
            if out is not None:
                return out
        return self._seed(omega, k, n_want)

    def _nearest(self, lam, k):
        """(selected, rest): indices of the values nearest SPARSE_SHIFT that make up k, nearest first.

        A conjugate pair counts 2 in a real problem (its Im λ < 0 half is left out) and is never split.
        """
        dist = np.abs(lam - SPARSE_SHIFT)
        if self._real:
            idx = np.flatnonzero(lam.imag >= 0)
            weight = np.where(lam.imag > 0, 2, 1)
        else:
            idx = np.arange(len(lam))
            weight = np.ones(len(lam), int)
        idx = idx[np.argsort(dist[idx], kind="stable")]
        cum = np.cumsum(weight[idx])
        n_sel = int(np.searchsorted(cum, k)) + 1 if len(cum) and cum[-1] >= k else len(idx)
        return idx[:n_sel], idx[n_sel:]

    def _seed(self, omega, k, n_want):
        """ARPACK at one speed; its pairs Newton-polished and kept as the start of a continuation."""
        self._paths.pop(k, None)
        if self._qep is None:
            if self._symmetric_pencil:
                try:
                    return self._eigsh(k)
                except (spla.ArpackError, spla.ArpackNoConvergence, RuntimeError):
                    pass        # e.g. M singular: the general problem
            return self._arpack(omega, k, n_want)
        lam, X = self._arpack(omega, min(k + CONT_SPARE, 2 * self.m - 2), n_want)
        dist = np.abs(lam - SPARSE_SHIFT)
        sel, rest = self._nearest(lam, k)
        if len(sel) == 0 or np.any(np.abs(lam[sel]) <= CONT_RIGID * self.rigid_limit):
            return lam[sel], X[:, sel]
        # Spares: the values just beyond the set are continued too, so that a near tie at its edge
        # does not end the continuation. One value at least stays out: every value left out is at
        # least as far from the shift as it (rho).
        n_sp = int(np.sum(dist[rest[:-1]] <= (1.0 + CONT_MARGIN) * dist[sel].max())) if len(rest) else 0
        track = np.concatenate([sel, rest[:n_sp]])
        rho = float(dist[rest[n_sp]]) if n_sp < len(rest) else float(dist.max())
        real = (lam[track].imag == 0) if self._real else None
        gap = np.minimum(_gaps(lam[track], self._real), rho - dist[track])
        lam_p, X_p, eta = self._qep.newton(omega, lam[track], X[:, track], real, gap)
        order = self._match(lam_p, lam[track], eta)
        if order is None:
            return lam[sel], X[:, sel]
        lam_p, X_p = lam_p[order], X_p[:, order]
        self._paths[k] = {"omega": omega, "rho": rho, "real": real, "hist": [(omega, lam_p, X_p)]}
        return lam_p[:len(sel)].copy(), X_p[:, :len(sel)].copy()

    def _match(self, lam, pred, eta):
        """Order of the converged values that continues the predicted ones, or None when not acceptable.

        Acceptable: all converged (backward error below CONT_TOL) and distinct, each prediction
        nearest a different value (a swap inside a close pair re-orders the path: the order is
        what the next prediction extrapolates), and a complex pair of a real problem still complex
        (a real root counts once, a pair twice).
        """
        if not np.all(eta <= CONT_TOL) or not np.all(np.isfinite(lam)):
            return None
        if not np.all(_gaps(lam, self._real) > 1e-8 * np.abs(lam)):
            return None
        order = np.argmin(np.abs(pred[:, None] - lam[None, :]), axis=1)
        if len(np.unique(order)) != len(lam):
            return None
        lam = lam[order]
        if self._real and not np.all((pred.imag == 0) == (lam.imag == 0)):
            return None
        if self._real and not np.all((pred.imag == 0) | (lam.imag > 1e-8 * np.abs(lam))):
            return None
        return order

    def _continue(self, omega, k):
        """The continued set at omega from the nearest solved speed, or None when a check fails."""
        path = self._paths[k]
        hist = path["hist"]
        dist = np.array([abs(omega - h[0]) for h in hist])
        near = np.argsort(dist, kind="stable")
        base = hist[near[0]]
        if dist[near[0]] == 0.0:
            sel, _ = self._nearest(base[1], k)
            return base[1][sel], base[2][:, sel]
        pred = _extrapolate(omega, [hist[i][:2] for i in near[:3]])
        if path["real"] is not None:
            pred[path["real"]] = pred[path["real"]].real
        # Distance to the nearest other eigenvalue: the set's, or one outside, at least rho(Ω) − |λ − σ| away.
        rho = path["rho"] - CONT_SLOPE * abs(omega - path["omega"])
        gap = np.minimum(_gaps(pred, self._real), rho - np.abs(pred - SPARSE_SHIFT))
        lam, X, eta = self._qep.newton(omega, pred, base[2], path["real"], gap)
        order = self._match(lam, pred, eta)
        ok = order is not None
        if ok:
            lam, X = lam[order], X[:, order]
        # The assumed speed of the eigenvalues outside the set holds for the ones inside it, ...
        ok = ok and bool(np.all(np.abs(lam - base[1]) <= CONT_SLOPE * dist[near[0]] + 1e-12 * np.abs(lam)))
        # ... so none of those came nearer than rho: the k nearest of the continued ones are the k nearest.
        sel, _ = self._nearest(lam, k)
        ok = ok and len(sel) > 0 and float(np.abs(lam[sel] - SPARSE_SHIFT).max()) < rho
        ok = ok and bool(np.all(np.abs(lam) > CONT_RIGID * self.rigid_limit))
        if not ok:
            del self._paths[k]
            return None
        hist.append((omega, lam, X))
        if len(hist) > CONT_HISTORY:
            hist.pop(int(np.argmax([abs(omega - h[0]) for h in hist])))
        return lam[sel], X[:, sel]

    # -- both -----------------------------------------------------------------------------------
    def solve(self, omega, n_want):
        """Oscillatory, non-rigid modes of this block at speed omega: (λ, X[block dofs])."""
        if not self.gyroscopic:
            omega = 0.0
            if self._cache is not None:
                return self._cache
        if self.dense and self._standard and self.planes is not None and n_want < self.m:
            lam, X = self._solve_selected(omega, n_want)
        else:
            lam, X = self._solve_dense(omega) if self.dense else self._solve_sparse(omega, n_want)
            finite = np.isfinite(lam)
            lam, X = lam[finite], X[:, finite]
            if self.planes is not None:
                lam, X = _expand_planes(lam, X, self.planes)
        keep = (lam.imag > 0) & (np.abs(lam) > self.rigid_limit)
        lam, X = lam[keep], X[:, keep]
        order = _frequency_order(lam)
        lam, X = lam[order], X[:, order]
        X = _mass_normalise(X, self._Mn, self._Mmax)
        out = (lam, X)
        if not self.gyroscopic:
            self._cache = out
        return out


def _plane_split(M, K, C, G, dofs):
    """The one-plane complex matrices of an isotropic lateral block, or None when it is not isotropic.

    `dofs`: the block's global DOF indices. Plane a = (u, θy), plane b = (v, −θx), paired node
    by node; every lateral DOF needs its partner in the block.
    """
    dofs = np.asarray(dofs)
    pos = {int(d): i for i, d in enumerate(dofs)}
    ia, ib, sb = [], [], []
    used = 0
    for node in np.unique(dofs // DOF_PER_NODE):
        base = DOF_PER_NODE * int(node)
        for a, b, sign in ((0, 1, 1.0), (4, 3, -1.0)):        # (u, v), (θy, θx → −θx)
            pa, pb = pos.get(base + a), pos.get(base + b)
            if (pa is None) != (pb is None):
                return None
            if pa is not None:
                ia.append(pa)
                ib.append(pb)
                sb.append(sign)
                used += 2
    if used != len(dofs) or not ia:
        return None
    ia, ib, sb = np.array(ia), np.array(ib), np.array(sb)
    Sb = sp.diags(sb)
    out = {}
    for name, X in (("K", K), ("C", C), ("M", M), ("G", G)):     # K, C first: anisotropic bearings
        X = X.tocsr()
        aa = X[ia][:, ia]
        bb = Sb @ X[ib][:, ib] @ Sb
        ab = X[ia][:, ib] @ Sb
        ba = Sb @ X[ib][:, ia]
        scale = abs(X).max() if X.nnz else 0.0
        tol = 1e-12 * max(scale, 1e-300)
        for diff in (aa - bb, ba + ab):
            if diff.nnz and abs(diff).max() > tol:
                return None
        out[name] = (aa - 1j * ab).tocsr()
    return {"matrices": tuple(out[name] for name in "MKCG"), "ia": ia, "ib": ib, "sb": sb}


def _expand_planes(lam, x, planes):
    """Real-system eigenpairs (Im λ ≥ 0) in block DOFs from the complex plane eigenpairs."""
    fwd = lam.imag >= 0
    lam_r = np.where(fwd, lam, lam.conj())
    a = np.where(fwd[None, :], x, x.conj())
    b = np.where(fwd[None, :], -1j * x, 1j * x.conj())
    n = len(planes["ia"]) + len(planes["ib"])
    X = np.zeros((n, len(lam)), dtype=complex)
    X[planes["ia"]] = a
    X[planes["ib"]] = planes["sb"][:, None] * b
    return lam_r, X


def _mass_normalise(X, M, m_max=None):
    """Columns scaled to x^H M x = 1 (or unit 2-norm where the kinetic energy vanishes); m_max = max |M_ij|."""
    if X.shape[1] == 0:
        return X
    mx = _real_times(M, X)
    norm2 = np.real(np.einsum("ij,ij->j", X.conj(), mx))
    fallback = np.einsum("ij,ij->j", X.conj(), X).real
    m_max = max(abs(M).max(), 1e-300) if m_max is None else m_max
    norm2 = np.where(norm2 > 1e-14 * np.maximum(fallback, 1e-300) * m_max, norm2, fallback)
    return X / np.sqrt(norm2)


def _real_times(A, X):
    """A @ X for a real (dense or sparse) A and a complex X, as one real product of X's float view."""
    if (np.iscomplexobj(X) and not np.iscomplexobj(A) and isinstance(A, np.ndarray) and X.ndim == 2
            and X.size >= 4096):
        # NumPy has no BLAS kernel for real @ complex: (n, 2m) float view of X, one dgemm
        Xr = np.ascontiguousarray(X).view(np.float64)
        return (A @ Xr).view(np.complex128)
    return A @ X


class LinearModel:
    """The linear model of a rotor, split into independent blocks when the matrices allow."""

    def __init__(self, rotor: Rotor, *, damped: bool = True, dense_max: int = DENSE_MAX,
                 rigid_tol: float = RIGID_TOL, split: bool = True, complex_planes: bool = True):
        if not isinstance(rotor, Rotor):
            raise TypeError(f"expected a rotorlib.Rotor, got {type(rotor).__name__}")
        self.rotor = rotor
        self.damped = bool(damped)
        asm = assemble(rotor)
        self.n_dof = n = rotor.n_dof
        M, K, G = asm.M.tocsr(), asm.K.tocsr(), asm.G.tocsr()
        C = asm.C.tocsr() if damped else sp.csr_matrix((n, n))
        for a in (M, K, C, G):
            a.eliminate_zeros()
        self.M, self.K, self.C, self.G = M, K, C, G
        local = np.arange(n) % DOF_PER_NODE
        group = np.empty(n, dtype=int)
        for g, name in enumerate(KINDS):
            group[np.isin(local, GROUPS[name])] = g
        self.group = group
        self.decoupled = split and all(_block_diagonal(a, group) for a in (M, K, C, G))
        # Null DOFs (no mass, stiffness, damping or gyroscopic term at all, e.g. the tilt of a
        # single disk without diametral inertia or tilt support) make the pencil singular:
        # they take no part in any mode and are left out.
        touched = np.zeros(n, bool)
        for a in (M, K, C, G):
            coo = a.tocoo()
            touched[coo.row[coo.data != 0]] = True
            touched[coo.col[coo.data != 0]] = True
        self.active = touched
        if self.decoupled:
            parts = [(name, np.flatnonzero((group == g) & touched)) for g, name in enumerate(KINDS)]
        else:
            parts = [("full", np.flatnonzero(touched))]
        self.blocks = []
        for name, dofs in parts:
            if len(dofs) == 0:
                continue
            sub = [a[dofs][:, dofs].tocsr() for a in (M, K, C, G)]
            self.blocks.append(_Block(name, dofs, *sub, dense_max=dense_max, rigid_tol=rigid_tol,
                                      complex_planes=complex_planes))
        # Operators for the mode properties: dense when small; above, the banded FE matrices are
        # cheaper as CSR (336-DOF M times 12 vectors: 0.06 ms sparse, 0.47 ms dense, measured).
        small = n <= DENSE_OPS_MAX
        self._Mop = M.toarray() if small else M
        self._group_M, self._group_K = [], []
        for g in range(len(KINDS)):
            idx = np.flatnonzero(group == g)
            for a, lst in ((M, self._group_M), (K, self._group_K)):
                sub = a[idx][:, idx]
                lst.append((idx, sub.toarray() if small else sub.tocsr()))
        # Weights of the whirl measure: the lumped (diagonal) translational and rotational inertia.
        dm = M.diagonal().reshape(-1, DOF_PER_NODE)
        self._w_trans = 0.5 * (dm[:, 0] + dm[:, 1])
        self._w_rot = 0.5 * (dm[:, 3] + dm[:, 4])

    @property
    def method(self) -> str:
        parts = ", ".join(f"{b.name} ({b.n} DOF, {b.formulation}, {b.solver})" for b in self.blocks)
        return ("state-space eigenproblem of M q'' + (C + Omega G) q' + K q = 0"
                + ("" if self.damped else " with C = 0 (undamped)") + "; blocks: " + parts)

    def solve(self, speed_rad_s: float, n_want: int = 20, blocks=None) -> Modes:
        """All (dense) or the lowest (sparse) oscillatory modes at a speed [rad/s], sorted by frequency."""
        parts = [(b, *block.solve(float(speed_rad_s), n_want)) for b, block in enumerate(self.blocks)
                 if blocks is None or b in blocks]
        lam = np.concatenate([p[1] for p in parts]) if parts else np.zeros(0, complex)
        block = np.concatenate([np.full(len(p[1]), p[0]) for p in parts]) if parts else np.zeros(0, int)
        order = _frequency_order(lam, by_damping=False)     # ties: block order, each block's own order
        # Each block's vectors go straight to their sorted columns of the full-DOF array.
        column = np.empty(len(lam), dtype=int)
        column[order] = np.arange(len(lam))
        X = np.zeros((self.n_dof, len(lam)), dtype=complex)
        start = 0
        for b, lam_b, X_b in parts:
            X[self.blocks[b].dofs[:, None], column[start:start + len(lam_b)]] = X_b
            start += len(lam_b)
        modes = Modes(lam[order], X, block[order])
        self._circularise(modes)
        return modes

    def synchronous(self, harmonic: float = 1.0):
        """Undamped speeds Ω [rad/s] at which a natural frequency equals harmonic·Ω (all blocks).

        With C = 0 and q = x e^{i h Ω t} the model gives the Hermitian pencil
        K x = Ω² (h² M − i h G) x: its positive eigenvalues are the critical speeds squared. An
        isotropic lateral block gives two real symmetric pencils in plane coordinates,
        K_c x = Ω² (h² M_c ∓ h i G_c) x (forward, backward). Returns (speeds, Modes with
        eigenvalue i·h·Ω), sorted by speed.
        """
        h = float(harmonic)
        speeds, vecs, ids = [], [], []
        for b, block in enumerate(self.blocks):
            pencils = []
            if block.planes is not None:
                Mc, Kc, _, Gc = (a.toarray() for a in block.planes["matrices"])
                H = 1j * Gc
                for sign in (1.0, -1.0):        # forward, backward
                    pencils.append((Kc, h * h * Mc - sign * h * H, sign))
            else:
                Kb, Mb, Gb = block.K.toarray(), block.M.toarray(), block.G.toarray()
                pencils.append((Kb.astype(complex), h * h * Mb - 1j * h * Gb, None))
            for Kp, Bp, sign in pencils:
                om, X = _positive_pencil(Kp, Bp)
                keep = h * om > block.rigid_limit
                om, X = om[keep], X[:, keep]
                if sign is not None:
                    lam = sign * 1j * h * om
                    _, X = _expand_planes(lam, X, block.planes)
                full = np.zeros((self.n_dof, len(om)), dtype=complex)
                full[block.dofs] = _mass_normalise(X, block._Mn)
                speeds.append(om)
                vecs.append(full)
                ids.append(np.full(len(om), b))
        om = np.concatenate(speeds) if speeds else np.zeros(0)
        X = np.concatenate(vecs, axis=1) if vecs else np.zeros((self.n_dof, 0), complex)
        block = np.concatenate(ids) if ids else np.zeros(0, int)
        order = np.argsort(om, kind="stable")
        om, X, block = om[order], X[:, order], block[order]
        X = self.circularise(om, X, block)
        return om, Modes(1j * h * om, X, block)

    # -- mode properties ------------------------------------------------------------------------
    def whirl_ratio(self, X: np.ndarray) -> np.ndarray:
        """(|forward|² − |backward|²) / (|forward|² + |backward|²) of the lateral motion, in [−1, 1].

        Translations (u, v) and the axis direction (θy, −θx) are decomposed into co- and
        counter-rotating circles, weighted by the lumped inertia. For a mode with Im λ > 0 the
        forward part of a node is (u + i v)/2, so the ratio is −2 Im(ū v) / (|u|² + |v|²).
        """
        Xn = X.reshape(-1, DOF_PER_NODE, X.shape[-1]) if X.ndim == 2 else X.reshape(-1, DOF_PER_NODE, 1)
        u, v, tx, ty = Xn[:, 0], Xn[:, 1], Xn[:, 3], Xn[:, 4]
        wt, wr = self._w_trans[:, None], self._w_rot[:, None]
        num = -2.0 * (wt * np.imag(u.conj() * v)).sum(0) - 2.0 * (wr * np.imag(ty.conj() * (-tx))).sum(0)
        den = (wt * (np.abs(u) ** 2 + np.abs(v) ** 2)).sum(0) + (wr * (np.abs(tx) ** 2 + np.abs(ty) ** 2)).sum(0)
        with np.errstate(invalid="ignore", divide="ignore"):
            r = np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)
        return r if X.ndim == 2 else r[0]

    def fractions(self, X: np.ndarray) -> np.ndarray:
        """(3, m) energy fractions (mean of kinetic and strain) in the lateral, axial, torsional DOFs."""
        X = X if X.ndim == 2 else X[:, None]
        out = np.zeros((3, X.shape[1]))
        for blocks in (self._group_M, self._group_K):
            e = np.zeros((3, X.shape[1]))
            for g, (idx, sub) in enumerate(blocks):
                Xg = X[idx]
                if Xg.any():                # modes of a decoupled block vanish in the other groups
                    e[g] = np.real(np.einsum("ij,ij->j", Xg.conj(), _real_times(sub, Xg)))
            e = np.clip(e, 0.0, None)
            tot = e.sum(0)
            out += np.where(tot > 0, e / np.where(tot > 0, tot, 1.0), 1.0 / 3.0)
        return out / 2.0

    def classify(self, modes: Modes):
        """(whirl, kind, whirl_ratio) labels of the modes."""
        if len(modes) == 0:
            return np.zeros(0, dtype=object), np.zeros(0, dtype=object), np.zeros(0)
        frac = self.fractions(modes.vectors)
        kind = np.full(len(modes), "mixed", dtype=object)
        for g, name in enumerate(KINDS):
            kind[frac[g] > KIND_FRACTION] = name
        ratio = self.whirl_ratio(modes.vectors)
        whirl = np.where(ratio > WHIRL_NONE, "forward", np.where(ratio < -WHIRL_NONE, "backward", "none"))
        whirl = whirl.astype(object)
        whirl[(kind == "axial") | (kind == "torsional")] = "none"
        return whirl, kind, ratio

    def mac(self, X: np.ndarray, Y: np.ndarray) -> np.ndarray:
        """Mass-weighted modal assurance criterion |x^H M y|² / (x^H M x · y^H M y), (mx, my)."""
        return _mac(X, Y, self._Mop)

    def block_mac(self, X: np.ndarray, x_block: np.ndarray, Y: np.ndarray, y_block: np.ndarray) -> np.ndarray:
        """`mac` of the pairs from the same block (0 elsewhere), with the block's own mass matrix.

        Modes of a block vanish outside its DOFs, so x^H M y = x_b^H M_b y_b for a pair of block b
        (and no other pair is ever matched): the products shrink to the block sizes.
        """
        if self.n_dof <= BLOCK_MAC_MIN:     # small models: one product is cheaper than the indexing
            return np.where(x_block[:, None] == y_block[None, :], self.mac(X, Y), 0.0)
        out = np.zeros((X.shape[1], Y.shape[1]))
        for b, block in enumerate(self.blocks):
            i, j = np.flatnonzero(x_block == b), np.flatnonzero(y_block == b)
            if len(i) and len(j):
                out[np.ix_(i, j)] = _mac(X[np.ix_(block.dofs, i)], Y[np.ix_(block.dofs, j)], block._Mn)
        return out

    def _circularise(self, modes: Modes):
        """Rotate every degenerate eigenspace into its extreme-whirl (forward/backward circular) basis."""
        modes.vectors[:] = self.circularise(modes.eigenvalue, modes.vectors, modes.block)

    def circularise(self, values, X, block=None):
        """Columns of X with every cluster of equal `values` rotated to its forward/backward whirls."""
        X = X.copy()
        m = len(values)
        block = np.zeros(m, int) if block is None else block
        values = np.asarray(values)
        # A cluster starts where the next value is within DEGENERATE_RTOL (same block): only there.
        starts = np.flatnonzero((np.abs(np.diff(values)) <= DEGENERATE_RTOL * np.abs(values[:-1]))
                                & (block[1:] == block[:-1])) if m > 1 else np.zeros(0, int)
        end = 0
        for i in starts:
            if i < end:                 # inside the previous cluster
                continue
            j = i + 1
            while j < m and abs(values[j] - values[i]) <= DEGENERATE_RTOL * abs(values[i]) \
                    and block[j] == block[i]:
                j += 1
            end = j
            Xc = X[:, i:j]
            H = self._whirl_form(Xc)
            N = Xc.conj().T @ _real_times(self._Mop, Xc)
            N = 0.5 * (N + N.conj().T)
            try:
                _, a = la.eigh(H, N)
            except la.LinAlgError:
                continue
            X[:, i:j] = _mass_normalise(Xc @ a[:, ::-1], self._Mop)   # most forward first
        return X

    def _whirl_form(self, X):
        """Hermitian matrix of the whirl form (numerator of whirl_ratio) on the columns of X."""
        Xn = X.reshape(-1, DOF_PER_NODE, X.shape[1])
        u, v, tx, ty = Xn[:, 0], Xn[:, 1], Xn[:, 3], Xn[:, 4]
        wt, wr = self._w_trans[:, None], self._w_rot[:, None]
        # −2 Im(ū v) = i (ū v − v̄ u): the Hermitian form i (x_u^H W x_v − x_v^H W x_u).
        H = 1j * (u.conj().T @ (wt * v) - v.conj().T @ (wt * u))
        # the axis direction: (θy, −θx) plays (u, v).
        H += 1j * (ty.conj().T @ (wr * -tx) - (-tx).conj().T @ (wr * ty))
        return 0.5 * (H + H.conj().T)


def _sparse_symmetric(A) -> bool:
    """True when a sparse matrix equals its transpose to 1e-14 of its largest entry."""
    if A.nnz == 0:
        return True
    diff = (A - A.T).tocoo()
    return bool(np.abs(diff.data).max(initial=0.0) <= 1e-14 * np.abs(A.data).max())


def _symmetric(A) -> bool:
    """True when a dense matrix equals its transpose to 1e-14 of its largest entry."""
    scale = np.abs(A).max(initial=0.0)
    return bool(np.abs(A - A.T).max(initial=0.0) <= 1e-14 * scale)


def _mac(X, Y, M):
    """|x^H M y|² / (x^H M x · y^H M y) of the columns of X and Y (0 where a norm vanishes)."""
    MY = _real_times(M, Y)
    MX = _real_times(M, X)
    num = np.abs(X.conj().T @ MY) ** 2
    nx = np.real(np.einsum("ij,ij->j", X.conj(), MX))
    ny = np.real(np.einsum("ij,ij->j", Y.conj(), MY))
    den = np.outer(nx, ny)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)


def _positive_pencil(K, B):
    """Positive real roots Ω of K x = Ω² B x (K, B Hermitian) and their vectors."""
    K = 0.5 * (K + K.conj().T)
    B = 0.5 * (B + B.conj().T)
    try:
        # K positive definite (a supported block): B x = ν K x, ν = 1/Ω², a definite problem.
        nu, X = la.eigh(B, K, check_finite=False)
        scale = max(np.abs(nu).max(), 1e-300) if len(nu) else 1.0
        ok = nu > 1e-13 * scale
        om = 1.0 / np.sqrt(nu[ok])
        return om, X[:, ok]
    except la.LinAlgError:
        pass
    with np.errstate(divide="ignore", invalid="ignore"):
        mu, X = la.eig(K, B, check_finite=False)
    ok = np.isfinite(mu) & (mu.real > 0) & (np.abs(mu.imag) <= 1e-8 * np.abs(mu))
    return np.sqrt(mu[ok].real), X[:, ok]


def _block_diagonal(a: sp.csr_matrix, group: np.ndarray) -> bool:
    """True when a matrix has no entry between different DOF groups."""
    coo = a.tocoo()
    if coo.nnz == 0:
        return True
    cross = (group[coo.row] != group[coo.col]) & (coo.data != 0.0)
    return not cross.any()
