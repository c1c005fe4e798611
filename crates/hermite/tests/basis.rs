//! Basis properties: partition of unity, interpolation, derivatives against finite differences,
//! and exact reproduction of polynomials by the elements.
use crate::common;
use mamma_hermite::{
    BoxSpec, ElementBasis, ElementKind, LocalFace, TricubicHermite, TrilinearLagrange,
    VolumeQuadrature,
};
use nalgebra::Vector3;
use rand::Rng;

fn bases() -> Vec<(&'static str, Box<dyn ElementBasis>)> {
    vec![
        ("tricubic Hermite", Box::new(TricubicHermite::default())),
        ("trilinear Lagrange", Box::new(TrilinearLagrange::default())),
    ]
}

#[test]
fn partition_of_unity_and_linear_completeness() {
    let mut r = common::rng(1);
    for (name, b) in bases() {
        let n = b.n_functions();
        let nd = b.derivs_per_node();
        let mut v = vec![0.0; n];
        for _ in 0..50 {
            let xi = [r.random::<f64>(), r.random::<f64>(), r.random::<f64>()];
            b.values_into(xi, &mut v);
            // sum of the value functions is 1
            let s: f64 = (0..8).map(|k| v[k * nd]).sum();
            assert!((s - 1.0).abs() < 1e-14, "{name}: {s}");
            // xi_a is reproduced: value coefficients = node coordinate, d/dxi_a = 1
            for a in 0..3 {
                let mut x = 0.0;
                for k in 0..8 {
                    x += v[k * nd] * ((k >> a) & 1) as f64;
                    if nd == 8 {
                        x += v[k * nd + (1 << a)];
                    }
                }
                assert!((x - xi[a]).abs() < 1e-14, "{name}");
            }
        }
    }
}

#[test]
fn interpolation_property_at_nodes() {
    for (name, b) in bases() {
        let n = b.n_functions();
        let nd = b.derivs_per_node();
        let mut v = vec![0.0; n];
        let mut g = vec![[0.0; 3]; n];
        let mut h = vec![[0.0; 6]; n];
        for k in 0..8 {
            let xi = [(k & 1) as f64, ((k >> 1) & 1) as f64, ((k >> 2) & 1) as f64];
            b.hessians_into(xi, &mut v, &mut g, &mut h);
            for f in 0..n {
                let (kf, df) = (f / nd, f % nd);
                let expect_v = if kf == k && df == 0 { 1.0 } else { 0.0 };
                assert!((v[f] - expect_v).abs() < 1e-15, "{name} f={f} at node {k}");
                if nd == 8 {
                    for a in 0..3 {
                        let e = if kf == k && df == 1 << a { 1.0 } else { 0.0 };
                        assert!((g[f][a] - e).abs() < 1e-15, "{name} grad f={f}");
                    }
                    // mixed second derivatives select the cross-derivative parameters
                    for (slot, mask) in [(3, 0b011), (4, 0b110), (5, 0b101)] {
                        let e = if kf == k && df == mask { 1.0 } else { 0.0 };
                        assert!((h[f][slot] - e).abs() < 1e-14, "{name} hess f={f}");
                    }
                }
            }
        }
    }
}

#[test]
fn gradients_and_hessians_match_finite_differences() {
    let mut r = common::rng(2);
    let eps = 1e-6;
    for (name, b) in bases() {
        let n = b.n_functions();
        let (mut v, mut g, mut h) = (vec![0.0; n], vec![[0.0; 3]; n], vec![[0.0; 6]; n]);
        let (mut vp, mut gp, mut hp) = (vec![0.0; n], vec![[0.0; 3]; n], vec![[0.0; 6]; n]);
        let (mut vm, mut gm, mut hm) = (vec![0.0; n], vec![[0.0; 3]; n], vec![[0.0; 6]; n]);
        let mut max_g: f64 = 0.0;
        let mut max_h: f64 = 0.0;
        for _ in 0..20 {
            let xi = [r.random::<f64>(), r.random::<f64>(), r.random::<f64>()];
            b.hessians_into(xi, &mut v, &mut g, &mut h);
            for a in 0..3 {
                let mut xp = xi;
                xp[a] += eps;
                let mut xm = xi;
                xm[a] -= eps;
                b.hessians_into(xp, &mut vp, &mut gp, &mut hp);
                b.hessians_into(xm, &mut vm, &mut gm, &mut hm);
                for f in 0..n {
                    let fd = (vp[f] - vm[f]) / (2.0 * eps);
                    max_g = max_g.max((fd - g[f][a]).abs());
                    for c in 0..3 {
                        let fd2 = (gp[f][c] - gm[f][c]) / (2.0 * eps);
                        // hessian slot of (a, c)
                        let slot = match (a.min(c), a.max(c)) {
                            (0, 0) => 0,
                            (1, 1) => 1,
                            (2, 2) => 2,
                            (0, 1) => 3,
                            (1, 2) => 4,
                            _ => 5,
                        };
                        max_h = max_h.max((fd2 - h[f][slot]).abs());
                    }
                }
            }
        }
        println!("{name}: max |grad - FD| = {max_g:.2e}, max |hess - FD| = {max_h:.2e}");
        assert!(max_g < 1e-8, "{name}");
        assert!(max_h < 1e-7, "{name}");
    }
}

