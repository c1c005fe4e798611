//! Where contact is enforced on a face: the enforcement points of a [`ContactRule`], each a
//! linear map of the element's coefficients with a reference-area weight, and the dense grid
//! on which the penetration of the surface itself is checked.
//!
//! # The control-net rule (default)
//!
//! The trace of an element on a face is a polynomial of degree `p` per direction (`p = 3` for
//! tricubic Hermite, `p = 1` for trilinear), so on each of `m x m` sub-squares of the face it
//! has the Bernstein (Bezier) form
//!
//! ```text
//! x(s, t) = sum_ij B_i(u) B_j(v) P_ij,     B_i(u) = C(p, i) u^i (1 - u)^(p - i) >= 0,
//! ```
//!
//! `(u, v)` the sub-square's own coordinates. The control points `P_ij` are linear in the
//! element coefficients, `P_ij = sum_f R_ij,f c_f`, with `R` found by interpolating each basis
//! function at `(p + 1)^2` points of the sub-square (exact: the functions are polynomials of
//! that degree). Because the `B_i B_j` are non-negative and sum to one, the surface lies in the
//! convex hull of its control net: **if no control point penetrates a flat plate, no point of
//! the surface does** (`g(s, t) = sum B_i B_j g(P_ij)`). Enforcing contact at the control points
//! is therefore honest for the whole surface, and it cannot contradict itself on a face only
//! partly in contact, as point-wise constraints at Gauss points of a cubic face do (the cubic
//! dips through the plate between them). Each control point carries the weight
//! `w_ij = int B_i B_j dA0` (reference area), which integrates a uniform traction exactly and
//! makes the control-point forces a lumped mortar coupling with a positive multiplier basis.
//! Subdividing (`m = 2, 3, ...`) moves the net towards the surface (the distance falls as
//! `m^-2`); `m = 1` is the face's own net (`(p + 1)^2` points, 4 x 4 on a Hermite face, the 4
//! nodes on a trilinear one).
//!
//! # The Gauss rule (kept as an option)
//!
//! `n x n` Gauss points of the face with `w = dA0 * weight` (the former law). Measured in
//! docs/contact.md: on Hermite faces its frictional force depends on `n` and the augmentation
//! stalls with 8 points.

use mamma_hermite::{ElementKind, FaceQuadrature, GaussLegendre, LocalFace, MeshError};
use nalgebra::{DMatrix, Vector3};
use serde::{Deserialize, Serialize};

/// Face points per direction of the dense grid on which the surface's own penetration is
/// checked (issue 20 asks for at least 10 x 10 per contact face), corners and edges included.
pub const CHECK_GRID: usize = 10;

/// Where contact is enforced on each contact face.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ContactRule {
    /// The Bernstein control net of the face's trace (`subdivisions` per direction): the
    /// surface cannot pass through a plate when its control points do not.
    #[default]
    ControlNet,
    /// `points x points` Gauss points of the face (the former law).
    Gauss,
    /// Mortar (weighted) gaps with the Bernstein functions of the control net as the
    /// multiplier basis: per control point `ij` of a sub-square, `g~_ij = int B_ij g dA0 /
    /// int B_ij dA0`, the law applied to `g~_ij` (a weak constraint: a face can lie on the
    /// plate on part of itself).
    Mortar,
    /// Mortar gaps with a lower-order (piecewise constant) multiplier: one per sub-square,
    /// `g~ = int g dA0 / A`, `A = int dA0` over the sub-square, weight `A` (the mortar rule
    /// with a 1 x 1 mass matrix per sub-square).
    MortarConstant,
}

/// Status of an enforcement point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PointStatus {
    /// Not in contact (positive trial pressure lacking, or outside the plate).
    Open,
    /// In contact, sticking (frictional plates) or frictionless.
    Stick,
    /// In contact, slipping at the Coulomb limit.
    Slip,
}

