"""Compiled loops for geometry (numba, arrays and scalars only): sampling, and triangle meshes
(closest points, Ericson 2004; the signed-distance grid with Bærentzen & Aanæs 2005
pseudo-normals, whose look-up the safety net samples: sph/safety_net_kernels.py). Every
parallel loop gathers: each iteration writes only its own outputs, so results are the same on
any number of threads."""

import math

import numpy as np
from numba import njit, prange

# -- triangle meshes ------------------------------------------------------------------------
# Shared by the signed-distance grid (geometry/sdf.py) and the mesh sampling (sampling.py).
# Triangles come as tri (nt, 3, 3) [m]: tri[t, corner, axis].

SQRT3 = math.sqrt(3.0)


@njit(cache=True, inline="always")
def _edge_dots(abx, aby, abz, acx, acy, acz, qx, qy, qz):
    """(ab . q, ac . q): a point's offset q from a corner along the triangle's edges ab, ac."""
    return abx * qx + aby * qy + abz * qz, acx * qx + acy * qy + acz * qz


@njit(cache=True, inline="always")
def _along(ox, oy, oz, ex, ey, ez, s, feature):
    """The point o + s e [m], s of the way along an edge e from its corner o, and its feature."""
    return ox + s * ex, oy + s * ey, oz + s * ez, feature


@njit(cache=True)
def closest_on_triangle(tri, t, px, py, pz):
    """Closest point q on triangle t to p and the feature it lies on (Ericson 2004, Real-Time
    Collision Detection, 5.1.5): 0 face, 1/2/3 vertex a/b/c, 4/5/6 edge ab/bc/ca.

    The region tests use the same dot products as the point's barycentric coordinates, so a
    point in a vertex's or an edge's Voronoi region is classified by that feature, which is
    what the pseudo-normal sign test needs. Triangles must not be degenerate.
    """
    ax, ay, az = tri[t, 0, 0], tri[t, 0, 1], tri[t, 0, 2]
    bx, by, bz = tri[t, 1, 0], tri[t, 1, 1], tri[t, 1, 2]
    cx, cy, cz = tri[t, 2, 0], tri[t, 2, 1], tri[t, 2, 2]
    abx, aby, abz = bx - ax, by - ay, bz - az
    acx, acy, acz = cx - ax, cy - ay, cz - az
    d1, d2 = _edge_dots(abx, aby, abz, acx, acy, acz, px - ax, py - ay, pz - az)
    d3, d4 = _edge_dots(abx, aby, abz, acx, acy, acz, px - bx, py - by, pz - bz)
    d5, d6 = _edge_dots(abx, aby, abz, acx, acy, acz, px - cx, py - cy, pz - cz)
    if d1 <= 0.0 and d2 <= 0.0:
        return ax, ay, az, 1
    if d3 >= 0.0 and d4 <= d3:
        return bx, by, bz, 2
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        return _along(ax, ay, az, abx, aby, abz, d1 / (d1 - d3), 4)
    if d6 >= 0.0 and d5 <= d6:
        return cx, cy, cz, 3
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        return _along(ax, ay, az, acx, acy, acz, d2 / (d2 - d6), 6)
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and d4 - d3 >= 0.0 and d5 - d6 >= 0.0:
        s = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        return _along(bx, by, bz, cx - bx, cy - by, cz - bz, s, 5)
    den = 1.0 / (va + vb + vc)
    v = vb * den
    w = vc * den
    return ax + abx * v + acx * w, ay + aby * v + acy * w, az + abz * v + acz * w, 0


@njit(cache=True)
def _triangle_block_range(tri, t, c0, bsize, bdims, reach):
    lo = np.empty(3, dtype=np.int64)
    hi = np.empty(3, dtype=np.int64)
    for a in range(3):
        tmin = min(tri[t, 0, a], tri[t, 1, a], tri[t, 2, a])
        tmax = max(tri[t, 0, a], tri[t, 1, a], tri[t, 2, a])
        lo[a] = max(0, math.ceil((tmin - reach - c0[a]) / bsize))
        hi[a] = min(bdims[a] - 1, math.floor((tmax + reach - c0[a]) / bsize))
    return lo, hi


