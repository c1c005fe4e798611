//! Element kernels: the internal virtual work of one element, its residual and tangent.
//!
//! # Formulation (total Lagrangian, reference configuration)
//!
//! With element coefficients `q` (displacement coefficients `u_f` of the weighted element
//! functions `N_f`, then pressure values `p_m` of the pressure functions `L_m`):
//!
//! * `F = I + sum_f u_f (x) grad_X N_f`, `C = F^T F`, `J = det F`;
//! * energy `Pi_e = int W_iso(C) + U(J) dV` (penalty) or `int W_iso(C) - p (J - 1) dV` (mixed);
//! * residual `r_{f,i} = dPi_e/du_{f,i} = int (F S)_{iJ} dN_f/dX_J dV` with
//!   `S = S_iso + J U' C^-1` or `S = S_iso - p J C^-1`;
//!   and, mixed, `r_m = dPi_e/dp_m = -int L_m (J - 1) dV`;
//! * tangent `K_{fi,hj} = int B_f^T D B_h dV + delta_ij int grad N_f . S grad N_h dV` (material
//!   and geometric stiffness), with `B_f` the 6 x 3 Voigt strain-displacement matrix
//!   (`dE_voigt = sum_f B_f du_f`, engineering shears) and `D = dS/dE` (6 x 6);
//!   the pressure coupling `K_{fi,m} = int (B_f^T voigt(-J C^-1)) L_m dV`, symmetric, and a zero
//!   pressure-pressure block.
//!
//! Gravity and tractions are dead loads, independent of `q`, assembled once elsewhere.
//!
//! Dense products use stacked GEMMs over all Gauss points, one per pair of displacement
//! components (see [`element_kernel`]).

use crate::MechanicsError;
use crate::problem::Problem;
use crate::regions::PointLaw;
use faer::linalg::matmul::triangular::{BlockStructure, matmul as tri_matmul};
use faer::{Accum, Mat, Par};
use mamma_material::{StrainState, pressure_coupling, pressure_stress, pressure_tangent};
use nalgebra::{DMatrix, Matrix3, Matrix6, Vector3};

/// Basis values at the quadrature points, shared by all elements.
#[derive(Clone, Debug)]
pub struct KernelTables {
    /// Element functions of the geometry/displacement basis.
    pub nf: usize,
    /// Quadrature points.
    pub ngp: usize,
    /// Quadrature weights (reference cube, sum 1).
    pub weights: Vec<f64>,
    /// Basis values, `ngp x nf`.
    pub n: Vec<f64>,
    /// Basis `xi`-gradients, `ngp x nf`.
    pub dn: Vec<[f64; 3]>,
    /// Pressure functions per element (0, 1 or 8).
    pub np: usize,
    /// Pressure basis values, `ngp x np`.
    pub pn: Vec<f64>,
}

impl KernelTables {
    /// Tables for the problem's mesh, quadrature and pressure layout.
    pub fn new(problem: &Problem, np: usize) -> Self {
        let basis = problem.mesh.basis();
        let nf = basis.n_functions();
        let q = problem.quadrature();
        let ngp = q.len();
        let mut n = vec![0.0; ngp * nf];
        let mut dn = vec![[0.0; 3]; ngp * nf];
        let mut pn = vec![0.0; ngp * np];
        let tri = mamma_hermite::ElementKind::trilinear();
        let mut tv = [0.0; 8];
        for (g, xi) in q.points.iter().enumerate() {
            basis.gradients_into(
                *xi,
                &mut n[g * nf..(g + 1) * nf],
                &mut dn[g * nf..(g + 1) * nf],
            );
            match np {
                0 => {}
                1 => pn[g] = 1.0,
                _ => {
                    tri.values_into(*xi, &mut tv);
                    pn[g * np..(g + 1) * np].copy_from_slice(&tv[..np]);
                }
            }
        }
        Self {
            nf,
            ngp,
            weights: q.weights.clone(),
            n,
            dn,
            np,
            pn,
        }
    }
}

/// The lower-triangle blocks `(i, j)`, `j <= i`, of the displacement tangent by displacement
/// component: `K_ij[f][h] = K[(3f + i), (3h + j)]`.
const COMPONENT_PAIRS: [(usize, usize); 6] = [(0, 0), (1, 0), (1, 1), (2, 0), (2, 1), (2, 2)];