/// The enforcement points of one local face of the reference element.
#[derive(Clone, Debug)]
pub(crate) struct FaceRule {
    /// `rows[k * nf + f]`: point `k` is `sum_f rows[k nf + f] c_f`.
    pub rows: Vec<f64>,
    /// Face coordinates of each point (the Greville abscissae of a control point, the Gauss
    /// point itself), for output.
    pub st: Vec<[f64; 2]>,
    /// Per point, the quadrature of its weight function on the face: `(st, value * weight)`;
    /// the point's weight on a mesh face is `sum value * weight * dA0(st)`.
    weight_quad: Vec<Vec<([f64; 2], f64)>>,
    /// Per point, the sub-square `[s0, s1] x [t0, t1]` whose Bernstein function it is (`None`
    /// for Gauss points), for interpolating point values on the face.
    patch: Vec<Option<[f64; 4]>>,
    /// Polynomial degree per direction of the trace (control net) or points per direction
    /// (Gauss).
    degree: usize,
    /// Values of the element functions at the dense check grid, `CHECK_GRID^2 x nf`.
    pub check: Vec<f64>,
    /// Mortar rules: the quadrature of each sub-square's mass matrix between the multipliers
    /// and the trace's Bernstein functions (`None`: the points are enforced as they are).
    mortar: Option<MortarQuad>,
}

/// The mass matrices `M_a,kl = int N_a B_kl dA0` of a mortar rule, `N_a` the multipliers of a
/// sub-square (its Bernstein functions, or the constant 1) and `B_kl` the trace's.
#[derive(Clone, Debug)]
struct MortarQuad {
    /// The quadrature points of every sub-square.
    points: Vec<MassPoint>,
    /// The control net's rows, `(p + 1)^2` per sub-square (`rows[k * nf + f]`).
    net_rows: Vec<f64>,
    /// Multipliers (enforcement points) per sub-square: `(p + 1)^2` or 1.
    multipliers: usize,
}

/// One quadrature point of a sub-square's mortar mass matrix.
#[derive(Clone, Debug)]
struct MassPoint {
    /// Index of the sub-square.
    square: usize,
    /// Face coordinates.
    st: [f64; 2],
    /// The sub-square's Bernstein functions there, `B_i(u) B_j(v)` at `j (p + 1) + i`.
    b: Vec<f64>,
    /// Quadrature weight on the face's parameter square.
    weight: f64,
}

impl FaceRule {
    /// Number of enforcement points.
    pub fn len(&self) -> usize {
        self.st.len()
    }

    /// Reference-area weights of the points on a mesh face, `da0(st)` the reference area
    /// density there.
    pub fn weights(&self, mut da0: impl FnMut([f64; 2]) -> f64) -> Vec<f64> {
        self.weight_quad
            .iter()
            .map(|q| q.iter().map(|(st, w)| w * da0(*st)).sum())
            .collect()
    }

    /// The enforcement rows of one mesh face, `da0(st)` its reference area density: the rule's
    /// own rows, or for a mortar rule the weighted rows `R~_a = sum_kl M_a,kl R_kl / w_a`
    /// with the mass matrix `M_a,kl = int N_a B_kl dA0` of each sub-square (`N_a = B_ij` for
    /// [`ContactRule::Mortar`], `N = 1` for [`ContactRule::MortarConstant`]) and
    /// `w_a = int N_a dA0 = sum_kl M_a,kl` (the law at the point `R~_a c` is the law on the
    /// weighted gap `g~_a = sum_kl M_a,kl g(P_kl) / w_a`, the plate being flat; with the
    /// weight `w_a` the residual is `-sum_a M_a,kl t_a R_kl` and the tangent
    /// `sum_a K_a (M_a,. R) (M_a,. R)^T / w_a`).
    pub fn face_rows(&self, nf: usize, mut da0: impl FnMut([f64; 2]) -> f64) -> Vec<f64> {
        let Some(mortar) = &self.mortar else {
            return self.rows.clone();
        };
        let n = (self.degree + 1) * (self.degree + 1);
        let nm = mortar.multipliers;
        let mut mass = vec![0.0; self.len() * n];
        for q in &mortar.points {
            let w = q.weight * da0(q.st);
            for a in 0..nm {
                let na = if nm == 1 { 1.0 } else { q.b[a] };
                let row = &mut mass[(q.square * nm + a) * n..(q.square * nm + a + 1) * n];
                row.iter_mut()
                    .zip(&q.b)
                    .for_each(|(m, bb)| *m += w * na * bb);
            }
        }
        let mut out = vec![0.0; self.len() * nf];
        for a in 0..self.len() {
            let first = (a / nm) * n;
            let m = &mass[a * n..(a + 1) * n];
            let w: f64 = m.iter().sum();
            let target = &mut out[a * nf..(a + 1) * nf];
            for (kl, mk) in m.iter().enumerate() {
                let src = &mortar.net_rows[(first + kl) * nf..(first + kl + 1) * nf];
                target
                    .iter_mut()
                    .zip(src)
                    .for_each(|(t, r)| *t += mk / w * r);
            }
        }
        out
    }

