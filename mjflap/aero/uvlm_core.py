"""The unsteady vortex-lattice method, compiled (numba): one physics step on a flat float64 buffer.

The buffer (``vortex_lattice.build_buffer``) is a header (slots ``I_*``) and the arrays of ``Views``
(``views``; shapes in ``shapes``): the lattice, rigid in the wing frame (its normal-wash influence matrix
A inverted once), and the state: bound ring strengths, the trailing-edge wake, the far wake's velocity.
``step`` advances it in place by one physics step and writes the wrench (N, N m about the wing origin,
wing frame); ``vortex_lattice_kernel`` is the ``AeroModel`` kernel around it. SI units, wake points
inertial. The method (Katz & Plotkin, Low-Speed Aerodynamics, 2nd ed., Sec. 13.8-13.12), per step:
  1. the wake's row 0 follows the trailing edge, its forming row at FORMING_FRACTION of that motion;
  2. once a lattice corner has moved ``buf[I_DS]`` since the last, a wake step: every free wake point
     moves with the local velocity (bound + wake, Scully cores, on the wake's segments growing with the
     age of their vorticity when ``buf[I_GROW]`` > 0; explicit Euler over the interval), the
     rows shift, a ring of zero area is released at the edge, rows beyond Kmax are dropped, and the far
     wake's velocity at the lattice is evaluated now and an interval ahead (interpolated in between);
     the first step after a reset is one;
  3. no penetration at the collocation points, with the Kutta condition at every step (the wake ring
     next to the edge carries the edge rings' circulation: a rank-N Woodbury update of A^-1);
  4. loads: Kutta-Joukowski rho s (V x l) on every bound segment (the leading edge as ``buf[I_EDGE]``
     says), -rho dGamma/dt A n per ring (A its own area, ``lattice.ring_areas``), and the blade
     elements' laminar skin friction when ``buf[I_NU]`` > 0 (``skin_friction``).
A wake point faster than ``buf[I_VFAC]`` times the fastest lattice-corner speed, or a non-finite value,
sets ``buf[I_STATUS]``; every later step writes NaN until the buffer is reset.
"""
import math
from collections import namedtuple

import numba
import numpy as np

from .skin_friction import add_laminar_friction

# The header: one float per slot, then I_CORN's 12 (the 4 lattice corners, inertial, at the last wake step),
# I_BODY's 12 (the carrying body's pose in the air's inertial frame: the stroke-plane frame's rotation, 9
# row-major, then its origin B, 3 m; see ``vortex_lattice_kernel``) and I_MOVED (1 once the body has moved).
(I_M, I_N, I_KMAX, I_S, I_NSTRIP, I_EDGE, I_CORE2, I_DS, I_VFAC, I_NEAR, I_CBAR, I_NU,
 I_K, I_TPREV, I_TSHED, I_DTW, I_INIT, I_STATUS, I_VMAX, I_NSTEP, I_NSHED, I_CORN) = range(22)
I_BODY = I_CORN + 12
I_MOVED = I_BODY + 12
I_GROW = I_MOVED + 1
"""m^2/s, the growth rate of the wake's core squared with the age of its vorticity, 4 alpha delta nu
(``viscous_core``; 0: every wake segment keeps the core ``I_CORE2``)."""
H = I_GROW + 1
"""Floats in the header; the arrays of ``Views`` follow it."""
STATUS_OK, STATUS_NONFINITE, STATUS_FAST = 0, 1, 2
EDGE_ATTACHED, EDGE_POLHAMUS, EDGE_NO_SUCTION = 0, 1, 2
"""``buf[I_EDGE]``, the leading edge's load: attached (full suction), Polhamus' suction analogy, no suction."""
UNSTEADY_TAU_CHORDS = 0.05
"""Time constant of the dGamma/dt low-pass: the time the fastest wing corner takes to travel 0.05 mean
chords (see ``step``)."""
FORMING_FRACTION = 0.5
"""The forming wake row (released at the edge at the last wake step) moves on with its edge at this fraction
of the edge's motion, so it lies halfway along the edge's path since then: the centroid of vorticity shed at
a steady rate along that path, where the vorticity it carries was shed (the classical discrete-vortex method
puts its newest wake vortex 0.2-0.3 of the last step's travel behind the trailing edge, Katz & Plotkin,
Sec. 13.7)."""
LAMB_OSEEN_ALPHA = 1.25643
"""Lamb-Oseen's constant: the core radius (peak swirl) of a diffusing line vortex grows as r_c^2 = r_0^2 +
4 alpha nu t (Bhagwat & Leishman, J. Am. Helicopter Soc. 47, 2002)."""
FOLD_GAIN = 10.0
"""The every-step Kutta solve is refused (the wake's ring 0 keeps its strengths) where it would give the
edge rings more than FOLD_GAIN times the larger of their last strengths and the solve without the wake ring."""


