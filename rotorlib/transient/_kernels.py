"""numba kernels of the run-up: residual and Jacobian of the non-linear model, band LU, the HHT-α and
Runge–Kutta steppers, energies.

Coordinates. The state holds, per node, (u, v, w, θx, θy, ψ) where ψ_i = θz_i − φ is the twist of node
i relative to the motor node m, except at the motor node's θz slot, which holds φ, the motor node's
whole rotation. So twists (~1e-7 rad) never ride on φ (~1e4 rad). Residuals and Jacobians are written
in physical DOFs; a physical increment maps back with Δφ = Δθz_m, Δψ_i = Δθz_i − Δθz_m.

`model` is a tuple (M0, K, C, kl, g_rows, g_cols, g_tz, g_b, f_grav, unb, drive, tab_x, tab_y, tab_z, tors,
sp_ptr, sp_idx, sp_val):
band matrices (row band layout ab[i, kl + j − i] = A[i, j], shape (n, 2kl + 1)), the gyroscopic blocks (rows (nb, 4), cols (nb, 4),
θz index (nb,), B (nb, 4, 4): the trilinear kinetic energy Σ θ̇z δ̇[rows]·B δ[cols]), the weight
vector, the unbalances (nu, 4: node, mass, eccentricity, phase), the drive parameters, a table, and the
torsional springs of the shaft elements and couplings (ne, 4: left node, right node, k_t, c_t), whose
strain is the Cardan-consistent twist (see `torsion_forces`); last, the non-zeros of M0, K, C in one
CSR pattern (sp_val rows 0, 1, 2): only 13–20 % of a 6-DOF band is non-zero, so the products that run
every Newton iteration use it and the band arrays serve the Jacobian.

drive = [code, motor node, p0, p1, load node, viscous, quadratic, gravity, alpha]
code: 0 linear motor T = p0 (1 − Ω/p1); 1 ramp T = p0 + p1 t; 2 table T(Ω) from (tab_x, tab_y);
3 prescribed speed Ω(t) from (tab_x = time, tab_y = speed, tab_z = angle at the knots); 4 no source.

Inlining. The small helpers that `hht_residual` and `hht_forces` call with arrays (twist coordinates,
the torsional springs, the gyroscopic blocks, the source and load torques) are `inline="always"`,
inlined by numba itself: a helper left to LLVM made numba take a reference (an atomic NRT
incref/decref pair) on every array of `model` at each call, about 30 % of `hht_forces` (session 4
profile in benchmarks/README.md).

Floating point. The hot path (`hht_residual`, `hht_forces`, `factor_solve`, `hht_run`) is compiled
with `fastmath={"contract"}` only: a·b + c may become one fused multiply-add (one rounding instead of
two; no reassociation, NaN and inf keep their meaning, so the finiteness checks stand). It made the
step 10–15 % cheaper (session 5, benchmarks/README.md).
"""

from __future__ import annotations

import numba as nb
import numpy as np

OK, NEWTON_FAILED, NOT_FINITE, SINGULAR, STEP_TOO_SMALL = 0, 1, 2, 3, 4


# --------------------------------------------------------------------------------------------------
# band algebra
@nb.njit(cache=True, inline="always")
def _u(i):
    """An index as unsigned: numba indexes with it without the negative-index fix-up."""
    return np.uint64(i)


@nb.njit(cache=True)
def band_matvec(ab, kl, x, out):
    """out += A x for A in row band storage ab[i, kl + j − i] = A[i, j]."""
    n = x.shape[0]
    for i in range(n):
        lo = max(0, i - kl)
        hi = min(n - 1, i + kl)
        s = 0.0
        for j in range(lo, hi + 1):
            s += ab[i, kl + j - i] * x[j]
        out[i] += s


@nb.njit(cache=True)
def csr_matvec(ptr, idx, val, which, x, out, w):
    """out += w A x for A = val[which] on the CSR pattern (ptr, idx)."""
    n = ptr.shape[0] - 1
    for i in range(n):
        s = 0.0
        for k in range(ptr[i], ptr[i + 1]):
            s += val[which, k] * x[idx[k]]
        out[i] += w * s


@nb.njit(cache=True)
def csr_quadratic(ptr, idx, val, which, x, y):
    """xᵀ A y for A = val[which] on the CSR pattern (ptr, idx)."""
    n = ptr.shape[0] - 1
    total = 0.0
    for i in range(n):
        s = 0.0
        for k in range(ptr[i], ptr[i + 1]):
            s += val[which, k] * y[idx[k]]
        total += x[i] * s
    return total


@nb.njit(cache=True)
def band_lu(ab, kl):
    """In-place LU without pivoting (the Jacobians are dominated by a positive definite mass term).

    Returns the smallest |pivot| relative to the largest diagonal entry (0 when singular)."""
    n = ab.shape[0]
    dmax = 0.0
    for i in range(n):
        dmax = max(dmax, abs(ab[i, kl]))
    if dmax == 0.0:
        return 0.0
    pmin = np.inf
    for k in range(n):
        piv = ab[k, kl]
        pmin = min(pmin, abs(piv))
        if piv == 0.0:
            return 0.0
        hi = min(n - 1, k + kl)
        for i in range(k + 1, hi + 1):
            lik = ab[i, _u(kl + k - i)] / piv
            ab[i, _u(kl + k - i)] = lik
            if lik != 0.0:
                off_i = kl - i
                off_k = kl - k
                for j in range(k + 1, hi + 1):
                    ukj = ab[k, _u(off_k + j)]
                    if ukj != 0.0:
                        ab[i, _u(off_i + j)] -= lik * ukj
    return pmin / dmax


@nb.njit(cache=True)
def band_solve(lu, kl, b):
    """Solve (LU) x = b in place for a factor from band_lu."""
    n = b.shape[0]
    for i in range(n):
        s = b[i]
        for j in range(max(0, i - kl), i):
            s -= lu[i, kl + j - i] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, min(n - 1, i + kl) + 1):
            s -= lu[i, kl + j - i] * b[j]
        b[i] = s / lu[i, kl]


@nb.njit(cache=True)
def factor_pattern(lu, kl, ptr, idx, val, dinv):
    """The non-zeros of a band_lu factor as CSR rows, L's (strictly lower) then U's (strictly upper)
    per row, into ptr (2n + 1,), idx, val (n (2kl),) [unsigned indices], and 1 / diag U into dinv.

    Only a fifth of a 6-DOF band is non-zero even after the fill of the LU (lateral, axial and
    torsional DOFs couple sparsely), so `factor_solve` on this pattern does a fifth of the work."""
    n = lu.shape[0]
    nz = 0
    ptr[0] = 0
    for i in range(n):
        # two passes over row i: L (j < i), then U (j > i)
        for part in range(2):
            lo, hi = (max(0, i - kl), i) if part == 0 else (i + 1, min(n - 1, i + kl) + 1)
            for j in range(lo, hi):
                v = lu[i, _u(kl + j - i)]
                if v != 0.0:
                    idx[nz] = j
                    val[nz] = v
                    nz += 1
            ptr[2 * i + 1 + part] = nz
        dinv[i] = 1.0 / lu[i, kl]


@nb.njit(cache=True, fastmath={'contract'})
def factor_solve(ptr, idx, val, dinv, b):
    """Solve (LU) x = b in place on the pattern of factor_pattern."""
    n = b.shape[0]
    for i in range(n):
        s = b[i]
        for k in range(ptr[2 * i], ptr[2 * i + 1]):
            s -= val[k] * b[idx[k]]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for k in range(ptr[2 * i + 1], ptr[2 * i + 2]):
            s -= val[k] * b[idx[k]]
        b[i] = s * dinv[i]


