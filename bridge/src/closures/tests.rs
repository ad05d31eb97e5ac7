use super::dispersion::{eddy_lifetime, Dispersion, OPENFOAM_CROSSING_COEFFICIENT};
use super::drag::GIDASPOW_SWITCH;
use super::*;
use crate::geom::{sphere_volume, Vector3};

fn water() -> FluidProperties {
    FluidProperties::new(1000.0, 1e-6).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Against the independent script `reference/drag_reference.py` (force form, as printed in the design notes):
/// every law at eps_f on both sides of 0.8 and 0.85 and Re on both sides of 1000.
#[test]
fn drag_laws_match_the_independent_reference() {
    let table = include_str!("reference/drag_reference.txt");
    let mut checked = 0;
    for line in table.lines().filter(|l| !l.starts_with('#')) {
        let f: Vec<&str> = line.split_whitespace().collect();
        let model: DragModel = f[0].parse().unwrap();
        let [eps_f, d, slip, k_ref] = [1, 2, 3, 4].map(|i| f[i].parse::<f64>().unwrap());
        let k = model.coefficient(&water(), d, eps_f, slip);
        assert!(rel(k, k_ref) < 1e-12, "{line}: K = {k}, relative error {}", rel(k, k_ref));
        checked += 1;
    }
    assert_eq!(checked, 5 * 8 * 8 - 8);
}

/// At eps_f = 1, Syamlal–O'Brien's V_r is 1 and C_d is the single-sphere (0.63 + 4.8 / sqrt(Re))^2.
#[test]
fn syamlal_obrien_tends_to_the_single_sphere_law() {
    let fluid = water();
    let d = 0.27e-3;
    for re in [0.1, 1.0, 10.0, 100.0, 1000.0] {
        let slip = re * fluid.nu / d;
        let cd = (0.63 + 4.8 / f64::sqrt(re)).powi(2);
        let k_sphere = 0.75 * cd * fluid.rho * slip / d * sphere_volume(d);
        assert!(rel(DragModel::SyamlalOBrien.coefficient(&fluid, d, 1.0, slip), k_sphere) < 1e-13);
        // and continuously so
        let near = DragModel::SyamlalOBrien.coefficient(&fluid, d, 1.0 - 1e-9, slip);
        assert!(rel(near, k_sphere) < 1e-7, "Re = {re}");
    }
}

/// Gidaspow's law jumps at eps_f = 0.8 (Ergun below, Wen–Yu above), as published; this documents by how much.
#[test]
fn gidaspow_is_discontinuous_at_its_switch() {
    let fluid = water();
    let d = 0.27e-3;
    let below = |slip| DragModel::Gidaspow.coefficient(&fluid, d, GIDASPOW_SWITCH, slip);
    let above = |slip| DragModel::Gidaspow.coefficient(&fluid, d, GIDASPOW_SWITCH + 1e-12, slip);
    // Wen–Yu over Ergun at the switch (the values in drag::gidaspow's documentation): 0.87 at Re = 0.01,
    // 0.94 at Re = 1, 0.62 at Re = 100 and 0.29 at Re = 1000.
    for (re, expected) in [(0.01, 0.871), (1.0, 0.935), (100.0, 0.619), (1000.0, 0.288)] {
        let slip = re * fluid.nu / d;
        let ratio = above(slip) / below(slip);
        assert!((ratio - expected).abs() < 0.001, "Re = {re}: {ratio}");
    }
    // Each branch on its own is continuous.
    let s = 10.0 * fluid.nu / d;
    let k = |e| DragModel::Gidaspow.coefficient(&fluid, d, e, s);
    assert!(rel(k(0.8 - 1e-9), k(0.8)) < 1e-7 && rel(k(0.8 + 1e-9), k(0.8 + 1e-12)) < 1e-7);
}

/// The dilute limit of Gidaspow's beta / eps_s is finite: eps_f = 1 gives Wen–Yu's single sphere.
#[test]
fn gidaspow_is_finite_at_eps_f_one() {
    let fluid = water();
    let (d, slip) = (0.27e-3, 0.05);
    let k1 = DragModel::Gidaspow.coefficient(&fluid, d, 1.0, slip);
    assert!(rel(DragModel::Gidaspow.coefficient(&fluid, d, 1.0 - 1e-10, slip), k1) < 1e-8);
    assert!(rel(k1, DragModel::SchillerNaumann.coefficient(&fluid, d, 1.0, slip)) < 1e-13);
}

/// Every law is finite and positive at zero slip (the products C_d |U_r| are formed without dividing by Re),
/// and at zero slip Schiller–Naumann is Stokes.
#[test]
fn zero_slip_is_finite() {
    let fluid = water();
    for m in DragModel::ALL {
        for eps_f in [0.4, 0.9, 1.0] {
            let k = m.coefficient(&fluid, 1e-4, eps_f, 0.0);
            assert!(k.is_finite() && k > 0.0, "{m:?} at eps_f {eps_f}: {k}");
        }
    }
    let stokes = DragModel::Stokes.coefficient(&fluid, 1e-4, 1.0, 0.0);
    assert!(rel(DragModel::SchillerNaumann.coefficient(&fluid, 1e-4, 1.0, 0.0), stokes) < 1e-14);
    assert!(rel(DragModel::Beetstra.coefficient(&fluid, 1e-4, 1.0, 0.0), stokes) < 1e-14);
}

/// The equation of motion of one sphere settling from rest, m dv/dt = (rho_p − rho_f) V_p g − K(v) v, integrated
/// with classical Runge–Kutta until it stops changing, reaches the root-solved terminal velocity to 1e-6.
#[test]
fn terminal_velocity_by_root_and_by_time_integration_agree() {
    let fluid = water();
    let (d, rho_p, g) = (0.27e-3, 2650.0, 9.81);
    let m = rho_p * sphere_volume(d);
    let weight = (rho_p - fluid.rho) * sphere_volume(d) * g;
    for model in DragModel::ALL {
        for eps_f in [1.0, 0.7] {
            let v_root = model.terminal_velocity(&fluid, d, rho_p, eps_f, g);
            let accel = |v: f64| (weight - model.coefficient(&fluid, d, eps_f, v) * v) / m;
            let tau = m / model.coefficient(&fluid, d, eps_f, 0.0);
            let dt = tau / 100.0;
            let mut v = 0.0;
            for _ in 0..200_000 {
                let k1 = accel(v);
                let k2 = accel(v + 0.5 * dt * k1);
                let k3 = accel(v + 0.5 * dt * k2);
                let k4 = accel(v + dt * k3);
                let dv = dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
                v += dv;
                if dv.abs() < 1e-15 * v {
                    break;
                }
            }
            assert!(rel(v, v_root) < 1e-6, "{model:?}, eps_f {eps_f}: integrated {v}, root {v_root}");
            assert!(v_root > 0.001 && v_root < 0.2, "{model:?}: implausible {v_root} m/s for medium sand");
        }
    }
}

/// A fluid fraction outside (0, 1] at a grain is an error naming the particle.
#[test]
fn grain_forces_reject_fluid_fractions_outside_the_unit_interval() {
    let fluid = water();
    let settings = ClosureSettings {
        drag_model: DragModel::SyamlalOBrien,
        drag: true,
        lift: false,
        lift_coefficient: 1.6,
        buoyancy: false,
        pressure_gradient: false,
        interpolation: crate::mesh::Interpolation::Cell,
        g: [0.0; 3],
    };
    let grains = Grains { tag: &[4, 5, 6], x: &[[0.0; 3]; 3], v: &[[0.0; 3]; 3], d: &[1e-4; 3], cell: &[0, 1, 2] };
    let flow = CellFlow {
        u: &[[0.0; 3]; 3],
        grad_u: &[[[0.0; 3]; 3]; 3],
        grad_p: &[[0.0; 3]; 3],
        ddt_u: &[[0.0; 3]; 3],
        k: &[0.0; 3],
        epsilon: &[0.0; 3],
    };
    let centres = [[0.0; 3]; 3];
    let forces = |eps_f: &[f64]| {
        let at = FluidAtCells {
            flow: &flow,
            centres: &centres,
            eps_f,
            grad_p_seen: &[],
            drive_grad_p: [0.0; 3],
            eddies: None,
        };
        grain_forces(&settings, &fluid, &grains, &at)
    };
    let ok = forces(&[0.5, 0.7, 1.0]).unwrap();
    assert!(ok.held.iter().all(|h| h.drag_coefficient > 0.0));
    for bad in [0.0, 1.2, f64::NAN] {
        let err = forces(&[0.5, bad, 1.0]).unwrap_err().to_string();
        assert_eq!(err.split(" at it").nth(1), Some(" is outside (0, 1]"), "{err}");
        assert!(err.starts_with("particle 5: fluid fraction"), "{err}");
    }
}

/// Saffman lift on a grain lagging a shear flow U = (G y, 0, 0) (vorticity (0, 0, −G)) points up the gradient,
/// with magnitude C_l rho_f nu^0.5 d^2 |U_r| sqrt(G).
#[test]
fn lift_on_a_lagging_grain_in_shear_points_up_the_gradient() {
    let fluid = water();
    let (d, g_shear, u_r) = (0.27e-3, 50.0, 0.02);
    let f = lift(&fluid, 1.6, d, Vector3::new(u_r, 0.0, 0.0), Vector3::new(0.0, 0.0, -g_shear));
    let expected = 1.6 * fluid.rho * fluid.nu.sqrt() * d * d * u_r * g_shear.sqrt();
    assert!(f[0] == 0.0 && f[2] == 0.0 && rel(f[1], expected) < 1e-14, "{f:?}");
    assert_eq!(lift(&fluid, 1.6, d, Vector3::new(u_r, 0.0, 0.0), Vector3::zeros()), Vector3::zeros());
}

/// The pressure-gradient force of a hydrostatic pressure, grad p = rho_f g, is the buoyancy: they must never
/// both be on for the same pressure.
#[test]
fn hydrostatic_pressure_gradient_force_is_buoyancy() {
    let fluid = water();
    let g = [0.0, -9.81, 0.0];
    let grad_p = g.map(|c| fluid.rho * c);
    let (a, b) = (pressure_gradient_force(1e-3, grad_p.into()), buoyancy(&fluid, 1e-3, g.into()));
    assert!((0..3).all(|k| (a[k] - b[k]).abs() <= 1e-15 * b[1].abs()));
    assert!(b[1] > 0.0);
}

#[test]
fn fluid_properties_must_be_positive() {
    assert!(FluidProperties::new(1000.0, 1e-6).is_ok());
    let msg = FluidProperties::new(1000.0, -1e-6).unwrap_err().to_string();
    assert!(msg.contains("transportProperties: entry 'nu'"), "{msg}");
}

/// A c_ps so large that the eddy's lifetime is its own, k / epsilon, whatever the slip: the eddies' statistics
/// alone.
const NO_CROSSING: f64 = 1e12;

/// Gosman & Ioannides's eddy velocity has independent normal components of variance 2 k / 3, so that
/// <u'.u'> / 2 = k, and no mean: over 40,000 grains at one step, each component's mean within 4 standard errors
/// of 0, its variance within 4% of 2 k / 3 (the standard error of a variance of n normals is sqrt(2 / n), 0.7%),
/// the correlation between components below 0.02, and the kurtosis a normal's 3 within 0.15.
#[test]
fn eddy_velocities_are_normal_with_variance_two_thirds_of_k() {
    let dispersion = Dispersion { seed: 7, crossing_coefficient: NO_CROSSING };
    let (k, epsilon, dt, n) = (0.04, 2.0, 1e-4, 40_000);
    let u: Vec<Vector3<f64>> =
        (1..=n).map(|tag| dispersion.velocity(tag, 1234, dt, k, epsilon, Vector3::zeros())).collect();
    let variance = 2.0 * k / 3.0;
    for c in 0..3 {
        let mean = u.iter().map(|v| v[c]).sum::<f64>() / n as f64;
        assert!(mean.abs() < 4.0 * (variance / n as f64).sqrt(), "component {c}: mean {mean}");
        let var = u.iter().map(|v| v[c] * v[c]).sum::<f64>() / n as f64;
        assert!(rel(var, variance) < 0.04, "component {c}: variance {var} against {variance}");
        let kurtosis = u.iter().map(|v| v[c].powi(4)).sum::<f64>() / n as f64 / (var * var);
        assert!((kurtosis - 3.0).abs() < 0.15, "component {c}: kurtosis {kurtosis}");
        let next = (c + 1) % 3;
        let corr = u.iter().map(|v| v[c] * v[next]).sum::<f64>() / n as f64 / variance;
        assert!(corr.abs() < 0.02, "components {c} and {next}: correlation {corr}");
    }
}

/// A grain's eddies start as a Poisson process of rate p = dt / t_e per CFD step: over 20,000 steps the fraction
/// of steps at which its eddy velocity changes (of 20 grains) is 1 − e^-p within 3% (its standard error 0.7%),
/// and the correlation of u'_x over m steps,
/// averaged over 2,000 grains, is the chance of no start in m steps, e^(−p m), within 0.03. The same inputs give
/// the same eddy to the bit (a restarted run continues as it went), another grain or seed another.
#[test]
fn a_grain_keeps_its_eddy_for_a_geometric_lifetime() {
    let dispersion = Dispersion { seed: 3, crossing_coefficient: NO_CROSSING };
    let (k, epsilon, dt) = (0.04, 2.0, 1e-3); // t_e = k / epsilon = 0.02 s: p = 0.05
    let p = dt * epsilon / k;
    let at = |tag: i32, step: u64| dispersion.velocity(tag, step, dt, k, epsilon, Vector3::zeros());
    let changes: usize = (1..=20).map(|tag| (1..20_000u64).filter(|&s| at(tag, s) != at(tag, s - 1)).count()).sum();
    let changing = 1.0 - (-p).exp();
    assert!(rel(changes as f64 / (20.0 * 19_999.0), changing) < 0.03, "{changes} changes in 20 x 19,999 steps");
    for m in [1u64, 10, 40] {
        let (mut product, mut square) = (0.0, 0.0);
        for tag in 1..=2000 {
            for start in [500u64, 5000, 9000] {
                let (a, b) = (at(tag, start)[0], at(tag, start + m)[0]);
                product += a * b;
                square += a * a;
            }
        }
        let expected = (-p * m as f64).exp();
        assert!((product / square - expected).abs() < 0.03, "lag {m}: {} against {expected}", product / square);
    }
    assert_eq!(at(5, 777), at(5, 777));
    assert_ne!(at(5, 777), at(6, 777));
    let other = Dispersion { seed: 4, ..dispersion };
    assert_ne!(at(5, 777), other.velocity(5, 777, dt, k, epsilon, Vector3::zeros()));
}

/// OpenFOAM's lifetime: min(k / epsilon, c_ps k^(3/2) / (epsilon |U_r|)); an eddy shorter than the step, and a
/// fluid without turbulence, give no eddy velocity; a grain slipping fast through the eddies changes eddy at
/// the rate dt / (its crossing time) per step, within 10%.
#[test]
fn eddy_lifetime_is_openfoams_and_an_eddy_shorter_than_the_step_is_not_seen() {
    let c = OPENFOAM_CROSSING_COEFFICIENT;
    assert_eq!(eddy_lifetime(0.04, 2.0, 0.0, c), 0.02);
    assert!(rel(eddy_lifetime(0.04, 2.0, 1.0, c), c * 0.008 / 2.0) < 1e-15);
    assert_eq!(eddy_lifetime(0.0, 2.0, 1.0, c), 0.0);
    let dispersion = Dispersion { seed: 0, crossing_coefficient: c };
    assert_eq!(dispersion.velocity(1, 10, 0.02, 0.04, 2.0, Vector3::zeros()), Vector3::zeros());
    assert_eq!(dispersion.velocity(1, 10, 1e-3, 0.0, 0.0, Vector3::zeros()), Vector3::zeros());
    let changes = |slip: f64| {
        let at = |s: u64| dispersion.velocity(2, s, 1e-4, 0.04, 2.0, Vector3::new(slip, 0.0, 0.0));
        (1..20_000u64).filter(|&s| at(s) != at(s - 1)).count() as f64 / 19_999.0
    };
    // slipping at 2 m/s (|U_r| = 2 m/s give or take the eddy's 0.16): the crossing time 3.3e-4 s, p = 0.30 per
    // step, and a change at 1 − e^-p of the steps
    let crossing = 1.0 - (-1e-4 / eddy_lifetime(0.04, 2.0, 2.0, c)).exp();
    let (slow, fast) = (changes(0.0), changes(2.0));
    assert!(rel(fast, crossing) < 0.1 && fast > 5.0 * slow, "{slow} and {fast} changes a step, {crossing} expected");
}