@njit(cache=True, inline="always")
def _blocks_near(tri, t, c0, bsize, bdims, reach, blocks, start):
    """How many blocks (centres c0 + b bsize [m]) lie within reach [m] of triangle t; their
    flat ids go to blocks[start:], in a fixed order, unless blocks is empty (counting only).

    The exact point-triangle distance of each block centre, not the triangle's bounding box,
    decides: a large slanted triangle (a machine's housing) then only claims the blocks along
    its plane.
    """
    lo, hi = _triangle_block_range(tri, t, c0, bsize, bdims, reach)
    r2 = reach * reach
    n = 0
    for bi in range(lo[0], hi[0] + 1):
        for bj in range(lo[1], hi[1] + 1):
            for bk in range(lo[2], hi[2] + 1):
                px = c0[0] + bi * bsize
                py = c0[1] + bj * bsize
                pz = c0[2] + bk * bsize
                qx, qy, qz, _ = closest_on_triangle(tri, t, px, py, pz)
                if (qx - px) ** 2 + (qy - py) ** 2 + (qz - pz) ** 2 <= r2:
                    if blocks.shape[0] > 0:
                        blocks[start + n] = (bi * bdims[1] + bj) * bdims[2] + bk
                    n += 1
    return n


@njit(cache=True, parallel=True)
def triangle_block_counts(tri, c0, bsize, bdims, reach, counts):
    """counts_t = how many blocks (centres c0 + b bsize [m]) lie within reach [m] of triangle t
    (see _blocks_near)."""
    none = np.empty(0, dtype=np.int64)
    for t in prange(tri.shape[0]):
        counts[t] = _blocks_near(tri, t, c0, bsize, bdims, reach, none, 0)


@njit(cache=True, parallel=True)
def triangle_block_fill(tri, c0, bsize, bdims, reach, offsets, blocks):
    """The flat ids of the blocks counted by triangle_block_counts, triangle t's at
    blocks[offsets[t]:offsets[t + 1]]."""
    for t in prange(tri.shape[0]):
        _blocks_near(tri, t, c0, bsize, bdims, reach, blocks, offsets[t])


@njit(cache=True)
def group_by_block(offsets, blocks, nblocks):
    """Counting sort of the (triangle, block) pairs by block: CSR block_offsets (nblocks + 1)
    and triangle ids, each block's in ascending triangle order (deterministic)."""
    bcount = np.zeros(nblocks + 1, dtype=np.int64)
    for k in range(blocks.shape[0]):
        bcount[blocks[k] + 1] += 1
    for b in range(nblocks):
        bcount[b + 1] += bcount[b]
    fill = bcount[:-1].copy()
    items = np.empty(blocks.shape[0], dtype=np.int64)
    for t in range(offsets.shape[0] - 1):
        for k in range(offsets[t], offsets[t + 1]):
            b = blocks[k]
            items[fill[b]] = t
            fill[b] += 1
    return bcount, items