@nb.njit(cache=True)
def _jadd(jac, kl, i, j, v):
    jac[_u(i), _u(kl + j - i)] += v


# --------------------------------------------------------------------------------------------------
# the source
@nb.njit(cache=True, inline="always")
def _interp(x, xs, ys):
    n = xs.shape[0]
    if x <= xs[0]:
        return ys[0], 0.0
    if x >= xs[n - 1]:
        return ys[n - 1], 0.0
    k = np.searchsorted(xs, x) - 1
    slope = (ys[k + 1] - ys[k]) / (xs[k + 1] - xs[k])
    return ys[k] + slope * (x - xs[k]), slope


@nb.njit(cache=True, inline="always")
def source_torque(t, speed, drive, tab_x, tab_y):
    """Driving torque [N·m] and its derivative with respect to the speed."""
    code = int(drive[0])
    if code == 0:
        return drive[2] * (1.0 - speed / drive[3]), -drive[2] / drive[3]
    if code == 1:
        return drive[2] + drive[3] * t, 0.0
    if code == 2:
        return _interp(speed, tab_x, tab_y)
    return 0.0, 0.0


@nb.njit(cache=True, inline="always")
def prescribed_motion(t, tab_x, tab_y, tab_z):
    """Angle [rad], speed [rad/s] and acceleration [rad/s²] of a piecewise-linear speed profile."""
    n = tab_x.shape[0]
    if t < tab_x[0]:
        return tab_z[0] + tab_y[0] * (t - tab_x[0]), tab_y[0], 0.0
    if t >= tab_x[n - 1]:
        return tab_z[n - 1] + tab_y[n - 1] * (t - tab_x[n - 1]), tab_y[n - 1], 0.0
    # the segment that starts at or before t: at a knot, the acceleration of the segment after it
    k = min(max(np.searchsorted(tab_x, t, side="right") - 1, 0), n - 2)
    acc = (tab_y[k + 1] - tab_y[k]) / (tab_x[k + 1] - tab_x[k])
    tau = t - tab_x[k]
    return tab_z[k] + tab_y[k] * tau + 0.5 * acc * tau * tau, tab_y[k] + acc * tau, acc


@nb.njit(cache=True, inline="always")
def load_torque(speed, drive):
    """Resisting torque [N·m] and its derivative with respect to the speed."""
    return drive[5] * speed + drive[6] * speed * abs(speed), drive[5] + 2.0 * drive[6] * abs(speed)


# --------------------------------------------------------------------------------------------------
# coordinates
@nb.njit(cache=True)
def physical(xq, vq, aq, m, xs, vs, vp, ap, theta):
    """Twist coordinates (motor slot 0) xs, vs; physical velocities, accelerations and angles."""
    n = xq.shape[0]
    nn = n // 6
    im = 6 * m + 5
    phi, phid, phidd = xq[im], vq[im], aq[im]
    for i in range(n):
        xs[i] = xq[i]
        vs[i] = vq[i]
        vp[i] = vq[i]
        ap[i] = aq[i]
    xs[im] = 0.0
    vs[im] = 0.0
    for k in range(nn):
        i = 6 * k + 5
        if k == m:
            theta[k] = phi
        else:
            theta[k] = phi + xq[i]
            vp[i] += phid
            ap[i] += phidd


@nb.njit(cache=True, inline="always")
def twist_coordinates(xq, vq, im, xs, vs):
    """xs, vs = the state with the motor slot im zeroed (twists only); returns (φ, φ̇)."""
    for i in range(xq.shape[0]):
        xs[i] = xq[i]
        vs[i] = vq[i]
    xs[im] = 0.0
    vs[im] = 0.0
    return xq[im], vq[im]


@nb.njit(cache=True)
def coordinate_buffers(n):
    """Work arrays for `physical`: xs, vs, vp, ap (n,) and theta (n // 6,)."""
    return np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n // 6)


# --------------------------------------------------------------------------------------------------
# Cardan-consistent torsion of the shaft elements and couplings
@nb.njit(cache=True, inline="always")
def _twist_terms(xs, vs, a, b):
    """Plain and corrected twist of the element between nodes a and b and their rates.

    With Cardan angles x → y → z the torsional strain is κz = θz' + θx' θy (the z component of the
    curvature in the body frame, as ωz = θ̇z + θ̇x θy is of the angular velocity; physics.md §2–3);
    over an element, trapezoidally: Δc = θz_b − θz_a + ½ (θx_b − θx_a)(θy_a + θy_b). A steady
    conical whirl then strains nothing (its Cardan θz carries −(a²/4) sin 2Ωt, which Δc cancels)."""
    ia = 6 * a
    ib = 6 * b
    dx = xs[_u(ib + 3)] - xs[_u(ia + 3)]
    sy = xs[_u(ia + 4)] + xs[_u(ib + 4)]
    dvx = vs[_u(ib + 3)] - vs[_u(ia + 3)]
    svy = vs[_u(ia + 4)] + vs[_u(ib + 4)]
    plain = xs[_u(ib + 5)] - xs[_u(ia + 5)]
    plain_rate = vs[_u(ib + 5)] - vs[_u(ia + 5)]
    corr = 0.5 * dx * sy
    corr_rate = 0.5 * (dvx * sy + dx * svy)
    return plain, plain_rate, corr, corr_rate, dx, sy, dvx, svy


@nb.njit(cache=True, inline="always")
def _twist_strain(k, plain, corr):
    """Spring energy of the corrected twist minus its linear part: ½ k (Δc² − Δ²) [J]."""
    return k * (plain * corr + 0.5 * corr * corr)


@nb.njit(cache=True, inline="always")
def _twist_power(c, plain_rate, corr_rate):
    """Dashpot power of the corrected twist minus its linear part: c (Δ̇c² − Δ̇²) [W]."""
    return c * (2.0 * plain_rate * corr_rate + corr_rate * corr_rate)


@nb.njit(cache=True, inline="always")
def _spring_torque(xs, vs, tors, e):
    """First DOFs of both nodes, k_t, c_t, the torque k_t Δc + c_t Δ̇c of spring e and the twist terms."""
    a = int(tors[e, 0])
    b = int(tors[e, 1])
    k = tors[e, 2]
    c = tors[e, 3]
    plain, plain_rate, corr, corr_rate, dx, sy, dvx, svy = _twist_terms(xs, vs, a, b)
    torque = k * (plain + corr) + c * (plain_rate + corr_rate)
    return 6 * a, 6 * b, k, c, torque, corr, corr_rate, dx, sy, dvx, svy


@nb.njit(cache=True, inline="always")
def torsion_forces(xs, vs, tors, out, weight=1.0):
    """out += weight × the torsional spring and dashpot forces of the corrected twist minus their
    linear part (k_t Δ, c_t Δ̇, already in K x and C v): U = ½ k_t Δc², R = ½ c_t Δ̇c², force
    (k_t Δc + c_t Δ̇c) ∇Δc. Returns the dissipation power and the strain energy minus their linear
    parts [W, J]."""
    power = 0.0
    strain = 0.0
    for e in range(tors.shape[0]):
        ia, ib, k, c, torque, corr, corr_rate, dx, sy, dvx, svy = _spring_torque(xs, vs, tors, e)
        power += _twist_power(c, vs[_u(ib + 5)] - vs[_u(ia + 5)], corr_rate)
        strain += _twist_strain(k, xs[_u(ib + 5)] - xs[_u(ia + 5)], corr)
        extra = weight * (k * corr + c * corr_rate)
        wt = 0.5 * weight * torque
        out[_u(ib + 5)] += extra
        out[_u(ia + 5)] -= extra
        out[_u(ib + 3)] += wt * sy
        out[_u(ia + 3)] -= wt * sy
        out[_u(ia + 4)] += wt * dx
        out[_u(ib + 4)] += wt * dx
    return power, strain


