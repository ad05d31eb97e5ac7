# SPDX-License-Identifier: GPL-3.0-or-later
"""The wave boundary layer's figures: the bed shear stress by the momentum integral, the phase lead of its first
harmonic over the free stream, the height of the velocity overshoot, and the laminar (Stokes) solution they are
checked against. Used by scripts/check-boundary-layer (fluid only) and scripts/validate (coupled runs).

Conventions (the paper's): x streamwise, y vertical; the free stream u(t) = u1 sin(wt) - u2 cos(2wt), w = 2 pi / T,
driven by the pressure gradient whose acceleration is a(t) = du/dt (paper Eqs. 7-8); the fluid gets eps_f a.

Bed shear stress (Pa), the momentum integral above the bed top y_b: in a horizontally homogeneous flow the
solver's streamwise momentum (foam-plugin/sediFoamRs/UEqn.H: eps_f div(R), -eps_f grad(p), periodic in x) reads
d(eps_f u)/dt = eps_f a + (1/rho) S - f_p/rho, with S the stress term (eps_f d(tau)/dy, tau the viscous and
turbulent stress: d(tau)/dy where the grains are few) and f_p the force the fluid puts on grains per unit volume.
With a free-slip top (tau = 0) it integrates to

    tau_b(t) = rho * integral_{y_b}^{H} ( eps_f a(t) - d(eps_f u)/dt ) dy

the momentum per unit bed area and time that the flow above y_b gives to everything below it and to the grains
above it (over a wall at y_b: the wall shear stress). Time derivatives are central differences of the sampled
profiles, a(t) among them (the free stream's); at T/100 sampling their relative error is (w dt)^2 / 6 = 7e-4 for
the first harmonic.
"""
import math

import numpy as np

U1, U2, PERIOD, RHO_F, NU = 1.06, 0.22, 5.0, 1000.0, 1e-6
# Issue 13's gates for a turbulent wave boundary layer at these conditions (a laminar one fails them): the crest
# bed shear stress (Pa), the lead of its first harmonic (degrees), the overshoot height at t/T = 0.25 (mm) and
# its ratio to the laminar one's.
GATES = {"crest_bed_shear_pa": 3.0, "lead_deg": (10.0, 28.0), "bl_height_mm": 8.0, "bl_height_over_laminar": 3.0}
# What is known of the real layer, for comparison, not as a gate: wave-friction formulas give a crest of 7-15 Pa
# for k_s of 2.5-20 d; the turbulent layer is 20-26 mm thick.
EXPECTED = {"crest_bed_shear_pa": (7.0, 15.0), "thickness_mm": (20.0, 26.0)}


def read_layers(path):
    """sedi-post's layers.dat (every layer's horizontal means at every snapshot) as (times (n,), y, dy (m,),
    eps_f, U_fx (n, m), y0): y0 the initial bed top the table's y_rel counts from."""
    lines = open(path).read().splitlines()
    names = [line[2:] for line in lines if line.startswith("# ")][-1].split()
    data = np.loadtxt(path, ndmin=2)
    col = {n: data[:, k] for k, n in enumerate(names)}
    times = np.unique(col["t"])
    m = len(col["t"]) // len(times)
    grid = lambda c: col[c].reshape(len(times), m)  # noqa: E731
    y0 = float(col["y"][0] - col["y_rel"][0])
    return times, grid("y")[0], grid("dy")[0], grid("eps_f"), grid("U_fx"), y0


def layers_of(y, volume):
    """The horizontal layers of cells at heights y (m) with volumes `volume`: (each cell's layer, each layer's
    volume-weighted mean height, each layer's volume); a layer is the cells of one height (to 1e-9 of the span)."""
    y, volume = np.asarray(y, dtype=float), np.asarray(volume, dtype=float)
    span = float(np.ptp(y)) or 1.0
    _, layer = np.unique(np.round(y / span, 9), return_inverse=True)
    layer_volume = np.bincount(layer, weights=volume)
    return layer, np.bincount(layer, weights=volume * y) / layer_volume, layer_volume


def free_stream_period(samples=1000, period=PERIOD):
    """The free stream u(t) sampled evenly over one period (samples at t = k T / samples), for period means."""
    return free_stream(np.arange(samples) / samples * period, period=period)