/// p(x, y, z): a full tricubic (every monomial x^i y^j z^k, i, j, k <= 3) with its mixed partial
/// derivatives (CMISS order).
fn tricubic(c: &[f64; 64], x: [f64; 3]) -> [f64; 8] {
    let mut out = [0.0; 8];
    for (m, o) in out.iter_mut().enumerate() {
        for i in 0..4 {
            for j in 0..4 {
                for k in 0..4 {
                    let pw = [i, j, k];
                    let mut term = c[i + 4 * j + 16 * k];
                    for a in 0..3 {
                        let d = (m >> a) & 1;
                        if d == 1 {
                            if pw[a] == 0 {
                                term = 0.0;
                            } else {
                                term *= pw[a] as f64 * x[a].powi(pw[a] as i32 - 1);
                            }
                        } else {
                            term *= x[a].powi(pw[a] as i32);
                        }
                    }
                    *o += term;
                }
            }
        }
    }
    out
}

#[test]
fn tricubic_field_is_reproduced_exactly_by_hermite_and_trilinear_by_lagrange() {
    let mut r = common::rng(3);
    let c: [f64; 64] = std::array::from_fn(|_| r.random_range(-1.0..1.0));
    let lin: [f64; 64] = std::array::from_fn(|i| {
        let (a, b, d) = (i % 4, (i / 4) % 4, i / 16);
        if a <= 1 && b <= 1 && d <= 1 {
            r.random_range(-1.0..1.0)
        } else {
            0.0
        }
    });
    for (kind, coeffs) in [(ElementKind::Hermite, &c), (ElementKind::Lagrange, &lin)] {
        // unequal element sizes along each axis (a box is affine per element)
        let mesh = BoxSpec {
            size: [0.8, 1.2, 1.6],
            elements: [3, 2, 4],
            origin: [-0.3, 0.1, -0.5],
            grading: Default::default(),
        }
        .build(kind)
        .unwrap();
        // element xi-derivatives of p(X(xi)) with X affine per element
        let field = mesh.field_from_element_data(|e, k| {
            let x0 = mesh.point(e, [0.0; 3]);
            let x1 = mesh.point(e, [1.0; 3]);
            let h = x1 - x0;
            let xn = mesh.point(
                e,
                [(k & 1) as f64, ((k >> 1) & 1) as f64, ((k >> 2) & 1) as f64],
            );
            let d = tricubic(coeffs, [xn[0], xn[1], xn[2]]);
            std::array::from_fn(|m| {
                let mut s = 1.0;
                for a in 0..3 {
                    if (m >> a) & 1 == 1 {
                        s *= h[a];
                    }
                }
                Vector3::new(d[m] * s, 0.0, 0.0)
            })
        });
        let mut max_err: f64 = 0.0;
        for _ in 0..200 {
            let e = r.random_range(0..mesh.n_elements());
            let xi = [r.random::<f64>(), r.random::<f64>(), r.random::<f64>()];
            let x = mesh.point(e, xi);
            let exact = tricubic(coeffs, [x[0], x[1], x[2]])[0];
            let got = mesh.eval(&field, e, xi)[0];
            max_err = max_err.max((got - exact).abs());
        }
        println!("{kind:?}: max reproduction error {max_err:.2e}");
        assert!(max_err <= 1e-12, "{kind:?}: {max_err}");
    }
}

#[test]
fn face_quadrature_and_normals_of_a_box() {
    let mesh = BoxSpec::seed_block([2, 2, 2])
        .build(ElementKind::Hermite)
        .unwrap();
    let q = VolumeQuadrature::gauss(3).unwrap();
    assert!((mesh.volume(&q) - 0.08 * 0.12 * 0.16).abs() < 1e-15);
    let expect = [
        ("x_min", [-1.0, 0.0, 0.0]),
        ("x_max", [1.0, 0.0, 0.0]),
        ("y_min", [0.0, -1.0, 0.0]),
        ("y_max", [0.0, 1.0, 0.0]),
        ("z_min", [0.0, 0.0, -1.0]),
        ("z_max", [0.0, 0.0, 1.0]),
    ];
    for (name, n) in expect {
        let faces = mesh.face_set(name).unwrap();
        assert_eq!(faces.len(), 4, "{name}");
        let mut area = 0.0;
        for bf in faces {
            let fq = mamma_hermite::FaceQuadrature::gauss(bf.face, 2).unwrap();
            for (st, w) in fq.face_points.iter().zip(&fq.weights) {
                let (nn, da) = mesh.face_normal(mesh.geometry(), bf.element, bf.face, *st);
                assert!((nn - Vector3::from(n)).norm() < 1e-14, "{name}");
                area += da * w;
            }
        }
        let full = [0.08, 0.12, 0.16];
        let a = n.iter().position(|c| *c != 0.0).unwrap();
        assert!((area - full.iter().product::<f64>() / full[a]).abs() < 1e-15);
    }
    assert_eq!(LocalFace::ALL.len(), 6);
}
