"""Exhaustive checks of the marching-cubes / marching-squares tables over all cases."""
import numpy as np
import pytest

from sph.surface import lut


def _bits(case):
    return [(case >> c) & 1 for c in range(8)]


def test_literal_table_equals_generator():
    assert np.array_equal(lut.generate_tri_table(), lut.TRI_TABLE)


@pytest.mark.parametrize("case", range(256))
def test_case_triangles(case):
    b = _bits(case)
    row = lut.TRI_TABLE[case]
    n = int(lut.TRI_COUNT[case])
    assert np.all(row[:3 * n] >= 0) and np.all(row[3 * n:] == -1)
    used = set(int(e) for e in row[:3 * n])
    crossing = {e for e in range(12) if b[lut.EDGES[e, 0]] != b[lut.EDGES[e, 1]]}
    # only edges whose endpoints differ in sign, and every such edge gets a vertex
    assert used == crossing
    assert lut.EDGE_TABLE[case] == sum(1 << e for e in crossing)
    tris = row[:3 * n].reshape(-1, 3)
    assert all(len(set(t)) == 3 for t in tris)
    # the patch is a union of disks: directed edges unique; edges used once lie on one cube face
    face_edges = [set(edge for edge in range(12)
                      if set(lut.EDGES[edge]) <= set(face)) for face in lut.FACES.tolist()]
    directed = [(t[i], t[(i + 1) % 3]) for t in tris for i in range(3)]
    assert len(set(directed)) == len(directed)
    und = {}
    for a, c in directed:
        und[frozenset((a, c))] = und.get(frozenset((a, c)), 0) + 1
    for e, k in und.items():
        on_face = any(e <= fe for fe in face_edges)
        assert k in (1, 2) and (k == 2 or on_face), (case, e, k)


def test_no_triangle_lies_in_a_cube_face():
    """A triangle with its three vertices on one face lies flat in it, and the neighbouring cell can lay the same
    triangle there, opposite: two coincident triangles and edges of four (a new user's 3D dam break meshed with
    --radius 0.002, session 26: 3 such pairs, fans of 6-7 vertex loops through an ambiguous face, 20 cases)."""
    on = [{f for f, face in enumerate(lut.FACES.tolist()) if set(lut.EDGES[e]) <= set(face)} for e in range(12)]
    for case in range(256):
        tris = lut.TRI_TABLE[case][:3 * lut.TRI_COUNT[case]].reshape(-1, 3)
        assert not any(on[a] & on[b] & on[c] for a, b, c in tris), case


def test_counts_symmetry_and_range():
    assert lut.TRI_COUNT.max() == 5 and lut.TRI_COUNT[0] == 0 and lut.TRI_COUNT[255] == 0
    assert lut.TRI_COUNT.sum() == 820
    # the crossing edges of a case and its complement are the same
    for c in range(256):
        assert lut.EDGE_TABLE[c] == lut.EDGE_TABLE[255 - c]
    # counts are complement-symmetric except where a face is ambiguous (topology then differs)
    amb = [c for c in range(256) if lut.TRI_COUNT[c] != lut.TRI_COUNT[255 - c]]
    for c in amb:
        b = _bits(c)
        assert any(b[f[0]] == b[f[2]] != b[f[1]] == b[f[3]] for f in lut.FACES.tolist())


def test_counts_match_vtk_every_case():
    pv = pytest.importorskip("pyvista")
    for case in range(256):
        g = pv.ImageData(dimensions=(2, 2, 2))
        vals = np.zeros(8)
        for c, (x, y, z) in enumerate(lut.CORNERS.tolist()):
            vals[x + 2 * y + 4 * z] = (case >> c) & 1   # VTK point id = x + 2y + 4z (Fortran order)
        g.point_data["v"] = vals
        m = g.contour([0.5], scalars="v", method="marching_cubes")
        assert m.n_cells == lut.TRI_COUNT[case], case
        # orientation: the patch's area vector depends only on its boundary loops (on the cube
        # faces), so it must equal VTK's even where the fan triangulation inside differs
        mid = (lut.CORNERS[lut.EDGES[:, 0]] + lut.CORNERS[lut.EDGES[:, 1]]) / 2.0
        tris = lut.TRI_TABLE[case][:3 * lut.TRI_COUNT[case]].reshape(-1, 3)
        ours = sum((np.cross(mid[t[1]] - mid[t[0]], mid[t[2]] - mid[t[0]]) for t in tris), np.zeros(3))
        if m.n_cells:
            f = m.regular_faces
            p = np.asarray(m.points)
            theirs = np.cross(p[f[:, 1]] - p[f[:, 0]], p[f[:, 2]] - p[f[:, 0]]).sum(axis=0)
            assert np.allclose(ours, theirs), (case, ours, theirs)


def test_squares_table():
    for c in range(16):
        b = [(c >> q) & 1 for q in range(4)]
        segs = lut.SQ_SEG_TABLE[c][lut.SQ_SEG_TABLE[c] >= 0].reshape(-1, 2)
        assert len(segs) == lut.SQ_SEG_COUNT[c]
        crossing = {e for e in range(4) if b[lut.SQ_EDGES[e, 0]] != b[lut.SQ_EDGES[e, 1]]}
        assert set(segs.ravel().tolist()) == crossing and len(segs.ravel()) == len(crossing)
        mid = (lut.SQ_CORNERS[lut.SQ_EDGES[:, 0]] + lut.SQ_CORNERS[lut.SQ_EDGES[:, 1]]) / 2.0
        for a, e in segs:   # inside on the left
            d = mid[e] - mid[a]
            left = np.array([-d[1], d[0]])
            for q in range(4):
                if b[q]:
                    side = np.dot(left, lut.SQ_CORNERS[q] - mid[a])
                    if len(segs) == 1 or np.linalg.norm(lut.SQ_CORNERS[q] - (mid[a] + mid[e]) / 2) < 0.8:
                        assert side > 0, (c, a, e, q)