def period_index(t, period=PERIOD):
    """The period k of the times t: k T < t <= (k + 1) T, to 1e-6 T (sedi-post's)."""
    return (np.ceil(np.asarray(t) / period - 1e-6) - 1).astype(int)


def phase_bin(t, bins, period=PERIOD):
    """The phase bin of the times t, one of `bins` per period: t/T rounded to the nearest 1/bins, modulo 1."""
    return np.round((np.asarray(t) % period) / period * bins).astype(int) % bins


def free_stream(t, u1=U1, u2=U2, period=PERIOD):
    """u(t) = u1 sin(wt) - u2 cos(2wt) (m/s), paper Eq. 7."""
    w = 2 * math.pi / period
    return u1 * np.sin(w * t) - u2 * np.cos(2 * w * t)


def drive_acceleration(t, u1=U1, u2=U2, period=PERIOD):
    """a(t) = du/dt = u1 w cos(wt) + 2 u2 w sin(2wt) (m/s^2), paper Eq. 8."""
    w = 2 * math.pi / period
    return u1 * w * np.cos(w * t) + 2 * u2 * w * np.sin(2 * w * t)


def fraction_above(y, dy, y_bed):
    """The fraction of each layer (centre y, thickness dy) that lies above y_bed."""
    return np.clip((np.asarray(y) + 0.5 * np.asarray(dy) - y_bed) / np.asarray(dy), 0.0, 1.0)


def bed_shear(t, y, dy, eps_f, u, y_bed, u1=U1, u2=U2, period=PERIOD, rho=RHO_F):
    """The bed shear stress tau_b (Pa) by the momentum integral above y_b (module doc), at t_mid = t[1:-1].

    t (n,) times (s); y, dy (m,) layer centres and thicknesses (m); eps_f, u (n, m) the horizontally averaged
    fluid fraction and streamwise fluid velocity (m/s) of each layer at each time."""
    t = np.asarray(t, dtype=float)
    eps_f, u = np.asarray(eps_f, dtype=float), np.asarray(u, dtype=float)
    if len(t) < 3:
        raise ValueError(f"bed_shear needs at least 3 times, got {len(t)}")
    w = np.asarray(dy) * fraction_above(y, dy, y_bed)
    momentum = (eps_f * u) @ w
    t_mid = t[1:-1]
    d_momentum = (momentum[2:] - momentum[:-2]) / (t[2:] - t[:-2])
    # The drive's acceleration as the same central difference of the free stream, so that the two cancel exactly
    # in the free stream: a(t) H and d(u H)/dt are each some 50 times tau_b / rho, and a(t) itself would leave
    # their differencing error, (w dt)^2 / 6 of a(t) H, some 4% of tau_b at T/100 sampling.
    u_free = free_stream(t, u1, u2, period)
    drive = (u_free[2:] - u_free[:-2]) / (t[2:] - t[:-2]) * (eps_f[1:-1] @ w)
    return t_mid, rho * (drive - d_momentum)


def harmonic(t, f, period=PERIOD, order=1):
    """Amplitude and phase (rad) of f's Fourier harmonic `order`, f ~ A sin(order w t + phase), by least squares
    over the samples (with the mean and the other of the first two harmonics fitted beside it)."""
    w = 2 * math.pi / period
    t = np.asarray(t, dtype=float)
    basis = [np.ones_like(t)]
    for k in (1, 2):
        basis += [np.sin(k * w * t), np.cos(k * w * t)]
    coef, *_ = np.linalg.lstsq(np.array(basis).T, np.asarray(f, dtype=float), rcond=None)
    s, c = coef[2 * order - 1], coef[2 * order]
    return math.hypot(s, c), math.atan2(c, s)