    /// Interpolation weights `(point, value)` of point values at face coordinates `st`: the
    /// Bernstein functions of the sub-square holding `st` (control net), the tensor Lagrange
    /// polynomials through the Gauss points (Gauss).
    pub fn interpolation(&self, st: [f64; 2]) -> Vec<(usize, f64)> {
        let p = self.degree;
        let mut out = Vec::new();
        if self.patch.first().is_some_and(|q| q.is_some()) {
            // the first sub-square containing st (edges belong to both; either gives the same)
            let holds =
                |q: &[f64; 4]| (q[0]..=q[1]).contains(&st[0]) && (q[2]..=q[3]).contains(&st[1]);
            let Some(first) = self
                .patch
                .iter()
                .position(|q| q.as_ref().is_some_and(holds))
            else {
                return out;
            };
            let q = self.patch[first].expect("control-net patch");
            if self.mortar.as_ref().is_some_and(|m| m.multipliers == 1) {
                // one constant multiplier per sub-square
                out.push((first, 1.0));
                return out;
            }
            let u = (st[0] - q[0]) / (q[1] - q[0]);
            let v = (st[1] - q[2]) / (q[3] - q[2]);
            for j in 0..=p {
                for i in 0..=p {
                    out.push((
                        first + j * (p + 1) + i,
                        bernstein(p, i, u) * bernstein(p, j, v),
                    ));
                }
            }
        } else {
            let n = p;
            let abscissae: Vec<f64> = (0..n).map(|i| self.st[i][0]).collect();
            let lag = |x: f64, i: usize| -> f64 {
                (0..n)
                    .filter(|&j| j != i)
                    .map(|j| (x - abscissae[j]) / (abscissae[i] - abscissae[j]))
                    .product()
            };
            for g in 0..self.len() {
                out.push((g, lag(st[0], g % n) * lag(st[1], g / n)));
            }
        }
        out
    }
}

/// Bernstein polynomial `B_i^p(u)`.
pub(crate) fn bernstein(p: usize, i: usize, u: f64) -> f64 {
    let binom = (0..i).fold(1.0, |b, k| b * (p - k) as f64 / (k + 1) as f64);
    binom * u.powi(i as i32) * (1.0 - u).powi((p - i) as i32)
}

/// Polynomial degree per direction of an element's face trace.
pub(crate) fn trace_degree(kind: ElementKind) -> usize {
    match kind {
        ElementKind::Hermite => 3,
        ElementKind::Lagrange => 1,
    }
}

/// Values of the `nf` element functions at face coordinates `st` of `face`.
fn values_at(
    basis: &dyn mamma_hermite::ElementBasis,
    nf: usize,
    face: LocalFace,
    st: [f64; 2],
) -> Vec<f64> {
    let mut v = vec![0.0; nf];
    basis.values_into(face.xi(st), &mut v);
    v
}

/// The dense check grid of a face: element function values at `CHECK_GRID^2` points.
fn check_grid(basis: &dyn mamma_hermite::ElementBasis, nf: usize, face: LocalFace) -> Vec<f64> {
    let n = CHECK_GRID;
    let mut out = Vec::with_capacity(n * n * nf);
    for j in 0..n {
        for i in 0..n {
            let st = [i as f64 / (n - 1) as f64, j as f64 / (n - 1) as f64];
            out.extend(values_at(basis, nf, face, st));
        }
    }
    out
}

/// The Gauss rule of `face`: `n x n` points.
pub(crate) fn gauss_rule(
    basis: &dyn mamma_hermite::ElementBasis,
    nf: usize,
    face: LocalFace,
    n: usize,
) -> Result<FaceRule, MeshError> {
    let q = FaceQuadrature::gauss(face, n)?;
    let mut rows = Vec::with_capacity(q.points.len() * nf);
    for st in &q.face_points {
        rows.extend(values_at(basis, nf, face, *st));
    }
    Ok(FaceRule {
        rows,
        st: q.face_points.clone(),
        weight_quad: q
            .face_points
            .iter()
            .zip(&q.weights)
            .map(|(st, w)| vec![(*st, *w)])
            .collect(),
        patch: vec![None; q.points.len()],
        degree: n,
        check: check_grid(basis, nf, face),
        mortar: None,
    })
}

