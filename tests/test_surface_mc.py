"""HistoPyramid marching cubes/squares against VTK, the naive oracle and analytic shapes."""
import numpy as np
import pytest
import pyvista as pv
from scipy.spatial import cKDTree

from sph.surface import GridTooLargeError, check_mesh, check_polyline, marching_cubes, marching_squares
from sph.surface.classify import classify_3d
from sph.surface.histopyramid import HistoPyramid, locate_all
from sph.surface.lut import EDGE_COUNT, TRI_COUNT
from sph.surface.marching_cubes import marching_cubes_naive


def _grid(shape, offset=(0.3, 0.2, 0.1)):
    ax = [np.arange(n) - (n - 1) / 2 + o for n, o in zip(shape, offset)]
    return np.meshgrid(*ax, indexing="ij")


def sphere(shape=(70, 70, 70), R=30.0):
    X, Y, Z = _grid(shape)
    return (R - np.sqrt(X * X + Y * Y + Z * Z)).astype(np.float32)


def torus(shape=(64, 64, 40), R=18.0, r=7.0):
    X, Y, Z = _grid(shape)
    return (r - np.sqrt((np.sqrt(X * X + Y * Y) - R) ** 2 + Z * Z)).astype(np.float32)


def two_spheres(shape=(60, 40, 40), R=10.0):
    X, Y, Z = _grid(shape)
    a = R - np.sqrt((X - R) ** 2 + Y * Y + Z * Z)
    b = R - np.sqrt((X + R) ** 2 + Y * Y + Z * Z)
    return np.maximum(a, b).astype(np.float32)   # touching at the origin


def blob_40x57x33():
    X, Y, Z = _grid((40, 57, 33))
    return (1.0 - (X / 15) ** 2 - (Y / 24) ** 2 - (Z / 12) ** 2 + 0.05 * np.sin(X) * np.cos(Y)).astype(np.float64)


def noise():
    return np.random.default_rng(1).random((23, 31, 17)).astype(np.float32)


def vtk_mc(f, iso):
    g = pv.ImageData(dimensions=f.shape)            # dims = field shape; points in Fortran order
    g.point_data["v"] = np.asarray(f, dtype=np.float64).ravel(order="F")
    m = g.contour([iso], scalars="v", method="marching_cubes")
    return np.asarray(m.points, dtype=np.float64), (m.regular_faces if m.n_cells else np.zeros((0, 3), int))


# Triangle counts per case are identical to VTK's table (test_surface_lut), so the counts must
# match exactly; VTK's fan inside a cell can start at another vertex, so triangles themselves are
# compared through the area and the enclosed volume, and vertices as point sets.
@pytest.mark.parametrize("name,f,iso", [("sphere", sphere((40, 40, 40), 15.0), 0.0), ("torus", torus(), 0.0),
                                         ("two_spheres", two_spheres(), 0.0), ("40x57x33", blob_40x57x33(), 0.0),
                                         ("noise", noise(), 0.5)])
def test_against_vtk(name, f, iso):
    v, t, _ = marching_cubes(f, iso)
    pv_, tv = vtk_mc(f, iso)
    assert len(t) == len(tv), name
    assert len(v) == len(pv_), name
    d1, _ = cKDTree(pv_).query(v)
    d2, _ = cKDTree(v).query(pv_)
    assert max(d1.max(), d2.max()) < 1e-4, name
    ours, theirs = check_mesh(v, t), check_mesh(pv_, tv)
    # different diagonals in 4- to 6-vertex loops: tiny on smooth fields, a few % on noise
    assert ours["area"] == pytest.approx(theirs["area"], rel=0.05 if name == "noise" else 1e-3)
    if name != "noise":
        assert ours["closed"] and theirs["closed"] and ours["euler"] == theirs["euler"]
        assert ours["volume"] == pytest.approx(theirs["volume"], rel=1e-3)