/// Voigt index of the symmetric pair `(a, b)` (the order of `mamma_material::voigt`).
const VOIGT: [[usize; 3]; 3] = [[0, 3, 5], [3, 1, 4], [5, 4, 2]];

/// Per-thread scratch space of the element kernel.
#[derive(Clone, Debug)]
pub struct Workspace {
    x0: Vec<Vector3<f64>>,
    grads: Vec<[f64; 3]>,
    /// Reference gradients of all points, `nf x 3 ngp`: column `3 g + A` holds `dN_f/dX_A`.
    gstack: Mat<f64>,
    /// Per component pair of [`COMPONENT_PAIRS`]: `nf x 3 ngp`, row `h`, column `3 g + A`:
    /// `sum_B AA_(iA)(jB) dN_h/dX_B dV` at point `g` (stored as `W^T`: point-wise writes are
    /// contiguous).
    wstack: Vec<Mat<f64>>,
    /// Per component pair: `K_ij = G W_ij` (`nf x nf`).
    kblocks: Vec<Mat<f64>>,
    cvec: Vec<f64>,
    /// Local residual.
    pub r: Vec<f64>,
    /// Local tangent (`local_len x local_len`, column major).
    pub k: DMatrix<f64>,
    q_pert: Vec<f64>,
    r_pert: Vec<f64>,
}

impl Workspace {
    /// Scratch for the tables.
    pub fn new(t: &KernelTables) -> Self {
        let nu = 3 * t.nf;
        let nl = nu + t.np;
        Self {
            x0: vec![Vector3::zeros(); t.nf],
            grads: vec![[0.0; 3]; t.nf],
            gstack: Mat::zeros(t.nf, 3 * t.ngp),
            wstack: vec![Mat::zeros(t.nf, 3 * t.ngp); COMPONENT_PAIRS.len()],
            kblocks: vec![Mat::zeros(t.nf, t.nf); COMPONENT_PAIRS.len()],
            cvec: vec![0.0; nu],
            r: vec![0.0; nl],
            k: DMatrix::zeros(nl, nl),
            q_pert: vec![0.0; nl],
            r_pert: vec![0.0; nl],
        }
    }
}

/// What the kernel computes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KernelMode {
    /// Energy and residual.
    Residual,
    /// Energy, residual and analytic tangent.
    Tangent,
}

/// Energy density, stress `S` and tangent `dS/dE` of the full law at a point (isochoric +
/// volumetric penalty and/or pressure term, as the point's law says).
#[inline]
pub fn constitutive(
    law: PointLaw<'_>,
    k: &StrainState,
    p: f64,
    tangent: bool,
) -> (f64, Matrix3<f64>, Matrix6<f64>) {
    let material = law.material;
    let mut w = material.energy(k);
    let (mut s, mut d) = if tangent {
        material.stress_and_tangent(k)
    } else {
        (material.stress(k), Matrix6::zeros())
    };
    if let Some(pen) = law.penalty {
        w += pen.energy(k.j);
        if tangent {
            let (sv, dv) = pen.stress_and_tangent(k);
            s += sv;
            d += dv;
        } else {
            s += pen.stress(k);
        }
    }
    if law.mixed {
        w -= p * (k.j - 1.0);
        s += pressure_stress(k, p);
        if tangent {
            d += pressure_tangent(k, p);
        }
    }
    (w, s, d)
}

/// The kinematics of one Gauss point: `F`, its strain state, the pressure and `dV`; the
/// reference gradients `dN_f/dX` are left in `ws.grads`.
struct GaussPoint {
    f: Matrix3<f64>,
    strain: StrainState,
    pressure: f64,
    dv: f64,
}

