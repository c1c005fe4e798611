//! Global assembly into a sparsity pattern built once.
//!
//! The pattern (lower triangle over the free unknowns) and, per element, the position in the
//! value array of every local pair are computed at construction; each assembly evaluates the
//! element kernels in parallel (rayon, chunks of elements, per-thread workspaces) and scatters
//! the chunk's results **sequentially in element order**, so the result is bitwise identical for
//! any number of threads.

use crate::MechanicsError;
use crate::contribution::{Contribution, ContributionContext, ElementSink};
use crate::dofs::{CONSTRAINED, DofLayout};
use crate::kernel::{KernelMode, KernelTables, Workspace, element_fd_tangent, element_kernel};
use crate::linsolve::SymmetricMatrix;
use crate::problem::{Problem, TangentKind};
use mamma_hermite::FaceQuadrature;
use nalgebra::{DMatrix, Vector3};
use rayon::prelude::*;

/// Energy, local residual and local tangent of one element, reused across assemblies (the
/// kernel's workspace buffers are swapped in, not copied).
#[derive(Debug)]
struct ElementOutput {
    energy: f64,
    r: Vec<f64>,
    k: DMatrix<f64>,
    error: Option<MechanicsError>,
}

/// Result of one assembly.
#[derive(Clone, Debug)]
pub struct Assembled {
    /// Residual over all unknowns (constrained rows hold the reactions) \[N, m^3\].
    pub residual: Vec<f64>,
    /// Total potential energy (internal + contributions - external work) \[J\].
    pub energy: f64,
    /// Wall time spent in the contributions (contact) \[s\].
    pub contributions_time_s: f64,
}

/// Assembler of one problem.
pub struct Assembler {
    /// Unknown numbering.
    pub layout: DofLayout,
    /// Basis tables.
    pub tables: KernelTables,
    /// The tangent over the free unknowns (values valid after a tangent assembly): the lower
    /// triangle, and the whole matrix when it is symmetric.
    pub matrix: SymmetricMatrix,
    /// For a non-symmetric tangent (a contribution says so), the transposed entries: at the
    /// position of `(i, j)`, `i >= j`, this holds `K[j][i]` while `matrix` holds `K[i][j]`.
    pub upper: Option<Vec<f64>>,
    /// For a non-symmetric tangent whose contributions give a symmetric correction
    /// ([`Contribution::symmetric_correction`]): the lower triangle of the symmetric
    /// approximation (the GMRES preconditioner's matrix), valid after a tangent assembly.
    pub symmetric_approximation: Option<SymmetricMatrix>,
    /// Scratch for the transposed entries of the corrections (discarded).
    correction_upper: Vec<f64>,
    positions: Vec<u32>,
    tri_len: usize,
    /// Dead external force at load factor 1 over all unknowns (gravity, tractions) \[N\].
    pub external: Vec<f64>,
    chunk: usize,
    threads: usize,
    outputs: Vec<ElementOutput>,
    loc: Vec<(usize, f64)>,
}

impl std::fmt::Debug for Assembler {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Assembler")
            .field("n_free", &self.layout.n_free)
            .field("nnz", &self.matrix.nnz())
            .finish()
    }
}

fn tri(i: usize, j: usize) -> usize {
    // i >= j
    i * (i + 1) / 2 + j
}

impl Assembler {
    /// Build the numbering, the pattern, the scatter maps and the dead loads.
    pub fn new(problem: &Problem) -> Result<Self, MechanicsError> {
        Self::with_contributions(problem, &[])
    }

