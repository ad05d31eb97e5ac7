"""The full LES cases' start (scripts/check-les-turbulence): the layer statistics of tools/les-turbulence-report.py
against a field whose horizontal means, variances and covariance are known in closed form. The check itself runs
for an hour (its report: docs/validation/sheetflow-case2/les-turbulence.md); tests/test_cases.py checks the start
it runs from, the precursor's profile and the seed, in the full cases as Allrun makes them."""
import numpy as np

from conftest import tool_module


def test_layer_statistics_of_whole_waves_are_their_closed_form():
    """u = U(y) + a cos(2 pi z / L_z), v = b cos(2 pi z / L_z) + c sin(2 pi x / L_x), w = 0 and k = k0 y on a
    uniform grid of whole waves: per layer <u> = U(y), <v> = 0, <u'u'> = a^2 / 2, <v'v'> = (b^2 + c^2) / 2,
    <u'v'> = a b / 2 (cos^2 averages to 1/2 over whole waves, cos sin to 0) and <k> = k0 y."""
    report = tool_module("les-turbulence-report.py")
    nx, ny, nz = 8, 5, 6
    x, y, z = np.meshgrid((np.arange(nx) + 0.5) / nx, np.arange(ny) * 1e-3, (np.arange(nz) + 0.5) / nz,
                          indexing="ij")
    x, y, z = x.ravel(), y.ravel(), z.ravel()
    a, b, c, k0 = 0.05, 0.02, 0.03, 2.0
    mean_u = 0.3 + 40 * y
    u = np.column_stack([mean_u + a * np.cos(2 * np.pi * z), b * np.cos(2 * np.pi * z) + c * np.sin(2 * np.pi * x),
                         np.zeros_like(x)])
    layer = np.round(y / 1e-3).astype(int)
    mean, var, uv, k = report.layer_statistics(u, k0 * y, layer, np.bincount(layer))
    levels = np.arange(ny) * 1e-3
    assert np.allclose(mean[:, 0], 0.3 + 40 * levels, rtol=0, atol=1e-15)
    assert np.allclose(mean[:, 1:], 0, atol=1e-15)
    assert np.allclose(var, [[a**2 / 2, (b**2 + c**2) / 2, 0]] * ny, rtol=1e-12, atol=1e-18)
    assert np.allclose(uv, a * b / 2, rtol=1e-12)
    assert np.allclose(k, k0 * levels, rtol=1e-12, atol=1e-18)
