"""The Verlet neighbour list of the DEM kernels.

Neighbour list: a Verlet list of pairs i < j closer than
``r_i + r_j + skin``, in CSR form (``nbr_start``, ``nbr_j``) sorted by j in
each row, rebuilt (from a cell grid) when a particle has moved more than
``skin / 2`` since the last build; the tangential history is carried over to
the new list by a sorted merge.  No array is allocated inside the time loop.
:func:`renumber_pairs` carries the list and its histories over to a new
numbering of the particles (the 2D simulation's sort by cell).
"""

from numba import njit

from granstat_dem._kernels.layout import P_SKIN

__all__ = ["build_neighbours", "merge_history", "rebuild", "renumber_pairs"]


@njit(cache=True)
def build_neighbours(pos, radius, skin, nbr_start, nbr_j, cell_head, cell_next):
    """Build the CSR Verlet list of pairs i < j with |x_j - x_i| < r_i + r_j + skin.

    Fills ``nbr_start`` (N + 1) and ``nbr_j`` (capacity); rows sorted by j.
    Returns the number of pairs, or -(needed pairs) when ``nbr_j`` is too small
    (``nbr_start`` is then invalid).
    """
    n = pos.shape[0]
    if n == 0:
        nbr_start[0] = 0
        return 0
    rmax = 0.0
    xmin = pos[0, 0]
    xmax = pos[0, 0]
    zmin = pos[0, 1]
    zmax = pos[0, 1]
    for i in range(n):
        if radius[i] > rmax:
            rmax = radius[i]
        x = pos[i, 0]
        z = pos[i, 1]
        if x < xmin:
            xmin = x
        if x > xmax:
            xmax = x
        if z < zmin:
            zmin = z
        if z > zmax:
            zmax = z
    cut = 2.0 * rmax + skin
    ncap = cell_head.shape[0]
    ex = xmax - xmin
    ez = zmax - zmin
    cs = cut
    # enlarge cells until the grid fits in the preallocated head array
    while (int(ex / cs) + 1) * (int(ez / cs) + 1) > ncap:
        cs *= 1.5
    ncx = int(ex / cs) + 1
    ncz = int(ez / cs) + 1
    for c in range(ncx * ncz):
        cell_head[c] = -1
    for i in range(n - 1, -1, -1):
        cx = int((pos[i, 0] - xmin) / cs)
        cz = int((pos[i, 1] - zmin) / cs)
        if cx >= ncx:
            cx = ncx - 1
        if cz >= ncz:
            cz = ncz - 1
        c = cz * ncx + cx
        cell_next[i] = cell_head[c]
        cell_head[c] = i
    cap = nbr_j.shape[0]
    count = 0
    for i in range(n):
        nbr_start[i] = count
        row0 = count
        xi = pos[i, 0]
        zi = pos[i, 1]
        ri = radius[i]
        cx = int((xi - xmin) / cs)
        cz = int((zi - zmin) / cs)
        if cx >= ncx:
            cx = ncx - 1
        if cz >= ncz:
            cz = ncz - 1
        for dz in range(-1, 2):
            czz = cz + dz
            if czz < 0 or czz >= ncz:
                continue
            for dx in range(-1, 2):
                cxx = cx + dx
                if cxx < 0 or cxx >= ncx:
                    continue
                j = cell_head[czz * ncx + cxx]
                while j >= 0:
                    if j > i:
                        ddx = pos[j, 0] - xi
                        ddz = pos[j, 1] - zi
                        lim = ri + radius[j] + skin
                        if ddx * ddx + ddz * ddz < lim * lim:
                            if count < cap:
                                # insertion into the sorted row
                                k = count
                                while k > row0 and nbr_j[k - 1] > j:
                                    nbr_j[k] = nbr_j[k - 1]
                                    k -= 1
                                nbr_j[k] = j
                            count += 1
                    j = cell_next[j]
    nbr_start[n] = count
    if count > cap:
        return -count
    return count


