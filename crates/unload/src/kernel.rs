//! The inverse element kernel: the element residual of the forward equations written with the
//! loaded configuration `x` known and the reference `X` unknown, and its derivative with respect
//! to `X` (and the pressure).
//!
//! # Formulation
//!
//! At a Gauss point with basis `xi`-gradients `dN_f`, the Jacobians `J_x = sum_f x_f (x) dN_f`
//! (known) and `J_X = sum_f X_f (x) dN_f` (unknown) give
//!
//! * `f = dX/dx = J_X J_x^-1`, `F = f^-1 = J_x J_X^-1`, `J = det F = det J_x / det J_X`;
//! * the reference gradients `G_f = grad_X N_f = J_X^-T dN_f` and `dV = det J_X w`;
//! * `S = S_iso + U'(J) J C^-1` (penalty) or `S_iso - p J C^-1` (mixed), `P = F S`.
//!
//! The residual is the forward residual, term by term at the same Gauss points:
//!
//! ```text
//! r_{f,i} = sum_gp [ P_iJ G_fJ - lambda rho0 g_i N_f ] dV  -  lambda sum_face t0_i N_f dA0
//! r_m     = -sum_gp L_m (J - 1) dV  =  -sum_gp L_m (det J_x - det J_X) w
//! ```
//!
//! which is the spatial form `int sigma : grad_x N_f dv - int rho0 g N_f j dv - ...` with
//! `sigma = j F S F^T`, `j = det f`, `dv = det J_x w`: gravity is a dead load **per reference
//! volume**, so on the known loaded domain it is integrated with `rho0 j dv`, not `rho0 dv`
//! (the two agree only where `J = 1` holds point-wise). Dead tractions are per reference area:
//! `dA0 = |X_b x X_c| w` (traction vector) or `N0 dA0 = X_b x X_c w` (pressure `-pi N0`), both
//! functions of the unknown `X`.
//!
//! At fixed `X`, `r` is the gradient of the element energy
//! `Pi_e = sum_gp [W(F) - p (J - 1) - lambda rho0 g . x] dV - lambda sum_face t0 . x dA0` with
//! respect to the **loaded** coefficients `x_f` and the pressures (checked by finite differences).
//!
//! # Tangent (with respect to `X`; the solver's unknown `U = x - X` flips the sign)
//!
//! With `dF = -(F dX_h) (x) G_h`, `d G_f = -G_h (dX_h . G_f)`, `d dV = (G_h . dX_h) dV` and the
//! first elasticity tensor `A_iJmL = delta_im S_JL + F_iI D_IJKL F_mK` (`D = dS/dE`):
//!
//! ```text
//! dr_{f,i}/dX_{h,k} = sum_gp G_fJ Q_{iJ,kL} G_hL dV  -  lambda rho0 g_i N_f G_hk dV  - (faces)
//! Q_{iJ,kL} = -(S_LJ F_ik + F_iI D_IJKL C_Kk) - delta_Jk P_iL + P_iJ delta_kL
//! dr_{f,i}/dp_m   = sum_gp (F dS/dp G_f)_i L_m dV,   dS/dp = -J C^-1
//! dr_m/dX_{h,k}   = sum_gp L_m G_hk dV
//! ```
//!
//! The tangent is not symmetric. The nine blocks `K^{ik} = G^T Q^{ik} G` are stacked GEMMs over
//! all Gauss points (faer), as in the forward kernel.

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};
use mamma_hermite::{FaceQuadrature, LocalFace};
use mamma_material::voigt::tangent_to_tensor;
use mamma_material::{StrainState, pressure_coupling};
use mamma_mechanics::kernel::{KernelTables, constitutive};
use mamma_mechanics::{MechanicsError, Problem};
use nalgebra::{DMatrix, Matrix3, Vector3};

/// Gauss points per direction of the face (traction) integrals, as in the forward solver.
pub const FACE_POINTS_PER_DIRECTION: usize = 4;

/// A dead surface load on one element face, per reference area.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FaceLoad {
    /// A traction vector \[Pa\] per reference area: `t0 dA0`.
    Traction(Vector3<f64>),
    /// A pressure \[Pa\] on the reference normal: `-pi N0 dA0`.
    Pressure(f64),
}

/// Basis values and `xi`-gradients at the Gauss points of each of the six local faces.
#[derive(Clone, Debug)]
pub struct FaceTables {
    /// Per local face ([`LocalFace::index`]): weights, values (`points x nf`), gradients.
    faces: Vec<(Vec<f64>, Vec<f64>, Vec<[f64; 3]>)>,
}

