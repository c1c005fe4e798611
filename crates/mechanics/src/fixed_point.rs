//! Accelerated fixed-point updates `x <- x + r(x)`, shared by the layers that iterate a map to
//! its fixed point: the contact multipliers (`lambda <- t(lambda)`, Uzawa) and the unloaded
//! reference (`X <- X + (x* - x(X))`, Sellier).
//!
//! A [`Mixer`] keeps the last iterates `x_i` and their residuals `r_i = g(x_i) - x_i` and
//! returns the next iterate ([`Acceleration`]). The map is a black box: only its values are
//! used, so a map with kinks (a contact status that switches) still gets a well-defined update;
//! [`Mixer::reset`] forgets the history when the map itself changes (a new load step, a new
//! penalty).

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Default Anderson depth: 5 previous iterates.
pub const DEFAULT_ANDERSON_DEPTH: usize = 5;

/// Largest Anderson depth accepted by the settings that expose one.
pub const MAX_ANDERSON_DEPTH: usize = 20;

/// Why an [`Acceleration`] is invalid (the reason settings errors give).
pub const INVALID_ANDERSON_DEPTH: &str = "an Anderson depth must be between 1 and 20";
const _: () = assert!(
    MAX_ANDERSON_DEPTH == 20,
    "INVALID_ANDERSON_DEPTH names the range"
);

/// How a fixed-point update is accelerated.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Acceleration {
    /// The plain update `x_{k+1} = x_k + r_k`.
    None,
    /// Aitken's dynamic relaxation `x_{k+1} = x_k + omega_k r_k`,
    /// `omega_k = -omega_{k-1} r_{k-1} . (r_k - r_{k-1}) / |r_k - r_{k-1}|^2`.
    Aitken,
    /// Anderson (type II) mixing over the last `depth` residual differences: with
    /// `dR = [r_{i+1} - r_i]`, `dX = [x_{i+1} - x_i]`, `gamma = argmin |r_k - dR gamma|`,
    /// `x_{k+1} = x_k + r_k - (dX + dR) gamma` (a multisecant quasi-Newton update).
    Anderson {
        /// Number of previous iterates used (1 to [`MAX_ANDERSON_DEPTH`]).
        depth: usize,
    },
}

impl Default for Acceleration {
    fn default() -> Self {
        Acceleration::Anderson {
            depth: DEFAULT_ANDERSON_DEPTH,
        }
    }
}

impl Acceleration {
    /// Whether the parameters are in range (an Anderson depth of 1 to [`MAX_ANDERSON_DEPTH`]).
    pub fn is_valid(&self) -> bool {
        match *self {
            Acceleration::Anderson { depth } => (1..=MAX_ANDERSON_DEPTH).contains(&depth),
            Acceleration::None | Acceleration::Aitken => true,
        }
    }
}

/// The update rule with its memory of past iterates.
#[derive(Clone, Debug)]
pub struct Mixer {
    acceleration: Acceleration,
    omega: f64,
    xs: Vec<DVector<f64>>,
    rs: Vec<DVector<f64>>,
}

impl Mixer {
    /// A mixer with no history.
    pub fn new(acceleration: Acceleration) -> Self {
        Self {
            acceleration,
            omega: 1.0,
            xs: Vec::new(),
            rs: Vec::new(),
        }
    }

    /// The acceleration it applies.
    pub fn acceleration(&self) -> Acceleration {
        self.acceleration
    }

    /// Aitken's current relaxation factor (1 for the other rules).
    pub fn omega(&self) -> f64 {
        self.omega
    }

    /// Forget the history (the map changed).
    pub fn reset(&mut self) {
        self.xs.clear();
        self.rs.clear();
        self.omega = 1.0;
    }

