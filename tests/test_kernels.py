"""Kernel normalisation, odd gradient and Laplacian consistency, every kernel and dimension."""
import math

import numpy as np
import pytest

from sph import kernels as K

NAMES = list(K.KERNELS)


def _lattice_integral(f, n, dim):
    """Midpoint-lattice sum of f(|x|) over [-1, 1]^dim (spacing 2/n), compiled so a fine lattice is cheap."""
    from numba import njit

    @njit
    def total(n, dim):
        s = 2.0 / n
        acc = 0.0
        for i in range(n):
            x = -1 + (i + 0.5) * s
            for j in range(n):
                y = -1 + (j + 0.5) * s
                if dim == 2:
                    acc += f(math.sqrt(x * x + y * y))
                else:
                    for k in range(n):
                        z = -1 + (k + 0.5) * s
                        acc += f(math.sqrt(x * x + y * y + z * z))
        return acc * s**dim

    return total(n, dim)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("name", NAMES)
def test_normalised(name, dim):
    """Integral of W = 1 within 1e-6: on a fine lattice (H = 1; 400^2 / 160^3 points), and for the
    viscosity kernel, whose h/(2r) term is singular at r = 0, by radial quadrature."""
    from scipy.integrate import quad

    f, _, _ = K.shape_functions(name)
    if name == "viscosity":
        shell = (lambda q: 2 * math.pi * q) if dim == 2 else (lambda q: 4 * math.pi * q * q)
        integral = K.sigma(name, dim) * quad(lambda q: f(q) * shell(q), 0.0, 1.0, limit=200)[0]
    else:
        integral = K.sigma(name, dim) * _lattice_integral(f, 400 if dim == 2 else 160, dim)
    assert abs(integral - 1.0) < 1e-6


@pytest.mark.parametrize("name", NAMES)
def test_gradient_is_derivative_and_odd(name):
    """dW/dr matches a central difference of W, is <= 0, and the vector gradient sums to zero on a lattice."""
    H = 1.0
    for r in np.linspace(0.05, 0.95, 19):
        fd = (K.w(name, r + 1e-6, H, 2) - K.w(name, r - 1e-6, H, 2)) / 2e-6
        assert K.dwdr(name, r, H, 2) == pytest.approx(fd, rel=1e-5, abs=1e-8)
        if name != "viscosity":
            assert K.dwdr(name, r, H, 2) <= 0
    r = np.arange(-10, 11) * 0.1
    X, Y = np.meshgrid(r, r)
    R = np.hypot(X, Y)
    m = (R > 0) & (R < H)
    dW = np.array([K.dwdr(name, q, H, 2) for q in R[m]])
    gx = (dW * X[m] / R[m]).sum()
    assert abs(gx) < 1e-9 * np.abs(dW).sum()


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("name", ["wendland_c2", "cubic_spline", "quintic_spline", "poly6", "viscosity"])
def test_laplacian_matches_finite_difference(name, dim):
    H = 1.0
    for r in (0.3, 0.55, 0.8):
        e = 1e-4
        f = lambda q: K.w(name, q, H, dim)  # noqa: E731
        d2 = (f(r + e) - 2 * f(r) + f(r - e)) / e**2
        d1 = (f(r + e) - f(r - e)) / (2 * e)
        assert K.laplacian(name, r, H, dim) == pytest.approx(d2 + (dim - 1) * d1 / r, rel=1e-4)


def test_wendland_lattice_moment_at_h13_is_measured():
    """The lattice moment M_xx = -sum V x dW/dx/r that the pressure gradient relies on: documented numbers
    (sph/defaults.toml and cases) quote 0.974 at h = 1.3 dx and ~1.000 for the quintic at h = dx."""
    def moment(name, hdx):
        H = K.KERNELS[name][0] * hdx
        r = np.arange(-8, 9)
        X, Y = np.meshgrid(r, r)
        X, Y = X.ravel().astype(float), Y.ravel().astype(float)
        R = np.hypot(X, Y)
        m = (R > 0) & (R < H)
        dW = np.array([K.dwdr(name, q, H, 2) for q in R[m]])
        return -np.sum(X[m] * dW * X[m] / R[m])

    assert moment("wendland_c2", 1.3) == pytest.approx(0.974, abs=1e-3)
    assert moment("quintic_spline", 1.0) == pytest.approx(1.0008, abs=2e-4)