/// The control-net rule of `face` for traces of degree `p`, with `m x m` sub-squares.
pub(crate) fn control_net_rule(
    basis: &dyn mamma_hermite::ElementBasis,
    nf: usize,
    face: LocalFace,
    p: usize,
    m: usize,
) -> Result<FaceRule, MeshError> {
    // the Bernstein Vandermonde matrix at the equispaced nodes u_a = a / p, and its inverse
    let nodes: Vec<f64> = (0..=p).map(|a| a as f64 / p as f64).collect();
    let v = DMatrix::from_fn(p + 1, p + 1, |a, i| bernstein(p, i, nodes[a]));
    let vinv = v
        .try_inverse()
        .expect("the Bernstein Vandermonde matrix at distinct nodes is invertible");
    // weights: Gauss with p + 1 points per direction integrates B_i B_j times a smooth dA0
    let gl = GaussLegendre::new((p + 1).max(2))?;
    let (mut rows, mut st, mut weight_quad, mut patch) = (vec![], vec![], vec![], vec![]);
    let h = 1.0 / m as f64;
    for pj in 0..m {
        for pi in 0..m {
            let sq = [
                pi as f64 * h,
                (pi + 1) as f64 * h,
                pj as f64 * h,
                (pj + 1) as f64 * h,
            ];
            let at = |u: f64, w: f64| [sq[0] + h * u, sq[2] + h * w];
            // function values at the (p+1)^2 interpolation nodes: vals[(a, b)][f]
            let vals: Vec<Vec<f64>> = (0..(p + 1) * (p + 1))
                .map(|ab| {
                    values_at(
                        basis,
                        nf,
                        face,
                        at(nodes[ab % (p + 1)], nodes[ab / (p + 1)]),
                    )
                })
                .collect();
            for j in 0..=p {
                for i in 0..=p {
                    // coefficient (i, j) = sum_ab Vinv[i, a] Vinv[j, b] vals[a, b]
                    let mut row = vec![0.0; nf];
                    for (ab, val) in vals.iter().enumerate() {
                        let c = vinv[(i, ab % (p + 1))] * vinv[(j, ab / (p + 1))];
                        if c != 0.0 {
                            row.iter_mut().zip(val).for_each(|(r, x)| *r += c * x);
                        }
                    }
                    rows.extend(row);
                    st.push(at(i as f64 / p as f64, j as f64 / p as f64));
                    let mut wq = Vec::with_capacity(gl.len() * gl.len());
                    for (b, (&y, &wy)) in gl.points.iter().zip(&gl.weights).enumerate() {
                        let _ = b;
                        for (&x, &wx) in gl.points.iter().zip(&gl.weights) {
                            let value = bernstein(p, i, x) * bernstein(p, j, y);
                            wq.push((at(x, y), value * wx * wy * h * h));
                        }
                    }
                    weight_quad.push(wq);
                    patch.push(Some(sq));
                }
            }
        }
    }
    Ok(FaceRule {
        rows,
        st,
        weight_quad,
        patch,
        degree: p,
        check: check_grid(basis, nf, face),
        mortar: None,
    })
}

/// Gauss points per direction of the mortar mass matrix beyond `p + 1`: `B_ij B_kl` has degree
/// `2p` per direction (exact with `p + 1` points), one more for the variation of `dA0`.
const MORTAR_EXTRA_POINTS: usize = 1;

/// The mortar rule on a face's control net (a [`control_net_rule`]): the net with the
/// quadrature of each sub-square's Bernstein mass matrix (the weighted rows are per mesh face,
/// [`FaceRule::face_rows`]).
pub(crate) fn mortar_rule(mut rule: FaceRule) -> Result<FaceRule, MeshError> {
    let n = (rule.degree + 1) * (rule.degree + 1);
    rule.mortar = Some(MortarQuad {
        points: mass_points(&rule)?,
        net_rows: rule.rows.clone(),
        multipliers: n,
    });
    Ok(rule)
}

