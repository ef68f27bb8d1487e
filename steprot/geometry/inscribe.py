"""A convex polygon with few vertices inside a measured region, for the stepping region.

The measured region is a simple polygon (e.g. a reach measured along rays) lying on one side
of a line ``y = separation``. :func:`inscribed_polygon` returns a convex polygon inside it,
at least ``margin`` from every edge not on that line (the line stands for an exact
constraint imposed elsewhere), with that line as one edge, at most ``max_vertices``
vertices, and every other edge ``n_eᵀ q ≤ b_e`` with ``b_e ≥ 0`` (the origin on its inner
side, see :mod:`steprot.geometry.region`). It is maximal, not maximum:

1. Rasterise the measured polygon minus the margin.
2. Grow a polygon with many fixed edge normals from a seed, all edges in turn by one cell
   (a balloon: no edge takes the room of its neighbours), each until it would take a cell
   outside.
3. Drop vertices, the one whose removal loses the least area first (dropping a vertex of a
   convex polygon leaves a polygon inside it), keeping the line's two and ``b ≥ 0``.
4. Grow the remaining edges again, and drop again if an edge became redundant.
5. Move single vertices outwards, or add one on an edge, while the polygon stays convex,
   inside, with the line's vertices on it and ``b ≥ 0`` (a hill climb on the area, from
   the polygons of 3 and 4, the larger kept): fixed normals cannot turn an edge that a
   dent stopped, so the balloon leaves corners beside dents unused.

Pure numpy/scipy.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from scipy.spatial import ConvexHull, HalfspaceIntersection

_ON_LINE = 1e-9  # [m]
_MIN_TURN = math.sin(math.radians(1.0))  # a vertex turning less is dropped: files round it


def _inside_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Crossing-number test of points (N, 2) in a simple polygon (M, 2), (N,) bool."""
    x, y = points[:, 0:1], points[:, 1:2]
    a, b = polygon, np.roll(polygon, -1, axis=0)
    straddle = (a[:, 1] > y) != (b[:, 1] > y)  # (N, M)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return np.count_nonzero(straddle & (x < x_cross), axis=1) % 2 == 1