@njit(cache=True, parallel=True)
def sdf_nodes(
    tri, feature_normals, origin, cell, nx, ny, nz, bnodes, block_offsets, items, radius,
    signed, shell_half, band, values, state,
):  # fmt: skip
    """Distance of every grid node within radius [m] of the mesh, per block of bnodes^3 nodes.

    values (nx*ny*nz,) float32 and state (same, int8) are flat C-order grids; a node within
    radius gets state 1 and its value: for a closed mesh the signed distance, negative where
    (p - q) . N < 0 with N the angle-weighted pseudo-normal of the closest feature (Bærentzen
    & Aanæs 2005; feature_normals (nt, 7, 3) in closest_on_triangle's feature order), for an
    open one min(distance - shell_half, band). Other nodes are left untouched (state 0).

    Each block owns its nodes (no two blocks write the same node) and visits its triangle list
    sorted by distance from the block centre c: a triangle at distance dc from c is at least
    dc - |p - c| from node p, so the scan stops once that bound passes the best distance.
    Ties keep the first triangle in that order, so the result is the same on any threads.
    """
    nbx = (nx + bnodes - 1) // bnodes
    nby = (ny + bnodes - 1) // bnodes
    nbz = (nz + bnodes - 1) // bnodes
    half = 0.5 * (bnodes - 1) * cell
    for b in prange(nbx * nby * nbz):
        s = block_offsets[b]
        m = block_offsets[b + 1] - s
        if m == 0:
            continue
        bk = b % nbz
        bj = (b // nbz) % nby
        bi = b // (nbz * nby)
        cx = origin[0] + bi * bnodes * cell + half
        cy = origin[1] + bj * bnodes * cell + half
        cz = origin[2] + bk * bnodes * cell + half
        dc = np.empty(m)
        for k in range(m):
            qx, qy, qz, _ = closest_on_triangle(tri, items[s + k], cx, cy, cz)
            dc[k] = math.sqrt((qx - cx) ** 2 + (qy - cy) ** 2 + (qz - cz) ** 2)
        order = np.argsort(dc)
        for i in range(bi * bnodes, min(bi * bnodes + bnodes, nx)):
            px = origin[0] + i * cell
            for j in range(bj * bnodes, min(bj * bnodes + bnodes, ny)):
                py = origin[1] + j * cell
                for k in range(bk * bnodes, min(bk * bnodes + bnodes, nz)):
                    pz = origin[2] + k * cell
                    rp = math.sqrt((px - cx) ** 2 + (py - cy) ** 2 + (pz - cz) ** 2)
                    best2 = radius * radius
                    best = radius
                    bt = -1
                    breg = 0
                    bqx = bqy = bqz = 0.0
                    for o in range(m):
                        kk = order[o]
                        if dc[kk] - rp > best:
                            break
                        t = items[s + kk]
                        qx, qy, qz, reg = closest_on_triangle(tri, t, px, py, pz)
                        d2 = (qx - px) ** 2 + (qy - py) ** 2 + (qz - pz) ** 2
                        if d2 < best2 or (bt < 0 and d2 <= best2):
                            best2 = d2
                            best = math.sqrt(d2)
                            bt = t
                            breg = reg
                            bqx, bqy, bqz = qx, qy, qz
                    if bt < 0:
                        continue
                    node = (i * ny + j) * nz + k
                    state[node] = 1
                    if signed:
                        dot = (
                            (px - bqx) * feature_normals[bt, breg, 0]
                            + (py - bqy) * feature_normals[bt, breg, 1]
                            + (pz - bqz) * feature_normals[bt, breg, 2]
                        )
                        values[node] = -best if dot < 0.0 else best
                    else:
                        values[node] = min(best - shell_half, band)


@njit(cache=True)
def winding_number(tri, px, py, pz):
    """Generalised winding number of the mesh at p (Jacobson et al. 2013): the sum of the
    triangles' signed solid angles (Van Oosterom & Strackee 1983) over 4 pi; about 1 inside a
    closed surface, 0 outside, and robust to small holes."""
    total = 0.0
    for t in range(tri.shape[0]):
        ax, ay, az = tri[t, 0, 0] - px, tri[t, 0, 1] - py, tri[t, 0, 2] - pz
        bx, by, bz = tri[t, 1, 0] - px, tri[t, 1, 1] - py, tri[t, 1, 2] - pz
        cx, cy, cz = tri[t, 2, 0] - px, tri[t, 2, 1] - py, tri[t, 2, 2] - pz
        la = math.sqrt(ax * ax + ay * ay + az * az)
        lb = math.sqrt(bx * bx + by * by + bz * bz)
        lc = math.sqrt(cx * cx + cy * cy + cz * cz)
        det = ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx)
        den = (
            la * lb * lc
            + (ax * bx + ay * by + az * bz) * lc
            + (bx * cx + by * cy + bz * cz) * la
            + (cx * ax + cy * ay + cz * az) * lb
        )
        total += 2.0 * math.atan2(det, den)
    return total / (4.0 * math.pi)