@nb.njit(cache=True)
def torsion_jacobian(xs, vs, tors, jac, kl, cv, cx, weight):
    """jac += weight (cv ∂/∂v + cx ∂/∂x) of torsion_forces, in physical DOFs:
    (cx k_t + cv c_t)(g gᵀ − e eᵀ) + cx (c_t g (H v)ᵀ + T H), g = ∇Δc, e = ∇Δ, H the Hessian of Δc."""
    idx = np.empty(6, dtype=np.int64)
    g = np.empty(6)
    hv = np.empty(6)
    for e in range(tors.shape[0]):
        ia, ib, k, c, torque, corr, corr_rate, dx, sy, dvx, svy = _spring_torque(xs, vs, tors, e)
        # local order: θx_a, θy_a, θz_a, θx_b, θy_b, θz_b
        idx[0] = ia + 3
        idx[1] = ia + 4
        idx[2] = ia + 5
        idx[3] = ib + 3
        idx[4] = ib + 4
        idx[5] = ib + 5
        g[0] = -0.5 * sy
        g[1] = 0.5 * dx
        g[2] = -1.0
        g[3] = 0.5 * sy
        g[4] = 0.5 * dx
        g[5] = 1.0
        hv[0] = -0.5 * svy
        hv[1] = 0.5 * dvx
        hv[2] = 0.0
        hv[3] = 0.5 * svy
        hv[4] = 0.5 * dvx
        hv[5] = 0.0
        s = weight * (cx * k + cv * c)
        for r in range(6):
            for q in range(6):
                v = s * g[r] * g[q] + weight * cx * c * g[r] * hv[q]
                if (r == 2 or r == 5) and (q == 2 or q == 5):
                    v -= s * g[r] * g[q]       # e eᵀ: the linear part, already in K and C
                if v != 0.0:
                    _jadd(jac, kl, idx[r], idx[q], v)
        # T H: ∂²Δc/∂θx∂θy = ±½
        wt = weight * cx * torque * 0.5
        for r, q, sgn in ((3, 1, 1.0), (3, 4, 1.0), (0, 1, -1.0), (0, 4, -1.0)):
            _jadd(jac, kl, idx[r], idx[q], sgn * wt)
            _jadd(jac, kl, idx[q], idx[r], sgn * wt)


@nb.njit(cache=True)
def torsion_energy(xs, vs, tors):
    """The corrected twist's strain energy and dissipation power minus their linear parts [J, W]."""
    strain = 0.0
    power = 0.0
    for e in range(tors.shape[0]):
        k = tors[e, 2]
        c = tors[e, 3]
        plain, plain_rate, corr, corr_rate, dx, sy, dvx, svy = _twist_terms(xs, vs, int(tors[e, 0]), int(tors[e, 1]))
        strain += _twist_strain(k, plain, corr)
        power += _twist_power(c, plain_rate, corr_rate)
    return strain, power


# --------------------------------------------------------------------------------------------------
# residual and Jacobian
@nb.njit(cache=True)
def static_forces(t, xq, vq, model, xs, vs, vp, theta, out):
    """out += f(t, x, v): damping, stiffness, weight, unbalance weight torque, source and load torques.

    The source torque enters with a minus sign (it is on the right-hand side); returns it [N·m]."""
    M0, K, C, kl, g_rows, g_cols, g_tz, g_b, f_grav, unb, drive, tab_x, tab_y, tab_z, tors, sp_ptr, sp_idx, sp_val = model
    n = xq.shape[0]
    csr_matvec(sp_ptr, sp_idx, sp_val, 2, vs, out, 1.0)
    csr_matvec(sp_ptr, sp_idx, sp_val, 1, xs, out, 1.0)
    torsion_forces(xs, vs, tors, out)
    for i in range(n):
        out[i] -= f_grav[i]
    g = drive[7]
    for k in range(unb.shape[0]):
        node = int(unb[k, 0])
        mu, e, ph = unb[k, 1], unb[k, 2], unb[k, 3]
        out[6 * node + 5] += mu * g * e * np.cos(theta[node] + ph)
    m = int(drive[1])
    im = 6 * m + 5
    torque, _ = source_torque(t, vp[im], drive, tab_x, tab_y)
    out[im] -= torque
    ld = int(drive[4])
    tl, _ = load_torque(vp[6 * ld + 5], drive)
    out[6 * ld + 5] += tl
    return torque


@nb.njit(cache=True)
def inertial_forces(xq, vq, aq, model, vp, ap, theta, out, jac, ca, cv, cx, want_jac, add_linear=True,
                    wa=1.0, wv=1.0):
    """out += wa (M(q) a) + wv h(q, v): the acceleration terms (M0 a and the configuration-dependent
    mass of the gyroscopic and unbalance terms) and the velocity terms (gyroscopic, centrifugal);
    their Jacobian (ca ∂/∂a + cv ∂/∂v + cx ∂/∂q) into jac if asked (M0's only if add_linear)."""
    M0, K, C, kl, g_rows, g_cols, g_tz, g_b, f_grav, unb, drive, tab_x, tab_y, tab_z, tors, sp_ptr, sp_idx, sp_val = model
    if wa != 0.0:
        csr_matvec(sp_ptr, sp_idx, sp_val, 0, ap, out, wa)
    if want_jac and ca != 0.0 and add_linear:
        for i in range(M0.shape[0]):
            for r in range(2 * kl + 1):
                jac[i, r] += wa * ca * M0[i, r]
    work = np.empty((8, 4))
    bd = work[0]     # (B δ)_r
    bv = work[1]     # (B δ̇)_r
    btv = work[2]    # (Bᵀ δ̇)_c
    bta = work[3]    # (Bᵀ δ̈)_c
    xc = work[4]     # the block's δ, δ̇ (cols) and δ̇, δ̈ (rows), gathered once
    vc = work[5]
    vr = work[6]
    ar = work[7]
    for b in range(g_rows.shape[0]):
        tz = g_tz[b]
        wz = vp[tz]
        az = ap[tz]
        for c in range(4):
            xc[c] = xq[_u(g_cols[b, c])]
            vc[c] = vq[_u(g_cols[b, c])]
            vr[c] = vq[_u(g_rows[b, c])]
            ar[c] = aq[_u(g_rows[b, c])]
        for r in range(4):
            s1 = 0.0
            s2 = 0.0
            s3 = 0.0
            s4 = 0.0
            for c in range(4):
                s1 += g_b[b, r, c] * xc[c]
                s2 += g_b[b, r, c] * vc[c]
                s3 += g_b[b, c, r] * vr[c]
                s4 += g_b[b, c, r] * ar[c]
            bd[r] = s1
            bv[r] = s2
            btv[r] = s3
            bta[r] = s4
        etz = 0.0
        for r in range(4):
            out[_u(g_rows[b, r])] += wa * az * bd[r] + wv * wz * bv[r]
            out[_u(g_cols[b, r])] -= wv * wz * btv[r]
            etz += wa * ar[r] * bd[r] + wv * vr[r] * bv[r]
        out[tz] += etz
        if want_jac:
            for r in range(4):
                i = g_rows[b, r]
                j = g_cols[b, r]
                _jadd(jac, kl, i, tz, wa * ca * bd[r] + wv * cv * bv[r])
                _jadd(jac, kl, tz, i, wa * ca * bd[r] + wv * cv * bv[r])
                _jadd(jac, kl, j, tz, -wv * cv * btv[r])
                _jadd(jac, kl, tz, j, wv * cv * btv[r] + wa * cx * bta[r])
                for c in range(4):
                    jj = g_cols[b, c]
                    ii = g_rows[b, c]
                    _jadd(jac, kl, i, jj, (wv * cv * wz + wa * cx * az) * g_b[b, r, c])
                    _jadd(jac, kl, j, ii, -wv * cv * wz * g_b[b, c, r])
    for k in range(unb.shape[0]):
        node = int(unb[k, 0])
        mu, e, ph = unb[k, 1], unb[k, 2], unb[k, 3]
        iu, iv, it = 6 * node, 6 * node + 1, 6 * node + 5
        th = theta[node] + ph
        s = np.sin(th)
        c = np.cos(th)
        w = vp[it]
        a = ap[it]
        me = mu * e
        out[iu] -= wa * me * a * s + wv * me * w * w * c
        out[iv] -= -wa * me * a * c + wv * me * w * w * s
        out[it] -= wa * me * (ap[iu] * s - ap[iv] * c)
        if want_jac:
            _jadd(jac, kl, iu, it, -wa * (ca * me * s + cx * me * a * c)
                  + wv * (-cv * 2.0 * me * w * c + cx * me * w * w * s))
            _jadd(jac, kl, iv, it, wa * (ca * me * c - cx * me * a * s)
                  - wv * (cv * 2.0 * me * w * s + cx * me * w * w * c))
            _jadd(jac, kl, it, iu, -wa * ca * me * s)
            _jadd(jac, kl, it, iv, wa * ca * me * c)
            _jadd(jac, kl, it, it, -wa * cx * me * (ap[iu] * c + ap[iv] * s))


