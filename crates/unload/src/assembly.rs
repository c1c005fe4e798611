//! Assembly of the inverse problem: the forward problem's numbering and sparsity pattern
//! (`mamma_mechanics::assembly::Assembler`), both triangles of the non-symmetric tangent, the
//! element kernels in parallel and scattered in element order (results independent of the
//! thread count).
//!
//! The unknowns are those of the forward problem: `z = [U; p]` with `U = x - X` per mesh dof
//! (the displacement that carries the reference to the loaded shape) and the pressures. A
//! support prescribes `U` exactly where the forward problem prescribes the displacement.

use crate::kernel::{ElementInput, FaceLoad, FaceTables, InverseWorkspace, inverse_element};
use mamma_hermite::LocalFace;
use mamma_mechanics::assembly::Assembler;
use mamma_mechanics::dofs::CONSTRAINED;
use mamma_mechanics::kernel::KernelTables;
use mamma_mechanics::linsolve::SymmetricMatrix;
use mamma_mechanics::{DofLayout, MechanicsError, Problem};
use nalgebra::{DMatrix, Vector3};
use rayon::prelude::*;

/// Marks a position in the transposed (upper) value array.
const UPPER: u32 = 1 << 31;
/// A local pair with a constrained unknown.
const NONE: u32 = u32::MAX;
/// Elements per rayon task.
const CHUNK: usize = 32;

/// Energy, local residual and local tangent of one element.
type ElementResult = (f64, Vec<f64>, Option<DMatrix<f64>>);

/// Residual and energy of one assembly.
#[derive(Clone, Debug)]
pub struct InverseAssembled {
    /// Residual over all unknowns (constrained rows hold the reactions) \[N, m^3\].
    pub residual: Vec<f64>,
    /// Sum of the element energies `Pi_e` \[J\] (a potential in the loaded coefficients, not in
    /// the unknown reference).
    pub energy: f64,
}

/// The assembler of the inverse problem of one loaded body.
#[derive(Debug)]
pub struct InverseAssembler {
    /// Numbering of the unknowns `[U; p]` (the forward problem's).
    pub layout: DofLayout,
    /// Volume basis tables.
    pub tables: KernelTables,
    faces: FaceTables,
    /// Lower triangle `K[i][j]`, `i >= j`, of the tangent `dR/dz` over the free unknowns.
    pub lower: SymmetricMatrix,
    /// At the position of `(i, j)` in `lower`, the transposed entry `K[j][i]`.
    pub upper: Vec<f64>,
    positions: Vec<u32>,
    face_loads: Vec<Vec<(LocalFace, FaceLoad)>>,
}

impl InverseAssembler {
    /// Numbering, pattern, scatter map and the face loads of `problem` (defined on the loaded
    /// mesh).
    pub fn new(problem: &Problem) -> Result<Self, MechanicsError> {
        let Assembler {
            layout,
            tables,
            matrix,
            ..
        } = Assembler::new(problem)?;
        if matrix.nnz() >= UPPER as usize {
            return Err(MechanicsError::OutOfMemory {
                what: "inverse tangent (more than 2^31 entries)",
            });
        }
        let mesh = &problem.mesh;
        let nl = layout.local_len;
        let mut positions = Vec::new();
        positions
            .try_reserve_exact(mesh.n_elements() * nl * nl)
            .map_err(|_| MechanicsError::OutOfMemory {
                what: "inverse scatter map",
            })?;
        let mut loc = Vec::with_capacity(nl);
        for e in 0..mesh.n_elements() {
            layout.element_unknowns_into(mesh, e, &mut loc);
            for a in 0..nl {
                let fa = layout.free_index[loc[a].0];
                for b in 0..nl {
                    let fb = layout.free_index[loc[b].0];
                    positions.push(pair_position(&matrix, fa, fb));
                }
            }
        }
        let mut face_loads = vec![Vec::new(); mesh.n_elements()];
        for t in &problem.tractions {
            let load = match t.pressure {
                Some(pi) => FaceLoad::Pressure(pi),
                None => FaceLoad::Traction(Vector3::from(t.traction)),
            };
            for bf in mesh.face_set(&t.faces)? {
                face_loads[bf.element].push((bf.face, load));
            }
        }
        let upper = vec![0.0; matrix.nnz()];
        Ok(Self {
            faces: FaceTables::new(problem)?,
            layout,
            tables,
            lower: matrix,
            upper,
            positions,
            face_loads,
        })
    }

