//! Pixel-exact checks of the renderer on a box, whose silhouette along an axis is known exactly:
//! coverage and the pixel-centre convention, depth tests of dots, markers, plates and mesh
//! lines, the colour bar's ends, marker positions against the projection, determinism.

use mamma_hermite::{BoxSpec, ElementKind, Mesh, PhantomPart, PhantomSpec};
use mamma_render::{
    Body, BodyOptions, Camera, Colour, ColourMap, ColourScale, LineStyle, Marker, Picture,
    PlateQuad, PointCloud, RenderError, Style, Visibility,
};
use mamma_tracking::Mirror;
use nalgebra::Vector3;

/// Box edge lengths \[m\] and pixel size \[m\]: `L / s = 40.25` and `H / s = 60.25` pixels, so the
/// far edges fall between pixel centres, while the near edges (at 0) fall exactly on centres.
const L: f64 = 0.0805;
const H: f64 = 0.1205;
const D: f64 = 0.05;
const S: f64 = 0.002;
/// Odd image sides: the look-at point (the origin) maps to the centre of pixel (60, 80).
const W: u32 = 121;
const HT: u32 = 161;

fn block(kind: ElementKind) -> Mesh {
    BoxSpec {
        size: [L, H, D],
        elements: [2, 3, 1],
        origin: [0.0; 3],
        grading: Default::default(),
    }
    .build(kind)
    .unwrap()
}

/// Flat black body on white: covered pixels are exactly black.
fn flat() -> Style {
    Style {
        background: Colour::WHITE,
        body_colour: Colour::BLACK,
        ambient: 1.0,
        diffuse: 0.0,
        supersampling: 1,
        ..Style::default()
    }
}

/// Looking down `-z` (from `z > D`), `y` up, `x` right, the origin at the centre of pixel (60, 80).
fn top_view() -> Camera {
    Camera::new(-Vector3::z(), Vector3::y())
        .centred_on(Vector3::zeros())
        .pixel_size(S)
}

fn covered(img: &image::RgbImage) -> Vec<(u32, u32)> {
    img.enumerate_pixels()
        .filter(|(_, _, p)| p.0 == [0, 0, 0])
        .map(|(i, j, _)| (i, j))
        .collect()
}

/// The pixels whose centres lie in `[x0, x1) x [y0, y1)` (image coordinates).
fn expected(x0: f64, x1: f64, y0: f64, y1: f64) -> Vec<(u32, u32)> {
    let mut v = Vec::new();
    for j in 0..HT {
        for i in 0..W {
            let (x, y) = (i as f64 + 0.5, j as f64 + 0.5);
            if x0 <= x && x < x1 && y0 <= y && y < y1 {
                v.push((i, j));
            }
        }
    }
    v.sort_by_key(|&(i, j)| (j, i));
    v
}

/// The level-1 quarter phantom and its mirrored body.
fn phantom() -> (Mesh, Body) {
    let mesh = PhantomSpec::level(PhantomPart::Quarter, 1)
        .build(ElementKind::Hermite)
        .unwrap();
    let body = Body::new(
        &mesh,
        mesh.geometry(),
        &BodyOptions::mirrored(Mirror::quarter_phantom()),
    )
    .unwrap();
    (mesh, body)
}

#[test]
fn box_seen_along_an_axis_covers_exactly_the_pixels_whose_centres_it_contains() {
    for kind in [ElementKind::Hermite, ElementKind::Lagrange] {
        let mesh = block(kind);
        let body = Body::new(&mesh, mesh.geometry(), &BodyOptions::default()).unwrap();
        let r = Picture::new(&body)
            .camera(top_view())
            .size(W, HT)
            .style(flat())
            .render()
            .unwrap();
        // x in [0, L] -> image x in [60.5, 100.75]; y in [0, H] -> image y in [20.25, 80.5]:
        // the left edge (on the centres of column 60) is included, the bottom edge (on the
        // centres of row 80) is not
        let want = expected(60.5, 60.5 + L / S, 80.5 - H / S, 80.5);
        assert_eq!(want.len(), 41 * 60);
        assert_eq!(covered(&r.image), want, "{kind:?}");
        assert_eq!(
            r.projection.pixel_of(&Vector3::zeros(), W, HT),
            Some((60, 80))
        );
    }
}

