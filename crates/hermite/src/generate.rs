//! Mesh generators: boxes and the breast phantom (a half-ellipsoid), and their scene-file
//! description.
//!
//! # The phantom
//!
//! The half-ellipsoid `(x/a)^2 + (y/b)^2 + (z/c)^2 <= 1, y >= 0` (chest wall `y = 0`, nipple at
//! `(0, b, 0)`) is meshed as an **O-grid**: a core box `[-h_x a, h_x a] x [0, h_y b] x [-h_z c,
//! h_z c]` (halved by the symmetry planes of the half and quarter models) surrounded by one shell
//! block on each core face that does not lie on the chest wall or a symmetry plane. A shell block
//! joins its core face to the skin along straight rays: the core point `P = (x, y, z)` moves along
//! `d = (x/a, y/b, z/c)` to the skin point `P + t d`, `|P + t d|_E = 1` with
//! `|v|_E^2 = (v_x/a)^2 + (v_y/b)^2 + (v_z/c)^2`, linearly in the radial parameter. The rays leave
//! the core faces' centres normally and its corners along the diagonal of the (physical) unit cube,
//! which keeps the elements at the core corners from shearing when the semi-axes differ (rays from
//! the centre, `d = P`, shear them to a scaled Jacobian of 0.17 for the default phantom).
//!
//! Every element is well shaped (no collapsed edges, positive Jacobian everywhere); the price is a
//! set of *extraordinary* edges where three shell blocks, or two shell blocks and the core, meet:
//! the core's edges and the rays from the core's corners to the skin. There the nodes carry
//! derivative versions (see [`crate::build`]) and the fields are C0, not C1, across the faces that
//! touch them. `docs/mesh.md` shows the layout and the measured accuracy.

use crate::MeshError;
use crate::blocks::{Block, mesh_blocks};
use crate::dual::Dual8;
use crate::error::{count, positive};
use crate::mesh::{ElementKind, Mesh};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Which part of the half-ellipsoid to mesh.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum PhantomPart {
    /// The whole half-ellipsoid `y >= 0`.
    Full,
    /// `z >= 0`, symmetry face `symmetry_z`.
    Half,
    /// `x >= 0, z >= 0`, symmetry faces `symmetry_x` and `symmetry_z`.
    #[default]
    Quarter,
}

impl PhantomPart {
    /// Volume fraction of the half-ellipsoid that the part holds.
    pub fn volume_fraction(&self) -> f64 {
        match self {
            PhantomPart::Full => 1.0,
            PhantomPart::Half => 0.5,
            PhantomPart::Quarter => 0.25,
        }
    }
}

fn default_semi_axes() -> [f64; 3] {
    [0.040, 0.120, 0.080]
}
fn default_core_fraction() -> [f64; 3] {
    [0.4, 0.5, 0.4]
}
fn default_core() -> [usize; 3] {
    [1, 3, 2]
}
fn default_radial() -> usize {
    2
}

/// The breast phantom: half-ellipsoid with semi-axes `a` (x, half-width), `b` (y, depth from the
/// chest wall), `c` (z, half-height) \[m\].
///
/// Face sets: `skin`, `chest_wall` (`y = 0`), and for the half and quarter models `symmetry_z`
/// (`z = 0`), for the quarter `symmetry_x` (`x = 0`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhantomSpec {
    /// Semi-axes `[a, b, c]` \[m\]. Default `[0.040, 0.120, 0.080]` (80 x 120 x 160 mm).
    #[serde(default = "default_semi_axes")]
    pub semi_axes: [f64; 3],
    /// Part of the half-ellipsoid. Default quarter.
    #[serde(default)]
    pub part: PhantomPart,
    /// Core box half-size as fractions `[h_x, h_y, h_z]` of the semi-axes; the core corner must
    /// lie well inside (`h_x^2 + h_y^2 + h_z^2 <= 0.6`). Default `[0.4, 0.5, 0.4]`.
    #[serde(default = "default_core_fraction")]
    pub core_fraction: [f64; 3],
    /// Elements of the core per half-axis `[x, y, z]`. Default `[1, 3, 2]`.
    #[serde(default = "default_core")]
    pub core: [usize; 3],
    /// Elements across the shell, core to skin. Default 2.
    #[serde(default = "default_radial")]
    pub radial: usize,
}