@nb.njit(cache=True)
def static_jacobian(t, xs, vs, vp, theta, model, jac, cv, cx, weight, add_linear=True):
    """jac += weight (cv ∂f/∂v + cx ∂f/∂x) of static_forces (the constant C, K part if add_linear)."""
    M0, K, C, kl, g_rows, g_cols, g_tz, g_b, f_grav, unb, drive, tab_x, tab_y, tab_z, tors, sp_ptr, sp_idx, sp_val = model
    rows = jac.shape[0]
    if add_linear:
        for i in range(rows):
            for r in range(2 * kl + 1):
                jac[i, r] += weight * (cv * C[i, r] + cx * K[i, r])
    torsion_jacobian(xs, vs, tors, jac, kl, cv, cx, weight)
    g = drive[7]
    for k in range(unb.shape[0]):
        node = int(unb[k, 0])
        mu, e, ph = unb[k, 1], unb[k, 2], unb[k, 3]
        it = 6 * node + 5
        _jadd(jac, kl, it, it, -weight * cx * mu * g * e * np.sin(theta[node] + ph))
    m = int(drive[1])
    im = 6 * m + 5
    _, dtdw = source_torque(t, vp[im], drive, tab_x, tab_y)
    _jadd(jac, kl, im, im, -weight * cv * dtdw)
    ld = int(drive[4])
    _, dldw = load_torque(vp[6 * ld + 5], drive)
    _jadd(jac, kl, 6 * ld + 5, 6 * ld + 5, weight * cv * dldw)
    return rows


