"""The pieces of the gather pass `density_summation` (rho = sum_j m_j W_ij and its EOS),
expanded by the gather loop of sph/passes/loops.py into each scene's step.
"""

DOC = '''
rho_i = sum_j m_j W_ij over fluid and wall particles, for fluid i; then its EOS (as eos_and_rates).
'''

PIECES = {
    "loop": "gather",
    "args": "pos, mass, fl, rho, p, prr, irho, start, lo, cell, ncell, xref, wx, nbs, nbl, nbf, cap, prm",
    "doc": DOC,
    "setup": '''
cw = SW / H ** DIM
''',
    "i": '''
if fl[i] == 0.0:
    continue
nh = _near(pos, xref, fl, i, ALL, buf, ws, start, lo, cell, ncell, L, H2, wx, nbs, nbl, nbf)
s = 0.0
for k in range(nh):
    j = buf[k]
    dx, dy, dz, r2 = _sep(pos, i, j, L)
    s += mass[j] * W_F(math.sqrt(r2) / H)
r = cw * s
rho[i] = r
pi = _pressure(r, prm)
p[i] = pi
prr[i] = pi / (r * r)
irho[i] = 1.0 / r
''',
}