impl Default for PhantomSpec {
    fn default() -> Self {
        Self {
            semi_axes: default_semi_axes(),
            part: PhantomPart::Quarter,
            core_fraction: default_core_fraction(),
            core: default_core(),
            radial: default_radial(),
        }
    }
}

impl PhantomSpec {
    /// The default phantom at mesh level `level >= 1`: `level` times the default element counts
    /// in every direction (level 1: 28 elements in the quarter, level 2: 224, level 3: 756).
    pub fn level(part: PhantomPart, level: usize) -> Self {
        let l = level.max(1);
        Self {
            part,
            core: default_core().map(|n| n * l),
            radial: default_radial() * l,
            ..Self::default()
        }
    }

    /// The exact volume of the part \[m^3\]: `(2/3) pi a b c` times the part's fraction.
    pub fn exact_volume(&self) -> f64 {
        let [a, b, c] = self.semi_axes;
        2.0 / 3.0 * std::f64::consts::PI * a * b * c * self.part.volume_fraction()
    }

    fn validate(&self) -> Result<(), MeshError> {
        for s in self.semi_axes {
            positive("semi_axes", s)?;
        }
        for h in self.core_fraction {
            positive("core_fraction", h)?;
            if h >= 1.0 {
                return Err(MeshError::InvalidParameter {
                    name: "core_fraction",
                    value: h,
                    reason: "must be < 1",
                });
            }
        }
        let r2: f64 = self.core_fraction.iter().map(|h| h * h).sum();
        if r2 > 0.6 {
            return Err(MeshError::InvalidParameter {
                name: "core_fraction",
                value: r2.sqrt(),
                reason: "core corner too close to the skin (need |h| <= sqrt(0.6))",
            });
        }
        for n in self.core {
            count("core", n)?;
        }
        count("radial", self.radial)?;
        Ok(())
    }

