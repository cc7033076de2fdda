"""The pieces of the gather pass `surface_forces` (the surface tension of the scene's model),
expanded by the gather loop of sph/passes/loops.py into each scene's step.
"""

DOC = '''
Surface tension of the scene's model (sph/terms/surface_tension.py), added to acc of fluid particles; needs
colour_pairs and colour_finish first. Not pair-symmetric (curvature fits are per particle): a gather per
particle. csf_lsq_balanced acts on every fluid particle with 2 (2D) or 4 (3D) surface neighbours, the
fewest its curvature fit takes (the whole surface band), in the tangent basis of the smoothed normal of
its surface neighbours, and adds sigma kappa_i g_i, g_i = sum_j m_j (1/rho_i^2 + 1/rho_j^2) grad W_ij
(fluid and wall j): the pressure gradient's operator.
'''

PIECES = {
    "loop": "gather",
    "args": ("pos, rho, irho, mass, fl, nhat, nmag, wsurf, start, lo, cell, ncell, xref, wx, nbs, nbl, nbf, cap, prm, "
             "acc"),
    "doc": DOC,
    "setup": '''
h = prm[I_h]
sigma = prm[I_SIGMA]
cw = SW / H ** DIM
cg = SG / H ** (DIM + 1)
clw = SW / H ** (DIM + 2)
''',
    "i": '''
w_i = wsurf[i]
if fl[i] == 0.0 or (w_i <= 0.0 and ST != CSF_LSQ_BALANCED):
    continue
nh = _near(pos, xref, fl, i, OTHERS, buf, ws, start, lo, cell, ncell, L, H2, wx, nbs, nbl, nbf)
nxi = nhat[0, i]
nyi = nhat[1, i]
nzi = nhat[2, i] if DIM == 3 else 0.0
if ST == CSF_LSQ_BALANCED:
    # the normal of i's surface neighbours, sum_j w_j f(q_ij) nhat_j (i included): below the surface row
    # i's own colour gradient is small and its direction is lattice noise
    nxi *= w_i
    nyi *= w_i
    nzi *= w_i
    nsn = 0
    for k in range(nh):
        j = buf[k]
        w_j = wsurf[j]
        if w_j > 0.0:
            nsn += 1
            dx, dy, dz, r2 = _sep(pos, i, j, L)
            fq = w_j * W_F(math.sqrt(r2) / H)
            nxi += fq * nhat[0, j]
            nyi += fq * nhat[1, j]
            if DIM == 3:
                nzi += fq * nhat[2, j]
    nn = math.sqrt(nxi * nxi + nyi * nyi + nzi * nzi)
    if nn == 0.0 or nsn < (4 if DIM == 3 else 2):
        continue  # no curvature fit (csf_lsq_curvature_2d / _3d: kappa = 0 below 2 / 4 surface neighbours)
    nxi /= nn
    nyi /= nn
    nzi /= nn
gbx = 0.0  # csf_lsq_balanced: g_i
gby = 0.0
gbz = 0.0
div = 0.0
shep = 0.0
lapc = 0.0
# csf_lsq: tangent basis of particle i and the least-squares sums of its surface neighbours
t1x = -nyi
t1y = nxi
t1z = 0.0
t2x = 0.0
t2y = 0.0
t2z = 0.0
if (ST == CSF_LSQ or ST == CSF_LSQ_BALANCED) and DIM == 3:
    if abs(nxi) < 0.9:
        t1x, t1y, t1z = 1.0 - nxi * nxi, -nxi * nyi, -nxi * nzi
    else:
        t1x, t1y, t1z = -nyi * nxi, 1.0 - nyi * nyi, -nyi * nzi
    tn = 1.0 / math.sqrt(t1x * t1x + t1y * t1y + t1z * t1z)
    t1x *= tn
    t1y *= tn
    t1z *= tn
    t2x = nyi * t1z - nzi * t1y
    t2y = nzi * t1x - nxi * t1z
    t2z = nxi * t1y - nyi * t1x
a11 = 0.0
a12 = 0.0
a22 = 0.0
b11 = 0.0
b12 = 0.0
b21 = 0.0
b22 = 0.0
ns = w_i  # surface number density sum, self term f(0) = 1
nsn = 0   # surface neighbours
for k in range(nh):
    j = buf[k]
    dx, dy, dz, r2 = _sep(pos, i, j, L)
    r = math.sqrt(r2)
    q = r / H
    mj = mass[j]
    if ST == CSF_MORRIS_2000:
        w_j = wsurf[j]
        if w_j > 0.0:
            Vj = w_j * mj * irho[j]
            dnx = nhat[0, j] - nxi
            dny = nhat[1, j] - nyi
            dnz = nhat[2, j] - nzi if DIM == 3 else 0.0
            div += Vj * _grad(r, q, cg, H) * (dnx * dx + dny * dy + dnz * dz)
            shep += Vj * cw * W_F(q)
    elif ST == COLOUR_FIELD_MUELLER_2003:
        if fl[j] > 0.0:
            lapc += mj * irho[j] * clw * (W_D2F(q) + (DIM - 1) * W_DF(q) / q)
    elif ST == CSF_LSQ or ST == CSF_LSQ_BALANCED:
        if ST == CSF_LSQ_BALANCED:
            gb = _grad(r, q, cg, H) * mj * (irho[i] * irho[i] + irho[j] * irho[j])
            gbx += gb * dx
            gby += gb * dy
            gbz += gb * dz
        w_j = wsurf[j]
        if w_j > 0.0:
            fq = W_F(q)
            ns += w_j * fq
            nsn += 1
            wq = w_j * mj * irho[j] * fq
            dnx = nhat[0, j] - nxi
            dny = nhat[1, j] - nyi
            dnz = nhat[2, j] - nzi if DIM == 3 else 0.0
            s1 = -(dx * t1x + dy * t1y + dz * t1z)  # (r_j - r_i).t1
            n1 = dnx * t1x + dny * t1y + dnz * t1z
            a11 += wq * s1 * s1
            b11 += wq * n1 * s1
            if DIM == 3:
                s2 = -(dx * t2x + dy * t2y + dz * t2z)
                n2 = dnx * t2x + dny * t2y + dnz * t2z
                a12 += wq * s1 * s2
                a22 += wq * s2 * s2
                b12 += wq * n1 * s2
                b21 += wq * n2 * s1
                b22 += wq * n2 * s2
s = 0.0
if ST == CSF_MORRIS_2000:
    s = csf_morris_2000(div, shep, w_i, sigma, nmag[i], rho[i])
elif ST == CSF_LSQ:
    if DIM == 2:
        kappa = csf_lsq_curvature_2d(a11, b11, nsn)
    else:
        kappa = csf_lsq_curvature_3d(a11, a12, a22, b11, b12, b21, b22, nsn)
    s = csf_lsq(kappa, (DIM - 1) / h, w_i, sigma, prm[I_DNORM], H ** (DIM - 1), mass[i], ns)
elif ST == COLOUR_FIELD_MUELLER_2003:
    s = colour_field_mueller_2003(lapc, w_i, sigma, rho[i])
if ST == CSF_LSQ_BALANCED:
    if DIM == 2:
        kappa = csf_lsq_curvature_2d(a11, b11, nsn)
    else:
        kappa = csf_lsq_curvature_3d(a11, a12, a22, b11, b12, b21, b22, nsn)
    sb = csf_lsq_balanced(kappa, (DIM - 1) / h, sigma, prm[I_SOFF] * prm[I_DX], DIM)
    acc[0, i] += sb * gbx
    acc[1, i] += sb * gby
    if DIM == 3:
        acc[2, i] += sb * gbz
    continue
acc[0, i] += s * nxi
acc[1, i] += s * nyi
if DIM == 3:
    acc[2, i] += s * nzi
''',
}