/// The lower-order mortar rule on a face's control net (a [`control_net_rule`]): one constant
/// multiplier per sub-square, at the sub-square's centre, weight `A = int dA0` over it; the
/// rule's own rows (used only without a mesh face) are the unweighted mean of the net's.
pub(crate) fn mortar_constant_rule(net: FaceRule) -> Result<FaceRule, MeshError> {
    let n = (net.degree + 1) * (net.degree + 1);
    let squares = net.len() / n;
    let nf = net.rows.len() / net.len();
    let points = mass_points(&net)?;
    let mut rows = vec![0.0; squares * nf];
    for (k, r) in net.rows.chunks(nf).enumerate() {
        let target = &mut rows[(k / n) * nf..(k / n + 1) * nf];
        target
            .iter_mut()
            .zip(r)
            .for_each(|(t, x)| *t += x / n as f64);
    }
    let patch: Vec<Option<[f64; 4]>> = net.patch.iter().step_by(n).copied().collect();
    let st = patch
        .iter()
        .map(|q| {
            let q = q.expect("control-net patch");
            [0.5 * (q[0] + q[1]), 0.5 * (q[2] + q[3])]
        })
        .collect();
    let weight_quad = (0..squares)
        .map(|sq| {
            points
                .iter()
                .filter(|q| q.square == sq)
                .map(|q| (q.st, q.weight))
                .collect()
        })
        .collect();
    Ok(FaceRule {
        rows,
        st,
        weight_quad,
        patch,
        degree: net.degree,
        check: net.check,
        mortar: Some(MortarQuad {
            points,
            net_rows: net.rows,
            multipliers: 1,
        }),
    })
}

/// The quadrature of every sub-square's mortar mass matrix on the control net `rule`: Gauss
/// points with the values of the trace's `(p + 1)^2` Bernstein functions.
fn mass_points(rule: &FaceRule) -> Result<Vec<MassPoint>, MeshError> {
    let p = rule.degree;
    let n = (p + 1) * (p + 1);
    let m = ((rule.len() / n) as f64).sqrt().round() as usize;
    let gl = GaussLegendre::new(p + 1 + MORTAR_EXTRA_POINTS)?;
    let h = 1.0 / m as f64;
    let mut quad = Vec::with_capacity(m * m * gl.len() * gl.len());
    for sq in 0..m * m {
        let (s0, t0) = ((sq % m) as f64 * h, (sq / m) as f64 * h);
        for (&y, &wy) in gl.points.iter().zip(&gl.weights) {
            for (&x, &wx) in gl.points.iter().zip(&gl.weights) {
                let b = (0..n)
                    .map(|ij| bernstein(p, ij % (p + 1), x) * bernstein(p, ij / (p + 1), y))
                    .collect();
                quad.push(MassPoint {
                    square: sq,
                    st: [s0 + h * x, t0 + h * y],
                    b,
                    weight: wx * wy * h * h,
                });
            }
        }
    }
    Ok(quad)
}

