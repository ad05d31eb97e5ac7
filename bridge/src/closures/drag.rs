//! Drag laws. Each gives the implicit coefficient K (kg/s) of one particle, with the drag force
//! f = K (U_f − u_p), as a function of the fluid's density rho_f (kg/m^3) and viscosity mu = rho_f nu (Pa s), the
//! particle diameter d (m), the fluid fraction eps_f (−) and the slip speed |U_r| = |U_f − u_p| (m/s).
//!
//! V_p = pi d^3 / 6. Every law is finite as |U_r| → 0: the products C_d |U_r| are formed without dividing by Re.

use std::f64::consts::PI;

fn volume(d: f64) -> f64 {
    PI * d * d * d / 6.0
}

/// Stokes: f = 3 pi mu d U_r, so K = 3 pi mu d (isolated sphere, Re << 1).
pub fn stokes(mu: f64, d: f64) -> f64 {
    3.0 * PI * mu * d
}

/// Schiller & Naumann (1933), an isolated sphere: Re = d |U_r| / nu,
/// C_d = 24 (1 + 0.15 Re^0.687) / Re for Re < 1000 and 0.44 above, f = (pi d^2 / 8) C_d rho_f |U_r| U_r.
pub fn schiller_naumann(rho: f64, mu: f64, d: f64, slip: f64) -> f64 {
    let nu = mu / rho;
    let re = d * slip / nu;
    // C_d |U_r|, with 24 / Re |U_r| = 24 nu / d
    let cd_u = if re < 1000.0 { 24.0 * nu / d * (1.0 + 0.15 * re.powf(0.687)) } else { 0.44 * slip };
    PI * d * d / 8.0 * cd_u * rho
}

/// Syamlal & O'Brien, in the form of MFIX and SediFoam: Re = d |U_r| / nu (without eps_f), A = eps_f^4.14,
/// B = 0.8 eps_f^1.28 if eps_f <= 0.85 else eps_f^2.65,
/// V_r = 0.5 (A − 0.06 Re + sqrt((0.06 Re)^2 + 0.12 Re (2B − A) + A^2)),
/// C_d = (0.63 + 4.8 sqrt(V_r / Re))^2, f = C V_p U_r with C = 0.75 C_d rho_f |U_r| eps_f / (d V_r^2).
/// At eps_f = 1, V_r = 1 and C_d is the single-sphere (0.63 + 4.8 / sqrt(Re))^2.
pub fn syamlal_obrien(rho: f64, mu: f64, d: f64, eps_f: f64, slip: f64) -> f64 {
    let nu = mu / rho;
    let re = d * slip / nu;
    let ln_eps = eps_f.ln();
    let a = (4.14 * ln_eps).exp();
    let b = if eps_f <= 0.85 { 0.8 * (1.28 * ln_eps).exp() } else { (2.65 * ln_eps).exp() };
    let r = 0.06 * re;
    let v_r = 0.5 * (a - r + (r * r + 0.12 * re * (2.0 * b - a) + a * a).sqrt());
    // C_d |U_r| = (0.63 sqrt(Re) + 4.8 sqrt(V_r))^2 / Re |U_r| = (0.63 sqrt(Re) + 4.8 sqrt(V_r))^2 nu / d
    let s = 0.63 * re.sqrt() + 4.8 * v_r.sqrt();
    let cd_u = s * s * nu / d;
    0.75 * cd_u * rho * eps_f / (d * v_r * v_r) * volume(d)
}

/// Di Felice (1994): Re = eps_f d |U_r| / nu, C_d = (0.63 + 4.8 / sqrt(Re))^2,
/// chi = 3.7 − 0.65 exp(−(1.5 − log10 Re)^2 / 2), f = (pi d^2 / 8) C_d rho_f eps_f^(2 − chi) |U_r| U_r.
pub fn di_felice(rho: f64, mu: f64, d: f64, eps_f: f64, slip: f64) -> f64 {
    let nu = mu / rho;
    let re = eps_f * d * slip / nu;
    // C_d |U_r| = (0.63 sqrt(Re) + 4.8)^2 / Re |U_r| = (0.63 sqrt(Re) + 4.8)^2 nu / (eps_f d)
    let s = 0.63 * re.sqrt() + 4.8;
    let cd_u = s * s * nu / (eps_f * d);
    let l = 1.5 - re.log10();
    let chi = 3.7 - 0.65 * (-0.5 * l * l).exp();
    PI * d * d / 8.0 * cd_u * rho * eps_f.powf(2.0 - chi)
}

