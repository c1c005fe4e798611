//! Coverage of triangles, thick segments and discs on a grid of sample centres, and the sample
//! buffers the picture is composed in.
//!
//! Coordinates are sample coordinates: sample `(i, j)` has its centre at `(i + 1/2, j + 1/2)`
//! (y down). A triangle covers a centre strictly inside it, or exactly on an edge that is a *top*
//! edge (horizontal, interior below) or a *left* edge (interior to the right): the top-left
//! rule. Each edge function is evaluated from the lexicographically smaller endpoint and negated
//! for the other direction, so the two triangles sharing an edge get exactly opposite values:
//! a centre on a shared edge is covered by exactly one of them, never by both or neither.

/// One sample: linear RGB in `[0, 1]`.
pub(crate) type Rgb = [f32; 3];

/// The edge function of `a -> b`, `cross(b - a, p - a)`, evaluated from the lexicographically
/// smaller endpoint, so that `Edge::new(a, b).at(p) == -Edge::new(b, a).at(p)` exactly.
#[derive(Clone, Copy)]
struct Edge {
    origin: [f64; 2],
    d: [f64; 2],
    sign: f64,
    /// A centre exactly on the edge is covered (top-left rule).
    owns_ties: bool,
}

impl Edge {
    fn new(a: [f64; 2], b: [f64; 2]) -> Self {
        let (origin, end, sign) = if (a[0], a[1]) <= (b[0], b[1]) {
            (a, b, 1.0)
        } else {
            (b, a, -1.0)
        };
        Self {
            origin,
            d: [end[0] - origin[0], end[1] - origin[1]],
            sign,
            owns_ties: top_left(a, b),
        }
    }

    #[inline]
    fn at(&self, p: [f64; 2]) -> f64 {
        self.sign * (self.d[0] * (p[1] - self.origin[1]) - self.d[1] * (p[0] - self.origin[0]))
    }

    #[inline]
    fn covers(&self, e: f64) -> bool {
        e > 0.0 || (e == 0.0 && self.owns_ties)
    }
}

