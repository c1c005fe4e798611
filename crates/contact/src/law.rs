//! The contact law at one enforcement point: augmented-Lagrangian normal contact and Coulomb
//! friction (Alart-Curnier), with the consistent linearisation of the stick, slip and open
//! branches.
//!
//! # Formulation (per reference area, SI: Pa)
//!
//! With the plate's unit normal `n` (plate to body), the gap `g = n . (x - p(lambda))` [m], the
//! tangential projector `P_T = I - n n^T`, the point's position `x_old` at the start of the load
//! step, and the multipliers `lambda_N` [Pa] and `lambda_T` (a tangential vector, Pa):
//!
//! ```text
//! t_N  = <lambda_N - eps_N g>                               (open when <= 0)
//! t_T* = lambda_T - eps_T P_T (x - x_old)                   (trial tangential traction)
//! t_T  = t_T*                       if |t_T*| <= mu t_N     (stick)
//!      = mu t_N t_T* / |t_T*|       otherwise               (slip)
//! ```
//!
//! The traction on the body is `t_N n + t_T`. The multipliers are augmented (Uzawa,
//! `lambda <- t`) until they stop changing: at that fixed point `g = 0` wherever `t_N > 0`
//! (normal) and `P_T (x - x_old) = 0` wherever `|t_T| < mu t_N` (exact stick), with
//! `t_T = -mu t_N` along the slip otherwise. This is the Alart-Curnier complementarity function
//! solved by Uzawa: the converged result does not depend on `eps_N` or `eps_T`; they set the
//! convergence rate only. The change of the multipliers divided by the penalty, `|Delta
//! lambda_N| / eps_N` (the penetration) and `|Delta lambda_T| / eps_T` (the residual stick slip),
//! measures how far a state is from that fixed point, in metres.
//!
//! Linearisation `K = -d(t_N n + t_T)/dx` [Pa/m]: open `0`; normal `eps_N n n^T`; stick
//! `+ eps_T P_T`; slip `+ mu t_N eps_T / |t_T*| (P_T - tau tau^T) + mu eps_N tau n^T`
//! (`tau = t_T*/|t_T*|`). The last term is not symmetric.

use crate::plate::Plate;
use crate::points::PointStatus;
use nalgebra::{Matrix3, Vector3};

/// Relative margin below the Coulomb limit under which a trial traction sticks.
const AT_LIMIT: f64 = 1e-10;

/// Penalties of the law \[Pa/m\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Penalties {
    /// Normal penalty `eps_N`.
    pub normal: f64,
    /// Tangential (stick) penalty `eps_T`.
    pub tangential: f64,
    /// Whether the slip linearisation keeps its non-symmetric term.
    pub consistent_slip: bool,
}

/// The state a point's law needs: multipliers and the start-of-step position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PointInput {
    /// Normal multiplier \[Pa\].
    pub lambda_n: f64,
    /// Tangential multiplier \[Pa\].
    pub lambda_t: Vector3<f64>,
    /// Position at the start of the step \[m\].
    pub x_old: Vector3<f64>,
}

/// The law's answer at one point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PointResponse {
    /// Open, stick or slip.
    pub status: PointStatus,
    /// Gap \[m\].
    pub gap: f64,
    /// Normal traction `t_N >= 0` \[Pa\].
    pub t_n: f64,
    /// Tangential traction on the body \[Pa\].
    pub t_t: Vector3<f64>,
    /// Energy density of the normal part `(t_N^2 - lambda_N^2) / (2 eps_N)` \[J/m^2\] (the
    /// tangential part is path-dependent and has none).
    pub energy: f64,
    /// Tangential slip of the step `|P_T (x - x_old)|` \[m\].
    pub slip: f64,
}

impl PointResponse {
    /// The traction on the body `t_N n + t_T` \[Pa\].
    pub fn traction(&self, plate: &Plate) -> Vector3<f64> {
        plate.n * self.t_n + self.t_t
    }
}