@njit(cache=True)
def sdf_far_signs(tri, values, state, nx, ny, nz, origin, cell, band, queue):
    """Sign of the nodes beyond the band (state 0): each 6-connected component of them takes
    the majority sign of the band nodes it touches, or, touching none (a grid that holds no
    surface), the sign the winding number gives one of its nodes. Sets them to +-band.

    queue: int32 scratch with room for every far node. Serial, so deterministic.
    """
    n = nx * ny * nz
    for start in range(n):
        if state[start] != 0:
            continue
        state[start] = 2
        queue[0] = start
        head = 0
        tail = 1
        pos = 0
        neg = 0
        while head < tail:
            node = queue[head]
            head += 1
            k = node % nz
            j = (node // nz) % ny
            i = node // (nz * ny)
            for a in range(6):
                ii, jj, kk = i, j, k
                if a == 0:
                    ii -= 1
                elif a == 1:
                    ii += 1
                elif a == 2:
                    jj -= 1
                elif a == 3:
                    jj += 1
                elif a == 4:
                    kk -= 1
                else:
                    kk += 1
                if ii < 0 or jj < 0 or kk < 0 or ii >= nx or jj >= ny or kk >= nz:
                    continue
                nb = (ii * ny + jj) * nz + kk
                st = state[nb]
                if st == 0:
                    state[nb] = 2
                    queue[tail] = nb
                    tail += 1
                elif st == 1:
                    if values[nb] > 0.0:
                        pos += 1
                    elif values[nb] < 0.0:
                        neg += 1
        if pos > neg:
            sign = 1.0
        elif neg > pos:
            sign = -1.0
        else:
            k = start % nz
            j = (start // nz) % ny
            i = start // (nz * ny)
            w = winding_number(
                tri, origin[0] + i * cell, origin[1] + j * cell, origin[2] + k * cell
            )
            sign = -1.0 if w > 0.5 else 1.0
        for q in range(tail):
            values[queue[q]] = sign * band


@njit(cache=True)
def sdf_lookup(values, origin, cell, band, px, py, pz):
    """Trilinear distance [m] at p and the gradient of the trilinear interpolant (not
    normalised). Outside the grid: +band and a zero gradient (far outside every solid)."""
    nx, ny, nz = values.shape
    fx = (px - origin[0]) / cell
    fy = (py - origin[1]) / cell
    fz = (pz - origin[2]) / cell
    # Written so that NaN coordinates also count as outside.
    if not (fx >= 0.0 and fy >= 0.0 and fz >= 0.0):
        return band, 0.0, 0.0, 0.0
    if not (fx <= nx - 1 and fy <= ny - 1 and fz <= nz - 1):
        return band, 0.0, 0.0, 0.0
    i = min(int(fx), nx - 2)
    j = min(int(fy), ny - 2)
    k = min(int(fz), nz - 2)
    tx = fx - i
    ty = fy - j
    tz = fz - k
    c000 = float(values[i, j, k])
    c001 = float(values[i, j, k + 1])
    c010 = float(values[i, j + 1, k])
    c011 = float(values[i, j + 1, k + 1])
    c100 = float(values[i + 1, j, k])
    c101 = float(values[i + 1, j, k + 1])
    c110 = float(values[i + 1, j + 1, k])
    c111 = float(values[i + 1, j + 1, k + 1])
    c00 = c000 + tx * (c100 - c000)
    c01 = c001 + tx * (c101 - c001)
    c10 = c010 + tx * (c110 - c010)
    c11 = c011 + tx * (c111 - c011)
    c0 = c00 + ty * (c10 - c00)
    c1 = c01 + ty * (c11 - c01)
    d = c0 + tz * (c1 - c0)
    gx0 = (c100 - c000) + ty * ((c110 - c010) - (c100 - c000))
    gx1 = (c101 - c001) + ty * ((c111 - c011) - (c101 - c001))
    gx = (gx0 + tz * (gx1 - gx0)) / cell
    gy = ((c10 - c00) + tz * ((c11 - c01) - (c10 - c00))) / cell
    gz = (c1 - c0) / cell
    return d, gx, gy, gz


@njit(cache=True, parallel=True)
def sdf_sample(values, origin, cell, band, points, distance, gradient):
    """Trilinear distance (n,) and unit gradient (n, 3) at points (zero where it vanishes)."""
    for p in prange(points.shape[0]):
        d, gx, gy, gz = sdf_lookup(
            values, origin, cell, band, points[p, 0], points[p, 1], points[p, 2]
        )
        distance[p] = d
        g = math.sqrt(gx * gx + gy * gy + gz * gz)
        inv = 1.0 / g if g > 1e-12 else 0.0
        gradient[p, 0] = gx * inv
        gradient[p, 1] = gy * inv
        gradient[p, 2] = gz * inv


@njit(cache=True, parallel=True)
def sdf_distance(values, origin, cell, band, points, distance):
    """Trilinear distance (n,) at points."""
    for p in prange(points.shape[0]):
        d, _, _, _ = sdf_lookup(
            values, origin, cell, band, points[p, 0], points[p, 1], points[p, 2]
        )
        distance[p] = d


@njit(cache=True, parallel=True)
def mesh_closest(points, tri, c0, bsize, bdims, block_offsets, items, radius, distance, closest):
    """Unsigned distance (n,) [m] and closest point (n, 3) on the mesh for each point, among
    the triangles within radius (buckets built with reach radius + half a block diagonal);
    distance inf where none is."""
    for p in prange(points.shape[0]):
        px, py, pz = points[p, 0], points[p, 1], points[p, 2]
        distance[p] = np.inf
        b = _block_of(px, py, pz, c0, bsize, bdims)
        if b < 0:
            continue
        best2 = radius * radius
        for k in range(block_offsets[b], block_offsets[b + 1]):
            qx, qy, qz, _ = closest_on_triangle(tri, items[k], px, py, pz)
            d2 = (qx - px) ** 2 + (qy - py) ** 2 + (qz - pz) ** 2
            if d2 <= best2:
                best2 = d2
                distance[p] = math.sqrt(d2)
                closest[p, 0], closest[p, 1], closest[p, 2] = qx, qy, qz


@njit(cache=True)
def _block_of(px, py, pz, c0, bsize, bdims):
    bi = math.floor((px - c0[0]) / bsize + 0.5)
    bj = math.floor((py - c0[1]) / bsize + 0.5)
    bk = math.floor((pz - c0[2]) / bsize + 0.5)
    if bi < 0 or bj < 0 or bk < 0 or bi >= bdims[0] or bj >= bdims[1] or bk >= bdims[2]:
        return -1
    return (bi * bdims[1] + bj) * bdims[2] + bk


@njit(cache=True, parallel=True)
def ray_first_hit(
    origins, directions, length, eps, tri, c0, bsize, bdims, block_offsets, items, hit
):
    """Distance [m] along each unit direction to the first triangle crossed in (eps, length]
    (Möller & Trumbore 1997), inf if none; buckets built with reach length + half a block
    diagonal, looked up at the ray's origin."""
    for p in prange(origins.shape[0]):
        ox, oy, oz = origins[p, 0], origins[p, 1], origins[p, 2]
        dx, dy, dz = directions[p, 0], directions[p, 1], directions[p, 2]
        hit[p] = np.inf
        b = _block_of(ox, oy, oz, c0, bsize, bdims)
        if b < 0:
            continue
        for k in range(block_offsets[b], block_offsets[b + 1]):
            t = items[k]
            e1x = tri[t, 1, 0] - tri[t, 0, 0]
            e1y = tri[t, 1, 1] - tri[t, 0, 1]
            e1z = tri[t, 1, 2] - tri[t, 0, 2]
            e2x = tri[t, 2, 0] - tri[t, 0, 0]
            e2y = tri[t, 2, 1] - tri[t, 0, 1]
            e2z = tri[t, 2, 2] - tri[t, 0, 2]
            hx = dy * e2z - dz * e2y
            hy = dz * e2x - dx * e2z
            hz = dx * e2y - dy * e2x
            det = e1x * hx + e1y * hy + e1z * hz
            if abs(det) < 1e-300:
                continue
            inv = 1.0 / det
            sx, sy, sz = ox - tri[t, 0, 0], oy - tri[t, 0, 1], oz - tri[t, 0, 2]
            u = (sx * hx + sy * hy + sz * hz) * inv
            if u < 0.0 or u > 1.0:
                continue
            qx = sy * e1z - sz * e1y
            qy = sz * e1x - sx * e1z
            qz = sx * e1y - sy * e1x
            w = (dx * qx + dy * qy + dz * qz) * inv
            if w < 0.0 or u + w > 1.0:
                continue
            s = (e2x * qx + e2y * qy + e2z * qz) * inv
            if eps < s <= length and s < hit[p]:
                hit[p] = s


CELL_BITS = 21
"""Bits per axis of a dart-throwing cell key (2 million cells of min_distance per axis)."""


@njit(cache=True)
def _cell_slot(keys, cx, cy, cz):
    """Open-addressing slot of cell (cx, cy, cz) in keys (a power of two long, -1 = empty):
    where it is, or the empty slot it would take. Spatial hash of Teschner et al. (2003)."""
    key = (cx << (2 * CELL_BITS)) | (cy << CELL_BITS) | cz
    mask = keys.shape[0] - 1
    h = ((cx * 73856093) ^ (cy * 19349663) ^ (cz * 83492791)) & mask
    while keys[h] != -1 and keys[h] != key:
        h = (h + 1) & mask
    return h, key


@njit(cache=True)
def rehash_cells(keys, slots, new_keys, new_slots):
    """Move every occupied cell of (keys, slots) into the larger, empty (new_keys, new_slots)."""
    low = (1 << CELL_BITS) - 1
    for h in range(keys.shape[0]):
        key = keys[h]
        if key == -1:
            continue
        g, _ = _cell_slot(new_keys, key >> (2 * CELL_BITS), (key >> CELL_BITS) & low, key & low)
        new_keys[g] = key
        for s in range(slots.shape[1]):
            new_slots[g, s] = slots[h, s]


_NEAR = np.array(
    [(0, 0, 0)] + [(a, b, c) for a in (-1, 0, 1) for b in (-1, 0, 1) for c in (-1, 0, 1)
                   if (a, b, c) != (0, 0, 0)], dtype=np.int64,
)  # fmt: skip


@njit(cache=True)
def accept_darts_hashed(points, min_distance, lo, keys, slots, samples, counts, accepted):
    """Dart throwing on a hashed grid (cells of side min_distance, corner lo
    at least one cell below every point), so a surface in a big box costs memory for the
    cells it occupies only, and resumable: call it on successive chunks of candidates.

    State kept between calls: keys (cap,) int64 / slots (cap, 8) int32 the cells and the
    accepted points in each, samples (m, 3) the accepted points, counts = [occupied cells,
    accepted points]; the caller keeps cap >= 2 (cells + len(points)) (rehash_cells) and room
    in samples. accepted (len(points),) bool tells which of this chunk were accepted, tried in
    order. Serial, so the result depends only on the candidates' order.
    """
    d2min = min_distance * min_distance
    near = _NEAR
    for i in range(points.shape[0]):
        accepted[i] = False
        cx = math.floor((points[i, 0] - lo[0]) / min_distance)
        cy = math.floor((points[i, 1] - lo[1]) / min_distance)
        cz = math.floor((points[i, 2] - lo[2]) / min_distance)
        ok = True
        # Own cell first: the likeliest to hold the point that rejects this one.
        for a in range(27):
            h, _ = _cell_slot(keys, cx + near[a, 0], cy + near[a, 1], cz + near[a, 2])
            if keys[h] == -1:
                continue
            for s in range(slots.shape[1]):
                j = slots[h, s]
                if j < 0:
                    break
                dx = samples[j, 0] - points[i, 0]
                dy = samples[j, 1] - points[i, 1]
                dz = samples[j, 2] - points[i, 2]
                if dx * dx + dy * dy + dz * dz < d2min:
                    ok = False
                    break
            if not ok:
                break
        if not ok:
            continue
        h, key = _cell_slot(keys, cx, cy, cz)
        if keys[h] == -1:
            keys[h] = key
            counts[0] += 1
        # Points pairwise >= min_distance apart: at most 8 in a cube of that side (corners).
        for s in range(slots.shape[1]):
            if slots[h, s] < 0:
                slots[h, s] = counts[1]
                break
        samples[counts[1], 0] = points[i, 0]
        samples[counts[1], 1] = points[i, 1]
        samples[counts[1], 2] = points[i, 2]
        counts[1] += 1
        accepted[i] = True