    /// As [`Assembler::new`], with the extra couplings the contributions declare.
    pub fn with_contributions(
        problem: &Problem,
        contributions: &[Box<dyn Contribution>],
    ) -> Result<Self, MechanicsError> {
        let layout = DofLayout::new(problem)?;
        let tables = KernelTables::new(problem, layout.p_per_element);
        let mesh = &problem.mesh;
        let ne = mesh.n_elements();
        let nl = layout.local_len;
        let tri_len = nl * (nl + 1) / 2;
        // pattern
        let mut cols: Vec<Vec<u32>> = vec![Vec::new(); layout.n_free];
        let mut loc = Vec::with_capacity(nl);
        for e in 0..ne {
            layout.element_unknowns_into(mesh, e, &mut loc);
            let free: Vec<u32> = loc
                .iter()
                .map(|&(g, _)| layout.free_index[g])
                .filter(|&f| f != CONSTRAINED)
                .collect();
            for &a in &free {
                for &b in &free {
                    if a >= b {
                        cols[b as usize].push(a);
                    }
                }
            }
            if e % 64 == 63 {
                for c in cols.iter_mut() {
                    c.sort_unstable();
                    c.dedup();
                }
            }
        }
        for c in contributions {
            for group in c.coupling_groups(problem) {
                let free: Vec<u32> = group
                    .iter()
                    .flat_map(|&g| (0..3).map(move |k| 3 * g + k))
                    .map(|k| layout.free_index[k])
                    .filter(|&f| f != CONSTRAINED)
                    .collect();
                for &a in &free {
                    for &b in &free {
                        if a >= b {
                            cols[b as usize].push(a);
                        }
                    }
                }
            }
        }
        let cols: Vec<Vec<usize>> = cols
            .into_iter()
            .map(|mut c| {
                c.sort_unstable();
                c.dedup();
                c.into_iter().map(|v| v as usize).collect()
            })
            .collect();
        let matrix = SymmetricMatrix::from_columns(&cols);
        drop(cols);
        let mut positions = Vec::new();
        positions
            .try_reserve_exact(ne * tri_len)
            .map_err(|_| MechanicsError::OutOfMemory {
                what: "element scatter map",
            })?;
        for e in 0..ne {
            layout.element_unknowns_into(mesh, e, &mut loc);
            for i in 0..nl {
                let fi = layout.free_index[loc[i].0];
                for j in 0..=i {
                    let fj = layout.free_index[loc[j].0];
                    let p = if fi == CONSTRAINED || fj == CONSTRAINED {
                        u32::MAX
                    } else {
                        matrix
                            .position(fi as usize, fj as usize)
                            .expect("pattern holds every element pair")
                            as u32
                    };
                    positions.push(p);
                }
            }
        }
        let external = external_loads(problem, &layout, &tables)?;
        let threads = problem.settings.threads;
        let upper = if contributions.iter().any(|c| !c.symmetric()) {
            Some(vec![0.0; matrix.nnz()])
        } else {
            None
        };
        Ok(Self {
            layout,
            tables,
            upper,
            matrix,
            positions,
            tri_len,
            external,
            chunk: 32,
            threads,
            outputs: Vec::new(),
            loc: Vec::with_capacity(nl),
            symmetric_approximation: None,
            correction_upper: Vec::new(),
        })
    }

    /// Number of threads requested (0 = ambient pool).
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Assemble the residual (and the tangent into `self.matrix` when `tangent`) at the unknowns
    /// `z` and load factor `lambda`. `lift`, when given, holds increments of the constrained
    /// unknowns (zero elsewhere); `K_fc lift` is added to the free residual rows (the linearised
    /// effect of moving the prescribed dofs), which makes the first Newton iteration of a
    /// displacement-driven step consistent.
    pub fn assemble(
        &mut self,
        problem: &Problem,
        z: &[f64],
        lambda: f64,
        tangent: bool,
        lift: Option<&[f64]>,
        contributions: &[Box<dyn Contribution>],
    ) -> Result<Assembled, MechanicsError> {
        let mut residual = vec![0.0; self.layout.n_total()];
        if tangent {
            self.matrix.values.iter_mut().for_each(|v| *v = 0.0);
            if let Some(u) = self.upper.as_mut() {
                u.iter_mut().for_each(|v| *v = 0.0);
            }
        }
        let mut energy = self.assemble_elements(problem, z, tangent, lift, &mut residual)?;
        let t_contrib = std::time::Instant::now();
        if !contributions.is_empty() {
            let ctx_data = split_displacement(problem, &self.layout, z);
            for c in contributions {
                energy += self.add_contribution(
                    problem,
                    c.as_ref(),
                    &ctx_data,
                    lambda,
                    tangent,
                    lift,
                    &mut residual,
                )?;
            }
        }
        if tangent && self.upper.is_some() {
            self.symmetric_approximation_into(problem, z, lambda, contributions)?;
        }
        let contributions_time_s = t_contrib.elapsed().as_secs_f64();
        energy -= self.subtract_dead_loads(z, lambda, &mut residual);
        if !energy.is_finite() || residual.iter().any(|v| !v.is_finite()) {
            return Err(MechanicsError::Diverged {
                load_factor: lambda,
                iterations: 0,
                reason: "non-finite residual".into(),
            });
        }
        Ok(Assembled {
            residual,
            energy,
            contributions_time_s,
        })
    }