#[test]
fn mirror_copies_meet_without_gap_or_overlap() {
    // the x = 0 face is on the mirror plane: dropped, and the reflected copy covers [-L, 0)
    let mesh = block(ElementKind::Hermite);
    let mirror = Mirror::coordinate(0, 0.0).unwrap();
    let body = Body::new(&mesh, mesh.geometry(), &BodyOptions::mirrored(vec![mirror])).unwrap();
    assert_eq!(body.n_copies(), 2);
    let style = Style {
        body_opacity: 1.0,
        ..flat()
    };
    let r = Picture::new(&body)
        .camera(top_view())
        .size(W, HT)
        .style(style)
        .render()
        .unwrap();
    let want = expected(60.5 - L / S, 60.5 + L / S, 80.5 - H / S, 80.5);
    assert_eq!(want.len(), 81 * 60);
    assert_eq!(covered(&r.image), want);
}

#[test]
fn a_dot_in_front_of_the_body_is_drawn_and_one_behind_it_is_not() {
    let mesh = block(ElementKind::Hermite);
    let body = Body::new(&mesh, mesh.geometry(), &BodyOptions::default()).unwrap();
    let front = Vector3::new(0.02, 0.03, D + 0.01);
    let behind = Vector3::new(0.06, 0.09, -0.01);
    let draw = |opacity: f64| {
        Picture::new(&body)
            .camera(top_view())
            .size(W, HT)
            .style(Style {
                body_opacity: opacity,
                ..flat()
            })
            .points(PointCloud::uniform(vec![front, behind], Colour::RED).radius(2.0))
            .render()
            .unwrap()
    };
    let r = draw(1.0);
    let at = |r: &mamma_render::Rendered, p: &Vector3<f64>| {
        let (i, j) = r.projection.pixel_of(p, W, HT).unwrap();
        r.image.get_pixel(i, j).0
    };
    assert_eq!(at(&r, &front), Colour::RED.0);
    assert_eq!(at(&r, &behind), Colour::BLACK.0);
    // seen through a transparent body
    let r = draw(0.0);
    assert_eq!(at(&r, &behind), Colour::RED.0);
    // a point within the depth tolerance (1 mm) behind the visible face still shows
    let r = Picture::new(&body)
        .camera(top_view())
        .size(W, HT)
        .style(flat())
        .points(PointCloud::uniform(
            vec![Vector3::new(0.04, 0.06, D - 0.5e-3)],
            Colour::RED,
        ))
        .render()
        .unwrap();
    assert_eq!(at(&r, &Vector3::new(0.04, 0.06, D)), Colour::RED.0);
}

#[test]
fn markers_are_drawn_where_the_projection_puts_them() {
    let (_, body) = phantom();
    let p = Vector3::new(0.012, 0.06, 0.025);
    let marker = Marker::sphere(p, 2e-3)
        .colour(Colour::BLUE)
        .visibility(Visibility::OnTop);
    let style = Style {
        supersampling: 1,
        ambient: 1.0,
        diffuse: 0.0,
        ..Style::default()
    };
    let r = Picture::new(&body)
        .camera(Camera::new(Vector3::new(-0.5, -0.8, -0.4), Vector3::z()))
        .size(300, 240)
        .style(style)
        .marker(marker)
        .render()
        .unwrap();
    let blue: Vec<(f64, f64)> = r
        .image
        .enumerate_pixels()
        .filter(|(_, _, px)| px.0 == Colour::BLUE.0)
        .map(|(i, j, _)| (i as f64 + 0.5, j as f64 + 0.5))
        .collect();
    assert!(blue.len() > 10);
    let n = blue.len() as f64;
    let (cx, cy) = blue
        .iter()
        .fold((0.0, 0.0), |a, b| (a.0 + b.0 / n, a.1 + b.1 / n));
    let [x, y, _] = r.projection.to_image(&p);
    assert!(
        (cx - x).abs() < 0.5 && (cy - y).abs() < 0.5,
        "centroid ({cx}, {cy}) vs ({x}, {y})"
    );
}

