"""Mesh checks reused by the tests: closedness, manifoldness, Euler characteristic, area, volume.

Area = sum of |(b - a) x (c - a)| / 2; enclosed volume by the divergence theorem,
V = sum over triangles of a . (b x c) / 6 (positive for outward, counter-clockwise triangles).
For polylines: length and the vertex degrees (a closed curve has degree 2 everywhere).
Hand-written (numpy) rather than VTK so that the tests check our own HistoPyramid output
(Dyken et al. 2008) with code that does not share VTK's assumptions.
"""
import numpy as np


def edge_use_counts(faces):
    """Dict-free edge histogram: (unique undirected edges (m, 2), use count per edge)."""
    f = np.asarray(faces, dtype=np.int64)
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    e.sort(axis=1)
    uniq, counts = np.unique(e, axis=0, return_counts=True)
    return uniq, counts


def check_mesh(verts, faces):
    """Summary dict: n_verts, n_faces, n_edges, closed, manifold, oriented, euler, area, volume.

    ``closed``: every edge is used by exactly 2 triangles; ``oriented``: every directed edge occurs
    once (neighbours agree on orientation); ``manifold``: closed, oriented, no degenerate
    triangle indices and every vertex used.
    """
    v = np.asarray(verts, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    if len(f) == 0:
        return dict(n_verts=len(v), n_faces=0, n_edges=0, closed=True, manifold=True, oriented=True,
                    euler=len(v), area=0.0, volume=0.0)
    uniq, counts = edge_use_counts(f)
    directed = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    n_dir_unique = len(np.unique(directed, axis=0))
    closed = bool(np.all(counts == 2))
    oriented = n_dir_unique == len(directed)
    degenerate = np.any((f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 0] == f[:, 2]))
    used = np.zeros(len(v), dtype=bool)
    used[f.ravel()] = True
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    cr = np.cross(b - a, c - a)
    return dict(n_verts=len(v), n_faces=len(f), n_edges=len(uniq), closed=closed,
                manifold=bool(closed and oriented and not degenerate and used.all()), oriented=oriented,
                euler=int(len(v) - len(uniq) + len(f)),
                area=float(0.5 * np.linalg.norm(cr, axis=1).sum()),
                volume=float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0))


def check_polyline(verts, lines):
    """Summary dict for segments: length, closed (every vertex has degree 2), signed area (2D)."""
    v = np.asarray(verts, dtype=np.float64)
    s = np.asarray(lines, dtype=np.int64)
    if len(s) == 0:
        return dict(length=0.0, closed=True, area=0.0, n_segments=0)
    deg = np.bincount(s.ravel(), minlength=len(v))
    a, b = v[s[:, 0]], v[s[:, 1]]
    area = 0.5 * float(np.sum(a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1]))
    return dict(length=float(np.linalg.norm(b - a, axis=1).sum()), closed=bool(np.all(deg == 2)),
                area=area, n_segments=len(s))