@nb.njit(cache=True)
def to_state_increment(dphys, m):
    """Map a physical increment to the state coordinates (Δφ = Δθz_m, Δψ_i = Δθz_i − Δθz_m)."""
    n = dphys.shape[0]
    im = 6 * m + 5
    dm = dphys[im]
    for k in range(n // 6):
        i = 6 * k + 5
        if i != im:
            dphys[i] -= dm


# --------------------------------------------------------------------------------------------------
# energies
@nb.njit(cache=True)
def energies(xq, vq, model, out):
    """out[:] = kinetic, strain, weight potential energy [J], dissipation power [W], and the angular
    momentum conjugate to φ, Σ_i ∂T/∂θ̇z_i [kg·m²/s]."""
    n = xq.shape[0]
    energies_into(xq, vq, model, out, np.empty(n), np.empty(n), np.empty(n), np.zeros(n))


@nb.njit(cache=True)
def energies_into(xq, vq, model, out, xs, vs, vp, work):
    """`energies` with its work arrays xs, vs, vp, work (n,) given: no allocation. All of them come
    from the one pass of `hht_forces` (the forces themselves go to work)."""
    _, power, strain, pot, kin, momentum = hht_forces(0.0, xq, vq, model, xs, vs, vp, 1.0, work)
    out[0] = kin
    out[1] = strain
    out[2] = pot
    out[3] = power
    out[4] = momentum


@nb.njit(cache=True)
def dissipation_power(xs, vs, model):
    """vsᵀ C vs plus the corrected twists' part [W] for twist coordinates xs, vs."""
    M0, K, C, kl, g_rows, g_cols, g_tz, g_b, f_grav, unb, drive, tab_x, tab_y, tab_z, tors, sp_ptr, sp_idx, sp_val = model
    return csr_quadratic(sp_ptr, sp_idx, sp_val, 2, vs, vs) + torsion_energy(xs, vs, tors)[1]


# --------------------------------------------------------------------------------------------------
# the HHT-α residual in one pass per term (the Newton loop's hot path; the Jacobian keeps the
# general inertial_forces / static_jacobian above)
@nb.njit(cache=True, inline="always")
def _block_dofs(g_rows, g_cols, b):
    """The row and column DOFs of gyroscopic block b."""
    return (_u(g_rows[b, 0]), _u(g_rows[b, 1]), _u(g_rows[b, 2]), _u(g_rows[b, 3]),
            _u(g_cols[b, 0]), _u(g_cols[b, 1]), _u(g_cols[b, 2]), _u(g_cols[b, 3]))


@nb.njit(cache=True, inline="always")
def _block_times(g_b, b, y0, y1, y2, y3):
    """B y of gyroscopic block b (a column-side vector to the rows' side)."""
    return (g_b[b, 0, 0] * y0 + g_b[b, 0, 1] * y1 + g_b[b, 0, 2] * y2 + g_b[b, 0, 3] * y3,
            g_b[b, 1, 0] * y0 + g_b[b, 1, 1] * y1 + g_b[b, 1, 2] * y2 + g_b[b, 1, 3] * y3,
            g_b[b, 2, 0] * y0 + g_b[b, 2, 1] * y1 + g_b[b, 2, 2] * y2 + g_b[b, 2, 3] * y3,
            g_b[b, 3, 0] * y0 + g_b[b, 3, 1] * y1 + g_b[b, 3, 2] * y2 + g_b[b, 3, 3] * y3)


@nb.njit(cache=True, inline="always")
def _block_transposed_times(g_b, b, y0, y1, y2, y3):
    """Bᵀ y of gyroscopic block b (a row-side vector to the columns' side)."""
    return (g_b[b, 0, 0] * y0 + g_b[b, 1, 0] * y1 + g_b[b, 2, 0] * y2 + g_b[b, 3, 0] * y3,
            g_b[b, 0, 1] * y0 + g_b[b, 1, 1] * y1 + g_b[b, 2, 1] * y2 + g_b[b, 3, 1] * y3,
            g_b[b, 0, 2] * y0 + g_b[b, 1, 2] * y1 + g_b[b, 2, 2] * y2 + g_b[b, 3, 2] * y3,
            g_b[b, 0, 3] * y0 + g_b[b, 1, 3] * y1 + g_b[b, 2, 3] * y2 + g_b[b, 3, 3] * y3)


@nb.njit(cache=True, inline="always")
def _unbalance_at(unb, k, xq, phi, im):
    """DOFs u, v, θz of unbalance k's node, m e [kg·m], and the sine and cosine of its angle."""
    node = int(unb[k, 0])
    it = 6 * node + 5
    th = phi + unb[k, 3] + (xq[it] if it != im else 0.0)
    return _u(6 * node), _u(6 * node + 1), _u(it), unb[k, 1] * unb[k, 2], np.sin(th), np.cos(th)


@nb.njit(cache=True, inline="always")
def _drive_forces(t, vq, phid, im, drive, tab_x, tab_y, weight, out):
    """out += weight × (−source torque on the motor's θz, + load torque on the load node's); returns
    the source torque [N·m]."""
    torque, _ = source_torque(t, phid, drive, tab_x, tab_y)
    out[im] -= weight * torque
    il = 6 * int(drive[4]) + 5
    tl, _ = load_torque(vq[il] + (phid if il != im else 0.0), drive)
    out[il] += weight * tl
    return torque


@nb.njit(cache=True, fastmath={'contract'})
def hht_forces(t, xq, vq, model, xs, vs, vp, weight, out):
    """out += weight (h(q, v) + f(t, q, v)): the velocity terms of the inertia (gyroscopic,
    centrifugal) and every static force of `static_forces`, in one pass, at state coordinates, and
    the energies of the state on the way.

    The same forces as `inertial_forces(wa=0, wv=1)` plus `static_forces`. Fills xs, vs with the
    twist coordinates and vp with the physical velocities. Returns (source torque [N·m], dissipation
    power vsᵀ C vs plus the corrected twists' part [W], strain energy ½ xsᵀ K xs plus the corrected
    twists' part [J], potential energy of the weight [J], kinetic energy T [J], Σ_i ∂T/∂θ̇z_i
    [kg·m²/s]). HHT calls it once per step, at the accepted state: the energies cost a third product
    (M0 vp) beside K xs and C vs in the same row loop, and a few multiply-adds per block."""
    M0, K, C, kl, g_rows, g_cols, g_tz, g_b, f_grav, unb, drive, tab_x, tab_y, tab_z, tors, sp_ptr, sp_idx, sp_val = model
    n = xq.shape[0]
    im = 6 * int(drive[1]) + 5
    phi, phid = twist_coordinates(xq, vq, im, xs, vs)
    for i in range(n):
        vp[i] = vq[i]
    for i in range(5, n, 6):
        if i != im:
            vp[i] += phid
    # C vs + K xs − weight; vsᵀ C vs, xsᵀ K xs, vpᵀ M0 vp, the weight's potential on the way
    power = 0.0
    strain = 0.0
    pot = 0.0
    kin = 0.0
    momentum = 0.0
    for i in range(n):
        sm = 0.0
        sc = 0.0
        sk = 0.0
        for k in range(sp_ptr[i], sp_ptr[i + 1]):
            j = sp_idx[k]
            sm += sp_val[0, k] * vp[j]
            sc += sp_val[2, k] * vs[j]
            sk += sp_val[1, k] * xs[j]
        kin += vp[i] * sm
        if i % 6 == 5:
            momentum += sm
        power += vs[i] * sc
        strain += xs[i] * sk
        pot -= f_grav[i] * xs[i]
        out[i] += weight * (sc + sk - f_grav[i])
    kin *= 0.5
    strain *= 0.5
    tors_power, tors_strain = torsion_forces(xs, vs, tors, out, weight)
    power += tors_power
    strain += tors_strain
    # T ∋ ωz δ̇_rowsᵀ B δ_cols per gyroscopic block: forces Ω (B δ̇)_rows, −Ω (Bᵀ δ̇_rows)_cols,
    # δ̇_rowsᵀ B δ̇_cols on θz; δ̇_rowsᵀ B δ_cols = δ_cols·(Bᵀ δ̇_rows) is the kinetic energy's part
    for b in range(g_rows.shape[0]):
        tz = _u(g_tz[b])
        wz = vq[tz] + (phid if tz != im else 0.0)
        r0, r1, r2, r3, c0, c1, c2, c3 = _block_dofs(g_rows, g_cols, b)
        vr0, vr1, vr2, vr3 = vq[r0], vq[r1], vq[r2], vq[r3]
        bv0, bv1, bv2, bv3 = _block_times(g_b, b, vq[c0], vq[c1], vq[c2], vq[c3])
        bt0, bt1, bt2, bt3 = _block_transposed_times(g_b, b, vr0, vr1, vr2, vr3)
        ww = weight * wz
        out[r0] += ww * bv0
        out[r1] += ww * bv1
        out[r2] += ww * bv2
        out[r3] += ww * bv3
        out[c0] -= ww * bt0
        out[c1] -= ww * bt1
        out[c2] -= ww * bt2
        out[c3] -= ww * bt3
        out[tz] += weight * (vr0 * bv0 + vr1 * bv1 + vr2 * bv2 + vr3 * bv3)
        s = xq[c0] * bt0 + xq[c1] * bt1 + xq[c2] * bt2 + xq[c3] * bt3
        kin += wz * s
        momentum += s
    # unbalance: centrifugal force and the torque of its weight; T ∋ θ̇z m e (−sin θ u̇ + cos θ v̇)
    g = drive[7]
    for k in range(unb.shape[0]):
        iu, iv, it, me, s, c = _unbalance_at(unb, k, xq, phi, im)
        w = vp[it]
        out[iu] -= weight * me * w * w * c
        out[iv] -= weight * me * w * w * s
        out[it] += weight * me * g * c
        pot += me * g * s
        cross = me * (c * vq[iv] - s * vq[iu])
        kin += w * cross
        momentum += cross
    torque = _drive_forces(t, vq, phid, im, drive, tab_x, tab_y, weight, out)
    return torque, power, strain, pot, kin, momentum


@nb.njit(cache=True, fastmath={'contract'})
def hht_residual(t, xq, vq, x_old, alpha, aq, model, xs, vs, ap, fprev, out):
    """out = fprev + M(q_α) a + (1 + α)(h(q, v) + f(t, q, v)): the HHT-α residual of a Newton iterate,
    the mass terms at q_α = (1 + α) q − α q_old, every other force at q, in one pass per term.

    The same as `inertial_forces(wa=1, wv=0)` at q_α plus (1 + α) × `hht_forces`; the M0, K and C
    products share one row loop and the gyroscopic blocks one visit. Fills xs, vs with the twist
    coordinates and ap with the physical accelerations; returns the source torque [N·m]."""
    M0, K, C, kl, g_rows, g_cols, g_tz, g_b, f_grav, unb, drive, tab_x, tab_y, tab_z, tors, sp_ptr, sp_idx, sp_val = model
    n = xq.shape[0]
    im = 6 * int(drive[1]) + 5
    opa = 1.0 + alpha
    phi, phid = twist_coordinates(xq, vq, im, xs, vs)
    phidd = aq[im]
    # M0 ap, ap the physical accelerations (φ̈ added to every θz but the motor node's)
    for i in range(n):
        ap[i] = aq[i]
    for i in range(5, n, 6):
        if i != im:
            ap[i] += phidd
    for i in range(n):
        sm = 0.0
        sc = 0.0
        sk = 0.0
        for k in range(sp_ptr[i], sp_ptr[i + 1]):
            j = sp_idx[k]
            sm += sp_val[0, k] * ap[j]
            sc += sp_val[2, k] * vs[j]
            sk += sp_val[1, k] * xs[j]
        out[i] = fprev[i] + sm + opa * (sc + sk - f_grav[i])
    torsion_forces(xs, vs, tors, out, opa)
    # gyroscopic blocks: the mass terms ω̇z (B δ_α)_rows and δ̈_rowsᵀ B δ_α on θz at q_α, the velocity
    # terms of `hht_forces` at q
    for b in range(g_rows.shape[0]):
        tz = _u(g_tz[b])
        wz = vq[tz] + (phid if tz != im else 0.0)
        az = aq[tz] + (phidd if tz != im else 0.0)
        r0, r1, r2, r3, c0, c1, c2, c3 = _block_dofs(g_rows, g_cols, b)
        vr0, vr1, vr2, vr3 = vq[r0], vq[r1], vq[r2], vq[r3]
        # the columns are lateral DOFs: state and physical coordinates agree
        bd0, bd1, bd2, bd3 = _block_times(g_b, b, opa * xq[c0] - alpha * x_old[c0], opa * xq[c1] - alpha * x_old[c1],
                                          opa * xq[c2] - alpha * x_old[c2], opa * xq[c3] - alpha * x_old[c3])
        bv0, bv1, bv2, bv3 = _block_times(g_b, b, vq[c0], vq[c1], vq[c2], vq[c3])
        bt0, bt1, bt2, bt3 = _block_transposed_times(g_b, b, vr0, vr1, vr2, vr3)
        ww = opa * wz
        out[r0] += az * bd0 + ww * bv0
        out[r1] += az * bd1 + ww * bv1
        out[r2] += az * bd2 + ww * bv2
        out[r3] += az * bd3 + ww * bv3
        out[c0] -= ww * bt0
        out[c1] -= ww * bt1
        out[c2] -= ww * bt2
        out[c3] -= ww * bt3
        out[tz] += (aq[r0] * bd0 + aq[r1] * bd1 + aq[r2] * bd2 + aq[r3] * bd3
                    + opa * (vr0 * bv0 + vr1 * bv1 + vr2 * bv2 + vr3 * bv3))
    # unbalance: its mass terms at q_α; centrifugal force and the torque of its weight at q
    g = drive[7]
    phi_a = opa * xq[im] - alpha * x_old[im]
    for k in range(unb.shape[0]):
        iu, iv, it, me, s, c = _unbalance_at(unb, k, xq, phi, im)
        th_a = phi_a + unb[k, 3] + ((opa * xq[it] - alpha * x_old[it]) if it != im else 0.0)
        sa = np.sin(th_a)
        ca = np.cos(th_a)
        w = vq[it] + (phid if it != im else 0.0)
        a = aq[it] + (phidd if it != im else 0.0)
        out[iu] += -me * a * sa - opa * me * w * w * c
        out[iv] += me * a * ca - opa * me * w * w * s
        out[it] += opa * me * g * c - me * (aq[iu] * sa - aq[iv] * ca)
    return _drive_forces(t, vq, phid, im, drive, tab_x, tab_y, opa, out)

# --------------------------------------------------------------------------------------------------
# HHT-α
@nb.njit(cache=True, fastmath={'contract'})
def hht_run(model, x, v, a, t, t_stop, dt, alpha, newton_tol, newton_rtol, max_iter, jac_every_iter,
            refactor_every, save_every, step_count, save_index, out_x, out_v, out_torque, out_energy, out_time,
            acc_work, fprev, torque_prev, rate_safety=10.0):
    """Integrate from t to t_stop with fixed steps dt (HHT-α, Newton on the full residual).

    The iteration matrix is factored at the first step of the call, every `refactor_every` steps and
    whenever the previous step needed more than 3 iterations (a modified Newton: the converged
    solution is that of the full residual; only the rate depends on the matrix's age).
    Convergence, per DOF, on the position and the velocity the correction δa moves:
    err = max_i βh²|δa_i| / (newton_tol + newton_rtol min(|x_i|, βh/γ |v_i|)) — the velocity part
    keeps the motor's speed, a free integral of its angle, converging relatively, not only its
    ~1e4 rad angle. The step is accepted when the remaining error is ≤ 1: err ≤ 1, or the
    contraction rate θ times the last correction, θ/(1 − θ) err ≤ 1 (Hairer & Wanner, Radau5), with
    θ measured at this step's second iteration, or, on the first, the last θ measured at an earlier
    step (with a matrix at least one step old), grown in proportion to the matrix's age (at least one
    step) and to the size of the correction, and by a safety factor `rate_safety` (a step whose
    estimate does not allow it simply iterates again, and measures). The rate per step of age
    carries over a refactor: the steps right after one need not iterate twice only to measure it
    (1.19 → 1.07 iterations per step on ROSS's rotor_example). It does not expire either: a limit of
    8 steps since the measurement made every 9th step of a smooth run iterate twice only to measure
    it again (1.126 → 1.001 iterations per step there); the growth with the age bounds its use.
    Saves every `save_every` steps (counted by step_count) into the out_* arrays at save_index.
    Returns (status, t, step_count, save_index, iterations); acc_work = [input work, dissipated],
    fprev = α-part of the previous step's forces, torque_prev = [source torque of the last step]."""
    M0, K, C, kl, g_rows, g_cols, g_tz, g_b, f_grav, unb, drive, tab_x, tab_y, tab_z, tors, sp_ptr, sp_idx, sp_val = model
    n = x.shape[0]
    m = int(drive[1])
    im = 6 * m + 5
    ld = int(drive[4])
    il = 6 * ld + 5
    prescribed = int(drive[0]) == 3
    beta = 0.25 * (1.0 - alpha) ** 2
    gamma = 0.5 - alpha
    opa = 1.0 + alpha
    xs, vs, vp, ap, theta = coordinate_buffers(n)
    res = np.empty(n)
    jac = np.empty((n, 2 * kl + 1))
    f_ptr = np.empty(2 * n + 1, dtype=np.uint64)
    f_idx = np.empty(2 * kl * n + 1, dtype=np.uint64)
    f_val = np.empty(2 * kl * n + 1)
    f_dinv = np.empty(n)
    # the constant part of the iteration matrix: M0 + (1 + α)(γh C + βh² K)
    jac0 = np.empty((n, 2 * kl + 1))
    for i in range(n):
        for r in range(2 * kl + 1):
            jac0[i, r] = M0[i, r] + opa * (gamma * dt * C[i, r] + beta * dt * dt * K[i, r])
    xt = np.empty(n)
    vt = np.empty(n)
    xn = np.empty(n)
    vn = np.empty(n)
    stat = np.zeros(n)
    anew = np.empty(n)
    xa = np.empty(n)
    va = np.empty(n)
    a_prev = np.zeros(n)
    a_prev2 = np.zeros(n)
    a_prev3 = np.zeros(n)
    nhist = 0           # accelerations of earlier steps of this call held in a_prev...
    total_iter = 0
    nsave = out_time.shape[0]
    factored = False
    last_iters = 0
    age = 0              # steps since the matrix was factored
    rate_known = False   # a contraction rate measured with the current factor
    rate_meas = 0.0
    rate_age = 1
    rate_err = 1.0
    bh2 = beta * dt * dt
    vx = beta * dt / gamma
    # powers at the start of the step, for the trapezoidal work and dissipation integrals
    twist_coordinates(x, v, im, xs, vs)
    p_diss0 = dissipation_power(xs, vs, model)
    wl0 = v[il] + (v[im] if il != im else 0.0)
    p_in0 = torque_prev[0] * v[im] - load_torque(wl0, drive)[0] * wl0
    while t < t_stop - 1e-12 * dt:
        h = dt
        t1 = t + h
        # predictor: the acceleration extrapolated from the last four steps (cubic; fewer at the start
        # of a call), which makes the first Newton correction O(h⁴) smaller
        for i in range(n):
            xt[i] = x[i] + h * v[i] + h * h * (0.5 - beta) * a[i]
            vt[i] = v[i] + h * (1.0 - gamma) * a[i]
            if nhist >= 3:
                anew[i] = 4.0 * a[i] - 6.0 * a_prev[i] + 4.0 * a_prev2[i] - a_prev3[i]
            elif nhist == 2:
                anew[i] = 3.0 * a[i] - 3.0 * a_prev[i] + a_prev2[i]
            elif nhist == 1:
                anew[i] = 2.0 * a[i] - a_prev[i]
            else:
                anew[i] = a[i]
            xn[i] = xt[i] + bh2 * anew[i]
            vn[i] = vt[i] + gamma * h * anew[i]
        if prescribed:
            pa, pv, pacc = prescribed_motion(t1, tab_x, tab_y, tab_z)
            xn[im] = pa
            vn[im] = pv
            anew[im] = pacc
        refactor = not factored or last_iters > 3 or age >= refactor_every
        if refactor:
            # the last matrix's rate per step of age carries over (its clock restarts): a fresh
            # matrix's own error, Newton's quadratic term, is below that of one step of age
            age = 0
        converged = False
        torque = 0.0
        err_prev = 0.0
        for it in range(max_iter):
            total_iter += 1
            want = jac_every_iter or (it == 0 and refactor)
            # the residual: a_{n+1} stands for the acceleration at t_{n+1+α}: the configuration-
            # dependent mass terms at q_{n+1+α} = (1 + α) q_{n+1} − α q_n; every other force, the
            # velocity-dependent gyroscopic and centrifugal ones included, weighted (1 + α) at t_{n+1}
            # and −α at t_n (with both, HHT keeps its second order on the non-linear model)
            torque = hht_residual(t1, xn, vn, x, alpha, anew, model, xs, vs, ap, fprev, res)
            if prescribed:
                # the torque the ideal source must supply: the residual of its own equation
                torque = res[im] / opa
                res[im] = 0.0
            if want:
                # the iteration matrix, from the general kernels (their forces go to a scratch array)
                jac[:, :] = jac0
                for i in range(n):
                    xa[i] = opa * xn[i] - alpha * x[i]
                    va[i] = opa * vn[i] - alpha * v[i]
                physical(xa, va, anew, m, xs, vs, vp, ap, theta)
                inertial_forces(xa, va, anew, model, vp, ap, theta, stat, jac, 1.0, 0.0, opa * bh2, True,
                                False, 1.0, 0.0)
                physical(xn, vn, anew, m, xs, vs, vp, ap, theta)
                inertial_forces(xn, vn, anew, model, vp, ap, theta, stat, jac, 0.0, gamma * h * opa,
                                bh2 * opa, True, False, 0.0, 1.0)
                static_jacobian(t1, xs, vs, vp, theta, model, jac, gamma * h, bh2, opa, False)
                if prescribed:
                    for j in range(max(0, im - kl), min(n - 1, im + kl) + 1):
                        jac[im, kl + j - im] = 0.0
                    jac[im, kl] = 1.0
                if band_lu(jac, kl) < 1e-14:
                    return SINGULAR, t, step_count, save_index, total_iter
                factor_pattern(jac, kl, f_ptr, f_idx, f_val, f_dinv)
                factored = True
            for i in range(n):
                res[i] = -res[i]
            factor_solve(f_ptr, f_idx, f_val, f_dinv, res)
            to_state_increment(res, m)
            err = 0.0
            poison = 0.0   # NaN when a correction is not finite: one test after the (vectorised) loop
            for i in range(n):
                da = res[i]
                poison += 0.0 * da
                anew[i] += da
                xn[i] += bh2 * da
                vn[i] += gamma * h * da
                err = max(err, abs(bh2 * da) / (newton_tol + newton_rtol * min(abs(xn[i]), vx * abs(vn[i]))))
            if poison != 0.0 or not np.isfinite(err):
                return NOT_FINITE, t, step_count, save_index, total_iter
            done = err <= 1.0
            if it > 0:
                rate = err / err_prev if err_prev > 0.0 else 0.0
                if it == 1 and age > 0 and not jac_every_iter:
                    # the rate of a matrix one step old or more: its age, not Newton's quadratic
                    # term of a fresh matrix, sets the rate of the steps that follow
                    rate_meas = rate
                    rate_age = age
                    rate_err = err_prev
                    rate_known = True
                if rate < 1.0:
                    done = done or rate / (1.0 - rate) * err <= 1.0
            elif rate_known:
                # the staleness grows with the matrix's age, Newton's own term with the correction
                est = rate_safety * rate_meas * (max(age, 1) / rate_age) * max(1.0, err / rate_err)
                if est < 0.5:
                    done = done or est / (1.0 - est) * err <= 1.0
            err_prev = err
            if done:
                converged = True
                last_iters = it + 1
                break
        if not converged:
            return NEWTON_FAILED, t, step_count, save_index, total_iter
        # accept the step
        # the oldest acceleration's array takes the newest (a rotation of references, not copies)
        a_prev3, a_prev2, a_prev = a_prev2, a_prev, a_prev3
        a_prev[:] = a
        x[:] = xn
        v[:] = vn
        a[:] = anew
        stat[:] = 0.0
        nhist = min(nhist + 1, 3)
        age += 1
        tq, p_diss1, strain, pot, kin, momentum = hht_forces(t1, x, v, model, xs, vs, vp, 1.0, stat)
        if prescribed:
            stat[im] -= torque   # the ideal source's torque acts as a source torque
        else:
            torque = tq
        for i in range(n):
            fprev[i] = -alpha * stat[i]
        torque_prev[0] = torque
        wl = v[il] + (v[im] if il != im else 0.0)
        p_in1 = torque * v[im] - load_torque(wl, drive)[0] * wl
        acc_work[0] += 0.5 * h * (p_in0 + p_in1)
        acc_work[1] += 0.5 * h * (p_diss0 + p_diss1)
        p_in0 = p_in1
        p_diss0 = p_diss1
        t = t1
        step_count += 1
        if step_count % save_every == 0 and save_index < nsave:
            # the energies came with the accepted state's forces above
            out_time[save_index] = t
            out_x[save_index, :] = x
            out_v[save_index, :] = v
            out_torque[save_index] = torque
            out_energy[save_index, 0] = kin
            out_energy[save_index, 1] = strain
            out_energy[save_index, 2] = pot
            out_energy[save_index, 3] = acc_work[1]
            out_energy[save_index, 4] = acc_work[0]
            out_energy[save_index, 5] = momentum
            save_index += 1
    return OK, t, step_count, save_index, total_iter


@nb.njit(cache=True)
def initial_acceleration(model, t, x, v, out_a):
    """Solve the equations of motion for the acceleration at a state; returns (status, source torque)."""
    M0, K, C, kl, g_rows, g_cols, g_tz, g_b, f_grav, unb, drive, tab_x, tab_y, tab_z, tors, sp_ptr, sp_idx, sp_val = model
    n = x.shape[0]
    m = int(drive[1])
    im = 6 * m + 5
    prescribed = int(drive[0]) == 3
    xs, vs, vp, ap, theta = coordinate_buffers(n)
    jac = np.zeros((n, 2 * kl + 1))
    res = np.zeros(n)
    a0 = np.zeros(n)
    if prescribed:
        _, _, a0[im] = prescribed_motion(t, tab_x, tab_y, tab_z)
    physical(x, v, a0, m, xs, vs, vp, ap, theta)
    inertial_forces(x, v, a0, model, vp, ap, theta, res, jac, 1.0, 0.0, 0.0, True)
    torque = static_forces(t, x, v, model, xs, vs, vp, theta, res)
    if prescribed:
        torque = res[im]
        res[im] = 0.0
        for j in range(max(0, im - kl), min(n - 1, im + kl) + 1):
            jac[im, kl + j - im] = 0.0
        jac[im, kl] = 1.0
    if band_lu(jac, kl) < 1e-14:
        return SINGULAR, 0.0
    for i in range(n):
        res[i] = -res[i]
    band_solve(jac, kl, res)
    to_state_increment(res, m)
    for i in range(n):
        out_a[i] = a0[i] + res[i]
    if prescribed:
        # with the acceleration known, the torque the source supplies (mass terms included)
        physical(x, v, out_a, m, xs, vs, vp, ap, theta)
        r2 = np.zeros(n)
        inertial_forces(x, v, out_a, model, vp, ap, theta, r2, jac, 0.0, 0.0, 0.0, False)
        static_forces(t, x, v, model, xs, vs, vp, theta, r2)
        torque = r2[im]
    return OK, torque


@nb.njit(cache=True)
def start_state(model, x, v, alpha, out_a, out_energy, fprev):
    """Everything run_up needs at t = 0 in one call (one cached entry point to load, not five):
    the acceleration, the energies, and −α × the forces of the state for HHT's first step.
    Returns (status, source torque)."""
    M0, K, C, kl, g_rows, g_cols, g_tz, g_b, f_grav, unb, drive, tab_x, tab_y, tab_z, tors, sp_ptr, sp_idx, sp_val = model
    n = x.shape[0]
    m = int(drive[1])
    status, torque = initial_acceleration(model, 0.0, x, v, out_a)
    if status != OK:
        return status, 0.0
    energies(x, v, model, out_energy)
    xs, vs, vp, ap, theta = coordinate_buffers(n)
    stat = np.zeros(n)
    physical(x, v, out_a, m, xs, vs, vp, ap, theta)
    inertial_forces(x, v, out_a, model, vp, ap, theta, stat, np.zeros((n, 1)), 0.0, 0.0, 0.0, False, False,
                    0.0, 1.0)
    static_forces(0.0, x, v, model, xs, vs, vp, theta, stat)
    if int(drive[0]) == 3:
        stat[6 * m + 5] -= torque   # the ideal source's torque acts as a source torque
    for i in range(n):
        fprev[i] = -alpha * stat[i]
    return OK, torque


# --------------------------------------------------------------------------------------------------
# explicit Runge–Kutta
@nb.njit(cache=True)
def rhs(model, t, y, dy, work):
    """dy/dt of y = (x, v, W, D): a from M(x) a = −(forces); returns status. work = [source torque]."""
    M0, K, C, kl, g_rows, g_cols, g_tz, g_b, f_grav, unb, drive, tab_x, tab_y, tab_z, tors, sp_ptr, sp_idx, sp_val = model
    n = (y.shape[0] - 2) // 2
    x = y[:n]
    v = y[n:2 * n]
    a = np.empty(n)
    status, torque = initial_acceleration(model, t, x, v, a)
    if status != OK:
        return status
    m = int(drive[1])
    im = 6 * m + 5
    ld = int(drive[4])
    xs, vs, vp, ap, theta = coordinate_buffers(n)
    physical(x, v, a, m, xs, vs, vp, ap, theta)
    for i in range(n):
        dy[i] = v[i]
        dy[n + i] = a[i]
    wl = vp[6 * ld + 5]
    dy[2 * n] = torque * vp[im] - load_torque(wl, drive)[0] * wl
    dy[2 * n + 1] = dissipation_power(xs, vs, model)
    work[0] = torque
    return OK


# Dormand & Prince (1980) RK5(4)7M tableau.
_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
_A = np.array([
    [0, 0, 0, 0, 0, 0],
    [1 / 5, 0, 0, 0, 0, 0],
    [3 / 40, 9 / 40, 0, 0, 0, 0],
    [44 / 45, -56 / 15, 32 / 9, 0, 0, 0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0, 0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0],
    [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84]])
_B5 = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0])
_B4 = np.array([5179 / 57600, 0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40])
# Classical RK4.
_C4 = np.array([0.0, 0.5, 0.5, 1.0])
_A4 = np.array([[0.0, 0, 0], [0.5, 0, 0], [0, 0.5, 0], [0, 0, 1.0]])
_B4C = np.array([1 / 6, 1 / 3, 1 / 3, 1 / 6])


