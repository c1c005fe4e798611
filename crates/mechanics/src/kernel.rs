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
//! Dense products use stacked GEMMs over all Gauss points: `K_mat = B_all^T (D B)_all`.

use crate::MechanicsError;
use crate::problem::Problem;
use crate::regions::PointLaw;
use faer::linalg::matmul::triangular::{BlockStructure, matmul as tri_matmul};
use faer::{Accum, Mat, Par};
use mamma_material::{StrainState, pressure_coupling, pressure_stress, pressure_tangent, to_voigt};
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

/// Per-thread scratch space of the element kernel.
#[derive(Clone, Debug)]
pub struct Workspace {
    x0: Vec<Vector3<f64>>,
    grads: Vec<[f64; 3]>,
    bstack: Mat<f64>,
    dbstack: Mat<f64>,
    gstack: Mat<f64>,
    sgstack: Mat<f64>,
    kmat: Mat<f64>,
    kgeo: Mat<f64>,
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
            bstack: Mat::zeros(6 * t.ngp, nu),
            dbstack: Mat::zeros(6 * t.ngp, nu),
            gstack: Mat::zeros(3 * t.ngp, t.nf),
            sgstack: Mat::zeros(3 * t.ngp, t.nf),
            kmat: Mat::zeros(nu, nu),
            kgeo: Mat::zeros(t.nf, t.nf),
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

/// Energy, residual (into `ws.r`) and, for [`KernelMode::Tangent`], the tangent (into `ws.k`) of
/// element `e` for local coefficients `q` (weighted displacement coefficients, then pressures).
pub fn element_kernel(
    problem: &Problem,
    t: &KernelTables,
    e: usize,
    q: &[f64],
    mode: KernelMode,
    ws: &mut Workspace,
) -> Result<f64, MechanicsError> {
    let mesh = &problem.mesh;
    let nf = t.nf;
    let nu = 3 * nf;
    let np = t.np;
    mesh.gather_into(e, mesh.geometry(), &mut ws.x0);
    ws.r.iter_mut().for_each(|v| *v = 0.0);
    let tangent = mode == KernelMode::Tangent;
    if tangent && np > 0 {
        ws.k.fill(0.0);
    }
    let mut energy = 0.0;
    for g in 0..t.ngp {
        let dn = &t.dn[g * nf..(g + 1) * nf];
        let nv = &t.pn[g * np..(g + 1) * np];
        // reference Jacobian dX/dxi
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
        let dv = det0 * t.weights[g];
        let mut f_def: Matrix3<f64> = Matrix3::identity();
        for f in 0..nf {
            let mut gr = [0.0; 3];
            for jx in 0..3 {
                gr[jx] =
                    dn[f][0] * inv0[(0, jx)] + dn[f][1] * inv0[(1, jx)] + dn[f][2] * inv0[(2, jx)];
            }
            ws.grads[f] = gr;
            let u = [q[3 * f], q[3 * f + 1], q[3 * f + 2]];
            for i in 0..3 {
                for jx in 0..3 {
                    f_def[(i, jx)] += u[i] * gr[jx];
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
        let ks = StrainState::from_deformation_gradient(&f_def).map_err(|source| {
            MechanicsError::Material {
                element: e,
                gauss_point: g,
                source,
            }
        })?;
        let p = (0..np).map(|m| nv[m] * q[nu + m]).sum::<f64>();
        let law = problem.law_at(e, g);
        let (w, s, d) = constitutive(law, &ks, p, tangent);
        energy += w * dv;
        let pk1 = f_def * s;
        for f in 0..nf {
            let gr = ws.grads[f];
            for i in 0..3 {
                ws.r[3 * f + i] +=
                    (pk1[(i, 0)] * gr[0] + pk1[(i, 1)] * gr[1] + pk1[(i, 2)] * gr[2]) * dv;
            }
        }
        for m in 0..np * usize::from(law.mixed) {
            ws.r[nu + m] -= nv[m] * (ks.j - 1.0) * dv;
        }
        if tangent {
            let dd: Matrix6<f64> = d * dv;
            let sd: Matrix3<f64> = s * dv;
            let row = 6 * g;
            for f in 0..nf {
                let gr = ws.grads[f];
                for i in 0..3 {
                    let c = 3 * f + i;
                    let b = [
                        f_def[(i, 0)] * gr[0],
                        f_def[(i, 1)] * gr[1],
                        f_def[(i, 2)] * gr[2],
                        f_def[(i, 0)] * gr[1] + f_def[(i, 1)] * gr[0],
                        f_def[(i, 1)] * gr[2] + f_def[(i, 2)] * gr[1],
                        f_def[(i, 0)] * gr[2] + f_def[(i, 2)] * gr[0],
                    ];
                    for r in 0..6 {
                        ws.bstack[(row + r, c)] = b[r];
                    }
                    for r in 0..6 {
                        let mut acc = 0.0;
                        for s6 in 0..6 {
                            acc += dd[(r, s6)] * b[s6];
                        }
                        ws.dbstack[(row + r, c)] = acc;
                    }
                }
                for a in 0..3 {
                    ws.gstack[(3 * g + a, f)] = gr[a];
                    ws.sgstack[(3 * g + a, f)] =
                        sd[(a, 0)] * gr[0] + sd[(a, 1)] * gr[1] + sd[(a, 2)] * gr[2];
                }
            }
            if np > 0 && law.mixed {
                let cp: nalgebra::Vector6<f64> = to_voigt(&pressure_coupling(&ks)) * dv;
                for c in 0..nu {
                    let mut acc = 0.0;
                    for r in 0..6 {
                        acc += ws.bstack[(row + r, c)] * cp[r];
                    }
                    ws.cvec[c] = acc;
                }
                for m in 0..np {
                    for c in 0..nu {
                        ws.k[(c, nu + m)] += ws.cvec[c] * nv[m];
                    }
                }
            }
        }
    }
    if tangent {
        // lower triangles of B^T (D B) and G^T (S G) (both symmetric), faer's GEMM
        tri_matmul(
            ws.kmat.as_mut(),
            BlockStructure::TriangularLower,
            Accum::Replace,
            ws.bstack.as_ref().transpose(),
            BlockStructure::Rectangular,
            ws.dbstack.as_ref(),
            BlockStructure::Rectangular,
            1.0,
            Par::Seq,
        );
        tri_matmul(
            ws.kgeo.as_mut(),
            BlockStructure::TriangularLower,
            Accum::Replace,
            ws.gstack.as_ref().transpose(),
            BlockStructure::Rectangular,
            ws.sgstack.as_ref(),
            BlockStructure::Rectangular,
            1.0,
            Par::Seq,
        );
        for cb in 0..nu {
            for ca in cb..nu {
                let v = ws.kmat[(ca, cb)];
                ws.k[(ca, cb)] = v;
                ws.k[(cb, ca)] = v;
            }
        }
        for fb in 0..nf {
            for fa in fb..nf {
                let v = ws.kgeo[(fa, fb)];
                for i in 0..3 {
                    ws.k[(3 * fa + i, 3 * fb + i)] += v;
                    if fa != fb {
                        ws.k[(3 * fb + i, 3 * fa + i)] += v;
                    }
                }
            }
        }
        for m in 0..np {
            for c in 0..nu {
                let v = ws.k[(c, nu + m)];
                ws.k[(nu + m, c)] = v;
            }
            for m2 in 0..np {
                ws.k[(nu + m, nu + m2)] = 0.0;
            }
        }
    }
    Ok(energy)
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