@njit(cache=True)
def merge_history(old_start, old_j, old_t, new_start, new_j, new_t):
    """Carry per-pair values (histories) of pairs present in both lists (rows sorted by j)."""
    n = new_start.shape[0] - 1
    for i in range(n):
        a = old_start[i]
        a_end = old_start[i + 1]
        for k in range(new_start[i], new_start[i + 1]):
            j = new_j[k]
            while a < a_end and old_j[a] < j:
                a += 1
            if a < a_end and old_j[a] == j:
                new_t[k] = old_t[a]
            else:
                new_t[k] = 0.0


@njit(cache=True)
def rebuild(pos, radius, params, nbr_start, nbr_j, tangential_pair, normal_pair,
            tmp_start, tmp_j, tmp_t, cell_head, cell_next, pos_ref):
    """Rebuild the neighbour list in place, keeping the tangential history.

    Returns the number of pairs, or -(needed pairs) if the capacity is too small
    (the current list is then left untouched).
    """
    npairs = build_neighbours(pos, radius, params[P_SKIN], tmp_start, tmp_j, cell_head, cell_next)
    if npairs < 0:
        return npairs
    if tangential_pair is not None:
        merge_history(nbr_start, nbr_j, tangential_pair, tmp_start, tmp_j, tmp_t)
        for k in range(npairs):
            tangential_pair[k] = tmp_t[k]
    merge_history(nbr_start, nbr_j, normal_pair, tmp_start, tmp_j, tmp_t)
    for k in range(npairs):
        normal_pair[k] = tmp_t[k]
    n = pos.shape[0]
    for i in range(n + 1):
        nbr_start[i] = tmp_start[i]
    for k in range(npairs):
        nbr_j[k] = tmp_j[k]
    for i in range(n):
        pos_ref[i, 0] = pos[i, 0]
        pos_ref[i, 1] = pos[i, 1]
    return npairs


@njit(cache=True)
def renumber_pairs(new_index, nbr_start, nbr_j, tangential_pair, normal_pair, tmp_start, tmp_j, tmp_t, tmp_n):
    """Renumber the list in place: particle ``i`` becomes ``new_index[i]``, its pairs' histories going along.

    Each pair ``(i, j)`` becomes ``(min, max)`` of the new numbers, the rows
    sorted by j again (a counting sort of the rows, an insertion sort within
    each), so that the list is the one the new numbering would have built.
    A pair's tangential spring and normal force keep their sign: swapping i
    and j flips both ``n`` and ``t``, and the law's ``v_t``, ``F_n`` and
    ``F_t`` are symmetric under that.  ``tmp_*`` are scratch arrays of the
    list's size (``tmp_n`` for the normal forces); ``tangential_pair`` is None
    without friction.  Returns the number of pairs.
    """
    n = nbr_start.shape[0] - 1
    npairs = nbr_start[n]
    for i in range(n + 1):
        tmp_start[i] = 0
    for i in range(n):
        a = new_index[i]
        for k in range(nbr_start[i], nbr_start[i + 1]):
            b = new_index[nbr_j[k]]
            tmp_start[min(a, b) + 1] += 1
    for i in range(n):
        tmp_start[i + 1] += tmp_start[i]
    fill = tmp_start[:n].copy()
    for i in range(n):
        a = new_index[i]
        for k in range(nbr_start[i], nbr_start[i + 1]):
            b = new_index[nbr_j[k]]
            lo = min(a, b)
            hi = max(a, b)
            q = fill[lo]
            fill[lo] += 1
            while q > tmp_start[lo] and tmp_j[q - 1] > hi:
                tmp_j[q] = tmp_j[q - 1]
                tmp_n[q] = tmp_n[q - 1]
                if tangential_pair is not None:
                    tmp_t[q] = tmp_t[q - 1]
                q -= 1
            tmp_j[q] = hi
            tmp_n[q] = normal_pair[k]
            if tangential_pair is not None:
                tmp_t[q] = tangential_pair[k]
    for i in range(n + 1):
        nbr_start[i] = tmp_start[i]
    for k in range(npairs):
        nbr_j[k] = tmp_j[k]
        normal_pair[k] = tmp_n[k]
    if tangential_pair is not None:
        for k in range(npairs):
            tangential_pair[k] = tmp_t[k]
    return npairs