    /// The element kernels in chunks of elements (parallel within a chunk), scattered into
    /// `residual` and `self.matrix`; returns the strain energy \[J\].
    fn assemble_elements(
        &mut self,
        problem: &Problem,
        z: &[f64],
        tangent: bool,
        lift: Option<&[f64]>,
        residual: &mut [f64],
    ) -> Result<f64, MechanicsError> {
        let mesh = &problem.mesh;
        let ne = mesh.n_elements();
        let mode = if tangent && problem.settings.tangent == TangentKind::Analytic {
            KernelMode::Tangent
        } else {
            KernelMode::Residual
        };
        let fd = tangent && problem.settings.tangent == TangentKind::FiniteDifference;
        let mut energy = 0.0;
        let chunk = self.chunk * rayon::current_num_threads().max(1);
        let mut start = 0;
        while start < ne {
            let end = (start + chunk).min(ne);
            self.evaluate_elements(problem, z, start..end, mode, fd, tangent);
            for (i, out) in self.outputs[..end - start].iter_mut().enumerate() {
                if let Some(err) = out.error.take() {
                    return Err(err);
                }
                let e = start + i;
                energy += out.energy;
                self.layout.element_unknowns_into(mesh, e, &mut self.loc);
                scatter(
                    &mut self.matrix.values,
                    self.upper.as_deref_mut(),
                    &self.positions[e * self.tri_len..(e + 1) * self.tri_len],
                    &self.layout.free_index,
                    &self.loc,
                    &out.r,
                    if tangent { Some(&out.k) } else { None },
                    lift,
                    residual,
                );
            }
            start = end;
        }
        Ok(energy)
    }

    /// `self.symmetric_approximation` = the assembled tangent plus every contribution's
    /// [`Contribution::symmetric_correction`] (lower triangle), or `None` when none gives one.
    fn symmetric_approximation_into(
        &mut self,
        problem: &Problem,
        z: &[f64],
        lambda: f64,
        contributions: &[Box<dyn Contribution>],
    ) -> Result<(), MechanicsError> {
        let (u, x) = split_displacement(problem, &self.layout, z);
        let ctx = ContributionContext {
            problem,
            layout: &self.layout,
            displacement: &u,
            geometry: &x,
            load_factor: lambda,
            tangent: true,
        };
        let mut sink = ElementSink::default();
        let mut any = false;
        for c in contributions {
            any |= c.symmetric_correction(&ctx, &mut sink)?;
        }
        if !any {
            self.symmetric_approximation = None;
            return Ok(());
        }
        let mut approx = self
            .symmetric_approximation
            .take()
            .unwrap_or_else(|| self.matrix.clone());
        approx.values.copy_from_slice(&self.matrix.values);
        self.correction_upper.resize(self.matrix.nnz(), 0.0);
        let nu_loc = 3 * self.tables.nf;
        let mut loc = Vec::with_capacity(self.layout.local_len);
        let mut ignored = vec![0.0; self.layout.n_total()];
        let zero = vec![0.0; nu_loc];
        for (e, _, k) in sink.entries {
            let Some(k) = k.filter(|k| k.nrows() == nu_loc) else {
                continue;
            };
            self.layout
                .element_unknowns_into(&problem.mesh, e, &mut loc);
            loc.truncate(nu_loc);
            scatter(
                &mut approx.values,
                Some(&mut self.correction_upper),
                &self.positions[e * self.tri_len..(e + 1) * self.tri_len],
                &self.layout.free_index,
                &loc,
                &zero,
                Some(&k),
                None,
                &mut ignored,
            );
        }
        self.symmetric_approximation = Some(approx);
        Ok(())
    }

