//! PCM deposition of the particles' quantities into their cells, and the fluid fraction that their (smoothed)
//! solid fraction leaves.

use crate::error::{BridgeError, Result};

/// Add `amount[i]` to the cell `cells[i]` (PCM deposition of an extensive quantity: volume, momentum, force).
/// Particles with no cell on this rank (`cells[i] < 0`) are skipped.
pub fn deposit(cells: &[i32], amount: &[f64], out: &mut [f64]) {
    for (&c, &a) in cells.iter().zip(amount) {
        if c >= 0 {
            out[c as usize] += a;
        }
    }
}

/// PCM deposition of a vector quantity (momentum, force): `amount[i]` added to the cell `cells[i]`.
pub fn deposit_vector(cells: &[i32], amount: &[[f64; 3]], out: &mut [[f64; 3]]) {
    for (&c, a) in cells.iter().zip(amount) {
        if c >= 0 {
            let o = &mut out[c as usize];
            for k in 0..3 {
                o[k] += a[k];
            }
        }
    }
}

/// The fluid fraction eps_f = 1 − min(eps_s, max_alpha) of each cell. The solid fraction is capped at
/// `max_alpha` (SediFoam's `maxPossibleAlpha`), so that eps_f never falls below 1 − max_alpha where smoothing
/// or a coarse mesh packs more particle volume into a cell than a packing can hold; eps_f stays in (0, 1].
/// The smoothing leaves errors of either sign where the field is nearly zero: backward Euler's iterative solution,
/// of the order of its tolerance times the field's size; the Chebyshev series, no less than −tolerance times the
/// largest deposit (`chebyshev`'s bound). Values down to −`noise` count as zero; a more negative or non-finite
/// eps_s is an error naming the cell.
pub fn fluid_fraction(eps_s: &[f64], max_alpha: f64, noise: f64, eps_f: &mut [f64]) -> Result<()> {
    if !(max_alpha > 0.0 && max_alpha < 1.0) {
        return Err(BridgeError::Dictionary {
            file: crate::error::CLOUD_PROPERTIES.into(),
            entry: "maxPossibleAlpha".into(),
            message: format!("{max_alpha} is not in (0, 1)"),
        });
    }
    for (i, (e, f)) in eps_s.iter().zip(eps_f.iter_mut()).enumerate() {
        if !(e.is_finite() && *e >= -noise) {
            return Err(BridgeError::Numerical(format!("cell {i}: solid fraction {e} is not a non-negative number")));
        }
        *f = 1.0 - e.clamp(0.0, max_alpha);
    }
    Ok(())
}
