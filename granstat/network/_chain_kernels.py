"""Numba kernels of the force chains, fields and correlations (arrays and scalars only, cache=True).

The callers in :mod:`granstat.network.chains`, :mod:`granstat.network.fields`
preallocate every output and work array; nothing here allocates inside a loop.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _find(parent, p):
    root = p
    while parent[root] != root:
        root = parent[root]
    while parent[p] != root:  # path compression
        nxt = parent[p]
        parent[p] = root
        p = nxt
    return root


@njit(cache=True)
def percolation_sweep(n_p, i, j, height, spread, n_at, largest, clusters, spanning, parent, size, lo, hi):
    """Union-find over the contacts (i[c], j[c]) added strongest first.

    ``n_at[t]``: how many of the first contacts have f above threshold t
    (non-increasing in t).  For each t: ``largest[t]`` (particles in the
    largest cluster; 1 with no contact), ``clusters[t]`` (clusters of >= 2
    particles), ``spanning[t]`` (a cluster's ``height`` range reaches
    ``spread``).  Work arrays: ``parent``, ``size`` (int, n_p), ``lo``, ``hi``
    (float, n_p).  O(N_c alpha(N_p)).
    """
    for p in range(n_p):
        parent[p] = p
        size[p] = 1
        lo[p] = height[p]
        hi[p] = height[p]
    best = 1 if n_p > 0 else 0
    n_clusters = 0
    spans = False
    added = 0
    n_t = n_at.size
    for t in range(n_t - 1, -1, -1):  # largest threshold first: fewest contacts
        target = n_at[t]
        while added < target:
            a = _find(parent, i[added])
            b = _find(parent, j[added])
            added += 1
            if a == b:
                continue
            if size[a] < size[b]:
                a, b = b, a
            if size[a] == 1:
                n_clusters += 1
            if size[b] > 1:
                n_clusters -= 1
            parent[b] = a
            size[a] += size[b]
            if lo[b] < lo[a]:
                lo[a] = lo[b]
            if hi[b] > hi[a]:
                hi[a] = hi[b]
            if size[a] > best:
                best = size[a]
            if hi[a] - lo[a] >= spread:
                spans = True
        largest[t] = best
        clusters[t] = n_clusters
        spanning[t] = spans


@njit(cache=True)
def deposit_lines(lo, h, shape, start, branch, values, nodes, weights, grid, dropped):
    """Cloud-in-cell deposit of line sources on a regular grid (1 to 3 axes).

    Contact c runs from ``start[c]`` along ``branch[c]`` (m); at the quadrature
    nodes ``s_q`` (in [0, 1], weights ``w_q`` summing to 1) the values
    ``values[c, :]`` times ``w_q`` are shared among the 2^d nearest grid
    nodes (linear weights; grid node n of axis a sits at ``lo[a] + n h[a]``, ``h`` the
    spacing along each axis, m).
    A point whose stencil leaves the grid is counted in ``dropped[0]`` and not
    deposited.  ``grid`` has shape (n_0, [n_1, [n_2]], n_values) flattened to
    (cells, n_values).  Point sources: ``branch`` zero and one node.
    """
    d = lo.size
    n_v = values.shape[1]
    for c in range(start.shape[0]):
        for q in range(nodes.size):
            s = nodes[q]
            wq = weights[q]
            inside = True
            idx0 = 0
            idx1 = 0
            idx2 = 0
            f0 = 0.0
            f1 = 0.0
            f2 = 0.0
            for a in range(d):
                u = (start[c, a] + s * branch[c, a] - lo[a]) / h[a]
                n = int(math.floor(u))
                if n < 0 or n + 1 >= shape[a]:
                    inside = False
                    break
                if a == 0:
                    idx0 = n
                    f0 = u - n
                elif a == 1:
                    idx1 = n
                    f1 = u - n
                else:
                    idx2 = n
                    f2 = u - n
            if not inside:
                dropped[0] += 1
                continue
            n_corner = 1 << d
            for corner in range(n_corner):
                w = wq
                flat = 0
                for a in range(d):
                    bit = (corner >> a) & 1
                    if a == 0:
                        n = idx0 + bit
                        w *= f0 if bit else 1.0 - f0
                    elif a == 1:
                        n = idx1 + bit
                        w *= f1 if bit else 1.0 - f1
                    else:
                        n = idx2 + bit
                        w *= f2 if bit else 1.0 - f2
                    flat = flat * shape[a] + n
                if w == 0.0:
                    continue
                for v in range(n_v):
                    grid[flat, v] += w * values[c, v]


@njit(cache=True)
def _cdf(u, width, kernel):
    """CDF of the 1D kernel (0 gaussian, truncated at 4 width and renormalised; 1 lucy of cutoff width)."""
    if kernel == 0:
        c = 4.0 * width
        if u <= -c:
            return 0.0
        if u >= c:
            return 1.0
        norm = math.erf(c / (math.sqrt(2.0) * width))
        return 0.5 + 0.5 * math.erf(u / (math.sqrt(2.0) * width)) / norm
    c = width
    if u <= -c:
        return 0.0
    if u >= c:
        return 1.0
    t = abs(u) / c
    half = 1.25 * (t - 2.0 * t**3 + 2.0 * t**4 - 0.6 * t**5)
    return 0.5 + half if u >= 0 else 0.5 - half


@njit(cache=True)
def _pdf(u, width, kernel):
    if kernel == 0:
        c = 4.0 * width
        if abs(u) >= c:
            return 0.0
        norm = math.erf(c / (math.sqrt(2.0) * width))
        return math.exp(-0.5 * (u / width) ** 2) / (math.sqrt(2.0 * math.pi) * width * norm)
    c = width
    t = abs(u) / c
    if t >= 1.0:
        return 0.0
    return 1.25 / c * (1.0 + 3.0 * t) * (1.0 - t) ** 3


@njit(cache=True)
def _table(u, lo, du, values):
    """Linear interpolation in ``values`` tabulated at lo + k du; clamped to the ends."""
    x = (u - lo) / du
    if x <= 0.0:
        return values[0]
    n = values.size - 1
    if x >= n:
        return values[n]
    k = int(x)
    t = x - k
    return values[k] + t * (values[k + 1] - values[k])


@njit(cache=True)
def cdf_table(width, kernel, cutoff, n, cdf, pdf):
    """The 1D kernel's CDF and density at n points from -cutoff to +cutoff (for :func:`line_profile`)."""
    du = 2.0 * cutoff / (n - 1)
    for k in range(n):
        u = -cutoff + k * du
        cdf[k] = _cdf(u, width, kernel)
        pdf[k] = _pdf(u, width, kernel)


