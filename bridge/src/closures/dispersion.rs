//! The grains' turbulent dispersion under a RANS closure: the velocity u' of the unresolved eddy each grain is
//! in, added to the resolved fluid velocity it sees.
//!
//! Gosman & Ioannides's (1983, AIAA 83-0143) discrete random walk, as OpenFOAM's `stochasticDispersionRAS`
//! (v1912, src/lagrangian/turbulence) writes it: a grain stays in one eddy for the eddy's lifetime
//!   t_e = min(k / epsilon, c_ps k^(3/2) / (epsilon |U_r|)),
//! the eddy's own time or the time the grain takes to cross it at its slip U_r relative to the velocity it sees
//! (c_ps = 0.16432, OpenFOAM's), and an eddy whose lifetime is shorter than the step is not seen (u' = 0). Each
//! eddy's velocity has independent normal components of variance 2 k / 3, so that <u'.u'> / 2 = k. (OpenFOAM's
//! draws a magnitude sigma |N(0, 1)| along a random direction, whose components have a third of that variance.)
//!
//! Stateless, so that a run continues bit for bit across restarts and does not depend on its decomposition: in
//! place of each grain's clock, every CFD step n is the start of a new eddy of grain `tag` with probability
//! p = dt / t_e, decided by a hash of (seed, tag, n) (a geometric renewal: the eddies last t_e on average), and
//! the grain is in the eddy that started at the last such step s <= n, whose velocity is a hash of (seed, tag, s).
//! The renewal probability is the one at the grain now: where k and epsilon change along its path, the eddy it
//! is in can change with them, which a grain's own clock would not do. The slip of the crossing time is the one
//! relative to the eddy the grain is in, found first with the eddy's own lifetime: that selection favours slow
//! eddies a little (for a grain at the mean fluid velocity with k = 0.04 m^2/s^2, epsilon = 2 m^2/s^3, the
//! components' variance is 0.95 of 2 k / 3).

use crate::geom::Vector3;

/// OpenFOAM's c_ps of the crossing-trajectory lifetime (`stochasticDispersionRAS`).
pub const OPENFOAM_CROSSING_COEFFICIENT: f64 = 0.16432;

/// A renewal further back than this many mean lifetimes is not looked for: its chance is e^-40.
const LOOKBACK_LIFETIMES: f64 = 40.0;

/// The dispersion's settings (`constant/cloudProperties`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dispersion {
    /// the seed of the eddies' random numbers
    pub seed: u64,
    /// c_ps of the crossing-trajectory lifetime
    pub crossing_coefficient: f64,
}

/// The lifetime (s) of an eddy of turbulent kinetic energy `k` (m^2/s^2) and dissipation rate `epsilon`
/// (m^2/s^3) for a grain slipping through it at `slip` (m/s): t_e = min(k / epsilon, c_ps k^(3/2) /
/// (epsilon |U_r|)). Zero without turbulence.
pub fn eddy_lifetime(k: f64, epsilon: f64, slip: f64, crossing_coefficient: f64) -> f64 {
    if !(k > 0.0 && epsilon > 0.0) {
        return 0.0;
    }
    let eddy = k / epsilon;
    if slip > 0.0 {
        eddy.min(crossing_coefficient * k.powf(1.5) / (epsilon * slip))
    } else {
        eddy
    }
}

/// splitmix64's finaliser (Steele, Lea & Flood 2014): a bijection of u64 whose outputs pass BigCrush.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// splitmix64's increment, 2^64 over the golden ratio.
const GOLDEN: u64 = 0x9e37_79b9_7f4a_7c15;

/// A uniform number in [0, 1) from (seed, tag, step, stream): 53 bits of the output number `stream` + 1 of a
/// splitmix64 sequence whose state is a hash of (seed, tag, step). The streams of one key are consecutive
/// outputs, independent even where one is conditioned on (the renewal's stream 0 below p).
fn uniform(seed: u64, tag: i32, step: u64, stream: u64) -> f64 {
    let state = mix(mix(mix(seed.wrapping_add(GOLDEN)) ^ tag as u32 as u64) ^ step);
    let h = mix(state.wrapping_add((stream + 1).wrapping_mul(GOLDEN)));
    (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

impl Dispersion {
    /// The last step s <= `step` at which grain `tag` entered a new eddy, each step being one with probability
    /// `p` in (0, 1]; the run's first step (0) is one.
    fn eddy_start(&self, tag: i32, step: u64, p: f64) -> u64 {
        let lookback = (LOOKBACK_LIFETIMES / p).ceil().min(step as f64) as u64;
        (step - lookback..=step).rev().find(|&s| uniform(self.seed, tag, s, 0) < p).unwrap_or(step - lookback)
    }

    /// The velocity (m/s) of the eddy that started at step `start` for a turbulence of kinetic energy `k`:
    /// components sqrt(2 k / 3) N(0, 1), by Box–Muller.
    fn eddy_velocity(&self, tag: i32, start: u64, k: f64) -> Vector3<f64> {
        let sigma = (2.0 * k / 3.0).sqrt();
        Vector3::from_fn(|i, _| {
            let (u1, u2) =
                (uniform(self.seed, tag, start, 1 + 2 * i as u64), uniform(self.seed, tag, start, 2 + 2 * i as u64));
            sigma * (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
        })
    }

    /// The eddy velocity u' (m/s) that grain `tag` sees at CFD step `step` (counted from the run's first start) of
    /// `dt` (s), in a turbulence `k` (m^2/s^2), `epsilon` (m^2/s^3), with `slip` (m/s) the resolved fluid velocity
    /// at the grain minus its own. The crossing-trajectory lifetime takes the slip relative to the velocity the
    /// grain sees, U_f + u' − u_p: the eddy found with the eddy's own lifetime k / epsilon gives that slip, and
    /// the lifetime with it (never longer) the eddy.
    pub fn velocity(&self, tag: i32, step: u64, dt: f64, k: f64, epsilon: f64, slip: Vector3<f64>) -> Vector3<f64> {
        let lifetime = eddy_lifetime(k, epsilon, 0.0, self.crossing_coefficient);
        if dt >= lifetime {
            return Vector3::zeros();
        }
        let first = self.eddy_velocity(tag, self.eddy_start(tag, step, dt / lifetime), k);
        let lifetime = eddy_lifetime(k, epsilon, (slip + first).norm(), self.crossing_coefficient);
        if dt >= lifetime {
            return Vector3::zeros();
        }
        self.eddy_velocity(tag, self.eddy_start(tag, step, dt / lifetime), k)
    }
}
