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
//! place of each grain's clock, its eddies start at the points of a Poisson process of rate p = dt / t_e per CFD
//! step (the eddies last t_e on average, exponentially distributed), drawn by hashes of (seed, tag): the steps
//! fall into blocks of B steps, B the power of two at or above 1 / p, and block b holds a Poisson(p B) number of
//! starts at uniform steps, all hashes of (seed, tag, B, b). The grain is in the eddy of the last start s <= n,
//! whose velocity is a hash of (seed, tag, s): found within two blocks on average whatever p, at a handful of
//! hashes. The rate is the one at the grain now: where k and epsilon change along its path, the eddy it is in
//! can change with them, which a grain's own clock would not do. The slip of the crossing time is the one
//! relative to the eddy the grain is in, found first with the eddy's own lifetime: that selection favours slow
//! eddies a little (for a grain at the mean fluid velocity with k = 0.04 m^2/s^2, epsilon = 2 m^2/s^3, the
//! components' variance is 0.95 of 2 k / 3).

use crate::geom::Vector3;

/// OpenFOAM's c_ps of the crossing-trajectory lifetime (`stochasticDispersionRAS`).
pub const OPENFOAM_CROSSING_COEFFICIENT: f64 = 0.16432;

/// The streams of the hashes: the eddy velocities' four (two Box–Muller pairs) from 1, a block's start count and
/// its starts' steps from [`BLOCK_STREAMS`].
const BLOCK_STREAMS: u64 = 5;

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
        eddy.min(crossing_coefficient * k * k.sqrt() / (epsilon * slip))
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
    /// The last step s <= `step` at which grain `tag` entered a new eddy, the eddies starting at the rate `p` in
    /// (0, 1] per step (see the module's notes); the run's first step (0) is a start.
    fn eddy_start(&self, tag: i32, step: u64, p: f64) -> u64 {
        let size = ((1.0 / p).ceil().min(2f64.powi(62)) as u64).next_power_of_two();
        let level = size.trailing_zeros();
        let mean = p * size as f64;
        let none = (-mean).exp();
        let mut block = step / size;
        loop {
            // the block's starts: a Poisson(p B) count by inversion, then each one's step in the block
            let key = (block << 6) | u64::from(level);
            let u = uniform(self.seed, tag, key, BLOCK_STREAMS);
            let (mut count, mut term) = (0u64, none);
            let mut cumulative = term;
            while u >= cumulative && count < 64 {
                count += 1;
                term *= mean / count as f64;
                cumulative += term;
            }
            let last_allowed = if block == step / size { step - block * size } else { size - 1 };
            let latest = (0..count)
                .map(|j| (uniform(self.seed, tag, key, BLOCK_STREAMS + 1 + j) * size as f64) as u64)
                .filter(|&offset| offset <= last_allowed)
                .max();
            if let Some(offset) = latest {
                return block * size + offset;
            }
            if block == 0 {
                return 0;
            }
            block -= 1;
        }
    }

    /// The velocity (m/s) of the eddy that started at step `start` for a turbulence of kinetic energy `k`:
    /// components sqrt(2 k / 3) N(0, 1), by Box–Muller (two pairs of uniforms, both of the first pair's normals).
    fn eddy_velocity(&self, tag: i32, start: u64, k: f64) -> Vector3<f64> {
        let sigma = (2.0 * k / 3.0).sqrt();
        let normals = |pair: u64| {
            let (u1, u2) = (uniform(self.seed, tag, start, 1 + 2 * pair), uniform(self.seed, tag, start, 2 + 2 * pair));
            let (sin, cos) = (std::f64::consts::TAU * u2).sin_cos();
            let r = sigma * (-2.0 * (1.0 - u1).ln()).sqrt();
            (r * cos, r * sin)
        };
        let ((x, y), (z, _)) = (normals(0), normals(1));
        Vector3::new(x, y, z)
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
        let first_start = self.eddy_start(tag, step, dt / lifetime);
        let first = self.eddy_velocity(tag, first_start, k);
        let lifetime = eddy_lifetime(k, epsilon, (slip + first).norm(), self.crossing_coefficient);
        if dt >= lifetime {
            return Vector3::zeros();
        }
        match self.eddy_start(tag, step, dt / lifetime) {
            start if start == first_start => first,
            start => self.eddy_velocity(tag, start, k),
        }
    }
}