@njit(cache=True)
def line_profile(z, h0, width, cutoff, cdf, pdf, zi, lz, values, out):
    """1D coarse-graining of line sources along one axis, through the kernel's CDF.

    ``out[k, v] += values[c, v] * int_0^1 phi(z[k] - zi[c] - s lz[c]) ds`` for
    every grid point z[k] (uniform, spacing ``h0``) within ``cutoff`` of the
    segment; the integral is ``(Phi(z - zi) - Phi(z - zi - lz)) / lz``, or
    ``phi`` at the segment's middle where ``|lz|`` is below 1e-3 of the width
    (error below 1e-7 relative).  Point sources: ``lz = 0``.  ``cdf``, ``pdf``:
    Phi and phi tabulated on [-cutoff, cutoff] (:func:`cdf_table`; linear
    interpolation, 4097 points: error ~1e-8 of the total).
    """
    n_z = z.size
    n_v = values.shape[1]
    z0 = z[0]
    du = 2.0 * cutoff / (cdf.size - 1)
    for c in range(zi.size):
        a = min(zi[c], zi[c] + lz[c]) - cutoff
        b = max(zi[c], zi[c] + lz[c]) + cutoff
        k0 = max(0, int(math.floor((a - z0) / h0)))
        k1 = min(n_z - 1, int(math.ceil((b - z0) / h0)))
        small = abs(lz[c]) < 1e-3 * width
        for k in range(k0, k1 + 1):
            if small:
                w = _table(z[k] - zi[c] - 0.5 * lz[c], -cutoff, du, pdf)
            else:
                w = (_table(z[k] - zi[c], -cutoff, du, cdf) - _table(z[k] - zi[c] - lz[c], -cutoff, du, cdf)) / lz[c]
            if w == 0.0:
                continue
            for v in range(n_v):
                out[k, v] += w * values[c, v]