/// Evaluate the law at position `x` against `plate` at load factor `lambda`; with `tangent`,
/// also `K = -d traction / dx`.
pub(crate) fn respond(
    plate: &Plate,
    lambda: f64,
    x: &Vector3<f64>,
    input: &PointInput,
    eps: &Penalties,
    tangent: Option<&mut Matrix3<f64>>,
) -> PointResponse {
    let gap = plate.gap(x, lambda);
    let slip_vec = plate.tangential(&(x - input.x_old));
    let mut out = PointResponse {
        status: PointStatus::Open,
        gap,
        t_n: 0.0,
        t_t: Vector3::zeros(),
        energy: 0.0,
        slip: slip_vec.norm(),
    };
    let tn = input.lambda_n - eps.normal * gap;
    if tn <= 0.0 || !plate.covers(x, lambda) {
        return out;
    }
    out.t_n = tn;
    out.energy = (tn * tn - input.lambda_n * input.lambda_n) / (2.0 * eps.normal);
    out.status = PointStatus::Stick;
    let nn = plate.n * plate.n.transpose();
    let mut k = nn * eps.normal;
    if plate.friction > 0.0 {
        let pt = Matrix3::identity() - nn;
        let trial = plate.tangential(&input.lambda_t) - slip_vec * eps.tangential;
        let limit = plate.friction * tn;
        let norm = trial.norm();
        // a trial traction at the limit (to round-off) is a point on the verge of slipping: it
        // is reported as slip (after an accepted step, x = x_old and t_T* = lambda_T)
        if norm <= limit * (1.0 - AT_LIMIT) || norm == 0.0 {
            out.t_t = trial;
            k += pt * eps.tangential;
        } else {
            out.status = PointStatus::Slip;
            let tau = trial / norm;
            out.t_t = tau * limit;
            k += (pt - tau * tau.transpose()) * (limit * eps.tangential / norm);
            if eps.consistent_slip {
                // t_T = mu t_N tau follows t_N = lambda_N - eps_N g: -dt_T/dx gets mu eps_N tau n^T
                k += tau * plate.n.transpose() * (plate.friction * eps.normal);
            }
        }
    }
    if let Some(t) = tangent {
        *t = k;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plate::PlateSpec;
    use mamma_material::testing::fd_jacobian;

    fn plate(mu: f64) -> Plate {
        Plate::new(&PlateSpec {
            name: "p".into(),
            normal: [0.2, -0.1, 1.0],
            point: [0.0, 0.0, 0.0],
            travel: 0.001,
            to: None,
            start_touching: false,
            size: None,
            t1: None,
            friction: mu,
        })
        .unwrap()
    }

    /// `K = -d traction/dx` against central differences of the traction, in each branch and at
    /// points just either side of the stick/slip and open/closed transitions (the derivative is
    /// one-sided there: the FD step stays within one branch).
    #[test]
    fn point_tangent_matches_finite_differences_in_every_branch() {
        let eps = Penalties {
            normal: 1e6,
            tangential: 2e6,
            consistent_slip: true,
        };
        let pl = plate(0.3);
        let input = PointInput {
            lambda_n: 50.0,
            lambda_t: pl.t1 * 1.0 - pl.t2 * 0.4,
            x_old: Vector3::new(0.001, -0.002, 0.0005),
        };
        let base = pl.position(0.5);
        // tangential offsets from x_old (scaled to the stick limit) and gaps
        let cases: [(&str, f64, f64, PointStatus); 5] = [
            ("stick", 0.2, -2e-5, PointStatus::Stick),
            ("slip", 3.0, -2e-5, PointStatus::Slip),
            ("just stick", 0.999, -3e-5, PointStatus::Stick),
            ("just slip", 1.001, -3e-5, PointStatus::Slip),
            ("just closed", 0.5, 4.0e-5, PointStatus::Stick),
        ];
        for (name, scale, gap, status) in cases {
            // the stick limit in slip distance: |t_T*| = mu t_N
            let tn = input.lambda_n - eps.normal * gap;
            let dir = (pl.t1 * 0.6 + pl.t2 * 0.8).normalize();
            // solve |lambda_T - eps_T s dir| = scale * mu * tn for s > 0
            let a = eps.tangential * eps.tangential;
            let b = -2.0 * eps.tangential * input.lambda_t.dot(&dir);
            let c = input.lambda_t.norm_squared() - (scale * pl.friction * tn).powi(2);
            let s = (-b + (b * b - 4.0 * a * c).sqrt()) / (2.0 * a);
            let x = base + pl.tangential(&(input.x_old - base)) + dir * s + pl.n * gap;
            let mut k = Matrix3::zeros();
            let r = respond(&pl, 0.5, &x, &input, &eps, Some(&mut k));
            assert_eq!(r.status, status, "{name}");
            let minus_traction = |y: &[f64]| {
                let y = Vector3::new(y[0], y[1], y[2]);
                -respond(&pl, 0.5, &y, &input, &eps, None).traction(&pl)
            };
            let fd = fd_jacobian(
                |y| minus_traction(y).as_slice().to_vec(),
                x.as_slice(),
                &[1e-11; 3],
            );
            let err = (&fd - nalgebra::DMatrix::from_column_slice(3, 3, k.as_slice()))
                .abs()
                .max()
                / k.abs().max();
            println!("{name}: tangent vs FD {err:.2e}");
            assert!(err < 1e-6, "{name}: {err:.3e}\n{k}\n{fd}");
        }
    }
}