#[test]
fn colour_bar_ends_are_the_colour_map_ends_and_so_are_the_body_extremes() {
    let mesh = block(ElementKind::Hermite);
    let body = Body::new(&mesh, mesh.geometry(), &BodyOptions::default()).unwrap();
    let x = body.sample(|sp| mesh.point(sp.element, sp.xi).x);
    let map = ColourMap::Viridis;
    let r = Picture::new(&body)
        .camera(Camera::new(-Vector3::z(), Vector3::y()))
        .size(240, 200)
        .style(flat())
        .field(x, ColourScale::new("x [mm]").display_scale(1e3).map(map))
        .unwrap()
        .render()
        .unwrap();
    let bar = r.colour_bar.clone().unwrap();
    // the data range (the mesh generator places the nodes at x = L to round-off)
    assert!(
        bar.range[0] == 0.0 && (bar.range[1] - L).abs() < 1e-15,
        "{:?}",
        bar.range
    );
    let px = |i: u32, j: u32| r.image.get_pixel(i, j).0;
    for i in bar.x..bar.x + bar.width {
        assert_eq!(px(i, bar.y), map.at(1.0).0, "top row = high end");
        assert_eq!(
            px(i, bar.y + bar.height - 1),
            map.at(0.0).0,
            "bottom row = low end"
        );
    }
    // the body's column at x = 0 has value 0 exactly: the low end
    let [x0, y0, _] = r.projection.to_image(&Vector3::new(0.0, 0.5 * H, D));
    let i = x0.ceil() as u32; // first column whose centre is at x >= 0
    let value_there = (i as f64 + 0.5 - x0) * r.projection.pixel_size;
    let c = px(i, y0 as u32);
    let expect = map.at(value_there / L).0;
    for k in 0..3 {
        assert!(
            (c[k] as i32 - expect[k] as i32).abs() <= 1,
            "{c:?} vs {expect:?}"
        );
    }
}

#[test]
fn plates_in_front_tint_the_body_and_plates_behind_are_hidden() {
    let mesh = block(ElementKind::Hermite);
    let body = Body::new(&mesh, mesh.geometry(), &BodyOptions::default()).unwrap();
    let plate = |z: f64| PlateQuad {
        centre: Vector3::new(0.5 * L, 0.5 * H, z),
        normal: Vector3::z(),
        t1: Vector3::x(),
        half_size: [L, H],
        colour: Colour::WHITE,
        opacity: 0.5,
    };
    let centre = Vector3::new(0.5 * L, 0.5 * H, D);
    for (z, want) in [(D + 0.01, [128, 128, 128]), (-0.01, [0, 0, 0])] {
        let r = Picture::new(&body)
            .camera(top_view())
            .size(W, HT)
            .style(flat())
            .plate(plate(z))
            .render()
            .unwrap();
        let (i, j) = r.projection.pixel_of(&centre, W, HT).unwrap();
        assert_eq!(r.image.get_pixel(i, j).0, want, "plate at z = {z}");
    }
}

#[test]
fn mesh_lines_follow_the_element_edges() {
    let mesh = block(ElementKind::Hermite);
    let body = Body::new(&mesh, mesh.geometry(), &BodyOptions::default()).unwrap();
    let style = Style {
        body_colour: Colour::WHITE,
        mesh_lines: Some(LineStyle {
            colour: Colour::RED,
            width_px: 1.0,
        }),
        ..flat()
    };
    let r = Picture::new(&body)
        .camera(top_view())
        .size(W, HT)
        .style(style)
        .render()
        .unwrap();
    // the element edge x = L / 2 on the top face, and an element interior
    let on = Vector3::new(0.5 * L, 0.5 * H, D);
    let off = Vector3::new(0.25 * L, 0.5 * H, D);
    let at = |p: &Vector3<f64>| {
        let (i, j) = r.projection.pixel_of(p, W, HT).unwrap();
        r.image.get_pixel(i, j).0
    };
    assert_eq!(at(&on), Colour::RED.0);
    assert_eq!(at(&off), Colour::WHITE.0);
}

#[test]
fn rendering_is_deterministic() {
    let (mesh, body) = phantom();
    let values = body.sample(|sp| mesh.point(sp.element, sp.xi).y);
    let render = || {
        Picture::new(&body)
            .camera(Camera::new(Vector3::new(-0.5, -0.8, -0.4), Vector3::z()))
            .size(200, 160)
            .style(Style {
                mesh_lines: Some(LineStyle::default()),
                ..Style::default()
            })
            .field(values.clone(), ColourScale::new("y"))
            .unwrap()
            .points(PointCloud::uniform(
                vec![Vector3::new(0.0, 0.1, 0.0)],
                Colour::RED,
            ))
            .caption("determinism")
            .render()
            .unwrap()
            .png_bytes()
            .unwrap()
    };
    assert_eq!(render(), render());
}

