"""The pieces of the gather pass `density_gradient` (antuono_2010's renormalised density gradient),
expanded by the gather loop of sph/passes/loops.py into each scene's step.
"""

DOC = '''
Renormalised density gradient of each fluid particle for the antuono_2010 diffusion (Antuono et al.
2010, Marrone et al. 2011): <grad rho>_i = A_i^-1 sum_j V_j (rho_j - rho_i) grad W_ij with
A_i = sum_j V_j grad W_ij (x) (r_j - r_i) = -sum_j V_j F_ij r_ij (x) r_ij (the identity for a full
support), over fluid and wall j; a half support at a free surface has det A ~ 1/4, a corner ~ 1/16, still
invertible. Where det A_i < DET_MIN (a particle with almost no neighbours) the gradient is taken without
the renormalisation. Walls get 0.
'''

PIECES = {
    "loop": "gather",
    "args": "pos, mass, rho, irho, fl, start, lo, cell, ncell, xref, wx, nbs, nbl, nbf, cap, prm, grho",
    "doc": DOC,
    "setup": '''
cg = SG / H ** (DIM + 1)
''',
    "i": '''
for k in range(DIM):
    grho[k, i] = 0.0
if fl[i] == 0.0:
    continue
nh = _near(pos, xref, fl, i, OTHERS, buf, ws, start, lo, cell, ncell, L, H2, wx, nbs, nbl, nbf)
rhoi = rho[i]
sx = 0.0
sy = 0.0
sz = 0.0
axx = 0.0
axy = 0.0
axz = 0.0
ayy = 0.0
ayz = 0.0
azz = 0.0
for k in range(nh):
    j = buf[k]
    dx, dy, dz, r2 = _sep(pos, i, j, L)
    r = math.sqrt(r2)
    VF = mass[j] * irho[j] * _grad(r, r / H, cg, H)
    d = (rho[j] - rhoi) * VF
    sx += d * dx
    sy += d * dy
    sz += d * dz
    axx -= VF * dx * dx
    axy -= VF * dx * dy
    ayy -= VF * dy * dy
    if DIM == 3:
        axz -= VF * dx * dz
        ayz -= VF * dy * dz
        azz -= VF * dz * dz
if DIM == 2:
    det = axx * ayy - axy * axy
    if det > DET_MIN:
        grho[0, i] = (ayy * sx - axy * sy) / det
        grho[1, i] = (axx * sy - axy * sx) / det
    else:
        grho[0, i] = sx
        grho[1, i] = sy
else:
    c00 = ayy * azz - ayz * ayz
    c01 = axz * ayz - axy * azz
    c02 = axy * ayz - axz * ayy
    det = axx * c00 + axy * c01 + axz * c02
    if det > DET_MIN:
        c11 = axx * azz - axz * axz
        c12 = axy * axz - axx * ayz
        c22 = axx * ayy - axy * axy
        grho[0, i] = (c00 * sx + c01 * sy + c02 * sz) / det
        grho[1, i] = (c01 * sx + c11 * sy + c12 * sz) / det
        grho[2, i] = (c02 * sx + c12 * sy + c22 * sz) / det
    else:
        grho[0, i] = sx
        grho[1, i] = sy
        grho[2, i] = sz
''',
}