    /// One contribution (contact...): its element entries scattered like element kernels, its
    /// global entries (rows and columns of any unknowns inside the declared coupling groups)
    /// added entry by entry; returns its energy \[J\].
    #[allow(clippy::too_many_arguments)]
    fn add_contribution(
        &mut self,
        problem: &Problem,
        c: &dyn Contribution,
        (u, x): &(Vec<Vector3<f64>>, Vec<Vector3<f64>>),
        lambda: f64,
        tangent: bool,
        lift: Option<&[f64]>,
        residual: &mut [f64],
    ) -> Result<f64, MechanicsError> {
        let mesh = &problem.mesh;
        let nu_loc = 3 * self.tables.nf;
        let layout = &self.layout;
        let ctx = ContributionContext {
            problem,
            layout,
            displacement: u,
            geometry: x,
            load_factor: lambda,
            tangent,
        };
        let mut sink = ElementSink::default();
        let energy = c.assemble(&ctx, &mut sink)?;
        let mut loc = Vec::with_capacity(layout.local_len);
        for (e, r, k) in sink.entries {
            if r.len() != nu_loc || k.as_ref().is_some_and(|k| k.nrows() != nu_loc) {
                return Err(MechanicsError::Contribution(format!(
                    "{}: element contribution of wrong size {}",
                    c.name(),
                    r.len()
                )));
            }
            layout.element_unknowns_into(mesh, e, &mut loc);
            loc.truncate(nu_loc);
            scatter(
                &mut self.matrix.values,
                self.upper.as_deref_mut(),
                &self.positions[e * self.tri_len..(e + 1) * self.tri_len],
                &layout.free_index,
                &loc,
                &r,
                k.as_ref(),
                lift,
                residual,
            );
        }
        for (unknowns, r, k) in sink.global {
            if r.len() != unknowns.len() || k.as_ref().is_some_and(|k| k.nrows() != unknowns.len())
            {
                return Err(MechanicsError::Contribution(format!(
                    "{}: global contribution of inconsistent size",
                    c.name()
                )));
            }
            for (a, &ka) in unknowns.iter().enumerate() {
                residual[ka] += r[a];
            }
            if let Some(k) = k {
                self.add_global_tangent(c, &unknowns, &k, lift, residual)?;
            }
        }
        Ok(energy)
    }

    /// A dense block `k` over global `unknowns` into the lower triangle of `self.matrix`; columns
    /// of constrained unknowns move `k lift` to the residual.
    fn add_global_tangent(
        &mut self,
        c: &dyn Contribution,
        unknowns: &[usize],
        k: &DMatrix<f64>,
        lift: Option<&[f64]>,
        residual: &mut [f64],
    ) -> Result<(), MechanicsError> {
        let free = &self.layout.free_index;
        for (a, &ka) in unknowns.iter().enumerate() {
            let fa = free[ka];
            if fa == CONSTRAINED {
                continue;
            }
            for (b, &kb) in unknowns.iter().enumerate() {
                let fb = free[kb];
                if fb == CONSTRAINED {
                    if let Some(lift) = lift
                        && lift[kb] != 0.0
                    {
                        residual[ka] += k[(a, b)] * lift[kb];
                    }
                    continue;
                }
                if fa >= fb {
                    let p = self
                        .matrix
                        .position(fa as usize, fb as usize)
                        .ok_or_else(|| {
                            MechanicsError::Contribution(format!(
                                "{}: coupling outside the declared groups",
                                c.name()
                            ))
                        })?;
                    self.matrix.values[p] += k[(a, b)];
                }
            }
        }
        Ok(())
    }