    /// Generate the mesh.
    pub fn build(&self, kind: ElementKind) -> Result<Mesh, MeshError> {
        self.validate()?;
        let s = self.semi_axes;
        let h = self.core_fraction;
        // mirrored axes: x for the full model, z for the full model
        let mirror = match self.part {
            PhantomPart::Full => [true, false, true],
            PhantomPart::Half => [true, false, false],
            PhantomPart::Quarter => [false, false, false],
        };
        let lo: [f64; 3] = std::array::from_fn(|a| if mirror[a] { -h[a] * s[a] } else { 0.0 });
        let hi: [f64; 3] = std::array::from_fn(|a| h[a] * s[a]);
        let ncore: [usize; 3] = std::array::from_fn(|a| {
            if mirror[a] {
                2 * self.core[a]
            } else {
                self.core[a]
            }
        });

        let mut blocks = Vec::new();
        // core
        blocks.push(Block::uniform(
            Box::new(move |p: [Dual8; 3]| -> [Dual8; 3] {
                std::array::from_fn(|a| p[a] * (hi[a] - lo[a]) + lo[a])
            }),
            ncore,
        ));
        // shells: +x, -x (mirrored), +y, +z, -z (mirrored)
        let mut faces = vec![(0usize, 1.0f64), (1, 1.0), (2, 1.0)];
        if mirror[0] {
            faces.push((0, -1.0));
        }
        if mirror[2] {
            faces.push((2, -1.0));
        }
        for (axis, side) in faces {
            let mut n = ncore;
            n[axis] = self.radial;
            blocks.push(Block::uniform(
                Box::new(move |p: [Dual8; 3]| -> [Dual8; 3] {
                    let r = if side > 0.0 { p[axis] } else { 1.0 - p[axis] };
                    let pin: [Dual8; 3] = std::array::from_fn(|a| {
                        if a == axis {
                            Dual8::constant(if side > 0.0 { hi[a] } else { lo[a] })
                        } else {
                            p[a] * (hi[a] - lo[a]) + lo[a]
                        }
                    });
                    // ray direction d = (x/a, y/b, z/c); skin point P + t d with |P + t d|_E = 1
                    let d: [Dual8; 3] = std::array::from_fn(|a| pin[a] * (1.0 / s[a]));
                    let dot = |u: &[Dual8; 3], v: &[Dual8; 3]| {
                        u[0] * v[0] * (1.0 / (s[0] * s[0]))
                            + u[1] * v[1] * (1.0 / (s[1] * s[1]))
                            + u[2] * v[2] * (1.0 / (s[2] * s[2]))
                    };
                    let qa = dot(&d, &d);
                    let qb = dot(&pin, &d);
                    let qc = dot(&pin, &pin) - 1.0;
                    let t = ((qb * qb - qa * qc).sqrt() - qb) / qa;
                    std::array::from_fn(|a| pin[a] + d[a] * t * r)
                }),
                n,
            ));
        }
        let tol = 1e-9 * s.iter().cloned().fold(0.0, f64::max);
        let quarter = self.part == PhantomPart::Quarter;
        let halfz = self.part != PhantomPart::Full;
        let classify = move |c: &[Vector3<f64>; 4], m: &Vector3<f64>| -> String {
            let on = |a: usize| c.iter().all(|p| p[a].abs() < tol) && m[a].abs() < tol;
            if on(1) {
                "chest_wall".into()
            } else if quarter && on(0) {
                "symmetry_x".into()
            } else if halfz && on(2) {
                "symmetry_z".into()
            } else {
                "skin".into()
            }
        };
        mesh_blocks(kind, &blocks, &classify)
    }
}

fn default_origin() -> [f64; 3] {
    [0.0; 3]
}

/// An axis-aligned box `[origin, origin + size]` \[m\] with `elements` per direction. Face sets
/// `x_min`, `x_max`, `y_min`, `y_max`, `z_min`, `z_max`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// Edge lengths \[m\].
    pub size: [f64; 3],
    /// Elements per direction.
    pub elements: [usize; 3],
    /// Lower corner \[m\]. Default the origin.
    #[serde(default = "default_origin")]
    pub origin: [f64; 3],
}

impl BoxSpec {
    /// The seed's block, 80 x 120 x 160 mm, with `n` elements per direction.
    pub fn seed_block(n: [usize; 3]) -> Self {
        Self {
            size: [0.080, 0.120, 0.160],
            elements: n,
            origin: [0.0; 3],
        }
    }

    /// Generate the mesh.
    pub fn build(&self, kind: ElementKind) -> Result<Mesh, MeshError> {
        for v in self.size {
            positive("size", v)?;
        }
        for v in self.origin {
            if !v.is_finite() {
                return Err(MeshError::InvalidParameter {
                    name: "origin",
                    value: v,
                    reason: "must be finite",
                });
            }
        }
        for n in self.elements {
            count("elements", n)?;
        }
        let (o, sz) = (self.origin, self.size);
        let map =
            move |p: [Dual8; 3]| -> [Dual8; 3] { std::array::from_fn(|a| p[a] * sz[a] + o[a]) };
        mapped_block_mesh(kind, Block::uniform(Box::new(map), self.elements))
    }
}