#[test]
fn bad_input_is_a_typed_error() {
    let mesh = block(ElementKind::Hermite);
    let body = Body::new(&mesh, mesh.geometry(), &BodyOptions::default()).unwrap();
    assert!(matches!(
        Picture::new(&body).field(vec![0.0; 3], ColourScale::new("x")),
        Err(RenderError::ValueCount { expected, got: 3, .. }) if expected == body.surface().vertices.len()
    ));
    assert!(matches!(
        Picture::new(&body).size(0, 10).render(),
        Err(RenderError::InvalidParameter {
            name: "image width",
            ..
        })
    ));
    assert!(matches!(
        Picture::new(&body)
            .camera(Camera::new(Vector3::z(), Vector3::z()))
            .render(),
        Err(RenderError::InvalidParameter {
            name: "camera up",
            ..
        })
    ));
    assert!(matches!(
        Body::new(&mesh, &mesh.geometry()[1..], &BodyOptions::default()),
        Err(RenderError::Tracking(_))
    ));
    let nan = vec![Vector3::repeat(f64::NAN); mesh.n_dofs()];
    assert!(matches!(
        Body::new(&mesh, &nan, &BodyOptions::default()),
        Err(RenderError::NonFiniteGeometry { .. }) | Err(RenderError::Tracking(_))
    ));
}

#[test]
fn unbounded_plates_get_their_mirror_partner_once() {
    let (_, body) = phantom();
    for (axis, normal) in [(0, [-1.0, 0.0, 0.0]), (2, [0.0, 0.0, -1.0])] {
        let mut point = [0.02, 0.06, 0.04];
        point[axis] = 0.025;
        let plate = mamma_contact::Plate::new(&mamma_contact::PlateSpec {
            name: "p".into(),
            normal,
            point,
            travel: 0.0,
            to: None,
            start_touching: false,
            size: None,
            t1: None,
            friction: 0.0,
        })
        .unwrap();
        // the mirror across the plate's normal adds the partner plate; the other mirror maps
        // the unbounded plate onto itself
        let quads = PlateQuad::from_plate(&plate, 1.0, &body);
        assert_eq!(quads.len(), 2, "axis {axis}");
        let mut at: Vec<f64> = quads.iter().map(|q| q.centre[axis]).collect();
        at.sort_by(f64::total_cmp);
        assert_eq!(at, vec![-0.025, 0.025]);
        assert!(quads.iter().all(|q| q.normal[axis].abs() == 1.0));
        // the drawn rectangle covers the body's extent in the plate's plane
        let (lo, hi) = body.bounds();
        let t = quads[0].t1;
        let extent = (0..3).map(|k| t[k].abs() * (hi[k] - lo[k])).sum::<f64>();
        assert!(2.0 * quads[0].half_size[0] >= extent);
    }
}

#[test]
fn tiny_and_extreme_pictures_render_without_panicking() {
    let (mesh, body) = phantom();
    let values = body.sample(|sp| mesh.point(sp.element, sp.xi).y);
    let cameras = [
        Camera::oblique(),
        Camera::oblique().zoom(1e6),
        Camera::oblique().zoom(1e-9),
        Camera::oblique().pixel_size(1e-12),
        Camera::oblique().centred_on(Vector3::repeat(1e9)),
    ];
    for (w, h) in [(1, 1), (2, 3), (40, 20), (300, 64)] {
        for camera in &cameras {
            let r = Picture::new(&body)
                .camera(camera.clone())
                .size(w, h)
                .style(Style {
                    mesh_lines: Some(LineStyle::default()),
                    ..Style::default()
                })
                .field(values.clone(), ColourScale::new("a long label [units]"))
                .unwrap()
                .points(PointCloud::uniform(vec![Vector3::zeros()], Colour::RED).radius(1e6))
                .marker(Marker::sphere(Vector3::new(0.0, 0.1, 0.0), 1e3))
                .gravity(Vector3::y())
                .caption("\u{3bb} \u{2192} non-ASCII is drawn as ?")
                .render()
                .unwrap();
            assert_eq!(r.image.dimensions(), (w, h));
            assert_eq!(r.colour_bar.is_some(), h >= 64 && w >= 100);
        }
    }
    assert!(matches!(
        Picture::new(&body).size(16384, 16384).render(),
        Err(RenderError::InvalidParameter { name, .. }) if name.starts_with("width x height")
    ));
}
