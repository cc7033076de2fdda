"""The step module's passes in modules of their own (sph.scheme._split): each holds its pass and what the pass
reads of the step's source, so scenes that differ in what a pass does not read share its compile."""
import ast

from sph import models, scheme
from sph.scene import load_scene


def _modules(path, overrides=None):
    scene = load_scene(path, overrides)
    src = scheme._source(scheme.config(scene), models.passes(scene), scene["numerics"]["integrator"])
    step, own = scheme._split(src)
    by_pass = {}
    for key, text in own:
        name = next(st.cached for st in scheme._statements(text) if st.cached)
        by_pass[name] = (key, text)
    return step, by_pass


def _config(text):
    """The CONFIG constants a module sets: {name: value text}."""
    return {n.targets[0].id: ast.unparse(n.value) for n in ast.parse(text).body
            if isinstance(n, ast.Assign) and isinstance(n.targets[0], ast.Name) and n.targets[0].id.isupper()}


def test_a_pass_holds_only_the_constants_it_reads_and_is_shared():
    step, a = _modules("cases/dam_break_2d.toml")
    _, b = _modules("cases/dam_break_2d.toml", {"numerics.integrator": "symplectic",
                                               "physics.viscosity": "morris_1997"})
    assert set(a) >= {"pair_rates", "wall_extrapolation", "eos_and_rates"} and not set(a) & set(scheme.LOOP)
    # the wall pass reads the EOS, the slip and gravity, not the viscosity or the integrator: one compile for both
    assert a["wall_extrapolation"][0] == b["wall_extrapolation"][0]
    cfg = _config(a["wall_extrapolation"][1])
    assert {"DIM", "EOS", "NO_SLIP", "GRAVITY"} <= set(cfg) and not {"VISC", "ST", "DIFFUSION"} & set(cfg)
    assert a["pair_rates"][0] != b["pair_rates"][0]  # pair_rates reads VISC
    assert _config(a["pair_rates"][1])["VISC"] == "0" and _config(b["pair_rates"][1])["VISC"] == "2"
    # the step module keeps every constant (a reader sees the scene's whole configuration) and imports each pass
    # from its module by the module's key
    assert {"ST", "VISC", "GRAVITY"} <= set(_config(step)) and "INTEGRATOR, HAS_SHIFT = 0" in step
    for name, (key, _) in a.items():
        assert f"from sph_pass_{key} import {name}" in step
        assert f"def {name}(" not in step


def test_the_modules_import_and_name_their_passes():
    """Each pass module runs on its own (nothing it reads is left out): imported, its pass is a dispatcher
    of that module, which the step module (the one evaluate_all and the time loop are compiled in) holds."""
    mod = scheme.build_step(load_scene("cases/droplet_2d.toml"))
    for name in ("pair_rates", "wall_extrapolation", "colour_finish", "surface_forces"):
        assert getattr(mod, name).py_func.__module__.startswith("sph_pass_"), name
    for name in scheme.LOOP:
        assert getattr(mod, name).py_func.__module__ == mod.__name__
