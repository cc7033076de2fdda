"""The pieces of the pair pass `colour_pairs` (colour normals and Sun's shift sums), expanded by
sph/passes/loops.py into each scene's step inside pair_rates' loop (sph.passes.loops.fuse: the candidates,
r_ij and F_ij found once for both; droplet_3d at R/dx 10, one thread: 7.7-7.8 -> 6.6-7.3 ms per step,
droplet_2d at 20: 0.76-0.78 -> 0.61-0.66 ms; the drop golden scene bitwise the same).
"""

DOC = '''
Colour gradient n_i = sum_j V_j grad W_ij over fluid j into nsum, and with SHIFT the sum of Sun
et al. 2017 over fluid and wall j, sum_j (1 + R (W_ij/W(dx))^4) V_j grad W_ij, R = 0.2, into ssum
(sph/terms/shifting.py).

Each pair once, in the loop of pair_rates (half stencil, x windows, strips in two phases: see there,
also on aliases): grad W_ji = -grad W_ij, so the pair adds V_j F_ij r_ij to i and -V_i F_ij r_ij to
j. nsum, ssum are 0 on entry; colour_finish turns the sums into normals, weights and the shift.
'''

# its variables that pair_rates also uses for something else (sph.passes.loops.fuse renames them)
CLASHES = ("vi", "vj", "ax", "ay", "az", "bx", "by", "bz", "gi", "gj", "fs")
PIECES = {
    "loop": "pair",
    "args": "pos, mass, irho, fl, start, glo, gcell, ncell, strips, prm, wx, nsum, ssum",
    "doc": DOC,
    "views": (("nsx", "nsy", "nsz", "nsum"), ("ssx", "ssy", "ssz", "ssum")),
    "setup": '''
iw_dx = 1.0 / W_F(prm[I_DX] / H)
''',
    "i": '''
fi = fl[i]
vi = mass[i] * irho[i]
ax = 0.0
ay = 0.0
az = 0.0
bx = 0.0
by = 0.0
bz = 0.0
''',
    "pair": '''
fj = fl[j]
vj = mass[j] * irho[j]
gi = F * fj * vj  # colour of fluid j seen by i
gj = F * fi * vi
ax += gi * dx
ay += gi * dy
az += gi * dz
nsx[j] -= gj * dx
nsy[j] -= gj * dy
if DIM == 3:
    nsz[j] -= gj * dz
if SHIFT:
    fs = sun_2017(F, W_F(q) * iw_dx)
    bx += fs * vj * dx
    by += fs * vj * dy
    bz += fs * vj * dz
    ssx[j] -= fs * vi * dx
    ssy[j] -= fs * vi * dy
    if DIM == 3:
        ssz[j] -= fs * vi * dz
''',
    "i_end": '''
nsx[i] += ax
nsy[i] += ay
if DIM == 3:
    nsz[i] += az
if SHIFT:
    ssx[i] += bx
    ssy[i] += by
    if DIM == 3:
        ssz[i] += bz
''',
}
