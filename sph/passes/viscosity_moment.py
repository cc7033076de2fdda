"""The pieces of the gather pass `viscosity_moment` (the second-moment correction of the Morris
viscosity, physics.viscosity_correction = "second_moment"), expanded by the gather loop of
sph/passes/loops.py into each scene's step; only a scene that chooses the correction has the pass.
"""

DOC = '''
c_i = dim / M_i, M_i = -sum_j V_j F_ij |r_ij|^2 over fluid and wall j != i, for each fluid particle
(sph.terms.viscosity.fatehi_2011_trace). The continuum value of M is dim (int -W'(r) r dV = dim int W dV),
so c_i corrects the Morris Laplacian for the kernel's discrete second moment on the particles' actual
arrangement. Walls get 1: pair_rates uses only c_i of the fluid side of a wall pair. A particle with
M_i <= 0 (no neighbour) gets 1.
'''

PIECES = {
    "loop": "gather",
    "args": "pos, mass, rho, irho, fl, start, lo, cell, ncell, xref, wx, nbs, nbl, nbf, cap, prm, cvis",
    "doc": DOC,
    "setup": '''
cg = SG / H ** (DIM + 1)
''',
    "i": '''
cvis[i] = 1.0
if fl[i] == 0.0:
    continue
nh = _near(pos, xref, fl, i, OTHERS, buf, ws, start, lo, cell, ncell, L, H2, wx, nbs, nbl, nbf)
m2 = 0.0
for k in range(nh):
    j = buf[k]
    dx, dy, dz, r2 = _sep(pos, i, j, L)
    r = math.sqrt(r2)
    m2 -= mass[j] * irho[j] * _grad(r, r / H, cg, H) * r2
cvis[i] = fatehi_2011_trace(m2, DIM)
''',
}
