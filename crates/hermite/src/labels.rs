//! Voxel label volumes (segmentations on a regular grid) and their NIfTI-1 files.
//!
//! A [`LabelVolume`] holds one integer label per voxel, `i` fastest, and the affine map from voxel
//! indices to world coordinates \[m\]: `X = A [i, j, k] + b`, the voxel centres at integer indices.
//! A point is read at the voxel whose centre is nearest (the grid clamped at its border); it is
//! *covered* when it lies within half a voxel of the outer voxel centres.
//!
//! Reading uses the `nifti` crate (`.nii` and `.nii.gz`; integer or integral floating-point data;
//! the sform when `sform_code > 0`, else the qform when `qform_code > 0`, else the voxel sizes;
//! spatial units from `xyzt_units`, "unknown" read as millimetres, which is what segmentation
//! tools write). Writing is a short NIfTI-1 writer of its own (the crate writes only with its
//! `ndarray` feature, which would bring a second matrix stack into the build): a single `.nii`
//! file, int32 labels, sform in millimetres.

use crate::Mesh;
use crate::region::RegionError;
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Millimetres per metre (NIfTI files store world coordinates in millimetres).
const MM_PER_M: f64 = 1e3;
/// Size of the NIfTI-1 header plus the 4-byte extension flag: the data offset of a `.nii` file.
const NIFTI1_DATA_OFFSET: usize = 352;

/// One integer label per voxel of a regular grid, with its voxel-to-world map.
#[derive(Clone, Debug, PartialEq)]
pub struct LabelVolume {
    dims: [usize; 3],
    affine: Matrix3<f64>,
    offset: Vector3<f64>,
    inverse: Matrix3<f64>,
    labels: Vec<i64>,
}

fn file_error(path: &Path, message: impl Into<String>) -> RegionError {
    RegionError::LabelFile {
        file: path.display().to_string(),
        message: message.into(),
    }
}

impl LabelVolume {
    /// A volume of `dims` voxels (`labels[i + n0 (j + n1 k)]`) whose voxel `(i, j, k)` has its
    /// centre at `affine [i, j, k] + offset` \[m\].
    pub fn new(
        dims: [usize; 3],
        affine: Matrix3<f64>,
        offset: Vector3<f64>,
        labels: Vec<i64>,
    ) -> Result<Self, RegionError> {
        let bad = |m: String| RegionError::InvalidSelector {
            region: "label volume".into(),
            reason: m,
        };
        let n = dims.iter().try_fold(1usize, |a, &d| a.checked_mul(d));
        if dims.contains(&0) || n != Some(labels.len()) {
            return Err(bad(format!(
                "{} labels for a grid of {dims:?} voxels",
                labels.len()
            )));
        }
        let finite = affine.iter().chain(offset.iter()).all(|v| v.is_finite());
        let inverse = affine
            .try_inverse()
            .filter(|i| finite && i.iter().all(|v| v.is_finite()))
            .ok_or_else(|| bad(format!("singular voxel-to-world map {affine:?}")))?;
        Ok(Self {
            dims,
            affine,
            offset,
            inverse,
            labels,
        })
    }

    /// An axis-aligned grid: voxel `(i, j, k)` centred at `origin + (i s0, j s1, k s2)` \[m\],
    /// its label `label(centre)`.
    pub fn from_fn(
        origin: Vector3<f64>,
        spacing: [f64; 3],
        dims: [usize; 3],
        label: impl Fn(&Vector3<f64>) -> i64,
    ) -> Result<Self, RegionError> {
        let affine = Matrix3::from_diagonal(&Vector3::from(spacing));
        let mut labels = Vec::with_capacity(dims.iter().product());
        for k in 0..dims[2] {
            for j in 0..dims[1] {
                for i in 0..dims[0] {
                    let c = origin + affine * Vector3::new(i as f64, j as f64, k as f64);
                    labels.push(label(&c));
                }
            }
        }
        Self::new(dims, affine, origin, labels)
    }

    /// Voxels per axis.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// The labels, `i` fastest.
    pub fn labels(&self) -> &[i64] {
        &self.labels
    }

    /// World position of the centre of voxel `(i, j, k)` \[m\].
    pub fn voxel_centre(&self, ijk: [usize; 3]) -> Vector3<f64> {
        self.affine * Vector3::new(ijk[0] as f64, ijk[1] as f64, ijk[2] as f64) + self.offset
    }

    /// World position of the continuous voxel coordinates `c` (voxel centres at integers) \[m\].
    pub fn world_point(&self, c: &Vector3<f64>) -> Vector3<f64> {
        self.affine * c + self.offset
    }

    /// Volume of one voxel \[m^3\].
    pub fn voxel_volume(&self) -> f64 {
        self.affine.determinant().abs()
    }

    /// Continuous voxel coordinates of a world point (voxel centres at integers).
    pub fn voxel_coordinates(&self, x: &Vector3<f64>) -> Vector3<f64> {
        self.inverse * (x - self.offset)
    }

