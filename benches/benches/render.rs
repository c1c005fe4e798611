//! Cost of a picture of the ML-compressed quarter phantom (the demo's `phantom-ml` state, solved
//! once and cached, see `mamma_benches::solved_state`), mirrored to the whole breast, as
//! `examples/render_states.rs` in `crates/render` draws it.
//!
//! * `render/body/L<level>`: `Body::new` (8 x 8 quads per boundary face, per-corner normals,
//!   element edges).
//! * `render/ml-ss<k>/L<level>`: `Picture::render` of 480 x 380 pixels with `k x k` supersampling
//!   (k = 1, 3): `|u|` colour map with its bar, mesh lines, both plates, the tumour marker seen
//!   through the skin.
//!
//! Single-threaded (the renderer does not use rayon).

use criterion::{Criterion, SamplingMode, criterion_group, criterion_main};
use mamma_benches::{SLOW_SAMPLE_SIZE, demo_prepared, solved_state};
use mamma_contact::{Plate, PlateSpec};
use mamma_render::{Body, BodyOptions, Camera, LineStyle, Marker, Picture, Quantity, Style};
use mamma_tracking::mirrors_of;
use nalgebra::Vector3;
use std::hint::black_box;

fn render(c: &mut Criterion) {
    let mut g = c.benchmark_group("render");
    g.sampling_mode(SamplingMode::Flat)
        .sample_size(SLOW_SAMPLE_SIZE);
    for level in [1, 2] {
        let state = solved_state("ml", level);
        let (prepared, _, _) = demo_prepared("ml", level);
        let problem = &prepared.problem;
        let options = BodyOptions::mirrored(mirrors_of(&problem.mesh));
        g.bench_function(format!("body/L{level}"), |b| {
            b.iter(|| Body::of_state(problem, black_box(&state), &options).expect("body"))
        });
        let body = Body::of_state(problem, &state, &options).expect("body");
        let plates: Vec<Plate> = prepared
            .scene
            .plates
            .iter()
            .map(|p: &PlateSpec| Plate::new(p).expect("plate"))
            .collect();
        let q = Quantity::DisplacementMagnitude;
        let values = q.sample(problem, &state, &body);
        for k in [1, 3] {
            let style = Style {
                supersampling: k,
                mesh_lines: Some(LineStyle::default()),
                body_opacity: 0.4,
                ..Style::default()
            };
            let mut picture = Picture::new(&body)
                .camera(Camera::oblique())
                .size(480, 380)
                .style(style)
                .field(values.clone(), q.scale())
                .expect("field")
                .marker(Marker::sphere(Vector3::new(0.01, 0.07, 0.03), 2.5e-3));
            for p in &plates {
                picture = picture.contact_plate(p, 1.0);
            }
            g.bench_function(format!("ml-ss{k}/L{level}"), |b| {
                b.iter(|| black_box(&picture).render().expect("picture"))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, render);
criterion_main!(benches);