fn edge(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> f64 {
    Edge::new(a, b).at(p)
}

/// Whether a centre exactly on the edge `a -> b` of a positively oriented triangle is covered.
fn top_left(a: [f64; 2], b: [f64; 2]) -> bool {
    let d = [b[0] - a[0], b[1] - a[1]];
    d[1] < 0.0 || (d[1] == 0.0 && d[0] > 0.0)
}

/// Inclusive range of sample indices whose centres `k + 1/2` lie in `[lo, hi]`, clipped to `n`.
fn centre_range(lo: f64, hi: f64, n: usize) -> std::ops::Range<usize> {
    let first = (lo - 0.5).ceil().max(0.0);
    let last = (hi - 0.5).floor().min(n as f64 - 1.0);
    if !(first <= last) {
        return 0..0;
    }
    first as usize..last as usize + 1
}

/// Call `f(i, j, [l0, l1, l2])` for every sample centre of a `w x h` grid covered by the
/// triangle `v`, with the barycentric weights of the centre. Degenerate (zero-area) and
/// non-finite triangles cover nothing.
pub(crate) fn cover_triangle(
    w: usize,
    h: usize,
    v: [[f64; 2]; 3],
    mut f: impl FnMut(usize, usize, [f64; 3]),
) {
    if !v.iter().flatten().all(|c| c.is_finite()) {
        return;
    }
    let (a, mut b, mut c) = (v[0], v[1], v[2]);
    let mut area = edge(a, b, c);
    let mut swapped = false;
    if area < 0.0 {
        std::mem::swap(&mut b, &mut c);
        area = -area;
        swapped = true;
    }
    if area == 0.0 {
        return;
    }
    let xs = centre_range(a[0].min(b[0]).min(c[0]), a[0].max(b[0]).max(c[0]), w);
    let ys = centre_range(a[1].min(b[1]).min(c[1]), a[1].max(b[1]).max(c[1]), h);
    let [e0, e1, e2] = [Edge::new(b, c), Edge::new(c, a), Edge::new(a, b)];
    let inv = 1.0 / area;
    for j in ys {
        let py = j as f64 + 0.5;
        for i in xs.clone() {
            let p = [i as f64 + 0.5, py];
            let (w0, w1, w2) = (e0.at(p), e1.at(p), e2.at(p));
            if e0.covers(w0) && e1.covers(w1) && e2.covers(w2) {
                let l = [w0 * inv, w1 * inv, w2 * inv];
                f(i, j, if swapped { [l[0], l[2], l[1]] } else { l });
            }
        }
    }
}

/// Call `f(i, j, t)` for every sample centre covered by the segment `a -> b` drawn with width
/// `2 half_width` and square caps, `t` in `[0, 1]` the position of the centre's projection on the
/// segment. Each centre is visited once.
pub(crate) fn cover_segment(
    w: usize,
    h: usize,
    a: [f64; 2],
    b: [f64; 2],
    half_width: f64,
    mut f: impl FnMut(usize, usize, f64),
) {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len = d[0].hypot(d[1]);
    let (ux, uy) = if len > 0.0 {
        (d[0] / len, d[1] / len)
    } else {
        (1.0, 0.0)
    };
    let (ex, ey) = (ux * half_width, uy * half_width); // cap extension
    let (nx, ny) = (-uy * half_width, ux * half_width);
    let q = [
        [a[0] - ex + nx, a[1] - ey + ny],
        [b[0] + ex + nx, b[1] + ey + ny],
        [b[0] + ex - nx, b[1] + ey - ny],
        [a[0] - ex - nx, a[1] - ey - ny],
    ];
    let mut visit = |i: usize, j: usize, _: [f64; 3]| {
        let p = [i as f64 + 0.5 - a[0], j as f64 + 0.5 - a[1]];
        let t = if len > 0.0 {
            ((p[0] * d[0] + p[1] * d[1]) / (len * len)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        f(i, j, t)
    };
    cover_triangle(w, h, [q[0], q[1], q[2]], &mut visit);
    cover_triangle(w, h, [q[0], q[2], q[3]], &mut visit);
}

/// Call `f(i, j, dx, dy)` for every sample centre within `radius` of `c` (offsets from `c`).
pub(crate) fn cover_disc(
    w: usize,
    h: usize,
    c: [f64; 2],
    radius: f64,
    mut f: impl FnMut(usize, usize, f64, f64),
) {
    if !(c[0].is_finite() && c[1].is_finite() && radius > 0.0) {
        return;
    }
    for j in centre_range(c[1] - radius, c[1] + radius, h) {
        for i in centre_range(c[0] - radius, c[0] + radius, w) {
            let (dx, dy) = (i as f64 + 0.5 - c[0], j as f64 + 0.5 - c[1]);
            if dx * dx + dy * dy <= radius * radius {
                f(i, j, dx, dy);
            }
        }
    }
}

/// A colour and depth buffer of `w x h` samples, row-major. Depth `+inf` = empty.
pub(crate) struct Layer {
    pub w: usize,
    pub colour: Vec<Rgb>,
    pub depth: Vec<f64>,
}

impl Layer {
    pub fn new(w: usize, h: usize, fill: Rgb) -> Self {
        Self {
            w,
            colour: vec![fill; w * h],
            depth: vec![f64::INFINITY; w * h],
        }
    }

    /// Write `c` at sample `k` if `z` is nearer than what is there (and record the depth).
    #[inline]
    pub fn test_and_set(&mut self, k: usize, z: f64, c: Rgb) -> bool {
        if z < self.depth[k] {
            self.depth[k] = z;
            self.colour[k] = c;
            true
        } else {
            false
        }
    }
}

/// `a (1 - alpha) + b alpha`.
#[inline]
pub(crate) fn blend(a: Rgb, b: Rgb, alpha: f32) -> Rgb {
    [0, 1, 2].map(|k| a[k] * (1.0 - alpha) + b[k] * alpha)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn coverage(w: usize, h: usize, tris: &[[[f64; 2]; 3]]) -> Vec<u32> {
        let mut n = vec![0u32; w * h];
        for t in tris {
            cover_triangle(w, h, *t, |i, j, _| n[j * w + i] += 1);
        }
        n
    }

    #[test]
    fn a_fan_of_triangles_covers_every_centre_once() {
        // 16 triangles around (4.5, 4.5): a pixel centre, on every shared edge
        let c = [4.5, 4.5];
        let ring: Vec<[f64; 2]> = (0..16)
            .map(|k| {
                let a = k as f64 / 16.0 * std::f64::consts::TAU;
                [c[0] + 4.0 * a.cos(), c[1] + 4.0 * a.sin()]
            })
            .collect();
        let tris: Vec<_> = (0..16).map(|k| [c, ring[k], ring[(k + 1) % 16]]).collect();
        let n = coverage(10, 10, &tris);
        assert!(n.iter().all(|&v| v <= 1), "double coverage");
        assert_eq!(n[4 * 10 + 4], 1, "the shared vertex is covered once");
    }

    #[test]
    fn rectangle_covers_centres_in_the_half_open_box() {
        // corners on pixel centres: left/top edges included, right/bottom excluded
        let (x0, x1, y0, y1) = (1.5, 4.5, 2.5, 6.5);
        let tris = [
            [[x0, y0], [x1, y0], [x1, y1]],
            [[x0, y0], [x1, y1], [x0, y1]],
        ];
        let n = coverage(8, 8, &tris);
        for j in 0..8 {
            for i in 0..8 {
                let (x, y) = (i as f64 + 0.5, j as f64 + 0.5);
                let inside = x0 <= x && x < x1 && y0 <= y && y < y1;
                assert_eq!(n[j * 8 + i], inside as u32, "pixel ({i}, {j})");
            }
        }
    }

    #[test]
    fn barycentric_weights_interpolate_the_vertices() {
        let v = [[0.0, 0.0], [8.0, 0.0], [0.0, 8.0]];
        cover_triangle(8, 8, v, |i, j, l| {
            let x = l[1] * 8.0;
            let y = l[2] * 8.0;
            assert!((x - (i as f64 + 0.5)).abs() < 1e-12 && (y - (j as f64 + 0.5)).abs() < 1e-12);
            assert!((l.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        });
        // the reversed orientation gives the same weights per vertex
        cover_triangle(8, 8, [v[0], v[2], v[1]], |i, _, l| {
            assert!((l[2] * 8.0 - (i as f64 + 0.5)).abs() < 1e-12);
        });
    }

    #[test]
    fn segments_and_discs_visit_each_centre_once() {
        let mut n = vec![0u32; 100];
        cover_segment(10, 10, [1.0, 1.0], [8.3, 6.1], 1.5, |i, j, t| {
            assert!((0.0..=1.0).contains(&t));
            n[j * 10 + i] += 1;
        });
        assert!(n.iter().all(|&v| v <= 1) && n.iter().sum::<u32>() > 10);
        let mut m = 0;
        cover_disc(10, 10, [5.0, 5.0], 2.0, |_, _, dx, dy| {
            assert!(dx * dx + dy * dy <= 4.0);
            m += 1;
        });
        assert_eq!(m, 12); // centres at (+-0.5, +-0.5), (+-1.5, +-0.5), (+-0.5, +-1.5)
    }
}
