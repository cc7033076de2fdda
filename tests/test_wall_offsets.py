"""sph.state.wall_offsets says where a + face's first wall layer really is (the lattice runs from domain_min)."""
import numpy as np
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
