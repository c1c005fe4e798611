//! The built-in scenes: the example scene files of `examples/scenes`, compiled in with
//! `include_str!` (one source of truth: the file a user reads is the scene the demo solves).
//!
//! [`Preset::scene`] parses one; [`Preset::phantom`] sets the phantom's semi-axes and mesh level
//! (scaling the plate positions and tracked points with the semi-axes, so that the compression
//! stays 37.5 % and the points stay at the same relative place).

use crate::scene::{Scene, SceneError};
use mamma_hermite::MeshSpec;
use std::path::Path;

/// A built-in scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Preset {
    /// `examples/scenes/block.toml`: the analytic block compressed 37.5 % by a frictionless
    /// plate (exact plate force 31.6535 N).
    Block,
    /// `examples/scenes/phantom-cc.toml`: quarter phantom, CC compression (plate normal to z).
    PhantomCc,
    /// `examples/scenes/phantom-ml.toml`: quarter phantom, ML compression (plate normal to x).
    PhantomMl,
    /// `examples/scenes/phantom-prone.toml`: quarter phantom under gravity along +y.
    PhantomProne,
    /// `examples/scenes/phantom-supine.toml`: quarter phantom under gravity along -y.
    PhantomSupine,
}

impl Preset {
    /// Every preset.
    pub const ALL: [Preset; 5] = [
        Preset::Block,
        Preset::PhantomCc,
        Preset::PhantomMl,
        Preset::PhantomProne,
        Preset::PhantomSupine,
    ];

    /// The four states of the phantom demo, in the demo's order.
    pub const PHANTOM_STATES: [Preset; 4] = [
        Preset::PhantomCc,
        Preset::PhantomMl,
        Preset::PhantomProne,
        Preset::PhantomSupine,
    ];

    /// The scene file's text.
    pub fn text(self) -> &'static str {
        match self {
            Preset::Block => include_str!("../../../examples/scenes/block.toml"),
            Preset::PhantomCc => include_str!("../../../examples/scenes/phantom-cc.toml"),
            Preset::PhantomMl => include_str!("../../../examples/scenes/phantom-ml.toml"),
            Preset::PhantomProne => include_str!("../../../examples/scenes/phantom-prone.toml"),
            Preset::PhantomSupine => include_str!("../../../examples/scenes/phantom-supine.toml"),
        }
    }

    /// The file name in `examples/scenes`.
    pub fn file_name(self) -> &'static str {
        match self {
            Preset::Block => "block.toml",
            Preset::PhantomCc => "phantom-cc.toml",
            Preset::PhantomMl => "phantom-ml.toml",
            Preset::PhantomProne => "phantom-prone.toml",
            Preset::PhantomSupine => "phantom-supine.toml",
        }
    }

    /// The short name of a phantom state (`cc`, `ml`, `prone`, `supine`; `block`).
    pub fn short_name(self) -> &'static str {
        match self {
            Preset::Block => "block",
            Preset::PhantomCc => "cc",
            Preset::PhantomMl => "ml",
            Preset::PhantomProne => "prone",
            Preset::PhantomSupine => "supine",
        }
    }

    /// The parsed scene.
    pub fn scene(self) -> Scene {
        // The files are compiled in and parsed by the tests of this crate: a failure is a
        // programming error, not user input.
        Scene::from_str_at(self.text(), Path::new(self.file_name()))
            .unwrap_or_else(|e: SceneError| panic!("built-in scene {}: {e}", self.file_name()))
    }

    /// A phantom preset with other semi-axes `[a, b, c]` \[m\] and mesh `level`: the plate
    /// points and the tracked points are scaled component-wise with the semi-axes (exactly the
    /// file's values for the file's semi-axes). The block is returned as it is.
    pub fn phantom(self, semi_axes: [f64; 3], level: usize) -> Scene {
        let mut s = self.scene();
        let Some(MeshSpec::Phantom {
            semi_axes: axes,
            level: l,
            ..
        }) = s.mesh.generator_mut()
        else {
            return s;
        };
        let scale: [f64; 3] = std::array::from_fn(|i| semi_axes[i] / axes[i]);
        let scaled = |p: [f64; 3]| -> [f64; 3] { std::array::from_fn(|i| p[i] * scale[i]) };
        *axes = semi_axes;
        *l = Some(level);
        for p in &mut s.plates {
            p.point = scaled(p.point);
            p.to = p.to.map(scaled);
        }
        for p in &mut s.points {
            p.material = scaled(p.material);
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_parses_and_prepares() {
        for p in Preset::ALL {
            let s = p.scene();
            assert_eq!(
                s.name.as_deref().map(|n| n.ends_with(p.short_name())),
                Some(true)
            );
            s.prepare(p.text(), Path::new(p.file_name()))
                .unwrap_or_else(|e| panic!("{e}"));
        }
    }

    #[test]
    fn phantom_scaling_keeps_the_file_at_its_own_semi_axes_and_scales_the_plate() {
        let ml = Preset::PhantomMl.phantom([0.040, 0.120, 0.080], 1);
        assert_eq!(ml, Preset::PhantomMl.scene());
        let big = Preset::PhantomMl.phantom([0.080, 0.120, 0.080], 2);
        // the plate starts at x = a and ends at 0.625 a: 37.5 % of the width
        assert_eq!(big.plates[0].point[0], 0.080);
        assert!((big.plates[0].to.unwrap()[0] - 0.625 * 0.080).abs() < 1e-15);
        assert!(matches!(
            big.mesh.generator(),
            Some(MeshSpec::Phantom { level: Some(2), .. })
        ));
    }
}