@nb.njit(cache=True)
def rk_run(model, y, t, t_stop, h, rtol, atol, adaptive, classic4, h_min, save_dt, next_save,
           save_index, out_x, out_v, out_torque, out_energy, out_time, counters, ctab, atab, b5, b4):
    """Integrate y = (x, v, W, D) from t to t_stop with DP5(4) (adaptive or fixed step) or RK4.

    Steps are shortened to land on the save times. Returns (status, t, h, next_save, save_index);
    counters = [steps, rejected, rhs evaluations]."""
    ny = y.shape[0]
    n = (ny - 2) // 2
    stages = ctab.shape[0]
    k = np.empty((stages, ny))
    ytmp = np.empty(ny)
    ynew = np.empty(ny)
    work = np.zeros(1)
    en = np.empty(5)
    e_xs, e_vs, e_vp, e_work = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    nsave = out_time.shape[0]
    while t < t_stop - 1e-12 * max(h, 1e-300):
        hs = min(h, next_save - t, t_stop - t)
        hit_save = hs >= next_save - t - 1e-12 * save_dt
        st = rhs(model, t, y, k[0], work)
        counters[2] += 1
        if st != OK:
            return st, t, h, next_save, save_index
        for s in range(1, stages):
            for i in range(ny):
                acc = 0.0
                for r in range(s):
                    acc += atab[s, r] * k[r, i]
                ytmp[i] = y[i] + hs * acc
            st = rhs(model, t + ctab[s] * hs, ytmp, k[s], work)
            counters[2] += 1
            if st != OK:
                return st, t, h, next_save, save_index
        for i in range(ny):
            acc = 0.0
            for s in range(stages):
                acc += b5[s] * k[s, i]
            ynew[i] = y[i] + hs * acc
        if adaptive and not classic4:
            err = 0.0
            for i in range(ny):
                e = 0.0
                for s in range(stages):
                    e += (b5[s] - b4[s]) * k[s, i]
                sc = atol + rtol * max(abs(y[i]), abs(ynew[i]))
                # the motor angle grows without bound: its error is judged on its increment
                err = max(err, abs(hs * e) / sc)
            if not np.isfinite(err):
                err = 1e10
            if err > 1.0:
                counters[1] += 1
                h = hs * max(0.2, 0.9 * err ** (-0.2))
                if h < h_min:
                    return STEP_TOO_SMALL, t, h, next_save, save_index
                continue
            fac = 5.0 if err == 0.0 else min(5.0, max(0.2, 0.9 * err ** (-0.2)))
            if not hit_save or fac < 1.0:
                h = hs * fac
            else:
                h = max(h, hs * fac)
        for i in range(ny):
            if not np.isfinite(ynew[i]):
                return NOT_FINITE, t, h, next_save, save_index
            y[i] = ynew[i]
        t = t + hs
        counters[0] += 1
        if hit_save:
            t = next_save
            if save_index < nsave:
                st = rhs(model, t, y, k[0], work)
                energies_into(y[:n], y[n:2 * n], model, en, e_xs, e_vs, e_vp, e_work)
                out_time[save_index] = t
                out_x[save_index, :] = y[:n]
                out_v[save_index, :] = y[n:2 * n]
                out_torque[save_index] = work[0]
                out_energy[save_index, 0] = en[0]
                out_energy[save_index, 1] = en[1]
                out_energy[save_index, 2] = en[2]
                out_energy[save_index, 3] = y[2 * n + 1]
                out_energy[save_index, 4] = y[2 * n]
                out_energy[save_index, 5] = en[4]
                save_index += 1
            next_save = next_save + save_dt
    return OK, t, h, next_save, save_index