def _segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance of points (N, 2) to the nearest of the segments ``a_k b_k`` (K, 2), (N,)."""
    d = b - a  # (K, 2)
    t = np.einsum("nkj,kj->nk", points[:, None, :] - a[None], d) / np.einsum("kj,kj->k", d, d)
    near = a[None] + np.clip(t, 0.0, 1.0)[..., None] * d[None]  # (N, K, 2)
    return np.min(np.linalg.norm(points[:, None, :] - near, axis=-1), axis=1)


class _Raster:
    """Cells of the measured polygon, and which of them are ``margin`` inside it."""

    def __init__(self, boundary: np.ndarray, margin: float, separation: float, resolution: float):
        # Padded with outside cells, so that no edge can grow past the raster.
        pad = margin + 3.0 * resolution
        lo, hi = boundary.min(axis=0) - pad, boundary.max(axis=0) + pad
        # Cell centres half a cell off the line: a point on it would be on the boundary.
        xs = np.arange(lo[0], hi[0] + resolution, resolution)
        ys = np.arange(separation + 0.5 * resolution, hi[1] + resolution, resolution)
        gx, gy = np.meshgrid(xs, ys)
        self.cells = np.stack([gx.ravel(), gy.ravel()], axis=1)  # (N, 2)
        inside = _inside_polygon(self.cells, boundary)
        # The margin is kept from the measured edges only, not from the line.
        nxt = np.roll(np.arange(len(boundary)), -1)
        on_line = np.abs(boundary[:, 1] - separation) < _ON_LINE
        measured = ~(on_line & on_line[nxt])
        a, b = boundary[measured], boundary[nxt[measured]]
        far = np.ones(len(self.cells), dtype=bool)
        for chunk in np.array_split(np.arange(len(self.cells)), max(1, len(self.cells) // 20000)):
            far[chunk] = _segment_distance(self.cells[chunk], a, b) >= margin
        self.allowed = inside & far
        self.separation = separation


def _grow(raster: _Raster, normals: np.ndarray, offsets: np.ndarray, step: float) -> np.ndarray:
    """Offsets (E,) after pushing the edges out by ``step`` in turn while cells allow.

    An edge stops when it would take a disallowed cell, or once it is past every cell
    (redundant there: the other edges bound the polygon).
    """
    b = offsets.copy()
    proj = raster.cells @ normals.T  # (N, E)
    beyond = proj.max(axis=0)
    violated = np.count_nonzero(proj > b, axis=1)  # cells are all on the line's inner side
    active = np.ones(len(b), dtype=bool)
    while active.any():
        for e in np.flatnonzero(active):
            if b[e] > beyond[e]:
                active[e] = False
                continue
            freed = (proj[:, e] > b[e]) & (proj[:, e] <= b[e] + step)  # cells e lets in
            if np.all(raster.allowed[freed & (violated == 1)]):
                b[e] += step
                violated[freed] -= 1
            else:
                active[e] = False
    return b


def _vertices(
    normals: np.ndarray, offsets: np.ndarray, separation: float, inside: np.ndarray
) -> np.ndarray:
    """CCW vertices of ``{n_eᵀ q ≤ b_e} ∩ {y ≥ separation}``, (M, 2)."""
    halfspaces = np.vstack([np.hstack([normals, -offsets[:, None]]), [[0.0, -1.0, separation]]])
    pts = HalfspaceIntersection(halfspaces, inside).intersections
    pts = pts[ConvexHull(pts).vertices]  # counter-clockwise in 2-D
    keep = [p for k, p in enumerate(pts) if all(np.linalg.norm(p - r) > 1e-6 for r in pts[:k])]
    return np.array(keep)


def _edges(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit outward normals (M, 2) and offsets (M,) of a CCW polygon's edges."""
    d = np.roll(vertices, -1, axis=0) - vertices
    n = np.stack([d[:, 1], -d[:, 0]], axis=1)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return n, np.einsum("ij,ij->i", n, vertices)


def _reduce(vertices: np.ndarray, separation: float, max_vertices: int) -> np.ndarray:
    """Drop vertices, least area lost first, keeping the line's and ``b ≥ 0`` edges."""
    v = vertices.copy()
    on_line = np.abs(v[:, 1] - separation) < _ON_LINE
    while len(v) > max_vertices:
        best, best_loss = -1, math.inf
        for k in range(len(v)):
            if on_line[k]:
                continue
            a, c = v[k - 1], v[(k + 1) % len(v)]
            if np.array([c[1] - a[1], a[0] - c[0]]) @ a < 0.0:  # the new edge would get b < 0
                continue
            u, w = v[k] - a, c - a
            loss = 0.5 * abs(u[0] * w[1] - u[1] * w[0])
            if loss < best_loss:
                best, best_loss = k, loss
        if best < 0:
            raise ValueError(f"no polygon with fewer than {len(v)} vertices keeps b >= 0")
        v, on_line = np.delete(v, best, axis=0), np.delete(on_line, best)
    return v


def _area(v: np.ndarray) -> float:
    return 0.5 * float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))


def _valid(v: np.ndarray, outside: np.ndarray, separation: float) -> bool:
    """Convex with every turn >= 1°, CCW, outer edges with ``b ≥ 0``, no outside cell in it."""
    d = np.roll(v, -1, axis=0) - v
    dn = np.roll(d, -1, axis=0)
    turn = (d[:, 0] * dn[:, 1] - d[:, 1] * dn[:, 0]) / (
        np.linalg.norm(d, axis=1) * np.linalg.norm(dn, axis=1)
    )
    if np.any(turn < _MIN_TURN):
        return False
    n, b = _edges(v)
    if np.any((b < 0.0) & (np.abs(n[:, 1] + 1.0) > _ON_LINE)):
        return False
    return not np.any(np.all(outside @ n.T <= b, axis=1))