@njit(cache=True)
def _largest_eigenpair_3(a, b, c, d, e, f, out_v):
    """Largest eigenvalue of the symmetric [[a, b, c], [b, d, e], [c, e, f]] (Smith's trigonometric
    formula) and its unit eigenvector into ``out_v`` (the largest cross product of two rows of
    A - lambda I; in a degenerate eigenspace some unit vector of it)."""
    p1 = b * b + c * c + e * e
    scale = p1 + a * a + d * d + f * f
    if p1 <= 1e-30 * scale or scale == 0.0:
        lam = a
        k = 0
        if d > lam:
            lam = d
            k = 1
        if f > lam:
            lam = f
            k = 2
        out_v[0] = 0.0
        out_v[1] = 0.0
        out_v[2] = 0.0
        out_v[k] = 1.0
        return lam
    q = (a + d + f) / 3.0
    p2 = (a - q) ** 2 + (d - q) ** 2 + (f - q) ** 2 + 2.0 * p1
    p = math.sqrt(p2 / 6.0)
    ba = (a - q) / p
    bd = (d - q) / p
    bf = (f - q) / p
    bb = b / p
    bc = c / p
    be = e / p
    r = 0.5 * (ba * (bd * bf - be * be) - bb * (bb * bf - be * bc) + bc * (bb * be - bd * bc))
    if r <= -1.0:
        phi = math.pi / 3.0
    elif r >= 1.0:
        phi = 0.0
    else:
        phi = math.acos(r) / 3.0
    lam = q + 2.0 * p * math.cos(phi)
    r0x, r0y, r0z = a - lam, b, c
    r1x, r1y, r1z = b, d - lam, e
    r2x, r2y, r2z = c, e, f - lam
    best = -1.0
    vx = 0.0
    vy = 0.0
    vz = 0.0
    for pair in range(3):
        if pair == 0:
            ux, uy, uz, wx, wy, wz = r0x, r0y, r0z, r1x, r1y, r1z
        elif pair == 1:
            ux, uy, uz, wx, wy, wz = r0x, r0y, r0z, r2x, r2y, r2z
        else:
            ux, uy, uz, wx, wy, wz = r1x, r1y, r1z, r2x, r2y, r2z
        cx = uy * wz - uz * wy
        cy = uz * wx - ux * wz
        cz = ux * wy - uy * wx
        n2 = cx * cx + cy * cy + cz * cz
        if n2 > best:
            best = n2
            vx, vy, vz = cx, cy, cz
    if best <= 1e-20 * scale * scale:
        # a double largest eigenvalue: A - lambda I has rank 1; any vector orthogonal to its largest row
        n0 = r0x * r0x + r0y * r0y + r0z * r0z
        n1 = r1x * r1x + r1y * r1y + r1z * r1z
        n2_ = r2x * r2x + r2y * r2y + r2z * r2z
        ux, uy, uz = r0x, r0y, r0z
        if n1 > n0 and n1 >= n2_:
            ux, uy, uz = r1x, r1y, r1z
        elif n2_ > n0 and n2_ > n1:
            ux, uy, uz = r2x, r2y, r2z
        if abs(ux) <= abs(uy) and abs(ux) <= abs(uz):  # cross with the least aligned axis
            vx, vy, vz = 0.0, uz, -uy
        elif abs(uy) <= abs(uz):
            vx, vy, vz = -uz, 0.0, ux
        else:
            vx, vy, vz = uy, -ux, 0.0
        best = vx * vx + vy * vy + vz * vz
        if best == 0.0:
            vx, vy, vz, best = 0.0, 0.0, 1.0, 1.0
    norm = math.sqrt(best)
    out_v[0] = vx / norm
    out_v[1] = vy / norm
    out_v[2] = vz / norm
    return lam


@njit(cache=True)
def most_compressive(sigma, s1, v):
    """For each (d, d) tensor of ``sigma`` (n, d, d), d = 2 or 3: the largest eigenvalue of its symmetric
    part into ``s1`` and the unit eigenvector into ``v`` (n, d); NaN where the tensor is not finite."""
    n = sigma.shape[0]
    d = sigma.shape[1]
    tmp = np.empty(3)
    for k in range(n):
        finite = True
        for a in range(d):
            for b in range(d):
                if not math.isfinite(sigma[k, a, b]):
                    finite = False
        if not finite:
            s1[k] = np.nan
            for a in range(d):
                v[k, a] = np.nan
            continue
        if d == 2:
            a_ = sigma[k, 0, 0]
            d_ = sigma[k, 1, 1]
            b_ = 0.5 * (sigma[k, 0, 1] + sigma[k, 1, 0])
            half = 0.5 * (a_ - d_)
            lam = 0.5 * (a_ + d_) + math.sqrt(half * half + b_ * b_)
            x1, y1 = b_, lam - a_
            x2, y2 = lam - d_, b_
            n1 = x1 * x1 + y1 * y1
            n2 = x2 * x2 + y2 * y2
            if n2 > n1:
                x1, y1, n1 = x2, y2, n2
            if n1 == 0.0:  # isotropic: every direction is principal
                x1, y1, n1 = 0.0, 1.0, 1.0
            norm = math.sqrt(n1)
            s1[k] = lam
            v[k, 0] = x1 / norm
            v[k, 1] = y1 / norm
        else:
            s1[k] = _largest_eigenpair_3(sigma[k, 0, 0], 0.5 * (sigma[k, 0, 1] + sigma[k, 1, 0]),
                                         0.5 * (sigma[k, 0, 2] + sigma[k, 2, 0]), sigma[k, 1, 1],
                                         0.5 * (sigma[k, 1, 2] + sigma[k, 2, 1]), sigma[k, 2, 2], tmp)
            v[k, 0] = tmp[0]
            v[k, 1] = tmp[1]
            v[k, 2] = tmp[2]


@njit(cache=True)
def accumulate_particle_moments(i, j, arm_i, arm_j, force, out):
    """``out[p, a, b] -= arm[a] f[b]`` summed over p's contacts: the particle stress times V_p.

    Contact c adds ``-arm_i[c] (x) force[c]`` to particle ``i[c]`` and, when
    ``j[c] >= 0`` (a pair), ``+arm_j[c] (x) force[c]`` to ``j[c]`` (the force on
    j is ``-force[c]``).  ``out`` (N_p, d, d) is zeroed here.
    """
    d = force.shape[1]
    for p in range(out.shape[0]):
        for a in range(d):
            for b in range(d):
                out[p, a, b] = 0.0
    for c in range(i.size):
        p = i[c]
        q = j[c]
        for a in range(d):
            for b in range(d):
                out[p, a, b] -= arm_i[c, a] * force[c, b]
                if q >= 0:
                    out[q, a, b] += arm_j[c, a] * force[c, b]
