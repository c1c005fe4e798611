//! Prints the phantom's volume and skin-deviation convergence table (docs/mesh.md).
//!
//! `cargo run --release -p mamma-hermite --example mesh_convergence`
use mamma_hermite::{ElementKind, PhantomPart, PhantomSpec, VolumeQuadrature};

fn main() {
    let q = VolumeQuadrature::gauss(4).unwrap();
    for part in [PhantomPart::Quarter, PhantomPart::Half, PhantomPart::Full] {
        for kind in [ElementKind::Hermite, ElementKind::Lagrange] {
            println!("{part:?} {kind:?}");
            for level in 1..=4 {
                let spec = PhantomSpec::level(part, level);
                let m = spec.build(kind).unwrap();
                let v = m.volume(&q);
                let ex = spec.exact_volume();
                let jr = m.jacobian_report(&q);
                let crease = m.interior_faces().iter().filter(|f| !f.smooth).count();
                println!(
                    "  level {level}: elems {:5} dofs {:6} vol err {:.3e} min detJ {:.3e} scaled {:.3} crease faces {}/{}",
                    m.n_elements(),
                    m.n_dofs(),
                    (v - ex) / ex,
                    jr.min_det,
                    jr.min_scaled,
                    crease,
                    m.interior_faces().len()
                );
            }
        }
    }
}