    /// Residual at `z = [U; p]` and load factor `lambda`; with `tangent`, `dR/dz` into
    /// `lower`/`upper`. `lift` (increments of constrained unknowns, zero elsewhere) adds
    /// `K_fc lift` to the free rows (needs `tangent`).
    pub fn assemble(
        &mut self,
        problem: &Problem,
        z: &[f64],
        lambda: f64,
        tangent: bool,
        lift: Option<&[f64]>,
    ) -> Result<InverseAssembled, MechanicsError> {
        let ne = problem.mesh.n_elements();
        let mut residual = vec![0.0; self.layout.n_total()];
        if tangent {
            self.lower.values.iter_mut().for_each(|v| *v = 0.0);
            self.upper.iter_mut().for_each(|v| *v = 0.0);
        }
        let mut energy = 0.0;
        let chunk = CHUNK * rayon::current_num_threads().max(1);
        let mut loc = Vec::with_capacity(self.layout.local_len);
        for start in (0..ne).step_by(chunk) {
            let end = (start + chunk).min(ne);
            let results = self.element_results(problem, z, lambda, tangent, start..end);
            for (i, res) in results.into_iter().enumerate() {
                let e = start + i;
                let (en, r, k) = res?;
                energy += en;
                self.layout
                    .element_unknowns_into(&problem.mesh, e, &mut loc);
                self.scatter(e, &loc, &r, k.as_ref(), lift, &mut residual);
            }
        }
        if !energy.is_finite() || residual.iter().any(|v| !v.is_finite()) {
            return Err(MechanicsError::Diverged {
                load_factor: lambda,
                iterations: 0,
                reason: "non-finite inverse residual".into(),
            });
        }
        Ok(InverseAssembled { residual, energy })
    }

    /// The element kernels of `range`, in parallel.
    fn element_results(
        &self,
        problem: &Problem,
        z: &[f64],
        lambda: f64,
        tangent: bool,
        range: std::ops::Range<usize>,
    ) -> Vec<Result<ElementResult, MechanicsError>> {
        let mesh = &problem.mesh;
        let (layout, tables) = (&self.layout, &self.tables);
        let nf = tables.nf;
        range
            .into_par_iter()
            .map_init(
                || {
                    let v = vec![Vector3::zeros(); nf];
                    (InverseWorkspace::new(tables), Vec::new(), v.clone(), v)
                },
                |(ws, loc, xl, xr), e| {
                    layout.element_unknowns_into(mesh, e, loc);
                    mesh.gather_into(e, mesh.geometry(), xl);
                    for f in 0..nf {
                        let u = Vector3::from_fn(|c, _| {
                            let (g, w) = loc[3 * f + c];
                            w * z[g]
                        });
                        xr[f] = xl[f] - u;
                    }
                    let p: Vec<f64> = loc[3 * nf..].iter().map(|&(g, w)| w * z[g]).collect();
                    let input = ElementInput {
                        element: e,
                        loaded: xl,
                        reference: xr,
                        pressure: &p,
                        load_factor: lambda,
                        faces: &self.face_loads[e],
                    };
                    let en = inverse_element(problem, tables, &self.faces, &input, tangent, ws)?;
                    Ok((en, ws.r.clone(), tangent.then(|| ws.k.clone())))
                },
            )
            .collect()
    }

    /// Scatter one element: residual rows with the dof weights; the tangent with respect to `z`
    /// (`dR/dU = -dR/dX` for the displacement columns) into both triangles; `K_fc lift`.
    fn scatter(
        &mut self,
        e: usize,
        loc: &[(usize, f64)],
        r: &[f64],
        k: Option<&DMatrix<f64>>,
        lift: Option<&[f64]>,
        residual: &mut [f64],
    ) {
        let nl = loc.len();
        let nu = 3 * self.tables.nf;
        for a in 0..nl {
            residual[loc[a].0] += loc[a].1 * r[a];
        }
        let Some(k) = k else { return };
        let pos = &self.positions[e * nl * nl..(e + 1) * nl * nl];
        let free = &self.layout.free_index;
        for a in 0..nl {
            let free_row = free[loc[a].0] != CONSTRAINED;
            for b in 0..nl {
                let sign = if b < nu { -1.0 } else { 1.0 };
                let v = loc[a].1 * loc[b].1 * sign * k[(a, b)];
                match pos[a * nl + b] {
                    NONE => {
                        if let Some(lift) = lift
                            && free_row
                            && free[loc[b].0] == CONSTRAINED
                        {
                            residual[loc[a].0] += v * lift[loc[b].0];
                        }
                    }
                    p if p & UPPER != 0 => self.upper[(p & !UPPER) as usize] += v,
                    p => self.lower.values[p as usize] += v,
                }
            }
        }
    }

    /// The free part of a full vector.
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

/// Where the entry `(fa, fb)` of the free unknowns goes: the lower array for `fa >= fb`, the
/// upper (transposed) array at the position of `(fb, fa)` otherwise; [`NONE`] if either is
/// constrained.
fn pair_position(m: &SymmetricMatrix, fa: u32, fb: u32) -> u32 {
    if fa == CONSTRAINED || fb == CONSTRAINED {
        return NONE;
    }
    let (fa, fb) = (fa as usize, fb as usize);
    if fa >= fb {
        m.position(fa, fb)
            .expect("pattern holds every element pair") as u32
    } else {
        m.position(fb, fa)
            .expect("pattern holds every element pair") as u32
            | UPPER
    }
}