@pytest.mark.parametrize("f,iso", [(torus((30, 31, 20), 9.0, 4.0), 0.0), (noise(), 0.5)])
def test_pyramid_equals_naive_oracle(f, iso):
    soup, _, _ = marching_cubes(f, iso, spacing=(1.0, 2.0, 0.5), origin=(1, 2, 3), weld=False)
    ref = marching_cubes_naive(f, iso, np.array([1.0, 2.0, 0.5]), np.array([1.0, 2.0, 3.0]))
    a = np.sort(soup.reshape(-1, 9).astype(np.float64).round(3), axis=0)
    b = np.sort(ref.reshape(-1, 9).round(3), axis=0)
    assert a.shape == b.shape and np.abs(a - b).max() < 2e-3
    welded, faces, _ = marching_cubes(f, iso, spacing=(1.0, 2.0, 0.5), origin=(1, 2, 3))
    assert np.allclose(np.sort(welded[faces].reshape(-1, 9), axis=0), np.sort(soup.reshape(-1, 9), axis=0))


def test_classify_and_traversal():
    f = noise()
    cases = np.empty(tuple(s - 1 for s in f.shape), np.uint8)
    emask = np.empty(f.shape, np.uint8)
    tri1 = np.empty(HistoPyramid.level1_shape(cases.shape), np.int32)
    edge1 = np.empty(HistoPyramid.level1_shape(emask.shape), np.int32)
    classify_3d(f, np.float32(0.5), cases, emask, tri1, edge1, TRI_COUNT, EDGE_COUNT)
    b = (f >= 0.5).astype(np.int64)
    ref = sum(b[x:x + cases.shape[0], y:y + cases.shape[1], z:z + cases.shape[2]] << c
              for c, (x, y, z) in enumerate([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0),
                                             (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]))
    assert np.array_equal(cases, ref)
    hp = HistoPyramid(cases, TRI_COUNT)
    assert np.array_equal(hp.flat[hp.off[1]:hp.off[2]].reshape(tri1.shape), tri1)   # fused level 1
    assert hp.total == TRI_COUNT[cases].sum()
    loc = locate_all(hp.total, *hp.args())          # one independent top-down walk per output
    cell_counts = np.zeros(cases.shape, np.int64)
    np.add.at(cell_counts, (loc[:, 0], loc[:, 1], loc[:, 2]), 1)
    assert np.array_equal(cell_counts, TRI_COUNT[cases])
    assert np.all(loc[:, 3] < TRI_COUNT[cases[loc[:, 0], loc[:, 1], loc[:, 2]]])
    edg = HistoPyramid(emask, EDGE_COUNT)
    assert np.array_equal(edg.flat[edg.off[1]:edg.off[2]].reshape(edge1.shape), edge1)
    assert edg.total == EDGE_COUNT[emask].sum()
    # rank via the level-1 down-sweep prefix == number of outputs before the node in pyramid order
    from sph.surface.histopyramid import rank1
    from numba import njit

    @njit
    def ranks(idx, pre, base, lut, off, shapes):
        out = np.empty(len(idx), np.int64)
        for q in range(len(idx)):
            out[q] = rank1(idx[q, 0], idx[q, 1], idx[q, 2], pre, base, lut, off, shapes)
        return out
    eloc = locate_all(edg.total, *edg.args())
    first = eloc[eloc[:, 3] == 0]
    r = ranks(first[:, :3].copy(), edg.prefix_level1(), emask, EDGE_COUNT, edg.off, edg.shapes)
    assert np.array_equal(r, np.nonzero(eloc[:, 3] == 0)[0])


def test_sphere_r30_closed_manifold():
    R = 30.0
    v, t, n = marching_cubes(sphere((70, 70, 70), R), 0.0)
    c = check_mesh(v, t)
    assert c["closed"] and c["manifold"] and c["euler"] == 2
    assert c["area"] == pytest.approx(4 * np.pi * R ** 2, rel=0.01)
    assert c["volume"] == pytest.approx(4 / 3 * np.pi * R ** 3, rel=0.01)
    # gradient normals point outwards, unit length
    centre = np.array([(70 - 1) / 2 - 0.3, (70 - 1) / 2 - 0.2, (70 - 1) / 2 - 0.1])
    radial = (v - centre) / np.linalg.norm(v - centre, axis=1)[:, None]
    assert np.allclose(np.linalg.norm(n, axis=1), 1, atol=1e-5)
    assert np.einsum("ij,ij->i", n, radial).min() > 0.99


