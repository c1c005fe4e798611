//! The demo's `report.md`.

use crate::demo::DemoSummary;
use std::fmt::Write as _;

fn mm(v: &[f64; 3]) -> String {
    format!("({:.2}, {:.2}, {:.2})", v[0] * 1e3, v[1] * 1e3, v[2] * 1e3)
}

pub(crate) fn report(s: &DemoSummary, notes: &[String]) -> String {
    let mut r = String::new();
    let _ = writeln!(r, "# mamma demo: locating a tumour from two mammograms\n");
    let _ = writeln!(
        r,
        "Phantom: half-ellipsoid with semi-axes {} mm (quarter model with symmetry planes), neo-Hookean c1 = 426 Pa, exactly incompressible. Tumour: sphere of {:.1} mm diameter at the material point {} mm.\n",
        mm(&s.phantom),
        s.tumour_size * 1e3,
        mm(&s.localisation.truth)
    );
    let _ = writeln!(r, "## Simulated states\n");
    let _ = writeln!(
        r,
        "| state | dofs | load steps | Newton iterations | wall time [s] | V/V0 - 1 | plate force [N] | nipple [mm] |"
    );
    let _ = writeln!(r, "|---|---|---|---|---|---|---|---|");
    for st in &s.states {
        let force = st
            .plates
            .first()
            .map(|p| format!("{:.4}", p.normal_force))
            .unwrap_or_else(|| "-".into());
        let nipple = st
            .points
            .iter()
            .find(|p| p.name == "nipple")
            .and_then(|p| p.deformed)
            .map(|d| mm(&d))
            .unwrap_or_else(|| "-".into());
        let _ = writeln!(
            r,
            "| {} | {} | {} | {} | {:.2} | {:.1e} | {} | {} |",
            st.name,
            st.dofs,
            st.load_steps,
            st.newton_iterations,
            st.wall_time_s,
            st.volume_ratio - 1.0,
            force,
            nipple
        );
    }
    let _ = writeln!(r, "\nPlate forces are those of the quarter model.\n");
    let _ = writeln!(r, "## Mammograms\n");
    let _ = writeln!(r, "| CC (beam along z) | ML (beam along x) |\n|---|---|");
    let _ = writeln!(
        r,
        "| ![CC](mammogram-cc-display.png) | ![ML](mammogram-ml-display.png) |\n"
    );
    let _ = writeln!(
        r,
        "Display versions: grey = line integral of the attenuation windowed to the body (white = more attenuating), the tumour's own path length in red. The 16-bit data images are `mammogram-cc.png` and `mammogram-ml.png`, with the pixel-to-world transform in their JSON sidecars.\n"
    );
    for n in notes {
        let _ = writeln!(r, "- {n}");
    }
    let l = &s.localisation;
    let _ = writeln!(r, "\n## Localisation\n");
    let _ = writeln!(r, "![candidate sets](candidates.png)\n");
    let _ = writeln!(
        r,
        "Candidate sets of the two views in the reference configuration (CC red, ML blue, common region green, truth white cross, estimate black cross), projected on the x-y, z-y and x-z planes.\n"
    );
    let _ = writeln!(r, "- truth: {} mm", mm(&l.truth));
    let _ = writeln!(
        r,
        "- estimate (centroid of the intersection): {} mm",
        mm(&l.estimate)
    );
    let _ = writeln!(r, "- **error: {:.3} mm**", l.error * 1e3);
    let _ = writeln!(
        r,
        "- intersection: {:.1} mm^3 (tumour {:.1} mm^3), box {} .. {} mm\n",
        l.volume * 1e9,
        std::f64::consts::PI / 6.0 * (s.tumour_size * 1e3).powi(3),
        mm(&l.bbox[0]),
        mm(&l.bbox[1])
    );
    let _ = writeln!(r, "## Forward tracking\n");
    let _ = writeln!(
        r,
        "| state | tumour (truth) [mm] | tumour (estimate) [mm] |\n|---|---|---|"
    );
    for st in &s.states {
        let get = |n: &str| {
            st.points
                .iter()
                .find(|p| p.name == n)
                .and_then(|p| p.deformed)
                .map(|d| mm(&d))
                .unwrap_or_else(|| "outside".into())
        };
        let _ = writeln!(
            r,
            "| {} | {} | {} |",
            st.name,
            get("tumour (truth)"),
            get("tumour (estimate)")
        );
    }
    let _ = writeln!(r, "\nTotal wall time: {:.1} s.", s.wall_time_s);
    r
}
