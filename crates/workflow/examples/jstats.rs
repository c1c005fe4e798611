//! J statistics of a saved state at Gauss points and element corners:
//! `cargo run --release -p mamma-workflow --example jstats -- demo-out/cc-state.json`
fn main() {
    let path = std::env::args().nth(1).expect("state.json");
    let l = mamma_workflow::tools::load_state(std::path::Path::new(&path)).unwrap();
    let p = &l.prepared.problem;
    let q = p.quadrature();
    let mut gp = Vec::new();
    let mut corners = Vec::new();
    let mut worst = (0.0f64, 0usize, [0.0; 3]);
    for e in 0..p.mesh.n_elements() {
        for xi in &q.points {
            let j = l.state.evaluate(p, e, *xi).map(|v| v.j).unwrap_or(f64::NAN);
            gp.push(j);
            if (j - 1.0).abs() > worst.0 {
                worst = ((j - 1.0).abs(), e, *xi);
            }
        }
        for k in 0..8 {
            let xi = [(k & 1) as f64, ((k >> 1) & 1) as f64, ((k >> 2) & 1) as f64];
            corners.push(l.state.evaluate(p, e, xi).map(|v| v.j).unwrap_or(f64::NAN));
        }
    }
    let stats = |v: &mut Vec<f64>| {
        v.sort_by(|a, b| a.partial_cmp(b).unwrap());
        (v[0], v[v.len() / 2], v[v.len() - 1])
    };
    println!(
        "Gauss points: min/median/max J = {:?}; worst |J-1| {:.3} at element {} xi {:?} X {:?}",
        stats(&mut gp),
        worst.0,
        worst.1,
        worst.2,
        (p.mesh.point(worst.1, worst.2) * 1e3).as_slice()
    );
    println!(
        "element corners: min/median/max J = {:?}",
        stats(&mut corners)
    );
}
