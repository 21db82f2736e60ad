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
which returns the modes of smallest |λ|.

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
WHIRL_NONE = 1e-4      # |whirl ratio| below this: planar motion, whirl "none"
KIND_FRACTION = 0.9    # energy fraction of a DOF group that names a mode's kind
SPARSE_SHIFT = -0.7310  # rad/s, the shift of the sparse solver (not an eigenvalue of any sensible model)


_ZGEEV, _ZGETRF, _ZGETRS = la.get_lapack_funcs(("geev", "getrf", "getrs"), dtype=complex)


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
        self._Mn = M.toarray() if self.n <= 1500 else M
        self.planes = _plane_split(M, K, C, G, self.dofs) if (complex_planes and name == "lateral") else None
        if self.planes is not None:
            mats = self.planes["matrices"]
        else:
            mats = (M, K, C, G)
        self._mats = mats
        self.m = mats[0].shape[0]     # size of the solved second-order system
        self.dense = self.n <= dense_max
        if self.dense:
            self._prepare_dense()

    @property
    def formulation(self) -> str:
        return "complex plane coordinates" if self.planes is not None else "real"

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

    def _solve_dense(self, omega):
        n = self.m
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
    def _solve_sparse(self, omega, n_want):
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
        # Real problems: conjugate pairs; complex plane problems: forward and backward separately.
        k = min(2 * n_want + 12, 2 * n - 2)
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
        order = np.argsort(lam.imag, kind="stable")
        lam, X = lam[order], X[:, order]
        X = _mass_normalise(X, self._Mn)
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
    out = []
    for X in (M, K, C, G):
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
        out.append((aa - 1j * ab).tocsr())
    return {"matrices": tuple(out), "ia": ia, "ib": ib, "sb": sb}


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


def _mass_normalise(X, M):
    """Columns scaled to x^H M x = 1 (or unit 2-norm where the kinetic energy vanishes)."""
    if X.shape[1] == 0:
        return X
    mx = M @ X
    norm2 = np.real(np.einsum("ij,ij->j", X.conj(), mx))
    fallback = np.einsum("ij,ij->j", X.conj(), X).real
    norm2 = np.where(norm2 > 1e-14 * np.maximum(fallback, 1e-300) * max(abs(M).max(), 1e-300), norm2, fallback)
    return X / np.sqrt(norm2)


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
        # Operators for the mode properties: dense when small (faster than sparse products).
        small = n <= 1500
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
        parts = ", ".join(f"{b.name} ({b.n} DOF, {b.formulation}, "
                          f"{'dense' if b.dense else 'shift-invert Arnoldi'})"
                          for b in self.blocks)
        return ("state-space eigenproblem of M q'' + (C + Omega G) q' + K q = 0"
                + ("" if self.damped else " with C = 0 (undamped)") + "; blocks: " + parts)

    def solve(self, speed_rad_s: float, n_want: int = 20, blocks=None) -> Modes:
        """All (dense) or the lowest (sparse) oscillatory modes at a speed [rad/s], sorted by frequency."""
        lams, vecs, ids = [], [], []
        for b, block in enumerate(self.blocks):
            if blocks is not None and b not in blocks:
                continue
            lam, X = block.solve(float(speed_rad_s), n_want)
            full = np.zeros((self.n_dof, len(lam)), dtype=complex)
            full[block.dofs] = X
            lams.append(lam)
            vecs.append(full)
            ids.append(np.full(len(lam), b))
        lam = np.concatenate(lams) if lams else np.zeros(0, complex)
        X = np.concatenate(vecs, axis=1) if vecs else np.zeros((self.n_dof, 0), complex)
        block = np.concatenate(ids) if ids else np.zeros(0, int)
        order = np.argsort(lam.imag, kind="stable")
        modes = Modes(lam[order], X[:, order], block[order])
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
                e[g] = np.real(np.einsum("ij,ij->j", Xg.conj(), sub @ Xg))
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
        MY = self._Mop @ Y
        MX = self._Mop @ X
        num = np.abs(X.conj().T @ MY) ** 2
        nx = np.real(np.einsum("ij,ij->j", X.conj(), MX))
        ny = np.real(np.einsum("ij,ij->j", Y.conj(), MY))
        den = np.outer(nx, ny)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)

    def _circularise(self, modes: Modes):
        """Rotate every degenerate eigenspace into its extreme-whirl (forward/backward circular) basis."""
        modes.vectors[:] = self.circularise(modes.eigenvalue, modes.vectors, modes.block)

    def circularise(self, values, X, block=None):
        """Columns of X with every cluster of equal `values` rotated to its forward/backward whirls."""
        X = X.copy()
        m = len(values)
        block = np.zeros(m, int) if block is None else block
        i = 0
        while i < m:
            j = i + 1
            while j < m and abs(values[j] - values[i]) <= DEGENERATE_RTOL * abs(values[i]) \
                    and block[j] == block[i]:
                j += 1
            if j - i > 1:
                Xc = X[:, i:j]
                H = self._whirl_form(Xc)
                N = Xc.conj().T @ (self._Mop @ Xc)
                N = 0.5 * (N + N.conj().T)
                try:
                    _, a = la.eigh(H, N)
                except la.LinAlgError:
                    i = j
                    continue
                X[:, i:j] = _mass_normalise(Xc @ a[:, ::-1], self._Mop)   # most forward first
            i = j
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
