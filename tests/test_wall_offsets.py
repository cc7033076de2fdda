"""sph.state.wall_offsets says where a + face's first wall layer really is (the lattice runs from domain_min)."""
import pytest

from sph.scene import load_scene
from sph.state import WALL, build_particles, wall_offsets


@pytest.mark.parametrize("case,res,faces", [("dam_break_impact_2d", 20.0, ["x+"]), ("dam_break_impact_2d", 40.0, ["x+"]),
                                            ("dam_break_2d", 20.0, []), ("cavity_2d", 25.0, [])])
def test_offsets_match_the_particles(case, res, faces):
    scene = load_scene(f"cases/{case}.toml", {"numerics.resolution": res})
    offs = wall_offsets(scene)
    assert [f for f, _ in offs] == faces
    P = build_particles(scene)
    hi = scene["geometry"]["domain_max"]
    for face in ("x+", "y+"):
        k = "xyz".index(face[0])
        if face not in scene["geometry"]["walls"]:
            continue
        beyond = P.pos[k, (P.tag == WALL) & (P.pos[k] > hi[k])]
        measured = (beyond.min() - hi[k]) / scene.dx
        expected = dict(offs).get(face, 0.5)
        assert measured == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize("res,allowed", [(20.0, 0.5), (40.0, 0.8333333333), (80.0, 0.5)])
def test_escape_limit_is_the_first_layer_or_half_dx(res, allowed):
    """The escape guard fires at the first wall layer where it lies beyond dx/2 (Lobovsky x+ at H/dx 40: 0.83 dx
    out), and at dx/2 where the lattice puts it nearer (0.17 dx at 20 and 80); the other faces at dx/2."""
    from sph.guards import escape_limits
    scene = load_scene("cases/dam_break_impact_2d.toml", {"numerics.resolution": res})
    lo, hi = escape_limits(scene)
    dx, g = scene.dx, scene["geometry"]
    assert (hi[0] - g["domain_max"][0]) / dx == pytest.approx(allowed, abs=1e-6)
    assert (g["domain_min"][0] - lo[0]) / dx == pytest.approx(0.5)
    assert (g["domain_min"][1] - lo[1]) / dx == pytest.approx(0.5)