    /// `r -= lambda f` for the dead loads `f` (gravity, tractions); returns their potential
    /// `lambda f . z` \[J\] (to subtract from the energy).
    fn subtract_dead_loads(&self, z: &[f64], lambda: f64, residual: &mut [f64]) -> f64 {
        let mut work = 0.0;
        if lambda != 0.0 {
            for (k, (r, f)) in residual.iter_mut().zip(&self.external).enumerate() {
                if *f != 0.0 {
                    *r -= lambda * f;
                    work += lambda * f * z[k];
                }
            }
        }
        work
    }

    /// Run the element kernels of `elements` in parallel into `self.outputs[..]` (one per
    /// element, in order; a failed element keeps its error there).
    fn evaluate_elements(
        &mut self,
        problem: &Problem,
        z: &[f64],
        elements: std::ops::Range<usize>,
        mode: KernelMode,
        fd: bool,
        tangent: bool,
    ) {
        let nl = self.layout.local_len;
        while self.outputs.len() < elements.len() {
            self.outputs.push(ElementOutput {
                energy: 0.0,
                r: vec![0.0; nl],
                k: DMatrix::zeros(nl, nl),
                error: None,
            });
        }
        let (layout, tables, mesh) = (&self.layout, &self.tables, &problem.mesh);
        let first = elements.start;
        self.outputs[..elements.len()]
            .par_iter_mut()
            .enumerate()
            .for_each_init(
                || {
                    (
                        Workspace::new(tables),
                        Vec::with_capacity(nl),
                        vec![0.0; nl],
                    )
                },
                |(ws, loc, q), (i, out)| {
                    let e = first + i;
                    layout.element_unknowns_into(mesh, e, loc);
                    for (l, &(g, w)) in loc.iter().enumerate() {
                        q[l] = w * z[g];
                    }
                    let result = if fd {
                        element_fd_tangent(problem, tables, e, q, ws)
                    } else {
                        element_kernel(problem, tables, e, q, mode, ws)
                    };
                    match result {
                        Ok(energy) => {
                            out.energy = energy;
                            std::mem::swap(&mut out.r, &mut ws.r);
                            if tangent {
                                std::mem::swap(&mut out.k, &mut ws.k);
                            }
                            out.error = None;
                        }
                        Err(err) => out.error = Some(err),
                    }
                },
            );
    }

    /// Residual restricted to the free unknowns.
    pub fn free_part(&self, full: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.layout.n_free];
        for (k, &f) in self.layout.free_index.iter().enumerate() {
            if f != CONSTRAINED {
                out[f as usize] = full[k];
            }
        }
        out
    }
}

/// Scatter one element's local residual (and tangent, lower triangle in local order) with the
/// dof weights; `K_fc lift` goes into the free residual rows.
#[allow(clippy::too_many_arguments)]
fn scatter(
    values: &mut [f64],
    mut upper: Option<&mut [f64]>,
    pos: &[u32],
    free_index: &[u32],
    loc: &[(usize, f64)],
    r: &[f64],
    k: Option<&DMatrix<f64>>,
    lift: Option<&[f64]>,
    residual: &mut [f64],
) {
    let n = loc.len();
    for a in 0..n {
        residual[loc[a].0] += loc[a].1 * r[a];
    }
    let Some(k) = k else { return };
    for a in 0..n {
        let wa = loc[a].1;
        let row = tri(a, 0);
        for b in 0..=a {
            let p = pos[row + b];
            if p != u32::MAX {
                let w = wa * loc[b].1;
                match upper.as_deref_mut() {
                    // symmetric: K[a][b] = K[b][a], read down column a (contiguous)
                    None => values[p as usize] += w * k[(b, a)],
                    Some(up) => {
                        // lower slot holds K[max][min] in global free numbering
                        let (fa, fb) = (free_index[loc[a].0], free_index[loc[b].0]);
                        let (lo, hi) = if fa >= fb {
                            (k[(a, b)], k[(b, a)])
                        } else {
                            (k[(b, a)], k[(a, b)])
                        };
                        values[p as usize] += w * lo;
                        if fa != fb {
                            up[p as usize] += w * hi;
                        }
                    }
                }
            }
        }
    }
    if let Some(lift) = lift {
        for a in 0..n {
            if free_index[loc[a].0] == CONSTRAINED {
                continue;
            }
            let mut acc = 0.0;
            for b in 0..n {
                if free_index[loc[b].0] == CONSTRAINED {
                    let d = lift[loc[b].0];
                    if d != 0.0 {
                        acc += k[(a, b)] * loc[b].1 * d;
                    }
                }
            }
            residual[loc[a].0] += loc[a].1 * acc;
        }
    }
}