/// Energy, residual (into `ws.r`) and, for [`KernelMode::Tangent`], the tangent (into `ws.k`) of
/// element `e` for local coefficients `q` (weighted displacement coefficients, then pressures).
///
/// The tangent is `K_(fi)(hj) = int dN_f/dX_A AA_(iA)(jB) dN_h/dX_B dV` with the first
/// elasticity tensor `AA_(iA)(jB) = dP_iA/dF_jB = delta_ij S_AB + F_iC CC_CAEB F_jE`
/// (`CC = dS/dE`; material and geometric stiffness together), computed per pair of displacement
/// components `(i, j)`, `j <= i` only (the tangent is symmetric): six GEMMs
/// `K_ij = G W_ij` over all Gauss points (`G`: `nf x 3 ngp` gradients), of which the three
/// diagonal ones only in their lower triangle. Contracting over `3 ngp` instead of the `6 ngp`
/// Voigt rows of `B^T D B` halves the flops again.
pub fn element_kernel(
    problem: &Problem,
    t: &KernelTables,
    e: usize,
    q: &[f64],
    mode: KernelMode,
    ws: &mut Workspace,
) -> Result<f64, MechanicsError> {
    let mesh = &problem.mesh;
    mesh.gather_into(e, mesh.geometry(), &mut ws.x0);
    ws.r.iter_mut().for_each(|v| *v = 0.0);
    let tangent = mode == KernelMode::Tangent;
    if tangent {
        // the displacement block is overwritten by `finish_tangent`; the pressure columns
        // accumulate the coupling and the pressure-pressure block is zero
        let nu = 3 * t.nf;
        ws.k.columns_mut(nu, t.np).fill(0.0);
        ws.k.view_mut((nu, 0), (t.np, nu)).fill(0.0);
    }
    let mut energy = 0.0;
    for g in 0..t.ngp {
        let point = gauss_point(t, e, g, q, ws)?;
        let law = problem.law_at(e, g);
        let (w, s, d) = constitutive(law, &point.strain, point.pressure, tangent);
        energy += w * point.dv;
        accumulate_residual(t, g, &point, &s, law.mixed, ws);
        if tangent {
            stack_tangent_point(t, g, &point, &s, &d, law.mixed, ws);
        }
    }
    if tangent {
        finish_tangent(t, ws);
    }
    Ok(energy)
}

/// Reference Jacobian, reference gradients (into `ws.grads`), `F`, the strain state and the
/// interpolated pressure at Gauss point `g`. Typed errors for a degenerate reference element, an
/// inverted point (`det F <= 0`) and a material failure.
fn gauss_point(
    t: &KernelTables,
    e: usize,
    g: usize,
    q: &[f64],
    ws: &mut Workspace,
) -> Result<GaussPoint, MechanicsError> {
    let nf = t.nf;
    let dn = &t.dn[g * nf..(g + 1) * nf];
    let mut j0: Matrix3<f64> = Matrix3::zeros();
    for f in 0..nf {
        let x = &ws.x0[f];
        for a in 0..3 {
            for i in 0..3 {
                j0[(i, a)] += x[i] * dn[f][a];
            }
        }
    }
    let det0 = j0.determinant();
    let inv0 = j0.try_inverse().ok_or(MechanicsError::InvertedElement {
        element: e,
        gauss_point: g,
        det_f: f64::NAN,
    })?;
    let mut f_def: Matrix3<f64> = Matrix3::identity();
    for f in 0..nf {
        let mut gr = [0.0; 3];
        for jx in 0..3 {
            gr[jx] = dn[f][0] * inv0[(0, jx)] + dn[f][1] * inv0[(1, jx)] + dn[f][2] * inv0[(2, jx)];
        }
        ws.grads[f] = gr;
        for i in 0..3 {
            for jx in 0..3 {
                f_def[(i, jx)] += q[3 * f + i] * gr[jx];
            }
        }
    }
    let det_f: f64 = f_def.determinant();
    if det_f.is_nan() || det_f <= 0.0 {
        return Err(MechanicsError::InvertedElement {
            element: e,
            gauss_point: g,
            det_f,
        });
    }
    let strain = StrainState::from_deformation_gradient(&f_def).map_err(|source| {
        MechanicsError::Material {
            element: e,
            gauss_point: g,
            source,
        }
    })?;
    let np = t.np;
    let nv = &t.pn[g * np..(g + 1) * np];
    let pressure = (0..np).map(|m| nv[m] * q[3 * nf + m]).sum::<f64>();
    Ok(GaussPoint {
        f: f_def,
        strain,
        pressure,
        dv: det0 * t.weights[g],
    })
}