@pytest.mark.parametrize("shape", [(1, 5, 5), (2, 2, 2), (3, 1, 4), (2, 9, 2), (17, 3, 2)])
def test_small_and_degenerate_shapes(shape):
    f = np.random.default_rng(0).random(shape)
    v, t, _ = marching_cubes(f, 0.5)
    ref = marching_cubes_naive(f, 0.5, np.ones(3), np.zeros(3))
    assert len(t) == len(ref)


def test_empty_field_gives_empty_mesh():
    v, t, n = marching_cubes(np.zeros((10, 11, 12), np.float32), 0.5)
    assert v.shape == (0, 3) and t.shape == (0, 3) and n.shape == (0, 3)
    v2, s2 = marching_squares(np.ones((8, 9)), 0.5)
    assert len(v2) == 0 and len(s2) == 0
    from sph.surface import surface_from_field
    assert surface_from_field(np.zeros((4, 4, 4)), 0.5).n_points == 0


def test_too_large_grid_clear_error():
    from sph.surface import particle_field
    with pytest.raises(GridTooLargeError, match=r"100001 x 3 x 3 nodes.*bytes"):
        marching_cubes(np.broadcast_to(np.float32(0), (100001, 3, 3)), 0.5, max_bytes=1000)
    pts = np.array([[0.0, 0, 0], [1000.0, 1000, 1000]])
    with pytest.raises(ValueError, match="bytes"):
        particle_field(pts, dx=1e-3)   # 4e6^3 nodes: refused before allocating anything


def test_marching_squares_circle():
    R = 40.0
    x = np.arange(100) - 49.3
    X, Y = np.meshgrid(x, x * 1.0 + 0.2, indexing="ij")
    f = R - np.sqrt(X * X + Y * Y)
    v, s = marching_squares(f, 0.0)
    c = check_polyline(v, s)
    assert c["closed"]
    assert c["length"] == pytest.approx(2 * np.pi * R, rel=0.01)
    assert c["area"] == pytest.approx(np.pi * R * R, rel=0.01)   # positive: counter-clockwise
    soup, _ = marching_squares(f, 0.0, weld=False)
    assert np.allclose(np.sort(v[s].reshape(-1, 4), axis=0), np.sort(soup.reshape(-1, 4), axis=0))


def test_marching_squares_matches_vtk_count():
    f = np.random.default_rng(3).random((37, 23))
    v, s = marching_squares(f, 0.5)
    g = pv.ImageData(dimensions=(37, 23, 1))
    g.point_data["v"] = f.ravel(order="F")
    m = g.contour([0.5], scalars="v")
    assert m.n_points == len(v)
    d, _ = cKDTree(np.asarray(m.points)[:, :2]).query(v)
    assert d.max() < 1e-4


def _long_rows(nz, seed=2):
    """Field with rows longer than one 64-bit sign word (nz = 64, 65, 129, 130 hit the edges)."""
    X, Y, Z = _grid((19, 23, nz))
    rng = np.random.default_rng(seed)
    return (9.0 - np.sqrt(X * X + Y * Y + (Z * 9.0 / nz * 2) ** 2)
            + 0.8 * rng.standard_normal((19, 23, nz))).astype(np.float32)


@pytest.mark.parametrize("f,iso", [(noise(), 0.5), (torus((30, 31, 20), 9.0, 4.0), 0.0), (_long_rows(64), 0.0),
                                   (_long_rows(65), 0.0), (_long_rows(129), 0.0), (_long_rows(130), 0.0)])