/// The fluid fraction at which Gidaspow's law switches from Ergun to Wen–Yu.
pub const GIDASPOW_SWITCH: f64 = 0.8;

/// Gidaspow (1994): the exchange coefficient beta of Ergun (1952) for eps_f <= 0.8,
/// beta = 150 eps_s^2 mu / (eps_f d^2) + 1.75 eps_s rho_f |U_r| / d, and of Wen & Yu (1966) above,
/// beta = 0.75 C_d eps_s eps_f rho_f |U_r| eps_f^(−2.65) / d with C_d = 24 (1 + 0.15 Re_e^0.687) / Re_e for
/// Re_e = eps_f Re < 1000 and 0.44 above, Re = d |U_r| / nu; f = beta V_p U_r / eps_s.
///
/// The law is discontinuous at eps_f = 0.8, as in MFIX's and SediFoam's implementations, and is kept as
/// published: just above the switch, Wen–Yu gives 0.87 of Ergun's drag at Re = 0.01, 0.94 at Re = 1, 0.62 at
/// Re = 100 and 0.29 at Re = 1000 (d = 0.27 mm in water; see the tests).
pub fn gidaspow(rho: f64, mu: f64, d: f64, eps_f: f64, slip: f64) -> f64 {
    let eps_s = 1.0 - eps_f;
    // beta / eps_s, so that the dilute limit eps_s → 0 stays finite
    let beta_per_eps_s = if eps_f <= GIDASPOW_SWITCH {
        150.0 * eps_s * mu / (eps_f * d * d) + 1.75 * rho * slip / d
    } else {
        let nu = mu / rho;
        let re_e = eps_f * d * slip / nu;
        // C_d |U_r| = 24 (1 + 0.15 Re_e^0.687) / Re_e |U_r| = 24 (1 + ...) nu / (eps_f d)
        let cd_u = if re_e < 1000.0 { 24.0 * nu / (eps_f * d) * (1.0 + 0.15 * re_e.powf(0.687)) } else { 0.44 * slip };
        0.75 * cd_u * eps_f * rho * eps_f.powf(-2.65) / d
    };
    beta_per_eps_s * volume(d)
}

/// Beetstra, van der Hoef & Kuipers (2007), as MFIX's BVK: Re = eps_f d |U_r| / nu,
/// F = 10 eps_s / eps_f^2 + eps_f^2 (1 + 1.5 sqrt(eps_s))
///     + 0.413 Re / (24 eps_f^2) (1/eps_f + 3 eps_f eps_s + 8.4 Re^(−0.343)) / (1 + 10^(3 eps_s) Re^(−(1 + 4 eps_s)/2)),
/// f = 3 pi mu d eps_f F U_r.
pub fn beetstra(rho: f64, mu: f64, d: f64, eps_f: f64, slip: f64) -> f64 {
    let nu = mu / rho;
    let eps_s = 1.0 - eps_f;
    let re = eps_f * d * slip / nu;
    let e2 = eps_f * eps_f;
    let inertial = if re > 0.0 {
        0.413 * re / (24.0 * e2) * (1.0 / eps_f + 3.0 * eps_f * eps_s + 8.4 * re.powf(-0.343))
            / (1.0 + 10f64.powf(3.0 * eps_s) * re.powf(-0.5 * (1.0 + 4.0 * eps_s)))
    } else {
        0.0 // the term vanishes like Re^(1.157 + 2 eps_s)
    };
    let f = 10.0 * eps_s / e2 + e2 * (1.0 + 1.5 * eps_s.sqrt()) + inertial;
    3.0 * PI * mu * d * eps_f * f
}