    /// Whether `x` lies within half a voxel of the grid's outer voxel centres.
    pub fn covers(&self, x: &Vector3<f64>) -> bool {
        let c = self.voxel_coordinates(x);
        (0..3).all(|a| c[a] >= -0.5 && c[a] <= self.dims[a] as f64 - 0.5)
    }

    /// The label of the voxel whose centre is nearest to `x` (indices clamped to the grid).
    pub fn label_at(&self, x: &Vector3<f64>) -> i64 {
        let c = self.voxel_coordinates(x);
        let idx: [usize; 3] = std::array::from_fn(|a| {
            let r = c[a].round();
            if r.is_nan() || r < 0.0 {
                0
            } else {
                (r as usize).min(self.dims[a] - 1)
            }
        });
        self.labels[idx[0] + self.dims[0] * (idx[1] + self.dims[1] * idx[2])]
    }

    /// How many voxels carry each label.
    pub fn label_counts(&self) -> BTreeMap<i64, usize> {
        let mut out = BTreeMap::new();
        for &l in &self.labels {
            *out.entry(l).or_insert(0) += 1;
        }
        out
    }

    /// Every label present must be mapped or background.
    pub(crate) fn check_labels(
        &self,
        region: &str,
        tissues: &BTreeMap<i64, usize>,
        background: &BTreeSet<i64>,
    ) -> Result<(), RegionError> {
        for (label, voxels) in self.label_counts() {
            if !tissues.contains_key(&label) && !background.contains(&label) {
                return Err(RegionError::UnknownLabel {
                    region: region.into(),
                    label,
                    voxels,
                });
            }
        }
        Ok(())
    }

    /// Every node of the mesh must be covered.
    pub(crate) fn check_covers(&self, region: &str, mesh: &Mesh) -> Result<(), RegionError> {
        for e in 0..mesh.n_elements() {
            for &n in &mesh.elements()[e] {
                let x = mesh.geometry()[mesh.node_value_dofs()[n]];
                if !self.covers(&x) {
                    return Err(RegionError::NotCovered {
                        region: region.into(),
                        element: e,
                        point: x.into(),
                    });
                }
            }
        }
        Ok(())
    }

    /// Read a NIfTI-1 or NIfTI-2 label volume (`.nii`, `.nii.gz`, or a `.hdr`/`.img` pair).
    pub fn read_nifti(path: impl AsRef<Path>) -> Result<Self, RegionError> {
        use nifti::{NiftiObject, ReaderOptions};
        let path = path.as_ref();
        let obj = ReaderOptions::new()
            .read_file(path)
            .map_err(|e| file_error(path, e.to_string()))?;
        let header = obj.header().clone();
        let dims = nifti_dims(path, &header.dim)?;
        let (affine, offset) = nifti_affine(path, &header)?;
        let labels = nifti_labels(path, obj.into_volume())?;
        Self::new(dims, affine, offset, labels).map_err(|e| RegionError::InLabelFile {
            file: path.display().to_string(),
            source: Box::new(e),
        })
    }

