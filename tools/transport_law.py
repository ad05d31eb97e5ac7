# SPDX-License-Identifier: GPL-3.0-or-later
"""Independent estimates of oscillatory sheet-flow transport, for scripts/validate's report: a quasi-steady
transport law driven either by the run's own bed shear stress or by a wave-friction formula under the case's
free stream, and the net rate that the run's own peak implies if q(t) follows u|u|^2.

The law is Ribberink's (1998, Coastal Engineering 34, 59-82), calibrated on oscillatory sheet-flow experiments in
tunnels like O'Donoghue & Wright's (the paper's reference data):

    q(t) / sqrt((s - 1) g d^3) = m (|theta(t)| - theta_c)^n sign(theta(t)),   theta = tau_b / ((rho_s - rho) g d)

with m = 11, n = 1.65 and theta_c = 0.05 (the Shields threshold of medium sand, negligible beside sheet flow's
theta of 1-5). The wave-friction stress is quasi-steady, tau_b(t) = rho f_w u(t) |u(t)| / 2, with Swart's (1974)

    f_w = exp(5.213 (k_s / A)^0.194 - 5.977),   A = u1 / w the free stream's orbital amplitude,

for a roughness k_s of a few grain diameters. With Nikuradse's k_s = 2.5 d (KS_OVER_D, not fitted) it gives the
paper's two cases 46 and 53 mm^2/s against the measured 56 and 45 (tests/test_transport_law.py): their scale
within 20% but not their order, and k_s of 1-5 d spans 32-76. Neither estimate includes phase lags (the grains' settling, the plug flow): for medium and
coarse sand at T = 5 s they are small, which is why the law fits these experiments.
"""
import math

import numpy as np

RHO_S, RHO_F, G = 2650.0, 1000.0, 9.81
# Ribberink (1998): q / sqrt((s - 1) g d^3) = RIBBERINK_M (|theta| - RIBBERINK_THETA_C)^RIBBERINK_N
RIBBERINK_M, RIBBERINK_N, RIBBERINK_THETA_C = 11.0, 1.65, 0.05
# the wave-friction estimate's roughness, over d: Nikuradse's grain roughness
KS_OVER_D = 2.5


def shields(tau, d, rho_s=RHO_S, rho=RHO_F, g=G):
    """The Shields number theta = tau / ((rho_s - rho) g d) of a bed shear stress tau (Pa) on grains of d (m)."""
    return np.asarray(tau, dtype=float) / ((rho_s - rho) * g * d)


def flux_scale(d, rho_s=RHO_S, rho=RHO_F, g=G):
    """sqrt((s - 1) g d^3) (m^2/s), the transport rate's scale."""
    return math.sqrt((rho_s / rho - 1) * g * d**3)


def ribberink_rate(theta, d, rho_s=RHO_S, rho=RHO_F, g=G):
    """Ribberink's quasi-steady transport rate (m^2/s, signed as theta) at the Shields number theta."""
    theta = np.asarray(theta, dtype=float)
    excess = np.maximum(np.abs(theta) - RIBBERINK_THETA_C, 0.0)
    return RIBBERINK_M * flux_scale(d, rho_s, rho, g) * excess**RIBBERINK_N * np.sign(theta)


def shields_of_rate(q, d, rho_s=RHO_S, rho=RHO_F, g=G):
    """The Shields number at which Ribberink's law gives the rate |q| (m^2/s): its inverse."""
    return RIBBERINK_THETA_C + (abs(q) / (RIBBERINK_M * flux_scale(d, rho_s, rho, g))) ** (1 / RIBBERINK_N)


def swart_friction(ks, u1, period):
    """Swart's wave friction factor f_w for the roughness ks (m) under a free stream of amplitude u1 (m/s) and
    period `period` (s); f_w is capped at 0.3 as Swart's own fit is for A / k_s above about 1.6."""
    amplitude = u1 * period / (2 * math.pi)
    return min(math.exp(5.213 * (ks / amplitude) ** 0.194 - 5.977), 0.3)


def wave_friction_stress(u, ks, u1, period, rho=RHO_F):
    """The quasi-steady bed shear stress rho f_w u |u| / 2 (Pa) of the free stream u (m/s), Swart's f_w."""
    u = np.asarray(u, dtype=float)
    return 0.5 * rho * swart_friction(ks, u1, period) * u * np.abs(u)


def period_estimate(tau, d):
    """Ribberink's rate over one period from a bed shear stress sampled evenly over it (tau, Pa, any number of
    samples): (its peak, its mean: the net rate), m^2/s."""
    q = ribberink_rate(shields(tau, d), d)
    return float(q.max()), float(q.mean())


def cubic_net_over_peak(u):
    """mean(u |u|^2) / max(u |u|^2) of a free stream sampled evenly over one period: the net rate over the peak
    of a transport that follows u|u|^2 (0.088 for the paper's wave, u1 = 1.06, u2 = 0.22 m/s)."""
    u = np.asarray(u, dtype=float)
    q = u * np.abs(u) ** 2
    return float(q.mean() / q.max())