def harmonic_lead_deg(t, tau, period=PERIOD):
    """The phase lead (degrees) of tau's first harmonic over u1 sin(wt), from the samples in whole periods (one
    sample short of a whole period counts as whole: bed_shear's central differences lose the series' ends, and
    the least-squares fit does not need the missing one): a laminar Stokes layer gives 45, a rough turbulent
    one 10-28."""
    t, tau = np.asarray(t), np.asarray(tau)
    spacing = (t[-1] - t[0]) / max(len(t) - 1, 1)  # evenly spaced samples cover their span plus one spacing
    whole = math.floor((t[-1] - t[0] + 2 * spacing) / period + 1e-9)
    if whole < 1:
        raise ValueError(f"the phase lead needs a whole period of samples, got {(t[-1] - t[0] + spacing) / period:.3f}")
    keep = t < t[0] + whole * period - 0.5 * spacing
    return math.degrees(harmonic(t[keep], tau[keep], period)[1])


def bl_height(y, u, y_bed, margin=1e-3):
    """Height (m) above y_bed of the first maximum of the profile u(y) going up from the bed that exceeds the
    velocity at the top by `margin` of it (the overshoot of the wave boundary layer at t/T = 0.25: a wiggle
    below the free stream's velocity is not it), refined by the parabola through the three layers around it;
    None when the profile has no such maximum (a layer that fills the whole column has no overshoot)."""
    y, u = np.asarray(y, dtype=float), np.asarray(u, dtype=float)
    above = np.nonzero(y > y_bed)[0]
    free = u[-1] * (1 + margin)
    for i in above[1:-1]:
        if u[i] > free and u[i] >= u[i - 1] and u[i] >= u[i + 1]:
            y0, y1, y2 = y[i - 1], y[i], y[i + 1]
            u0, u1_, u2_ = u[i - 1], u[i], u[i + 1]
            den = (y0 - y1) * (y0 - y2) * (y1 - y2)
            a = (y2 * (u1_ - u0) + y1 * (u0 - u2_) + y0 * (u2_ - u1_)) / den
            b = (y2 * y2 * (u0 - u1_) + y1 * y1 * (u2_ - u0) + y0 * y0 * (u1_ - u2_)) / den
            peak = -b / (2 * a) if a < 0 else y1
            return min(max(peak, y0), y2) - y_bed
    return None


def layer_top(y, u, y_bed, margin=1e-3):
    """Height (m) above y_bed of the lowest layer whose velocity comes within `margin` of the largest above the
    bed: where a profile without an overshoot (bl_height None: the layer fills the column) reaches its free
    stream. None when no layer lies above the bed."""
    y, u = np.asarray(y, dtype=float), np.asarray(u, dtype=float)
    above = np.nonzero(y > y_bed)[0]
    if len(above) == 0:
        return None
    top = u[above].max()
    return float(y[above[np.nonzero(u[above] >= (1 - margin) * top)[0][0]]] - y_bed)


def stokes_layer(y, t, u1=U1, u2=U2, period=PERIOD, nu=NU):
    """The laminar solution over a no-slip wall at y = 0 under the free stream of Eq. 7 (Stokes' second problem,
    one term per harmonic): u = Re[U_k e^{i k w t} (1 - exp(-(1 + i) y / delta_k))], delta_k = sqrt(2 nu / (k w)).
    Returns u (len(t), len(y)) in m/s."""
    w = 2 * math.pi / period
    y, t = np.asarray(y, dtype=float)[None, :], np.asarray(t, dtype=float)[:, None]
    u = np.zeros((t.shape[0], y.shape[1]))
    for k, amplitude in ((1, -1j * u1), (2, -u2 + 0j)):
        delta = math.sqrt(2 * nu / (k * w))
        u += np.real(amplitude * np.exp(1j * k * w * t) * (1 - np.exp(-(1 + 1j) * y / delta)))
    return u


def stokes_shear(t, u1=U1, u2=U2, period=PERIOD, nu=NU, rho=RHO_F):
    """The laminar bed shear stress rho nu du/dy at the wall (Pa): each harmonic leads its free stream by 45
    degrees, with amplitude rho sqrt(k w nu) |U_k|."""
    w = 2 * math.pi / period
    t = np.asarray(t, dtype=float)
    tau = np.zeros_like(t)
    for k, amplitude in ((1, -1j * u1), (2, -u2 + 0j)):
        delta = math.sqrt(2 * nu / (k * w))
        tau += rho * nu * np.real(amplitude * np.exp(1j * k * w * t) * (1 + 1j) / delta)
    return tau
