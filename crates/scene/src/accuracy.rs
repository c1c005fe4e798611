//! `[accuracy]`: the accuracy-targeted mode's part of the scene schema, and the parsing of a
//! length with a unit (`--accuracy 0.1mm`). The mode itself (the Richardson estimate, the
//! solves of increasing levels) is `mamma_workflow::accuracy`.

use crate::scene::Scene;
use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::{Deserialize, Serialize};

/// `[accuracy]` of a scene: the accuracy-targeted mode.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AccuracySpec {
    /// Target error \[m\] (tracked-point positions and skin RMS).
    pub target: f64,
    /// Highest level (phantom `level`, or `refine`) to try. Default 4 (level) or 3 (refine).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_level: Option<usize>,
    /// Assumed convergence order `p` of the Richardson estimate. Default 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub order: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AccuracyTable {
    target: f64,
    #[serde(default)]
    max_level: Option<usize>,
    #[serde(default)]
    order: Option<f64>,
}

impl<'de> Deserialize<'de> for AccuracySpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = AccuracySpec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "a target error in metres (`accuracy = 1e-4`) or a table `[accuracy]` with \
                     `target`, `max_level`, `order`",
                )
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<AccuracySpec, E> {
                Ok(AccuracySpec {
                    target: v,
                    max_level: None,
                    order: None,
                })
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<AccuracySpec, E> {
                self.visit_f64(v as f64)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<AccuracySpec, E> {
                self.visit_f64(v as f64)
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<AccuracySpec, A::Error> {
                let t = AccuracyTable::deserialize(de::value::MapAccessDeserializer::new(map))?;
                Ok(AccuracySpec {
                    target: t.target,
                    max_level: t.max_level,
                    order: t.order,
                })
            }
        }
        d.deserialize_any(V)
    }
}

/// Parse a length for `--accuracy`: metres (`1e-4`, `1e-4m`) or with a unit (`0.1mm`, `100um`,
/// `0.01cm`).
pub fn parse_length(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let (num, scale) = [
        ("mm", 1e-3),
        ("um", 1e-6),
        ("µm", 1e-6),
        ("cm", 1e-2),
        ("m", 1.0),
    ]
    .iter()
    .find_map(|(u, k)| t.strip_suffix(u).map(|n| (n.trim(), *k)))
    .unwrap_or((t, 1.0));
    let v: f64 = num
        .parse()
        .map_err(|_| format!("`{s}`: expected a length such as 1e-4 (m), 0.1mm or 100um"))?;
    let v = v * scale;
    if !(v.is_finite() && v > 0.0) {
        return Err(format!("`{s}`: the target must be finite and > 0"));
    }
    Ok(v)
}

/// The accuracy request of a run: the scene's `[accuracy]`, with its target replaced by the
/// command line's when given.
pub fn requested(scene: &Scene, cli_target: Option<f64>) -> Option<AccuracySpec> {
    match (cli_target, &scene.accuracy) {
        (Some(target), Some(s)) => Some(AccuracySpec {
            target,
            ..s.clone()
        }),
        (Some(target), None) => Some(AccuracySpec {
            target,
            max_level: None,
            order: None,
        }),
        (None, s) => s.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn lengths_parse_with_units() {
        assert_eq!(parse_length("1e-4").unwrap(), 1e-4);
        assert!((parse_length("0.1mm").unwrap() - 1e-4).abs() < 1e-18);
        assert!((parse_length("100um").unwrap() - 1e-4).abs() < 1e-18);
        assert_eq!(parse_length("0.002 m").unwrap(), 0.002);
        assert!(parse_length("-1mm").is_err());
        assert!(parse_length("abc").is_err());
        assert!(parse_length("0").is_err());
    }

    #[test]
    fn the_scene_accepts_both_forms() {
        let base = crate::Preset::Block.text();
        let p = Path::new("block.toml");
        let short = format!("accuracy = 2e-4\n{base}");
        let s = Scene::from_str_at(&short, p).unwrap();
        assert_eq!(s.accuracy.as_ref().unwrap().target, 2e-4);
        let table = format!("{base}\n[accuracy]\ntarget = 1e-4\nmax_level = 2\norder = 3.0\n");
        let s = Scene::from_str_at(&table, p).unwrap();
        let a = s.accuracy.clone().unwrap();
        assert_eq!((a.target, a.max_level, a.order), (1e-4, Some(2), Some(3.0)));
        // round trip through TOML (state.json keeps the scene)
        let again = Scene::from_str_at(&toml::to_string(&s).unwrap(), p).unwrap();
        assert_eq!(again, s);
        // the command line replaces the target only
        assert_eq!(requested(&s, Some(5e-3)).unwrap().max_level, Some(2));
        let bad = format!("{base}\n[accuracy]\ntarget = 1e-4\ntarg = 2\n");
        let e = Scene::from_str_at(&bad, p).unwrap_err();
        assert!(e.message.contains("targ"), "{e}");
    }
}
