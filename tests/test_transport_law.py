# SPDX-License-Identifier: GPL-3.0-or-later
"""tools/transport_law.py, the independent transport estimates of scripts/validate's report, against numbers from
outside the code: Ribberink's law at a hand-computed point, Soulsby's (1997) form of Swart's friction factor, the
first-order expansion of mean(u|u|^2) in u2, and the measured net rates of the paper's two cases."""
import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tools"))
import transport_law as tl  # noqa: E402
import wave_bl  # noqa: E402

D1, D2 = 0.27e-3, 0.46e-3


def test_ribberink_law_at_an_excess_shields_number_of_one_and_its_inverse():
    """theta - theta_c = 1: q = 11 sqrt(1.65 g d^3), 196 mm^2/s for d = 0.27 mm; below theta_c nothing moves."""
    scale = math.sqrt(1.65 * 9.81 * D1**3)
    assert tl.ribberink_rate(1.05, D1) == pytest.approx(11 * scale, rel=1e-12)
    assert 11 * scale * 1e6 == pytest.approx(196.3, abs=0.1)
    assert tl.ribberink_rate(-1.05, D1) == pytest.approx(-11 * scale, rel=1e-12)
    assert tl.ribberink_rate(0.04, D1) == 0.0
    assert tl.shields_of_rate(tl.ribberink_rate(2.3, D1), D1) == pytest.approx(2.3, rel=1e-12)
    # the Shields number of 10 Pa on 0.27 mm quartz: 10 / (1650 * 9.81 * 0.27e-3)
    assert tl.shields(10.0, D1) == pytest.approx(2.2883, rel=1e-4)


def test_swart_friction_factor_matches_soulsbys_form():
    """Soulsby (1997, Dynamics of marine sands, Eq. 60a): f_w = 0.00251 exp(5.21 r^-0.19), r = A / k_s; at r = 100
    that is 0.0221 (Swart's own constants give 3% less); capped at 0.3 for a roughness near the orbit's size."""
    u1, period = 1.0, 2 * math.pi  # A = 1 m
    assert tl.swart_friction(0.01, u1, period) == pytest.approx(0.00251 * math.exp(5.21 * 100**-0.19), rel=0.04)
    assert tl.swart_friction(1.0, u1, period) == 0.3


def test_cubic_law_net_over_peak_is_its_closed_form():
    """u|u|^2 = u^3, and for u1 sin(wt) - u2 cos(2wt) only the 3 u1^2 u2 sin^2 cos term survives the period's mean:
    3 u1^2 u2 / 4, its peak (u1 + u2)^3 at the crest (u1 > 4 u2); zero for a pure sine."""
    t = np.arange(20000) / 20000 * 5.0
    assert abs(tl.cubic_net_over_peak(np.sin(2 * math.pi * t / 5.0))) < 1e-12
    closed = 0.75 * 1.06**2 * 0.22 / (1.06 + 0.22) ** 3
    assert tl.cubic_net_over_peak(wave_bl.free_stream(t)) == pytest.approx(closed, rel=1e-9)


@pytest.mark.parametrize("d, measured", [(D1, 56.0), (D2, 45.0)])
def test_wave_friction_estimate_gives_the_measured_net_rates_within_20_percent(d, measured):
    """The paper's cases (u1 = 1.06, u2 = 0.22 m/s, T = 5 s; O'Donoghue & Wright's medium and coarse sand, net
    rates 56 and 45 mm^2/s as the paper cites them): the law under Swart's stress with Nikuradse's k_s = 2.5 d
    (not fitted to these rates) gives 46 and 53, their scale within 20% but not their order (the coarser sand's
    measured rate is the smaller): an estimate of size, which is what the report uses it for."""
    t = np.arange(1000) / 1000 * 5.0
    tau = tl.wave_friction_stress(wave_bl.free_stream(t), tl.KS_OVER_D * d, 1.06, 5.0)
    peak, net = tl.period_estimate(tau, d)
    assert net * 1e6 == pytest.approx(measured, rel=0.2)
    assert net / peak == pytest.approx(0.1, abs=0.03)   # near the u|u|^2 law's 0.088: theta^1.65 ~ |u|^3.3