/// Mesh one block; boundary faces are named after the parameter face they lie on (`x_min` is
/// `u = 0`, `x_max` is `u = 1`, and so on).
pub fn mapped_block_mesh(kind: ElementKind, block: Block) -> Result<Mesh, MeshError> {
    let names = ["x_min", "x_max", "y_min", "y_max", "z_min", "z_max"];
    let mut mesh = mesh_blocks(kind, std::slice::from_ref(&block), &|_, _| {
        "boundary".into()
    })?;
    let faces = mesh.face_sets.remove("boundary").unwrap_or_default();
    let n: [usize; 3] = std::array::from_fn(|a| block.breaks[a].len() - 1);
    for bf in faces {
        // element index -> cell (single block, xi1 fastest)
        let e = bf.element;
        let cell = [e % n[0], (e / n[0]) % n[1], e / (n[0] * n[1])];
        let a = bf.face.axis;
        let at_min = bf.face.side == 0 && cell[a] == 0;
        let at_max = bf.face.side == 1 && cell[a] == n[a] - 1;
        debug_assert!(at_min || at_max);
        let name = names[2 * a + usize::from(at_max)];
        mesh.face_sets.entry(name.into()).or_default().push(bf);
    }
    Ok(mesh)
}

/// How a scene file describes the mesh: a generator, its parameters, the element type and a
/// number of uniform refinements.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "generator", rename_all = "kebab-case", deny_unknown_fields)]
pub enum MeshSpec {
    /// An axis-aligned box.
    Box {
        /// Edge lengths \[m\].
        size: [f64; 3],
        /// Elements per direction.
        elements: [usize; 3],
        /// Lower corner \[m\].
        #[serde(default = "default_origin")]
        origin: [f64; 3],
        /// Element type.
        #[serde(default)]
        element: ElementKind,
        /// Uniform 2x2x2 refinements applied after generation.
        #[serde(default)]
        refine: usize,
    },
    /// The half-ellipsoid phantom.
    Phantom {
        /// Semi-axes \[m\].
        #[serde(default = "default_semi_axes")]
        semi_axes: [f64; 3],
        /// Part.
        #[serde(default)]
        part: PhantomPart,
        /// Mesh level (multiplies the default element counts of the core and the shell); `core` and
        /// `radial`, when given, override the corresponding counts.
        #[serde(default)]
        level: Option<usize>,
        /// Core element counts (overrides `level`).
        #[serde(default)]
        core: Option<[usize; 3]>,
        /// Radial element count (overrides `level`).
        #[serde(default)]
        radial: Option<usize>,
        /// Core fractions.
        #[serde(default = "default_core_fraction")]
        core_fraction: [f64; 3],
        /// Element type.
        #[serde(default)]
        element: ElementKind,
        /// Uniform 2x2x2 refinements applied after generation.
        #[serde(default)]
        refine: usize,
    },
}

impl MeshSpec {
    /// Build the described mesh.
    pub fn build(&self) -> Result<Mesh, MeshError> {
        let (mesh, refine) = match self {
            MeshSpec::Box {
                size,
                elements,
                origin,
                element,
                refine,
            } => (
                BoxSpec {
                    size: *size,
                    elements: *elements,
                    origin: *origin,
                }
                .build(*element)?,
                *refine,
            ),
            MeshSpec::Phantom {
                semi_axes,
                part,
                level,
                core,
                radial,
                core_fraction,
                element,
                refine,
            } => {
                let l = level.unwrap_or(1);
                count("level", l)?;
                let mut p = PhantomSpec::level(*part, l);
                p.semi_axes = *semi_axes;
                p.core_fraction = *core_fraction;
                if let Some(c) = core {
                    p.core = *c;
                }
                if let Some(r) = radial {
                    p.radial = *r;
                }
                (p.build(*element)?, *refine)
            }
        };
        if refine > 4 {
            return Err(MeshError::InvalidParameter {
                name: "refine",
                value: refine as f64,
                reason: "at most 4 uniform refinements (each multiplies the elements by 8)",
            });
        }
        let mut m = mesh;
        for _ in 0..refine {
            m = m.refine()?;
        }
        Ok(m)
    }
}