    /// Write the volume as a single-file NIfTI-1 `.nii` (int32 labels, sform in millimetres),
    /// atomically (a temporary file renamed into place).
    pub fn write_nifti(&self, path: impl AsRef<Path>) -> Result<(), RegionError> {
        let path = path.as_ref();
        let mut bytes = self.nifti1_header(path)?;
        for &l in &self.labels {
            let v = i32::try_from(l)
                .map_err(|_| file_error(path, format!("label {l} does not fit in int32")))?;
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        let tmp = path.with_extension("nii.partial");
        let io = |e: std::io::Error| RegionError::LabelIo {
            file: path.display().to_string(),
            action: crate::FileAction::Write,
            kind: e.kind(),
        };
        std::fs::write(&tmp, &bytes).map_err(io)?;
        std::fs::rename(&tmp, path).map_err(io)
    }

    /// The 352 bytes before the data of a `.nii` file (header and an empty extension flag).
    fn nifti1_header(&self, path: &Path) -> Result<Vec<u8>, RegionError> {
        let mut h = vec![0u8; NIFTI1_DATA_OFFSET];
        let mut put = |at: usize, b: &[u8]| h[at..at + b.len()].copy_from_slice(b);
        put(0, &348i32.to_le_bytes());
        let mut dim = [1i16; 8];
        dim[0] = 3;
        for a in 0..3 {
            dim[a + 1] = i16::try_from(self.dims[a])
                .map_err(|_| file_error(path, "more than 32767 voxels along an axis"))?;
        }
        for (k, d) in dim.iter().enumerate() {
            put(40 + 2 * k, &d.to_le_bytes());
        }
        put(70, &8i16.to_le_bytes()); // datatype int32
        put(72, &32i16.to_le_bytes()); // bitpix
        let mut pixdim = [1f32; 8];
        for a in 0..3 {
            pixdim[a + 1] = (self.affine.column(a).norm() * MM_PER_M) as f32;
        }
        for (k, p) in pixdim.iter().enumerate() {
            put(76 + 4 * k, &p.to_le_bytes());
        }
        put(108, &(NIFTI1_DATA_OFFSET as f32).to_le_bytes());
        put(112, &1f32.to_le_bytes()); // scl_slope
        put(123, &[2]); // xyzt_units: millimetres
        put(254, &2i16.to_le_bytes()); // sform_code: aligned anatomical
        for r in 0..3 {
            for c in 0..4 {
                let v = if c < 3 {
                    self.affine[(r, c)]
                } else {
                    self.offset[r]
                };
                put(280 + 16 * r + 4 * c, &((v * MM_PER_M) as f32).to_le_bytes());
            }
        }
        put(344, b"n+1\0");
        Ok(h)
    }
}

fn nifti_dims(path: &Path, dim: &[u16; 8]) -> Result<[usize; 3], RegionError> {
    let rank = dim[0] as usize;
    let extra_ok = (4..=rank.min(7)).all(|k| dim[k] == 1);
    if !(3..=7).contains(&rank) || !extra_ok {
        return Err(file_error(
            path,
            format!("a label volume must be 3-D (dim = {dim:?})"),
        ));
    }
    Ok([dim[1] as usize, dim[2] as usize, dim[3] as usize])
}

/// Metres per unit of the file's spatial unit code (low 3 bits of `xyzt_units`).
fn nifti_unit(path: &Path, xyzt_units: u8) -> Result<f64, RegionError> {
    match xyzt_units & 0x07 {
        0 | 2 => Ok(1.0 / MM_PER_M),
        1 => Ok(1.0),
        3 => Ok(1e-6),
        u => Err(file_error(path, format!("unknown spatial unit code {u}"))),
    }
}

/// The voxel-to-world map in metres: sform, else qform, else the voxel sizes.
fn nifti_affine(
    path: &Path,
    h: &nifti::NiftiHeader,
) -> Result<(Matrix3<f64>, Vector3<f64>), RegionError> {
    let unit = nifti_unit(path, h.xyzt_units)?;
    let (a, b) = if h.sform_code > 0 {
        let rows = [h.srow_x, h.srow_y, h.srow_z];
        let a = Matrix3::from_fn(|r, c| rows[r][c] as f64);
        (a, Vector3::from_fn(|r, _| rows[r][3] as f64))
    } else {
        let d = Vector3::new(h.pixdim[1], h.pixdim[2], h.pixdim[3]).map(|v| v.abs() as f64);
        if h.qform_code > 0 {
            let (qb, qc, qd) = (h.quatern_b as f64, h.quatern_c as f64, h.quatern_d as f64);
            let qa = (1.0 - qb * qb - qc * qc - qd * qd).max(0.0).sqrt();
            let rot = UnitQuaternion::from_quaternion(Quaternion::new(qa, qb, qc, qd));
            let qfac = if h.pixdim[0] < 0.0 { -1.0 } else { 1.0 };
            let scale = Matrix3::from_diagonal(&Vector3::new(d[0], d[1], qfac * d[2]));
            let off = Vector3::new(h.quatern_x, h.quatern_y, h.quatern_z).map(|v| v as f64);
            (rot.to_rotation_matrix().into_inner() * scale, off)
        } else {
            (Matrix3::from_diagonal(&d), Vector3::zeros())
        }
    };
    Ok((a * unit, b * unit))
}

/// The voxel data as integer labels (integral floating-point values accepted; `scl_slope`
/// rescaling is not applied: label files store the labels themselves).
fn nifti_labels(path: &Path, v: nifti::InMemNiftiVolume) -> Result<Vec<i64>, RegionError> {
    use nifti::{NiftiType as T, NiftiVolume};
    let err = |e: nifti::NiftiError| file_error(path, e.to_string());
    let ints = |v: Vec<i64>| Ok(v);
    let floats = |v: Vec<f64>| -> Result<Vec<i64>, RegionError> {
        v.iter()
            .map(|&x| {
                if x.is_finite() && x.fract() == 0.0 && x.abs() < 9.0e15 {
                    Ok(x as i64)
                } else {
                    Err(file_error(path, format!("label {x} is not an integer")))
                }
            })
            .collect()
    };
    match v.data_type() {
        T::Uint8 => ints(conv(v.into_nifti_typed_data::<u8>().map_err(err)?)),
        T::Int8 => ints(conv(v.into_nifti_typed_data::<i8>().map_err(err)?)),
        T::Uint16 => ints(conv(v.into_nifti_typed_data::<u16>().map_err(err)?)),
        T::Int16 => ints(conv(v.into_nifti_typed_data::<i16>().map_err(err)?)),
        T::Uint32 => ints(conv(v.into_nifti_typed_data::<u32>().map_err(err)?)),
        T::Int32 => ints(conv(v.into_nifti_typed_data::<i32>().map_err(err)?)),
        T::Int64 => ints(v.into_nifti_typed_data::<i64>().map_err(err)?),
        T::Float32 => floats(conv(v.into_nifti_typed_data::<f32>().map_err(err)?)),
        T::Float64 => floats(v.into_nifti_typed_data::<f64>().map_err(err)?),
        t => Err(file_error(
            path,
            format!("unsupported label data type {t:?}"),
        )),
    }
}

fn conv<A: Copy, B: From<A>>(v: Vec<A>) -> Vec<B> {
    v.into_iter().map(B::from).collect()
}