/// The point `sum_f row[f] c_f`.
pub(crate) fn apply(row: &[f64], coef: &[Vector3<f64>]) -> Vector3<f64> {
    row.iter().zip(coef).map(|(r, c)| c * *r).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use mamma_hermite::{BoxSpec, ElementKind};

    /// The control net reproduces the surface: `sum B_i B_j P_ij = x(s, t)` at random face
    /// points, on a curved Hermite element, for one and two subdivisions.
    #[test]
    fn control_net_reproduces_the_face_trace() {
        let mesh = mamma_hermite::PhantomSpec::level(mamma_hermite::PhantomPart::Quarter, 1)
            .build(ElementKind::Hermite)
            .unwrap();
        let nf = mesh.n_element_functions();
        let mut coef = vec![Vector3::zeros(); nf];
        let e = mesh.n_elements() - 1;
        mesh.gather_into(e, mesh.geometry(), &mut coef);
        for m in [1, 2] {
            for face in LocalFace::ALL {
                let rule = control_net_rule(mesh.basis(), nf, face, 3, m).unwrap();
                let net: Vec<Vector3<f64>> = (0..rule.len())
                    .map(|k| apply(&rule.rows[k * nf..(k + 1) * nf], &coef))
                    .collect();
                for st in [[0.1, 0.7], [0.5, 0.5], [0.93, 0.02], [1.0, 1.0]] {
                    let x = mesh.point(e, face.xi(st));
                    let y: Vector3<f64> = rule
                        .interpolation(st)
                        .iter()
                        .map(|(k, w)| net[*k] * *w)
                        .sum();
                    assert!((x - y).norm() < 1e-13, "m {m} face {face:?} st {st:?}");
                }
            }
        }
    }

    /// The weights of the control points of a face sum to its reference area (a uniform
    /// traction is integrated exactly), on a box face with a known area.
    #[test]
    fn control_net_weights_sum_to_the_face_area() {
        for kind in [ElementKind::Hermite, ElementKind::Lagrange] {
            let mesh = BoxSpec::seed_block([1, 1, 1]).build(kind).unwrap();
            let nf = mesh.n_element_functions();
            let face = LocalFace { axis: 0, side: 1 };
            for m in [1, 3] {
                let rule = control_net_rule(mesh.basis(), nf, face, trace_degree(kind), m).unwrap();
                let w = rule.weights(|st| mesh.face_normal(mesh.geometry(), 0, face, st).1);
                let area: f64 = w.iter().sum();
                assert!(
                    (area - 0.120 * 0.160).abs() < 1e-15,
                    "{kind:?} m {m}: {area}"
                );
                assert!(w.iter().all(|w| *w > 0.0));
            }
        }
    }

    /// The mortar rows on a face of constant area density are the control net's rows mixed by
    /// the closed-form Bernstein mass matrix, `int_0^1 B_i B_k = C(p,i) C(p,k) / (C(2p,i+k)
    /// (2p+1))` per direction, over `int_0^1 B_i = 1 / (p+1)`; the rows of a face still sum
    /// to what the net's do (a rigid translation moves every weighted point with it).
    #[test]
    fn mortar_rows_use_the_bernstein_mass_matrix() {
        let mesh = BoxSpec::seed_block([1, 1, 1])
            .build(ElementKind::Hermite)
            .unwrap();
        let nf = mesh.n_element_functions();
        let face = LocalFace { axis: 2, side: 1 };
        let p = 3;
        let binom =
            |n: usize, k: usize| (0..k).fold(1.0, |b, j| b * (n - j) as f64 / (j + 1) as f64);
        let m1 = |i: usize, k: usize| {
            binom(p, i) * binom(p, k) / (binom(2 * p, i + k) * (2 * p + 1) as f64) * (p + 1) as f64
        };
        for m in [1, 2] {
            let net = control_net_rule(mesh.basis(), nf, face, p, m).unwrap();
            let mortar = mortar_rule(net.clone()).unwrap();
            let da0 = |st| mesh.face_normal(mesh.geometry(), 0, face, st).1;
            let rows = mortar.face_rows(nf, da0);
            let n = (p + 1) * (p + 1);
            let mut worst = 0.0f64;
            for ij in 0..net.len() {
                let (first, a) = (ij - ij % n, ij % n);
                for f in 0..nf {
                    let expected: f64 = (0..n)
                        .map(|kl| {
                            m1(a % (p + 1), kl % (p + 1))
                                * m1(a / (p + 1), kl / (p + 1))
                                * net.rows[(first + kl) * nf + f]
                        })
                        .sum();
                    worst = worst.max((rows[ij * nf + f] - expected).abs());
                }
            }
            assert!(worst < 1e-13, "m {m}: {worst}");
            assert_eq!(mortar.weights(da0), net.weights(da0));
        }
    }

    /// The lower-order mortar rows on a face of constant area density are the mean of each
    /// sub-square's control-net rows (`int B_kl dA / A = 1 / (p + 1)^2` per function), one per
    /// sub-square, and the weights are the sub-squares' areas (summing to the face's).
    #[test]
    fn mortar_constant_rows_are_the_mean_of_each_sub_square_net() {
        for kind in [ElementKind::Hermite, ElementKind::Lagrange] {
            let mesh = BoxSpec::seed_block([1, 1, 1]).build(kind).unwrap();
            let nf = mesh.n_element_functions();
            let face = LocalFace { axis: 0, side: 1 };
            let p = trace_degree(kind);
            let n = (p + 1) * (p + 1);
            for m in [1, 2] {
                let net = control_net_rule(mesh.basis(), nf, face, p, m).unwrap();
                let rule = mortar_constant_rule(net.clone()).unwrap();
                assert_eq!(rule.len(), m * m);
                let da0 = |st| mesh.face_normal(mesh.geometry(), 0, face, st).1;
                let rows = rule.face_rows(nf, da0);
                let mut worst = 0.0f64;
                for sq in 0..m * m {
                    for f in 0..nf {
                        let mean: f64 = (0..n).map(|kl| net.rows[(sq * n + kl) * nf + f]).sum();
                        worst = worst.max((rows[sq * nf + f] - mean / n as f64).abs());
                    }
                }
                assert!(worst < 1e-13, "{kind:?} m {m}: {worst}");
                let w = rule.weights(da0);
                let area = 0.120 * 0.160;
                assert!(w.iter().all(|w| (w - area / (m * m) as f64).abs() < 1e-15));
                // a point inside sub-square 0 interpolates from its one multiplier
                assert_eq!(rule.interpolation([0.1, 0.1]), vec![(0, 1.0)]);
            }
        }
    }
}