impl FaceTables {
    /// Tables for the problem's basis.
    pub fn new(problem: &Problem) -> Result<Self, MechanicsError> {
        let basis = problem.mesh.basis();
        let nf = basis.n_functions();
        let mut faces = Vec::with_capacity(6);
        for face in LocalFace::ALL {
            let fq = FaceQuadrature::gauss(face, FACE_POINTS_PER_DIRECTION)?;
            let np = fq.weights.len();
            let mut n = vec![0.0; np * nf];
            let mut dn = vec![[0.0; 3]; np * nf];
            for (g, xi) in fq.points.iter().enumerate() {
                basis.gradients_into(
                    *xi,
                    &mut n[g * nf..(g + 1) * nf],
                    &mut dn[g * nf..(g + 1) * nf],
                );
            }
            faces.push((fq.weights, n, dn));
        }
        Ok(Self { faces })
    }
}

/// Per-thread scratch space of the inverse kernel.
#[derive(Clone, Debug)]
pub struct InverseWorkspace {
    /// Local residual (`3 nf + np`).
    pub r: Vec<f64>,
    /// Local derivative of the residual with respect to `(X, p)` (`local x local`).
    pub k: DMatrix<f64>,
    grads: Vec<[f64; 3]>,
    gstack: Mat<f64>,
    qg: Vec<Mat<f64>>,
    nstack: Mat<f64>,
    gk: Vec<Mat<f64>>,
    block: Mat<f64>,
}

impl InverseWorkspace {
    /// Scratch for the tables.
    pub fn new(t: &KernelTables) -> Self {
        let nl = 3 * t.nf + t.np;
        Self {
            r: vec![0.0; nl],
            k: DMatrix::zeros(nl, nl),
            grads: vec![[0.0; 3]; t.ngp * t.nf],
            gstack: Mat::zeros(3 * t.ngp, t.nf),
            qg: (0..9).map(|_| Mat::zeros(3 * t.ngp, t.nf)).collect(),
            nstack: Mat::zeros(t.ngp, t.nf),
            gk: (0..3).map(|_| Mat::zeros(t.ngp, t.nf)).collect(),
            block: Mat::zeros(t.nf, t.nf),
        }
    }
}

/// The element's data: loaded and reference local coefficients (weighted, as
/// [`mamma_hermite::Mesh::gather_into`] gives them), pressures, load factor, face loads.
#[derive(Clone, Copy, Debug)]
pub struct ElementInput<'a> {
    /// Element index (for error reports).
    pub element: usize,
    /// Loaded coefficients `x_f` \[m\].
    pub loaded: &'a [Vector3<f64>],
    /// Reference coefficients `X_f` \[m\].
    pub reference: &'a [Vector3<f64>],
    /// Pressure coefficients \[Pa\] (empty for the penalty formulation).
    pub pressure: &'a [f64],
    /// Load factor of gravity and tractions.
    pub load_factor: f64,
    /// Dead loads on faces of this element.
    pub faces: &'a [(LocalFace, FaceLoad)],
}

/// Quantities at one Gauss point.
struct PointState {
    f: Matrix3<f64>,
    s: Matrix3<f64>,
    pk1: Matrix3<f64>,
    d: nalgebra::Matrix6<f64>,
    strain: StrainState,
    dv: f64,
}

/// Energy `Pi_e`; residual into `ws.r`; with `tangent`, `d r / d(X, p)` into `ws.k`.
pub fn inverse_element(
    problem: &Problem,
    t: &KernelTables,
    faces: &FaceTables,
    input: &ElementInput<'_>,
    tangent: bool,
    ws: &mut InverseWorkspace,
) -> Result<f64, MechanicsError> {
    let (nf, np) = (t.nf, t.np);
    let nu = 3 * nf;
    ws.r.iter_mut().for_each(|v| *v = 0.0);
    if tangent {
        ws.k.fill(0.0);
    }
    let body = problem
        .gravity
        .map(|g| Vector3::from(g.acceleration) * (g.density * input.load_factor))
        .unwrap_or_else(Vector3::zeros);
    let mut energy = 0.0;
    for g in 0..t.ngp {
        let ps = point_state(problem, t, input, g, tangent, ws, &mut energy)?;
        let nv = &t.n[g * nf..(g + 1) * nf];
        let lv = &t.pn[g * np..(g + 1) * np];
        let x_here: Vector3<f64> = (0..nf).map(|f| input.loaded[f] * nv[f]).sum();
        energy -= body.dot(&x_here) * ps.dv;
        for f in 0..nf {
            let gr = ws.grads[g * nf + f];
            for i in 0..3 {
                let pg = ps.pk1[(i, 0)] * gr[0] + ps.pk1[(i, 1)] * gr[1] + ps.pk1[(i, 2)] * gr[2];
                ws.r[3 * f + i] += (pg - body[i] * nv[f]) * ps.dv;
            }
        }
        for m in 0..np {
            ws.r[nu + m] -= lv[m] * (ps.strain.j - 1.0) * ps.dv;
        }
        if tangent {
            point_tangent(t, g, &ps, ws);
        }
    }
    if tangent {
        stacked_blocks(&body, ws);
    }
    for (face, load) in input.faces {
        energy += face_load(t, faces, input, *face, *load, tangent, ws);
    }
    Ok(energy)
}