/// Displacement and current geometry coefficients (per mesh dof) of an unknown vector.
pub fn split_displacement(
    problem: &Problem,
    layout: &DofLayout,
    z: &[f64],
) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
    let geo = problem.mesh.geometry();
    let n = layout.n_u / 3;
    let u: Vec<Vector3<f64>> = (0..n)
        .map(|g| Vector3::new(z[3 * g], z[3 * g + 1], z[3 * g + 2]))
        .collect();
    let x = u.iter().zip(geo).map(|(u, x)| u + x).collect();
    (u, x)
}

/// Dead loads at load factor 1: gravity `int rho g N dV` and tractions `int t N dA`.
fn external_loads(
    problem: &Problem,
    layout: &DofLayout,
    tables: &KernelTables,
) -> Result<Vec<f64>, MechanicsError> {
    let mesh = &problem.mesh;
    let mut f = vec![0.0; layout.n_total()];
    let nf = tables.nf;
    let mut loc = Vec::new();
    if let Some(g) = &problem.gravity {
        let b = Vector3::from(g.acceleration) * g.density;
        for e in 0..mesh.n_elements() {
            layout.element_unknowns_into(mesh, e, &mut loc);
            for (gp, xi) in problem.quadrature().points.iter().enumerate() {
                let (_, j0) = mesh.point_and_jacobian(e, *xi);
                let dv = j0.determinant() * tables.weights[gp];
                for fn_ in 0..nf {
                    let nval = tables.n[gp * nf + fn_];
                    for c in 0..3 {
                        let (k, w) = loc[3 * fn_ + c];
                        f[k] += w * b[c] * nval * dv;
                    }
                }
            }
        }
    }
    if let Some(bf) = &problem.body_force {
        for e in 0..mesh.n_elements() {
            layout.element_unknowns_into(mesh, e, &mut loc);
            for (gp, xi) in problem.quadrature().points.iter().enumerate() {
                let (x0, j0) = mesh.point_and_jacobian(e, *xi);
                let dv = j0.determinant() * tables.weights[gp];
                let b = (bf.0)([x0.x, x0.y, x0.z]);
                for fn_ in 0..nf {
                    let nval = tables.n[gp * nf + fn_];
                    for c in 0..3 {
                        let (k, w) = loc[3 * fn_ + c];
                        f[k] += w * b[c] * nval * dv;
                    }
                }
            }
        }
    }
    let basis = mesh.basis();
    let mut nv = vec![0.0; nf];
    for t in &problem.tractions {
        let faces = mesh.face_set(&t.faces)?;
        for bf in faces {
            layout.element_unknowns_into(mesh, bf.element, &mut loc);
            let fq = FaceQuadrature::gauss(bf.face, 4)?;
            for (st, w) in fq.face_points.iter().zip(&fq.weights) {
                let (n0, da) = mesh.face_normal(mesh.geometry(), bf.element, bf.face, *st);
                let tr = match t.pressure {
                    Some(p) => -p * n0,
                    None => Vector3::from(t.traction),
                };
                basis.values_into(bf.face.xi(*st), &mut nv);
                for fn_ in 0..nf {
                    for c in 0..3 {
                        let (k, wt) = loc[3 * fn_ + c];
                        f[k] += wt * tr[c] * nv[fn_] * da * w;
                    }
                }
            }
        }
    }
    Ok(f)
}