    /// The next iterate from the current one `x` and its residual `r = g(x) - x`.
    pub fn next(&mut self, x: DVector<f64>, r: DVector<f64>) -> DVector<f64> {
        let out = match self.acceleration {
            Acceleration::None => &x + &r,
            Acceleration::Aitken => {
                if let Some(r_old) = self.rs.last() {
                    let dr = &r - r_old;
                    let den = dr.norm_squared();
                    if den > 0.0 {
                        self.omega = -self.omega * r_old.dot(&dr) / den;
                    }
                }
                &x + &r * self.omega
            }
            Acceleration::Anderson { depth } => anderson(&self.xs, &self.rs, &x, &r, depth),
        };
        self.xs.push(x);
        self.rs.push(r);
        let keep = match self.acceleration {
            Acceleration::Anderson { depth } => depth + 1,
            _ => 1,
        };
        if self.xs.len() > keep {
            self.xs.remove(0);
            self.rs.remove(0);
        }
        out
    }
}

/// One Anderson (type II) step from the stored iterates; the plain update when there are none
/// or the least-squares problem has no solution.
fn anderson(
    xs: &[DVector<f64>],
    rs: &[DVector<f64>],
    x: &DVector<f64>,
    r: &DVector<f64>,
    depth: usize,
) -> DVector<f64> {
    let m = xs.len().min(depth);
    if m == 0 {
        return x + r;
    }
    let start = xs.len() - m;
    let n = x.len();
    let mut dr = DMatrix::zeros(n, m);
    let mut dx = DMatrix::zeros(n, m);
    for j in 0..m {
        let (x0, r0) = (&xs[start + j], &rs[start + j]);
        let (x1, r1) = if start + j + 1 < xs.len() {
            (&xs[start + j + 1], &rs[start + j + 1])
        } else {
            (x, r)
        };
        dr.set_column(j, &(r1 - r0));
        dx.set_column(j, &(x1 - x0));
    }
    let svd = dr.clone().svd(true, true);
    let gamma = match svd.solve(r, 1e-12 * svd.singular_values.max()) {
        Ok(g) => g,
        Err(_) => return x + r,
    };
    x + r - (dx + dr) * gamma
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The linear map `g(x) = A x + b` with contraction factors 0.9 and 0.5: the plain update
    /// contracts the slow mode 0.9 per step; Anderson with depth >= 2 solves a 2-d affine
    /// fixed point exactly in 3 steps; Aitken, a scalar relaxation, lies between.
    fn iterate(acceleration: Acceleration, steps: usize) -> f64 {
        let a = DMatrix::from_row_slice(2, 2, &[0.9, 0.0, 0.0, 0.5]);
        let b = DVector::from_vec(vec![1.0, 1.0]);
        let fixed = DVector::from_vec(vec![10.0, 2.0]);
        let mut mixer = Mixer::new(acceleration);
        let mut x = DVector::zeros(2);
        for _ in 0..steps {
            let r = &a * &x + &b - &x;
            x = mixer.next(x, r);
        }
        (x - fixed).norm()
    }

    #[test]
    fn anderson_solves_an_affine_two_mode_map_in_three_steps() {
        let plain = iterate(Acceleration::None, 3);
        let anderson = iterate(Acceleration::default(), 3);
        assert!(plain > 2.0, "plain error {plain}");
        assert!(anderson < 1e-10, "anderson error {anderson}");
    }

    #[test]
    fn aitken_beats_the_plain_update_on_a_slow_mode() {
        let plain = iterate(Acceleration::None, 10);
        let aitken = iterate(Acceleration::Aitken, 10);
        assert!(aitken < 0.5 * plain, "aitken {aitken} plain {plain}");
    }

    #[test]
    fn reset_forgets_the_history() {
        let mut mixer = Mixer::new(Acceleration::default());
        let x = DVector::from_vec(vec![1.0]);
        let _ = mixer.next(x.clone(), DVector::from_vec(vec![0.5]));
        mixer.reset();
        let next = mixer.next(x, DVector::from_vec(vec![0.25]));
        assert_eq!(next[0], 1.25);
    }

    #[test]
    fn depths_outside_one_to_twenty_are_invalid() {
        assert!(!Acceleration::Anderson { depth: 0 }.is_valid());
        assert!(!Acceleration::Anderson { depth: 21 }.is_valid());
        assert!(Acceleration::Anderson { depth: 20 }.is_valid());
        assert!(Acceleration::None.is_valid() && Acceleration::Aitken.is_valid());
    }
}