def _refine(v: np.ndarray, raster: _Raster, separation: float, max_vertices: int) -> np.ndarray:
    """Hill climb on the area: move one vertex by a step, or add one on an edge (pushed out).

    Each round takes the valid trial that adds the most area.
    """
    outside = raster.cells[~raster.allowed]
    moves = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    for step in (0.02, 0.01, 0.005, 0.002):
        improved = True
        while improved:
            improved = False
            on_line = np.abs(v[:, 1] - separation) < _ON_LINE
            trials = []
            for k in range(len(v)):
                for move in moves[:2] if on_line[k] else moves:  # line vertices stay on it
                    trial = v.copy()
                    trial[k] += step * move
                    trials.append(trial)
            if len(v) < max_vertices:
                n, _ = _edges(v)
                for k in np.flatnonzero(np.abs(n[:, 1] + 1.0) > _ON_LINE):
                    mid = 0.5 * (v[k] + v[(k + 1) % len(v)]) + step * n[k]
                    trials.append(np.insert(v, k + 1, mid, axis=0))
            # The best move of all: the first one found makes the result depend on the order.
            trials.sort(key=_area, reverse=True)
            for trial in trials:
                if _area(trial) <= _area(v) + 1e-9:
                    break
                if _valid(trial, outside, separation):
                    v, improved = trial, True
                    break
    return v


def inscribed_polygon(
    boundary: npt.ArrayLike,
    *,
    separation: float,
    margin: float,
    seed: npt.ArrayLike,
    max_vertices: int = 8,
    normals: int = 36,
    resolution: float = 0.002,
) -> np.ndarray:
    """A convex polygon inside a measured one, with few vertices (module docstring).

    Args:
        boundary: The measured polygon, simple, (D, 2) [m], in ``y ≥ separation``; edges
            on the line ``y = separation`` get no margin.
        separation: The line that is one edge of the result [m], ``> 0``.
        margin: Distance kept from the measured edges [m].
        seed: A point at least ``margin`` + 1 cm inside, where the growth starts [m], (2,).
        max_vertices: Most vertices of the result (the line's two included).
        normals: Number of edge directions grown before the reduction.
        resolution: Raster cell size [m]; the result may stick out by up to one cell.

    Returns:
        Vertices (M, 2), counter-clockwise, ``M <= max_vertices``, two on the line.

    Raises:
        ValueError: The seed is not inside the eroded polygon, or the vertex count cannot be
            met with ``b ≥ 0``.
    """
    pts = np.asarray(boundary, dtype=float)
    o = np.asarray(seed, dtype=float)
    raster = _Raster(pts, margin, separation, resolution)
    angles = 2.0 * math.pi * np.arange(normals) / normals
    n = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    # Normals towards the origin's side would give b < 0 near the line, which is there anyway.
    n = n[n[:, 1] > -0.5]
    b0 = n @ o + min(0.01, 0.5 * (o[1] - separation))
    if not np.all(raster.allowed[np.all(raster.cells @ n.T <= b0, axis=1)]):
        raise ValueError(f"the seed {o.tolist()} is not {margin} m inside the measured polygon")
    b = _grow(raster, n, b0, resolution)
    reduced = _reduce(_vertices(n, b, separation, o), separation, max_vertices)
    n2, b2 = _edges(reduced)
    outer = np.abs(n2[:, 1] + 1.0) > _ON_LINE  # all but the line
    b2 = _grow(raster, n2[outer], b2[outer], 0.5 * resolution)
    regrown = _reduce(_vertices(n2[outer], b2, separation, o), separation, max_vertices)
    # The hill climb ends in a local optimum: start it from both, keep the larger.
    refined = [_refine(v, raster, separation, max_vertices) for v in (reduced, regrown)]
    return max(refined, key=_area)