/// `r_fi += P_iA dN_f/dX_A dV` and, where the point's law is mixed, `r_m -= L_m (J - 1) dV`.
fn accumulate_residual(
    t: &KernelTables,
    g: usize,
    point: &GaussPoint,
    s: &Matrix3<f64>,
    mixed: bool,
    ws: &mut Workspace,
) {
    let nu = 3 * t.nf;
    let pk1 = point.f * s;
    for f in 0..t.nf {
        let gr = ws.grads[f];
        for i in 0..3 {
            ws.r[3 * f + i] +=
                (pk1[(i, 0)] * gr[0] + pk1[(i, 1)] * gr[1] + pk1[(i, 2)] * gr[2]) * point.dv;
        }
    }
    let nv = &t.pn[g * t.np..(g + 1) * t.np];
    for m in 0..t.np * usize::from(mixed) {
        ws.r[nu + m] -= nv[m] * (point.strain.j - 1.0) * point.dv;
    }
}

/// The first elasticity tensor `AA_(iA)(jB) dV` (`9 x 9`, row `3 i + A`, column `3 j + B`).
fn first_elasticity(point: &GaussPoint, s: &Matrix3<f64>, d: &Matrix6<f64>) -> [[f64; 9]; 9] {
    let f = &point.f;
    // m[(C, A)][(j, B)] = sum_E CC_CAEB F_jE
    let mut m = [[0.0; 9]; 9];
    for c in 0..3 {
        for a in 0..3 {
            let r = VOIGT[c][a];
            for j in 0..3 {
                for b in 0..3 {
                    m[3 * c + a][3 * j + b] = (0..3).map(|x| d[(r, VOIGT[x][b])] * f[(j, x)]).sum();
                }
            }
        }
    }
    let mut aa = [[0.0; 9]; 9];
    for i in 0..3 {
        for a in 0..3 {
            for col in 0..9 {
                let (j, b) = (col / 3, col % 3);
                let geometric = if i == j { s[(a, b)] } else { 0.0 };
                let material: f64 = (0..3).map(|c| f[(i, c)] * m[3 * c + a][col]).sum();
                aa[3 * i + a][col] = (geometric + material) * point.dv;
            }
        }
    }
    aa
}

/// Stack Gauss point `g` into the tangent's GEMM operands (`gstack`, `wstack`) and add its
/// pressure coupling `K_(fi)m += (F (-J C^-1))_iA dN_f/dX_A L_m dV` to `ws.k` (where the
/// point's law is mixed).
fn stack_tangent_point(
    t: &KernelTables,
    g: usize,
    point: &GaussPoint,
    s: &Matrix3<f64>,
    d: &Matrix6<f64>,
    mixed: bool,
    ws: &mut Workspace,
) {
    let nf = t.nf;
    let aa = first_elasticity(point, s, d);
    for a in 0..3 {
        let col = ws.gstack.col_as_slice_mut(3 * g + a);
        for (c, gr) in col.iter_mut().zip(&ws.grads) {
            *c = gr[a];
        }
    }
    for (pair, &(i, j)) in COMPONENT_PAIRS.iter().enumerate() {
        let w = &mut ws.wstack[pair];
        for a in 0..3 {
            let row = &aa[3 * i + a][3 * j..3 * j + 3];
            let col = w.col_as_slice_mut(3 * g + a);
            for (c, gr) in col.iter_mut().zip(&ws.grads) {
                *c = row[0] * gr[0] + row[1] * gr[1] + row[2] * gr[2];
            }
        }
    }
    if t.np == 0 || !mixed {
        return;
    }
    let nu = 3 * nf;
    let coupling = point.f * pressure_coupling(&point.strain) * point.dv;
    for h in 0..nf {
        let gr = ws.grads[h];
        for i in 0..3 {
            ws.cvec[3 * h + i] =
                coupling[(i, 0)] * gr[0] + coupling[(i, 1)] * gr[1] + coupling[(i, 2)] * gr[2];
        }
    }
    let nv = &t.pn[g * t.np..(g + 1) * t.np];
    let nl = ws.k.nrows();
    let k = ws.k.as_mut_slice();
    for m in 0..t.np {
        let col = &mut k[(nu + m) * nl..(nu + m) * nl + nu];
        for (kc, cv) in col.iter_mut().zip(&ws.cvec) {
            *kc += cv * nv[m];
        }
    }
}

