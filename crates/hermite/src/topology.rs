//! Local topology of the reference hexahedron: nodes, faces and their orientation.

use serde::{Deserialize, Serialize};

/// One of the six faces of the reference hexahedron: `xi[axis] = side` (`side` 0 or 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct LocalFace {
    /// The `xi` direction normal to the face (0, 1, 2).
    pub axis: usize,
    /// 0 for `xi[axis] = 0`, 1 for `xi[axis] = 1`.
    pub side: usize,
}

impl LocalFace {
    /// All six faces, ordered `(axis, side)`.
    pub const ALL: [LocalFace; 6] = [
        LocalFace { axis: 0, side: 0 },
        LocalFace { axis: 0, side: 1 },
        LocalFace { axis: 1, side: 0 },
        LocalFace { axis: 1, side: 1 },
        LocalFace { axis: 2, side: 0 },
        LocalFace { axis: 2, side: 1 },
    ];

    /// The two in-face axes `[b, c]` in cyclic order after `axis`, so that for a right-handed
    /// element `dx/dxi_b x dx/dxi_c` points towards increasing `xi[axis]`. The outward normal of
    /// the face is this cross product for `side = 1` and its opposite for `side = 0`.
    pub fn tangent_axes(&self) -> [usize; 2] {
        [(self.axis + 1) % 3, (self.axis + 2) % 3]
    }

    /// The outward orientation sign: +1 for `side = 1`, -1 for `side = 0`.
    pub fn outward_sign(&self) -> f64 {
        if self.side == 1 { 1.0 } else { -1.0 }
    }

    /// The four local nodes on the face, ordered by the face coordinates `(xi_b, xi_c)`:
    /// `(0,0), (1,0), (0,1), (1,1)`.
    pub fn nodes(&self) -> [usize; 4] {
        let [b, c] = self.tangent_axes();
        let base = self.side << self.axis;
        [
            base,
            base | (1 << b),
            base | (1 << c),
            base | (1 << b) | (1 << c),
        ]
    }

    /// Index 0..6 of the face in [`LocalFace::ALL`].
    pub fn index(&self) -> usize {
        2 * self.axis + self.side
    }

    /// Element `xi` of the face point with face coordinates `(s, t)` along `tangent_axes()`.
    pub fn xi(&self, st: [f64; 2]) -> [f64; 3] {
        let [b, c] = self.tangent_axes();
        let mut xi = [0.0; 3];
        xi[self.axis] = self.side as f64;
        xi[b] = st[0];
        xi[c] = st[1];
        xi
    }
}

/// Position `(i, j, l)` in `{0, 1}^3` of local node `k = i + 2 j + 4 l`.
pub fn node_bits(k: usize) -> [usize; 3] {
    [k & 1, (k >> 1) & 1, (k >> 2) & 1]
}

/// The twelve edges of the hexahedron as `(axis, first local node)`: the edge runs from
/// `first` to `first | 1 << axis`.
pub fn edges() -> impl Iterator<Item = (usize, usize)> {
    (0..3).flat_map(|a| {
        (0..8)
            .filter(move |k| (k >> a) & 1 == 0)
            .map(move |k| (a, k))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn face_nodes_lie_on_face() {
        for f in LocalFace::ALL {
            for k in f.nodes() {
                assert_eq!(node_bits(k)[f.axis], f.side);
            }
        }
        assert_eq!(edges().count(), 12);
    }
}