def test_row_pyramid_levels_walk_and_compaction(f, iso):
    """Packed row pyramids == dense classification; per-triangle walk == row compaction."""
    from sph.surface.histopyramid import locate_triangles
    from sph.surface.marching_cubes import classify_packed, soup_by_walk

    iso = f.dtype.type(iso)
    cases = np.empty(tuple(s - 1 for s in f.shape), np.uint8)
    emask = np.empty(f.shape, np.uint8)
    tri1 = np.empty(HistoPyramid.level1_shape(cases.shape), np.int32)
    edge1 = np.empty(HistoPyramid.level1_shape(emask.shape), np.int32)
    classify_3d(f, iso, cases, emask, tri1, edge1, TRI_COUNT, EDGE_COUNT)
    hp = classify_packed(f, iso)
    counts = TRI_COUNT[cases].astype(np.int64)
    nz1 = cases.shape[2]
    pad = np.zeros(cases.shape[:2] + (hp.wcnt.shape[2] * 64,), np.int64)
    pad[:, :, :nz1] = counts
    assert np.array_equal(hp.wcnt, pad.reshape(cases.shape[:2] + (-1, 64)).sum(axis=3))   # level 1
    assert np.array_equal(hp.rows, counts.sum(axis=2))                                    # level 2
    for a in range(3):
        assert np.array_equal(hp.ecnt[:, :, a], ((emask >> a) & 1).sum(axis=2))
    assert np.array_equal(hp.erows, hp.ecnt.sum(axis=2))
    assert hp.ntri == counts.sum() == HistoPyramid(cases, TRI_COUNT).total
    assert hp.nvert == EDGE_COUNT[emask].sum()
    # textbook traversal: one top-down walk per triangle lands on every cell TRI_COUNT times,
    # in pyramid order (row prefix from the quadtree, then k)
    loc = locate_triangles(hp.ntri, *hp.tri_args(), TRI_COUNT)
    cell_counts = np.zeros(cases.shape, np.int64)
    np.add.at(cell_counts, (loc[:, 0], loc[:, 1], loc[:, 2]), 1)
    assert np.array_equal(cell_counts, counts)
    pre = hp.tri.prefix()
    first = np.r_[True, np.any(loc[1:, :3] != loc[:-1, :3], axis=1)]
    assert np.array_equal(loc[first, 3], np.zeros(first.sum()))
    rowstart = np.r_[True, np.any(loc[1:, :2] != loc[:-1, :2], axis=1)]
    assert np.array_equal(pre[loc[rowstart, 0], loc[rowstart, 1]], np.nonzero(rowstart)[0])
    # stream compaction by rows gives exactly the walk's output (same order, same numbers)
    soup, _, nrm = marching_cubes(f, iso, weld=False)
    walk, nrm_walk = soup_by_walk(f, iso)
    assert np.array_equal(soup, walk) and np.array_equal(nrm, nrm_walk)
    ref = marching_cubes_naive(f, iso, np.ones(3), np.zeros(3))
    assert np.allclose(np.sort(soup.reshape(-1, 9), axis=0), np.sort(ref.reshape(-1, 9), axis=0), atol=1e-5)
    v, t, _ = marching_cubes(f, iso)
    assert len(v) == hp.nvert and np.array_equal(np.unique(t), np.arange(len(v)))    # every vertex used
    assert np.array_equal(v[t].reshape(-1, 3), soup)                                   # welding is exact


def test_output_identical_for_1_and_2_threads():
    import numba

    from sph.surface.bench import blob_field

    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("needs 2 Numba threads")
    f = blob_field(96)
    old = numba.get_num_threads()
    try:
        out = {}
        for nt in (1, 2):
            numba.set_num_threads(nt)
            out[nt] = marching_cubes(f, 0.5) + marching_cubes(f, 0.5, weld=False)
    finally:
        numba.set_num_threads(old)
    assert len(out[1][1]) > 10000
    for a, b in zip(out[1], out[2]):
        assert a.dtype == b.dtype and np.array_equal(a, b)