/// Kinematics and stress at Gauss point `g`; stores the reference gradients in `ws.grads` and
/// adds the strain energy to `energy`.
fn point_state(
    problem: &Problem,
    t: &KernelTables,
    input: &ElementInput<'_>,
    g: usize,
    tangent: bool,
    ws: &mut InverseWorkspace,
    energy: &mut f64,
) -> Result<PointState, MechanicsError> {
    let nf = t.nf;
    let dn = &t.dn[g * nf..(g + 1) * nf];
    let (mut jx, mut jr) = (Matrix3::<f64>::zeros(), Matrix3::<f64>::zeros());
    for f in 0..nf {
        for a in 0..3 {
            for i in 0..3 {
                jx[(i, a)] += input.loaded[f][i] * dn[f][a];
                jr[(i, a)] += input.reference[f][i] * dn[f][a];
            }
        }
    }
    let det_r = jr.determinant();
    let inverted = MechanicsError::InvertedElement {
        element: input.element,
        gauss_point: g,
        det_f: det_r,
    };
    if !(det_r > 0.0) {
        return Err(inverted);
    }
    let inv = jr.try_inverse().ok_or(inverted)?;
    for f in 0..nf {
        ws.grads[g * nf + f] = std::array::from_fn(|jj| {
            dn[f][0] * inv[(0, jj)] + dn[f][1] * inv[(1, jj)] + dn[f][2] * inv[(2, jj)]
        });
    }
    let f_def = jx * inv;
    let strain = StrainState::from_deformation_gradient(&f_def).map_err(|source| {
        MechanicsError::Material {
            element: input.element,
            gauss_point: g,
            source,
        }
    })?;
    let lv = &t.pn[g * t.np..(g + 1) * t.np];
    let p: f64 = lv.iter().zip(input.pressure).map(|(l, p)| l * p).sum();
    let (w, s, d) = constitutive(problem.law_at(input.element, g), &strain, p, tangent);
    let dv = det_r * t.weights[g];
    *energy += w * dv;
    Ok(PointState {
        f: f_def,
        s,
        pk1: f_def * s,
        d,
        strain,
        dv,
    })
}

/// Fill the stacked GEMM operands of Gauss point `g` (`Q G`, `G`, and the gravity operands) and
/// add its pressure rows and columns to `ws.k`.
fn point_tangent(t: &KernelTables, g: usize, ps: &PointState, ws: &mut InverseWorkspace) {
    let (nf, np) = (t.nf, t.np);
    let nu = 3 * nf;
    let dd = tangent_to_tensor(&ps.d);
    let c = ps.f.transpose() * ps.f;
    // q[i][jj][k][l] = Q_{iJ,kL} dV
    let mut q = [[[[0.0f64; 3]; 3]; 3]; 3];
    for i in 0..3 {
        for jj in 0..3 {
            for k in 0..3 {
                for l in 0..3 {
                    let mut a = ps.s[(l, jj)] * ps.f[(i, k)];
                    for ii in 0..3 {
                        let mut dc = 0.0;
                        for kk in 0..3 {
                            dc += dd[ii][jj][kk][l] * c[(kk, k)];
                        }
                        a += ps.f[(i, ii)] * dc;
                    }
                    let mut v = -a + if k == l { ps.pk1[(i, jj)] } else { 0.0 };
                    if jj == k {
                        v -= ps.pk1[(i, l)];
                    }
                    q[i][jj][k][l] = v * ps.dv;
                }
            }
        }
    }
    let nv = &t.n[g * nf..(g + 1) * nf];
    for h in 0..nf {
        let gr = ws.grads[g * nf + h];
        for jj in 0..3 {
            ws.gstack[(3 * g + jj, h)] = gr[jj];
        }
        for i in 0..3 {
            for k in 0..3 {
                let m = &mut ws.qg[3 * i + k];
                for jj in 0..3 {
                    let qq = &q[i][jj][k];
                    m[(3 * g + jj, h)] = qq[0] * gr[0] + qq[1] * gr[1] + qq[2] * gr[2];
                }
            }
        }
        ws.nstack[(g, h)] = nv[h] * ps.dv;
        for k in 0..3 {
            ws.gk[k][(g, h)] = gr[k];
        }
    }
    if np == 0 {
        return;
    }
    let dpdp = ps.f * pressure_coupling(&ps.strain) * ps.dv;
    let lv = &t.pn[g * np..(g + 1) * np];
    for f in 0..nf {
        let gr = ws.grads[g * nf + f];
        let col = dpdp * Vector3::from(gr);
        for m in 0..np {
            for i in 0..3 {
                ws.k[(3 * f + i, nu + m)] += col[i] * lv[m];
                ws.k[(nu + m, 3 * f + i)] += lv[m] * gr[i] * ps.dv;
            }
        }
    }
}

