"""The passes of the step, as source that sph.scheme puts together per scene (the formulas they call
are in sph/terms/):

- cells.py          templates: the EOS dispatch and the gather machinery (_home, _run, _hits, _sep, _grad)
- pairs.py          templates: half-stencil runs and x windows of the pair passes (_frun, _window, _pair_run)
- loops.py          the two loops, each written once: the pair loop (strips, phases, cells, runs,
                    candidates) and the gather loop (blocks of particles), and their expansion
- pair_rates.py     pieces of the pair pass pair_rates (pressure, viscosity, continuity, delta-SPH)
- colour_pairs.py   pieces of the pair pass colour_pairs (colour normals, Sun's shift sums), run in pair_rates' loop
- density_summation.py, surface_forces.py, density_gradient.py, viscosity_moment.py: pieces of the
                    gather passes
- particles.py      templates: eos_and_rates, init_rates
- walls.py          template: wall_extrapolation (Adami 2012)
- colour_finish.py  template: colour_finish (normals, surface weights, shift)

A template is a module whose CONFIG block imports stand-in constants (_defaults.py); sph.scheme
pastes the rest after the scene's own constants. Pieces are source text that loops.py puts into a loop.
"""