@numba.njit(cache=True)
def _seg(ax, ay, az, bx, by, bz, s, pts, n, core2, out):
    """Add the velocity induced at pts[:n] by the segment a -> b of strength s (Scully core).
    Branch-free over the points; a point on the segment's line gets 0. Compiled without fastmath, so that
    a fresh compile and numba's cache give the same round-off (a free wake amplifies it)."""
    r0x, r0y, r0z = bx - ax, by - ay, bz - az
    l2 = r0x * r0x + r0y * r0y + r0z * r0z
    if l2 == 0.0:
        return
    c2 = (core2 + 1e-12 * l2) * l2    # a core of 1e-6 segment lengths at least: on-line points get 0
    f = s / (4.0 * math.pi)
    for k in range(n):
        px, py, pz = pts[k, 0], pts[k, 1], pts[k, 2]
        r1x, r1y, r1z = px - ax, py - ay, pz - az
        r2x, r2y, r2z = px - bx, py - by, pz - bz
        cx = r1y * r2z - r1z * r2y
        cy = r1z * r2x - r1x * r2z
        cz = r1x * r2y - r1y * r2x
        d = cx * cx + cy * cy + cz * cz + c2
        i1 = 1.0 / math.sqrt(r1x * r1x + r1y * r1y + r1z * r1z + 1e-300)
        i2 = 1.0 / math.sqrt(r2x * r2x + r2y * r2y + r2z * r2z + 1e-300)
        kk = f * (r0x * (r1x * i1 - r2x * i2) + r0y * (r1y * i1 - r2y * i2) + r0z * (r1z * i1 - r2z * i2)) / d
        out[k, 0] += cx * kk
        out[k, 1] += cy * kk
        out[k, 2] += cz * kk


@numba.njit(cache=True)
def grid_induce(X, G, N, a, b, pts, n, core2, out, skip_front=False):
    """Velocity at pts[:n] (added to out) of the rings of rows [a, b) of the ring grid with
    vertices X (rows+1, N+1, 3) and strengths G (rows, N); see lattice.py for the segment rule.
    ``skip_front`` leaves out the spanwise segments on vertex row a (see ``front_row``). Every segment
    has the core radius^2 ``core2`` (m^2); ``grid_induce_aged`` with ``grow`` = 0, operation for operation."""
    grid_induce_aged(X, G, N, a, b, pts, n, core2, out, skip_front, _NO_AGE, 0.0)


_NO_AGE = np.zeros(1)