/// `K^{ik} = G^T (Q^{ik} G)` over all Gauss points, plus the gravity term
/// `-lambda rho0 g_i (N dV)^T G_k` (`body = lambda rho0 g`).
fn stacked_blocks(body: &Vector3<f64>, ws: &mut InverseWorkspace) {
    for i in 0..3 {
        for k in 0..3 {
            matmul(
                ws.block.as_mut(),
                Accum::Replace,
                ws.gstack.as_ref().transpose(),
                ws.qg[3 * i + k].as_ref(),
                1.0,
                Par::Seq,
            );
            add_block(&mut ws.k, &ws.block, i, k, 1.0);
        }
    }
    if body.norm() == 0.0 {
        return;
    }
    for k in 0..3 {
        matmul(
            ws.block.as_mut(),
            Accum::Replace,
            ws.nstack.as_ref().transpose(),
            ws.gk[k].as_ref(),
            1.0,
            Par::Seq,
        );
        for i in 0..3 {
            add_block(&mut ws.k, &ws.block, i, k, -body[i]);
        }
    }
}

/// `k[(3 f + i, 3 h + c)] += alpha block[(f, h)]`.
fn add_block(k: &mut DMatrix<f64>, block: &Mat<f64>, i: usize, c: usize, alpha: f64) {
    for h in 0..block.ncols() {
        for f in 0..block.nrows() {
            k[(3 * f + i, 3 * h + c)] += alpha * block[(f, h)];
        }
    }
}

/// A dead load on one face of the element: `r_f -= lambda N_f t0 dA0`, energy
/// `-lambda t0 . x dA0`, and with `tangent` the derivative with respect to `X` of the reference
/// area element: `d(X_b x X_c)/dX_{h,k} = e_k x v_h`, `v_h = dN_h/dxi_b X_c - dN_h/dxi_c X_b`
/// (times the outward sign), `d|a| = a^ . da`. Returns the energy.
fn face_load(
    t: &KernelTables,
    faces: &FaceTables,
    input: &ElementInput<'_>,
    face: LocalFace,
    load: FaceLoad,
    tangent: bool,
    ws: &mut InverseWorkspace,
) -> f64 {
    let nf = t.nf;
    let (weights, n, dn) = &faces.faces[face.index()];
    let [b, c] = face.tangent_axes();
    let sign = face.outward_sign();
    let mut energy = 0.0;
    for (g, wg) in weights.iter().enumerate() {
        let nv = &n[g * nf..(g + 1) * nf];
        let dv = &dn[g * nf..(g + 1) * nf];
        let xb: Vector3<f64> = (0..nf).map(|f| input.reference[f] * dv[f][b]).sum();
        let xc: Vector3<f64> = (0..nf).map(|f| input.reference[f] * dv[f][c]).sum();
        let a = xb.cross(&xc) * sign;
        let scale = input.load_factor * wg;
        let tr = match load {
            FaceLoad::Traction(t0) => t0 * (a.norm() * scale),
            FaceLoad::Pressure(pi) => a * (-pi * scale),
        };
        let x_here: Vector3<f64> = (0..nf).map(|f| input.loaded[f] * nv[f]).sum();
        energy -= tr.dot(&x_here);
        for f in 0..nf {
            for i in 0..3 {
                ws.r[3 * f + i] -= tr[i] * nv[f];
            }
        }
        if !tangent {
            continue;
        }
        let a_hat = a / a.norm();
        for h in 0..nf {
            let v = (xc * dv[h][b] - xb * dv[h][c]) * sign;
            let dtr: Matrix3<f64> = match load {
                FaceLoad::Traction(t0) => t0 * v.cross(&a_hat).transpose() * scale,
                FaceLoad::Pressure(pi) => v.cross_matrix() * (pi * scale),
            };
            for f in 0..nf {
                for i in 0..3 {
                    for k in 0..3 {
                        ws.k[(3 * f + i, 3 * h + k)] -= nv[f] * dtr[(i, k)];
                    }
                }
            }
        }
    }
    energy
}
