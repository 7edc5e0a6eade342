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
    nodes (linear weights; grid node n of axis a sits at ``lo[a] + n h``).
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
                u = (start[c, a] + s * branch[c, a] - lo[a]) / h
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
def line_profile(z, h0, width, cutoff, kernel, zi, lz, values, out):
    """1D coarse-graining of line sources along one axis, exactly.

    ``out[k, v] += values[c, v] * int_0^1 phi(z[k] - zi[c] - s lz[c]) ds`` for
    every grid point z[k] (uniform, spacing ``h0``) within ``cutoff`` of the
    segment; the integral is ``(Phi(z - zi) - Phi(z - zi - lz)) / lz`` (Phi the
    kernel's CDF), or ``phi`` at the segment's middle where ``|lz|`` is below
    1e-3 of the width (error below 1e-7 relative).  Point sources: ``lz = 0``.
    """
    n_z = z.size
    n_v = values.shape[1]
    z0 = z[0]
    for c in range(zi.size):
        a = min(zi[c], zi[c] + lz[c]) - cutoff
        b = max(zi[c], zi[c] + lz[c]) + cutoff
        k0 = max(0, int(math.floor((a - z0) / h0)))
        k1 = min(n_z - 1, int(math.ceil((b - z0) / h0)))
        small = abs(lz[c]) < 1e-3 * width
        for k in range(k0, k1 + 1):
            if small:
                w = _pdf(z[k] - zi[c] - 0.5 * lz[c], width, kernel)
            else:
                w = (_cdf(z[k] - zi[c], width, kernel) - _cdf(z[k] - zi[c] - lz[c], width, kernel)) / lz[c]
            if w == 0.0:
                continue
            for v in range(n_v):
                out[k, v] += w * values[c, v]