/// The six GEMMs `K_ij = G W_ij` and the symmetric fill of `ws.k` (displacement blocks, the
/// transposed pressure coupling, the zero pressure-pressure block).
fn finish_tangent(t: &KernelTables, ws: &mut Workspace) {
    let nf = t.nf;
    for (pair, &(i, j)) in COMPONENT_PAIRS.iter().enumerate() {
        let structure = if i == j {
            BlockStructure::TriangularLower
        } else {
            BlockStructure::Rectangular
        };
        tri_matmul(
            ws.kblocks[pair].as_mut(),
            structure,
            Accum::Replace,
            ws.gstack.as_ref(),
            BlockStructure::Rectangular,
            ws.wstack[pair].as_ref().transpose(),
            BlockStructure::Rectangular,
            1.0,
            Par::Seq,
        );
        // K[(3f + i), (3h + j)] and its transpose, each written down the columns of ws.k
        let kb = &ws.kblocks[pair];
        let nl = ws.k.nrows();
        let k = ws.k.as_mut_slice();
        for h in 0..nf {
            let f0 = if i == j { h } else { 0 };
            let col = &kb.col_as_slice(h)[f0..];
            let out = &mut k[(3 * h + j) * nl..(3 * h + j + 1) * nl];
            for (f, &v) in (f0..nf).zip(col) {
                out[3 * f + i] = v;
            }
        }
        for f in 0..nf {
            let h1 = if i == j { f + 1 } else { nf };
            let out = &mut k[(3 * f + i) * nl..(3 * f + i + 1) * nl];
            for h in 0..h1 {
                out[3 * h + j] = kb[(f, h)];
            }
        }
    }
    let nu = 3 * nf;
    for m in 0..t.np {
        for c in 0..nu {
            let v = ws.k[(c, nu + m)];
            ws.k[(nu + m, c)] = v;
        }
    }
}

/// Element tangent by central differences of the element residual (`2 n` residual evaluations,
/// `n` the local unknowns); residual and energy at `q` are left in `ws.r` / returned. Steps:
/// `1e-6` of the element size for displacement coefficients, `1e-6 mu0` for pressures.
pub fn element_fd_tangent(
    problem: &Problem,
    t: &KernelTables,
    e: usize,
    q: &[f64],
    ws: &mut Workspace,
) -> Result<f64, MechanicsError> {
    let nl = q.len();
    let nu = 3 * t.nf;
    let (lo, hi) = problem.mesh.element_aabb(problem.mesh.geometry(), e);
    let size = (hi - lo).norm();
    let mu = problem.shear_modulus();
    ws.q_pert.copy_from_slice(q);
    let mut kfd = DMatrix::zeros(nl, nl);
    for j in 0..nl {
        let h = if j < nu { 1e-6 * size } else { 1e-6 * mu };
        ws.q_pert[j] = q[j] + h;
        let qp = ws.q_pert.clone();
        element_kernel(problem, t, e, &qp, KernelMode::Residual, ws)?;
        ws.r_pert.copy_from_slice(&ws.r);
        ws.q_pert[j] = q[j] - h;
        let qm = ws.q_pert.clone();
        element_kernel(problem, t, e, &qm, KernelMode::Residual, ws)?;
        for i in 0..nl {
            kfd[(i, j)] = (ws.r_pert[i] - ws.r[i]) / (2.0 * h);
        }
        ws.q_pert[j] = q[j];
    }
    // symmetrise (the exact tangent is symmetric)
    for j in 0..nl {
        for i in 0..j {
            let v = 0.5 * (kfd[(i, j)] + kfd[(j, i)]);
            kfd[(i, j)] = v;
            kfd[(j, i)] = v;
        }
    }
    let energy = element_kernel(problem, t, e, q, KernelMode::Residual, ws)?;
    ws.k.copy_from(&kfd);
    Ok(energy)
}