@numba.njit(cache=True)
def grid_induce_aged(X, G, N, a, b, pts, n, core2, out, skip_front, age, grow):
    """``grid_induce`` with cores that grow with age: a segment from vertex row p to row q has the core
    radius^2 core2 + grow (age[p] + age[q]) / 2 (m^2; age (rows+1,) s per vertex row, grow m^2/s); with
    ``grow`` = 0 every segment has ``core2`` and ``age`` is not read.

    The same sum as ``_seg`` over the grid's segments, spanwise rows first and then chordwise, each point
    adding them in that order with the same arithmetic, so bit for bit the same; but a point's distances
    to the grid's vertices (and their inverses) are computed once for the up to four segments that share
    each vertex, not once per segment."""
    if b <= a:
        return
    np1 = N + 1
    ns_max = (b - a + 1) * N + (b - a) * np1
    ia = np.empty(ns_max, np.int64)     # the segment's start and end vertex, row-major from row a
    ib = np.empty(ns_max, np.int64)
    seg = np.empty((ns_max, 5))         # r0 (3), the core term c2, the strength / (4 pi)
    ns = 0
    for p in range(a + 1 if skip_front else a, b + 1):
        for j in range(N):
            s = 0.0
            if p - 1 >= a:
                s += G[p - 1, j]
            if p < b:
                s -= G[p, j]
            if s != 0.0:
                ia[ns], ib[ns] = (p - a) * np1 + j, (p - a) * np1 + j + 1
                seg[ns, 4] = s
                ns += 1
    for p in range(a, b):
        for j in range(np1):
            s = 0.0
            if j < N:
                s += G[p, j]
            if j >= 1:
                s -= G[p, j - 1]
            if s != 0.0:
                ia[ns], ib[ns] = (p - a) * np1 + j, (p + 1 - a) * np1 + j
                seg[ns, 4] = s
                ns += 1
    nv = (b - a + 1) * np1
    V = X[a:b + 1].reshape((nv, 3))
    m = 0
    for q in range(ns):
        k0, k1 = ia[q], ib[q]
        r0x, r0y, r0z = V[k1, 0] - V[k0, 0], V[k1, 1] - V[k0, 1], V[k1, 2] - V[k0, 2]
        l2 = r0x * r0x + r0y * r0y + r0z * r0z
        if l2 == 0.0:                   # as _seg: a segment of no length induces nothing
            continue
        ia[m], ib[m] = k0, k1
        seg[m, 0], seg[m, 1], seg[m, 2] = r0x, r0y, r0z
        c2q = core2
        if grow > 0.0:
            c2q = core2 + grow * 0.5 * (age[a + k0 // np1] + age[a + k1 // np1])
        seg[m, 3] = (c2q + 1e-12 * l2) * l2
        seg[m, 4] = seg[q, 4] / (4.0 * math.pi)
        m += 1
    rv = np.empty((nv, 4))              # point to vertex (3) and its inverse length
    for k in range(n):
        px, py, pz = pts[k, 0], pts[k, 1], pts[k, 2]
        for v in range(nv):
            rx, ry, rz = px - V[v, 0], py - V[v, 1], pz - V[v, 2]
            rv[v, 0], rv[v, 1], rv[v, 2] = rx, ry, rz
            rv[v, 3] = 1.0 / math.sqrt(rx * rx + ry * ry + rz * rz + 1e-300)
        ox, oy, oz = out[k, 0], out[k, 1], out[k, 2]
        for q in range(m):
            k0, k1 = ia[q], ib[q]
            r1x, r1y, r1z, i1 = rv[k0, 0], rv[k0, 1], rv[k0, 2], rv[k0, 3]
            r2x, r2y, r2z, i2 = rv[k1, 0], rv[k1, 1], rv[k1, 2], rv[k1, 3]
            r0x, r0y, r0z = seg[q, 0], seg[q, 1], seg[q, 2]
            cx = r1y * r2z - r1z * r2y
            cy = r1z * r2x - r1x * r2z
            cz = r1x * r2y - r1y * r2x
            d = cx * cx + cy * cy + cz * cz + seg[q, 3]
            kk = seg[q, 4] * (r0x * (r1x * i1 - r2x * i2) + r0y * (r1y * i1 - r2y * i2)
                              + r0z * (r1z * i1 - r2z * i2)) / d
            ox += cx * kk
            oy += cy * kk
            oz += cz * kk
        out[k, 0], out[k, 1], out[k, 2] = ox, oy, oz


@numba.njit(cache=True)
def front_row(X, G, N, p, pts, n, core2, out):
    """The spanwise segments on vertex row p as the front of rings [p, ...): strength -G[p].
    The far wake (rings 1..K-1) is held between wake steps while the wing moves; its front row
    carries the full ring strength (the near ring's rear row carries the opposite), so it is
    recomputed every step with the near ring and the held part has only difference strengths."""
    for j in range(N):
        s = -G[p, j]
        if s != 0.0:
            _seg(X[p, j, 0], X[p, j, 1], X[p, j, 2], X[p, j + 1, 0], X[p, j + 1, 1], X[p, j + 1, 2],
                 s, pts, n, core2, out)


Views = namedtuple("Views", ("col", "area", "cent", "verts", "ainv", "smid", "slen", "scoef", "bmat", "gamma",
                             "gamma_prev", "dgamma", "te", "te_gamma", "far", "far_next", "work", "strips",
                             "age"))
"""The buffer's arrays after its header, in their order there (``views``; shapes in ``shapes``)."""


@numba.njit(cache=True)
def shapes(M, N, S, Kmax, P):
    """The shapes of the ``Views`` arrays of an M x N lattice with S bound segments, a wake of at most Kmax
    rows and P blade elements."""
    MN = M * N
    work = 2 * (Kmax + 1) * (N + 1) + (M + 1) * (N + 1) + 2 * (MN + S)
    return Views(
        (MN, 3), (MN,), (MN, 3),      # col, area, cent: collocation points m, ring areas m^2, centroids m
        (M + 1, N + 1, 3),            # verts: ring-vortex corners m (lattice.py)
        (MN, MN),                     # ainv: the inverse of the normal-wash influence matrix
        (S, 3), (S, 3), (S, MN),      # smid, slen, scoef: segment midpoints m, vectors m, strengths per ring
        (S * 3, MN),                  # bmat: segment-midpoint velocity per unit ring strength
        (MN,), (MN,), (MN,),          # gamma, gamma_prev, dgamma: ring strengths m^2/s, at the last step, d/dt
        (Kmax + 1, N + 1, 3),         # te: wake points m, inertial, row 0 on the trailing edge
        (Kmax, N),                    # te_gamma: wake ring strengths m^2/s, ring 0 next to the edge
        (MN + S, 3), (MN + S, 3),     # far, far_next: the held far wake's velocity now and a wake interval on
        (work, 3),                    # work: scratch (wake points and velocities, bound vertices, lattice points)
        (3, P),                       # strips: the blade elements' r, c, dr m (skin friction)
        (Kmax + 1,))                  # age: s, the age of each wake vertex row's vorticity (at the last wake step)


@numba.njit(cache=True)
def _take(buf, o, shape):
    n = 1
    for d in shape:
        n *= d
    return buf[o:o + n].reshape(shape), o + n


@numba.njit(cache=True)
def views(buf):
    """The buffer's arrays, ``Views`` of ``buf``."""
    sh = shapes(int(buf[I_M]), int(buf[I_N]), int(buf[I_S]), int(buf[I_KMAX]), int(buf[I_NSTRIP]))
    col, o = _take(buf, H, sh.col)
    area, o = _take(buf, o, sh.area)
    cent, o = _take(buf, o, sh.cent)
    verts, o = _take(buf, o, sh.verts)
    ainv, o = _take(buf, o, sh.ainv)
    smid, o = _take(buf, o, sh.smid)
    slen, o = _take(buf, o, sh.slen)
    scoef, o = _take(buf, o, sh.scoef)
    bmat, o = _take(buf, o, sh.bmat)
    gamma, o = _take(buf, o, sh.gamma)
    gamma_prev, o = _take(buf, o, sh.gamma_prev)
    dgamma, o = _take(buf, o, sh.dgamma)
    te, o = _take(buf, o, sh.te)
    te_gamma, o = _take(buf, o, sh.te_gamma)
    far, o = _take(buf, o, sh.far)
    far_next, o = _take(buf, o, sh.far_next)
    work, o = _take(buf, o, sh.work)
    strips, o = _take(buf, o, sh.strips)
    age, o = _take(buf, o, sh.age)
    return Views(col, area, cent, verts, ainv, smid, slen, scoef, bmat, gamma, gamma_prev, dgamma, te, te_gamma,
                 far, far_next, work, strips, age)


@numba.njit(cache=True)
def _to_inertial(Rm, X0, p, out, n):
    for k in range(n):
        for i in range(3):
            out[k, i] = X0[i] + Rm[i, 0] * p[k, 0] + Rm[i, 1] * p[k, 1] + Rm[i, 2] * p[k, 2]


@numba.njit(cache=True)
def _lattice_points_inertial(buf, Rm, X0, pts):
    """Collocation points then segment midpoints, inertial, into pts[:MN+S]."""
    v = views(buf)
    MN = v.col.shape[0]
    _to_inertial(Rm, X0, v.col, pts, MN)
    _to_inertial(Rm, X0, v.smid, pts[MN:], v.smid.shape[0])


@numba.njit(cache=True)
def _move_off_plate(P, v, dtw, Rm, X0, verts, N, hmin):
    """Move the wake point P (3,) inertial by v dtw, but never through the plate: a point that
    would cross the plate's plane over the planform, or come nearer than ``hmin`` (the core
    radius) to it, is put back on its own side at ``hmin``. (Discrete bound vortices induce
    normal velocities between collocation points that a free point near the plate can follow
    through it; a sheet on the wrong side would then face the wrong flow.)"""
    q0 = np.empty(3)
    q1 = np.empty(3)
    for a in range(3):
        d0 = P[a] - X0[a]
        q0[a] = d0
        q1[a] = d0 + v[a] * dtw
    # wing-frame coordinates, R^T q
    x0 = Rm[0, 0] * q0[0] + Rm[1, 0] * q0[1] + Rm[2, 0] * q0[2]
    x1 = Rm[0, 0] * q1[0] + Rm[1, 0] * q1[1] + Rm[2, 0] * q1[2]
    y1 = Rm[0, 1] * q1[0] + Rm[1, 1] * q1[1] + Rm[2, 1] * q1[2]
    z1 = Rm[0, 2] * q1[0] + Rm[1, 2] * q1[1] + Rm[2, 2] * q1[2]
    M = verts.shape[0] - 1
    y_lo, y_hi = verts[0, 0, 1], verts[0, N, 1]
    inside = False
    if y1 >= y_lo and y1 <= y_hi and z1 <= 0.0:
        j = 0
        while j < N - 1 and verts[0, j + 1, 1] < y1:
            j += 1
        w = (y1 - verts[0, j, 1]) / (verts[0, j + 1, 1] - verts[0, j, 1])
        zt = verts[M, j, 2] + w * (verts[M, j + 1, 2] - verts[M, j, 2])
        inside = z1 >= zt
    if inside and (x0 * x1 < 0.0 or abs(x1) < hmin):
        side = 1.0 if (x0 > 0.0 or (x0 == 0.0 and x1 >= 0.0)) else -1.0
        dx = side * hmin - x1
        for a in range(3):
            q1[a] += Rm[a, 0] * dx
    for a in range(3):
        P[a] = X0[a] + q1[a]


@numba.njit(cache=True)
def _wake_step(buf, Rm, X0, V0, om, dtw):
    M, N, Kmax, S = int(buf[I_M]), int(buf[I_N]), int(buf[I_KMAX]), int(buf[I_S])
    K = int(buf[I_K])
    core2 = buf[I_CORE2]
    grow = buf[I_GROW]
    v = views(buf)
    verts, te, teG, far, work = v.verts, v.te, v.te_gamma, v.far, v.work
    age = v.age
    MN = M * N
    np1 = N + 1
    if K > 0 and dtw > 0.0:
        npts = K * np1
        pts = work[:npts]
        vel = work[npts:2 * npts]
        for k in range(K):
            for j in range(np1):
                for i in range(3):
                    pts[k * np1 + j, i] = te[k + 1, j, i]
        vel[:, :] = 0.0
        # bound lattice in inertial coordinates (its vertices go to the tail of work)
        bv = work[2 * npts:2 * npts + (M + 1) * np1].reshape(((M + 1) * np1, 3))
        _to_inertial(Rm, X0, verts.reshape(((M + 1) * np1, 3)), bv, (M + 1) * np1)
        grid_induce(bv.reshape((M + 1, np1, 3)), v.gamma.reshape((M, N)), N, 0, M, pts, npts, core2, vel)
        grid_induce_aged(te, teG, N, 0, K, pts, npts, core2, vel, False, v.age, grow)
        bound = buf[I_VFAC] * max(buf[I_VMAX], 1e-3)
        for k in range(npts):
            v2 = vel[k, 0] * vel[k, 0] + vel[k, 1] * vel[k, 1] + vel[k, 2] * vel[k, 2]
            if not math.isfinite(v2):
                buf[I_STATUS] = STATUS_NONFINITE
                return
            if v2 > bound * bound:
                buf[I_STATUS] = STATUS_FAST
                return
        hmin = math.sqrt(core2)
        for k in range(K):
            # the forming row carries vorticity shed over the interval, on average (1 - FORMING_FRACTION)
            # of it ago (it already lies where that vorticity was shed): it convects for that long only
            dt_k = (1.0 - FORMING_FRACTION) * dtw if k == 0 else dtw
            for j in range(np1):
                _move_off_plate(te[k + 1, j], vel[k * np1 + j], dt_k, Rm, X0, verts, N, hmin)
            # the vorticity's age, on the same clock as its motion
            age[k + 1] += dt_k
    newK = min(K + 1, Kmax)
    for p in range(newK, 1, -1):
        age[p] = age[p - 1]
        for j in range(np1):
            for i in range(3):
                te[p, j, i] = te[p - 1, j, i]
    age[1] = 0.0
    for k in range(newK - 1, 0, -1):
        for j in range(N):
            teG[k, j] = teG[k - 1, j]
    for j in range(np1):
        for i in range(3):
            te[1, j, i] = te[0, j, i]
    for j in range(N):
        teG[0, j] = v.gamma[(M - 1) * N + j]
    buf[I_K] = newK
    buf[I_NSHED] += 1
    # far wake (rows 1..K-1) at the lattice points, held until the next wake step
    far[:, :] = 0.0
    nn = int(buf[I_NEAR])
    if newK > nn:
        pts = work[:MN + S]
        _lattice_points_inertial(buf, Rm, X0, pts)
        grid_induce_aged(te, teG, N, nn, newK, pts, MN + S, core2, far, True, age, grow)
        # the same far wake at the lattice points one interval ahead (the wing's current
        # velocity), so the step can interpolate instead of holding
        f1 = v.far_next
        f1[:, :] = 0.0
        col, smid = v.col, v.smid
        for k in range(MN + S):
            px = col[k, 0] if k < MN else smid[k - MN, 0]
            py = col[k, 1] if k < MN else smid[k - MN, 1]
            pz = col[k, 2] if k < MN else smid[k - MN, 2]
            vx = V0[0] + om[1] * pz - om[2] * py
            vy = V0[1] + om[2] * px - om[0] * pz
            vz = V0[2] + om[0] * py - om[1] * px
            for a in range(3):
                pts[k, a] += (Rm[a, 0] * vx + Rm[a, 1] * vy + Rm[a, 2] * vz) * dtw
        grid_induce_aged(te, teG, N, nn, newK, pts, MN + S, core2, f1, True, age, grow)
    else:
        v.far_next[:, :] = 0.0
    buf[I_DTW] = dtw


@numba.njit(cache=True)
def _corners(buf, Rm, X0, out4):
    verts = views(buf).verts
    M, N = int(buf[I_M]), int(buf[I_N])
    for q in range(4):
        i = 0 if q < 2 else M
        j = 0 if q % 2 == 0 else N
        for a in range(3):
            out4[q, a] = X0[a] + Rm[a, 0] * verts[i, j, 0] + Rm[a, 1] * verts[i, j, 1] + Rm[a, 2] * verts[i, j, 2]


@numba.njit(cache=True)
def _near_known(X, G, N, nn, K, pts, n, core2, out, age, grow):
    """The known part of the near wake at pts[:n]: rings 1..nn-1 and the front row of the held
    rings (ring 0 joins the solve, see ``_ring0_unit``); cores as ``grid_induce_aged``."""
    if nn >= 2:
        grid_induce_aged(X, G, N, 1, nn, pts, n, core2, out, False, age, grow)
    if K > nn:
        front_row(X, G, N, nn, pts, n, core2 + grow * age[nn] if grow > 0.0 else core2, out)


@numba.njit(cache=True)
def _ring0_unit(X, N, pts, n, core2, u0):
    """Unit-strength velocity of each wake ring 0 (vertex rows 0-1) at pts[:n] into u0[:, :, j]; the
    edge row lies on the lattice's trailing-edge segment: unregularised, like it. Its vorticity is at most a
    wake interval old: it keeps the core ``core2`` with or without ``I_GROW``."""
    for j in range(N):
        uj = u0[:, :, j]
        _seg(X[0, j, 0], X[0, j, 1], X[0, j, 2], X[1, j, 0], X[1, j, 1], X[1, j, 2], 1.0, pts, n, core2, uj)
        _seg(X[1, j, 0], X[1, j, 1], X[1, j, 2], X[1, j + 1, 0], X[1, j + 1, 1], X[1, j + 1, 2],
             1.0, pts, n, core2, uj)
        _seg(X[1, j + 1, 0], X[1, j + 1, 1], X[1, j + 1, 2], X[0, j + 1, 0], X[0, j + 1, 1], X[0, j + 1, 2],
             1.0, pts, n, core2, uj)
        _seg(X[0, j + 1, 0], X[0, j + 1, 1], X[0, j + 1, 2], X[0, j, 0], X[0, j, 1], X[0, j, 2],
             1.0, pts, n, 0.0, uj)


@numba.njit(cache=True)
def step(buf, Rm, X0, V0, om, t, rho, out):
    """One physics step at time t (s): Rm (3, 3) wing-to-inertial rotation, X0 (3,) m wing origin
    (inertial), V0 (3,) m/s its velocity and om (3,) rad/s the angular velocity, both wing frame.
    Writes the wrench (F N, M about the origin N m; wing frame) into out (6,); NaN when the wake
    has blown up (``buf[I_STATUS]`` says why)."""
    out[:] = 0.0
    if buf[I_STATUS] != STATUS_OK:
        out[:] = math.nan
        return
    M, N, S = int(buf[I_M]), int(buf[I_N]), int(buf[I_S])
    polhamus = int(buf[I_EDGE]) == EDGE_POLHAMUS
    no_suction = int(buf[I_EDGE]) == EDGE_NO_SUCTION
    MN = M * N
    np1 = N + 1
    core2 = buf[I_CORE2]
    v = views(buf)
    col, area, cent, verts, ainv = v.col, v.area, v.cent, v.verts, v.ainv
    smid, slen, scoef, bmat = v.smid, v.slen, v.scoef, v.bmat
    te, teG, far, work = v.te, v.te_gamma, v.far, v.work
    # 1. the trailing edge carries the wake's row 0; the forming row (row 1, released at the last
    # wake step) moves with it at FORMING_FRACTION of the edge's speed, so it stays halfway along
    # the edge's path since then (te[0] still holds the last step's edge)
    forming = buf[I_INIT] > 0.5 and buf[I_K] >= 1
    for j in range(np1):
        for a in range(3):
            e = X0[a] + Rm[a, 0] * verts[M, j, 0] + Rm[a, 1] * verts[M, j, 1] + Rm[a, 2] * verts[M, j, 2]
            if forming:
                te[1, j, a] += FORMING_FRACTION * (e - te[0, j, a])
            te[0, j, a] = e
    corners = np.empty((4, 3))
    _corners(buf, Rm, X0, corners)
    # fastest lattice-corner speed so far: the scale of the blow-up bound
    for q in range(4):
        i = 0 if q < 2 else M
        j = 0 if q % 2 == 0 else N
        px, py, pz = verts[i, j, 0], verts[i, j, 1], verts[i, j, 2]
        vx = V0[0] + om[1] * pz - om[2] * py
        vy = V0[1] + om[2] * px - om[0] * pz
        vz = V0[2] + om[0] * py - om[1] * px
        buf[I_VMAX] = max(buf[I_VMAX], math.sqrt(vx * vx + vy * vy + vz * vz))
    first = buf[I_INIT] < 0.5
    if first:
        buf[I_INIT] = 1.0
        buf[I_TSHED] = t
        buf[I_TPREV] = t
        buf[I_CORN:I_CORN + 12] = corners.reshape(12)
        # the impulsive start sheds at once: a ring of zero area at the edge, so the Kutta
        # condition holds from the first step and the starting vortex leaves the edge then
        _wake_step(buf, Rm, X0, V0, om, 0.0)
    else:
        moved = 0.0
        for q in range(4):
            d2 = 0.0
            for a in range(3):
                d = corners[q, a] - buf[I_CORN + 3 * q + a]
                d2 += d * d
            moved = max(moved, d2)
        if moved >= buf[I_DS] * buf[I_DS]:
            _wake_step(buf, Rm, X0, V0, om, t - buf[I_TSHED])
            if buf[I_STATUS] != STATUS_OK:
                out[:] = math.nan
                return
            buf[I_TSHED] = t
            buf[I_CORN:I_CORN + 12] = corners.reshape(12)
    K = int(buf[I_K])
    # 3. wake velocity at the lattice points: held far part + the near ring, inertial -> wing
    pts = work[:MN + S]
    vw = work[MN + S:2 * (MN + S)]
    f1 = v.far_next
    lam = (t - buf[I_TSHED]) / buf[I_DTW] if buf[I_DTW] > 0.0 else 0.0
    for k in range(MN + S):
        for a in range(3):
            vw[k, a] = far[k, a] + lam * (f1[k, a] - far[k, a])
    # wake ring 0 (edge to the last shed row) carries the edge rings' current circulation (Kutta
    # at every step): its unit influence joins the solve, a column per spanwise ring
    u0 = np.zeros((MN + S, 3, N))
    if K > 0:
        nn = min(int(buf[I_NEAR]), K)
        _lattice_points_inertial(buf, Rm, X0, pts)
        _near_known(te, teG, N, nn, K, pts, MN + S, core2, vw, v.age, buf[I_GROW])
        _ring0_unit(te, N, pts, MN + S, core2, u0)
    for k in range(MN + S):
        x = Rm[0, 0] * vw[k, 0] + Rm[1, 0] * vw[k, 1] + Rm[2, 0] * vw[k, 2]
        y = Rm[0, 1] * vw[k, 0] + Rm[1, 1] * vw[k, 1] + Rm[2, 1] * vw[k, 2]
        z = Rm[0, 2] * vw[k, 0] + Rm[1, 2] * vw[k, 1] + Rm[2, 2] * vw[k, 2]
        vw[k, 0], vw[k, 1], vw[k, 2] = x, y, z
        if K > 0:
            for j in range(N):
                x = Rm[0, 0] * u0[k, 0, j] + Rm[1, 0] * u0[k, 1, j] + Rm[2, 0] * u0[k, 2, j]
                y = Rm[0, 1] * u0[k, 0, j] + Rm[1, 1] * u0[k, 1, j] + Rm[2, 1] * u0[k, 2, j]
                z = Rm[0, 2] * u0[k, 0, j] + Rm[1, 2] * u0[k, 1, j] + Rm[2, 2] * u0[k, 2, j]
                u0[k, 0, j], u0[k, 1, j], u0[k, 2, j] = x, y, z
    # no penetration on x_w: (bound + wake - kinematic) . x_w = 0
    rhs = np.empty(MN)
    for k in range(MN):
        kin_x = V0[0] + om[1] * col[k, 2] - om[2] * col[k, 1]
        rhs[k] = kin_x - vw[k, 0]
    g = v.gamma
    gp = v.gamma_prev
    for k in range(MN):
        acc = 0.0
        for m in range(MN):
            acc += ainv[k, m] * rhs[m]
        g[k] = acc
    if K > 0:
        # (A + U E^T) g = rhs, U = the wake rings 0's normal wash per column, E^T g their strengths
        # (those of the trailing-edge rings); Woodbury on A^-1
        te0 = (M - 1) * N
        Z = np.zeros((MN, N))
        for k in range(MN):
            for j in range(N):
                acc = 0.0
                for m in range(MN):
                    acc += ainv[k, m] * u0[m, 0, j]
                Z[k, j] = acc
        Sm = np.eye(N)
        yb = np.empty(N)
        held = np.empty(N)
        for i in range(N):
            yb[i] = g[te0 + i]
            held[i] = teG[0, i]
            for j in range(N):
                Sm[i, j] += Z[te0 + i, j]
        y = np.linalg.solve(Sm, yb)
        # A ring folded back over the plate (the edge reversing over its last shed row) can make
        # the update near-singular: then this step keeps the rings' strengths (the explicit scheme).
        big = 0.0
        for j in range(N):
            big = max(big, abs(yb[j]), abs(held[j]))
        folded = False
        for j in range(N):
            if not abs(y[j]) <= FOLD_GAIN * big + 1e-300:
                folded = True
        if folded:
            # Z = A^-1 U: the rings' known strengths move to the right-hand side
            for k in range(MN):
                for j in range(N):
                    g[k] -= Z[k, j] * held[j]
        else:
            for k in range(MN):
                acc = 0.0
                for j in range(N):
                    acc += Z[k, j] * y[j]
                g[k] -= acc
            for j in range(N):
                teG[0, j] = g[te0 + j]
        for k in range(MN + S):
            for j in range(N):
                gj = teG[0, j]
                vw[k, 0] += u0[k, 0, j] * gj
                vw[k, 1] += u0[k, 1, j] * gj
                vw[k, 2] += u0[k, 2, j] * gj
    # 4. loads: Kutta-Joukowski on every bound segment
    fx = fy = fz = mx = my = mz = 0.0
    for s_ in range(S):
        s = 0.0
        for m in range(MN):
            s += scoef[s_, m] * g[m]
        if s_ >= M * N and s_ < M * N + N and K > 0:
            s -= teG[0, s_ - M * N]
        px, py, pz = smid[s_, 0], smid[s_, 1], smid[s_, 2]
        ux = -(V0[0] + om[1] * pz - om[2] * py) + vw[MN + s_, 0]
        uy = -(V0[1] + om[2] * px - om[0] * pz) + vw[MN + s_, 1]
        uz = -(V0[2] + om[0] * py - om[1] * px) + vw[MN + s_, 2]
        for m in range(MN):
            ux += bmat[3 * s_, m] * g[m]
            uy += bmat[3 * s_ + 1, m] * g[m]
            uz += bmat[3 * s_ + 2, m] * g[m]
        lx, ly, lz = slen[s_, 0], slen[s_, 1], slen[s_, 2]
        f1 = rho * s * (uy * lz - uz * ly)
        f2 = rho * s * (uz * lx - ux * lz)
        f3 = rho * s * (ux * ly - uy * lx)
        if polhamus and s_ < N:
            # Polhamus' analogy: the sharp edge cannot carry the suction (the in-plane force on the
            # leading segment); the separated flow turns it normal, on the side of the normal force
            fs = math.sqrt(f2 * f2 + f3 * f3)
            f1 += fs if f1 >= 0.0 else -fs
            f2 = 0.0
            f3 = 0.0
        elif no_suction:
            # no suction, none given back (K_v = 0): the pressure jump alone, normal to the plate, on
            # every segment (the discrete lattice spreads the suction behind the leading one)
            f2 = 0.0
            f3 = 0.0
        fx += f1
        fy += f2
        fz += f3
        mx += py * f3 - pz * f2
        my += pz * f1 - px * f3
        mz += px * f2 - py * f1
    # the unsteady term: -rho dGamma/dt A n, n = +x_w, dGamma/dt low-passed over UNSTEADY_TAU_CHORDS
    # of travel time. It spreads the jump of a wake step (which moves the whole wake at once) and
    # keeps its impulse; and it keeps the explicit added-mass coupling stable: the rig applies the
    # load a step late, a feedback of gain (added inertia / wing inertia), above 1 for the light
    # thorax wing; the filter keeps |1 - a (1 + gain)| < 1, a = dt / (tau + dt).
    dt = t - buf[I_TPREV]
    gd = v.dgamma
    if not first and dt > 0.0:
        tau = UNSTEADY_TAU_CHORDS * buf[I_CBAR] / max(buf[I_VMAX], 1e-9)
        a_f = dt / (tau + dt)
        for k in range(MN):
            gd[k] += a_f * ((g[k] - gp[k]) / dt - gd[k])
            f1 = -rho * gd[k] * area[k]
            fx += f1
            my += cent[k, 2] * f1
            mz -= cent[k, 1] * f1
    if dt > 0.0 or first:
        for k in range(MN):
            gp[k] = g[k]
        buf[I_TPREV] = t
    buf[I_NSTEP] += 1
    out[0], out[1], out[2], out[3], out[4], out[5] = fx, fy, fz, mx, my, mz
    if buf[I_NU] > 0.0:
        add_laminar_friction(v.strips[0], v.strips[1], v.strips[2], buf[I_NU], rho, V0, om, out)
    for i in range(6):
        if not math.isfinite(out[i]):
            buf[I_STATUS] = STATUS_NONFINITE
            out[i] = math.nan


@numba.njit(cache=True)
def flapper_pose(theta_f, theta_r, Rm):
    """R_s^w = R_z(theta_f) R_y(theta_r): wing to stroke-plane frame (inertial for the air)."""
    cf, sf = math.cos(theta_f), math.sin(theta_f)
    cr, sr = math.cos(theta_r), math.sin(theta_r)
    # R_z = [[cf, -sf, 0], [sf, cf, 0], [0, 0, 1]], R_y = [[cr, 0, sr], [0, 1, 0], [-sr, 0, cr]]
    Rm[0, 0], Rm[0, 1], Rm[0, 2] = cf * cr, -sf, cf * sr
    Rm[1, 0], Rm[1, 1], Rm[1, 2] = sf * cr, cf, sf * sr
    Rm[2, 0], Rm[2, 1], Rm[2, 2] = -sr, 0.0, cr


@numba.njit(cache=True)
def rotate_by(Q, wx, wy, wz):
    """Q <- Q exp([w]x): Q (9,) a row-major rotation turned by the rotation vector w (rad) in its own
    frame (Rodrigues' formula)."""
    th = math.sqrt(wx * wx + wy * wy + wz * wz)
    if th == 0.0:
        return
    kx, ky, kz = wx / th, wy / th, wz / th
    s, c = math.sin(th), math.cos(th)
    v = 1.0 - c
    E = np.empty(9)
    E[0], E[1], E[2] = c + kx * kx * v, kx * ky * v - kz * s, kx * kz * v + ky * s
    E[3], E[4], E[5] = ky * kx * v + kz * s, c + ky * ky * v, ky * kz * v - kx * s
    E[6], E[7], E[8] = kz * kx * v - ky * s, kz * ky * v + kx * s, c + kz * kz * v
    P = np.empty(9)
    for i in range(3):
        for j in range(3):
            P[3 * i + j] = Q[3 * i] * E[j] + Q[3 * i + 1] * E[3 + j] + Q[3 * i + 2] * E[6 + j]
    for i in range(9):
        Q[i] = P[i]


@numba.njit(cache=True)
def vortex_lattice_kernel(state, r, c, dr, rho, coeffs, out):
    """The AeroModel kernel (``base`` API 2): state (13,) = theta_r, dtheta_f, dtheta_r, ddtheta_f, ddtheta_r,
    theta_f (rad, rad/s, rad/s^2), t (s), then the body's motion u (m/s, the velocity of the wing base B
    relative to still air) and w (rad/s, the stroke-plane frame's angular velocity), both wing frame;
    ``coeffs`` is the model's buffer, updated in place.

    The wake lives in an inertial frame: the one the stroke-plane frame occupies at the flight's first step
    (after a reset). The body's pose in it (``buf[I_BODY]``) is integrated from u and w at every call by the
    rule MuJoCo's semi-implicit Euler integrator applies to a free body, with the current step's velocities:
    Q <- Q exp([R_sp^w w dt]x), B <- B + dt Q R_sp^w u, dt the time since the last call. While the body has
    never moved (u = w = 0 at every step since the reset: a rig bolted to the ground) the pose stays the
    identity and the step is the fixed rig's, operation for operation."""
    Rs = np.empty((3, 3))
    flapper_pose(state[5], state[0], Rs)
    om = np.empty(3)
    st, ct = math.sin(state[0]), math.cos(state[0])
    om[0] = -state[1] * st
    om[1] = state[2]
    om[2] = state[1] * ct
    buf = coeffs
    if buf[I_MOVED] < 0.5:
        for i in range(7, 13):
            if state[i] != 0.0:
                buf[I_MOVED] = 1.0
    if buf[I_MOVED] < 0.5:
        X0 = np.zeros(3)
        V0 = np.zeros(3)
        step(coeffs, Rs, X0, V0, om, state[6], rho, out)
        return
    # the stroke-plane frame's angular velocity in its own axes: R_sp^w w
    ws = np.empty(3)
    for i in range(3):
        ws[i] = Rs[i, 0] * state[10] + Rs[i, 1] * state[11] + Rs[i, 2] * state[12]
    dt = state[6] - buf[I_TPREV] if buf[I_INIT] > 0.5 else 0.0
    Q = buf[I_BODY:I_BODY + 9]
    rotate_by(Q, ws[0] * dt, ws[1] * dt, ws[2] * dt)
    Rm = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            Rm[i, j] = Q[3 * i] * Rs[0, j] + Q[3 * i + 1] * Rs[1, j] + Q[3 * i + 2] * Rs[2, j]
    X0 = np.empty(3)
    V0 = np.empty(3)
    for i in range(3):
        buf[I_BODY + 9 + i] += dt * (Rm[i, 0] * state[7] + Rm[i, 1] * state[8] + Rm[i, 2] * state[9])
        X0[i] = buf[I_BODY + 9 + i]
        V0[i] = state[7 + i]
        om[i] += state[10 + i]
    step(coeffs, Rm, X0, V0, om, state[6], rho, out)
