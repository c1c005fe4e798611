//! Colours, colour maps (the `colorous` crate's d3 schemes) and the scale a field is mapped with.

use crate::raster::Rgb;
use serde::{Deserialize, Serialize};

/// An 8-bit sRGB colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Colour(pub [u8; 3]);

impl Colour {
    /// White.
    pub const WHITE: Colour = Colour([255, 255, 255]);
    /// Black.
    pub const BLACK: Colour = Colour([0, 0, 0]);
    /// The default skin colour (a light warm grey).
    pub const SKIN: Colour = Colour([222, 196, 178]);
    /// Grey drawn where a field has no value (NaN).
    pub const NO_DATA: Colour = Colour([150, 150, 150]);
    /// Default plate colour (light blue).
    pub const PLATE: Colour = Colour([120, 170, 230]);
    /// Default marker colour (red).
    pub const RED: Colour = Colour([220, 40, 40]);
    /// Blue.
    pub const BLUE: Colour = Colour([40, 90, 220]);
    /// Green.
    pub const GREEN: Colour = Colour([30, 170, 70]);
    /// Dark grey (mesh lines).
    pub const DARK_GREY: Colour = Colour([60, 60, 60]);

    pub(crate) fn rgb(self) -> Rgb {
        self.0.map(|c| c as f32 / 255.0)
    }
}

/// A colour map: `t` in `[0, 1]` to a colour. Names (serde, [`std::str::FromStr`]): `viridis`,
/// `cividis`, `inferno`, `plasma`, `turbo`, `red-blue`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum ColourMap {
    /// Perceptually uniform blue-green-yellow (matplotlib's default).
    #[default]
    Viridis,
    /// Perceptually uniform, colour-vision-deficiency friendly blue-yellow.
    Cividis,
    /// Black-red-yellow.
    Inferno,
    /// Blue-red-yellow.
    Plasma,
    /// Rainbow with a smooth lightness profile (Google's Turbo).
    Turbo,
    /// Diverging red-white-blue (low = red); for signed fields such as `J - 1` or pressure.
    RedBlue,
}

impl ColourMap {
    /// Every map, in the order of the names above.
    pub const ALL: [ColourMap; 6] = [
        ColourMap::Viridis,
        ColourMap::Cividis,
        ColourMap::Inferno,
        ColourMap::Plasma,
        ColourMap::Turbo,
        ColourMap::RedBlue,
    ];

    /// The map's name.
    pub fn name(self) -> &'static str {
        match self {
            ColourMap::Viridis => "viridis",
            ColourMap::Cividis => "cividis",
            ColourMap::Inferno => "inferno",
            ColourMap::Plasma => "plasma",
            ColourMap::Turbo => "turbo",
            ColourMap::RedBlue => "red-blue",
        }
    }

    fn gradient(self) -> colorous::Gradient {
        match self {
            ColourMap::Viridis => colorous::VIRIDIS,
            ColourMap::Cividis => colorous::CIVIDIS,
            ColourMap::Inferno => colorous::INFERNO,
            ColourMap::Plasma => colorous::PLASMA,
            ColourMap::Turbo => colorous::TURBO,
            ColourMap::RedBlue => colorous::RED_BLUE,
        }
    }

    /// The colour at `t` (clamped to `[0, 1]`); `t = 0` is the low end.
    pub fn at(self, t: f64) -> Colour {
        let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
        Colour(self.gradient().eval_continuous(t).as_array())
    }
}

impl std::str::FromStr for ColourMap {
    type Err = crate::RenderError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        crate::error::by_name("colour map", &Self::ALL, ColourMap::name, s)
    }
}

/// How a scalar is coloured and labelled: the map, the value range (default: the data's finite
/// minimum and maximum, or the smallest range centred on `centre` that holds them, for a
/// diverging map) and the colour-bar label with the factor applied to the tick values (e.g.
/// `1e3` with label `"|u| [mm]"` for a displacement in metres).
#[derive(Clone, Debug, PartialEq)]
pub struct ColourScale {
    /// Colour map.
    pub map: ColourMap,
    /// Value range `[low, high]` in the data's unit; `None` = the data's range.
    pub range: Option<[f64; 2]>,
    /// Value the data's range is centred on (e.g. `J = 1`), when `range` is `None`.
    pub centre: Option<f64>,
    /// Colour-bar title.
    pub label: String,
    /// Factor from the data's unit to the displayed tick values.
    pub display_scale: f64,
}

impl ColourScale {
    /// A scale with the default map, the data's range and no unit conversion.
    pub fn new(label: impl Into<String>) -> Self {
        Self {
            map: ColourMap::default(),
            range: None,
            centre: None,
            label: label.into(),
            display_scale: 1.0,
        }
    }

    /// Set the map.
    pub fn map(mut self, map: ColourMap) -> Self {
        self.map = map;
        self
    }

    /// Set a fixed range (data unit).
    pub fn range(mut self, low: f64, high: f64) -> Self {
        self.range = Some([low, high]);
        self
    }

    /// Centre the data's range on `value`.
    pub fn centred_on(mut self, value: f64) -> Self {
        self.centre = Some(value);
        self
    }

    /// Set the factor applied to the tick values.
    pub fn display_scale(mut self, factor: f64) -> Self {
        self.display_scale = factor;
        self
    }

    /// The range used for `values`: the fixed one, else their finite min and max (`[0, 1]` when
    /// there is none), widened to be centred on `centre` when given. A zero-width range is
    /// widened so that its value maps to the middle.
    pub fn resolve(&self, values: &[f64]) -> [f64; 2] {
        let [lo, hi] = self.range.unwrap_or_else(|| {
            let finite = values.iter().copied().filter(|v| v.is_finite());
            let lo = finite.clone().fold(f64::INFINITY, f64::min);
            let hi = finite.fold(f64::NEG_INFINITY, f64::max);
            match (lo <= hi, self.centre) {
                (false, _) => [0.0, 1.0],
                (true, None) => [lo, hi],
                (true, Some(c)) => {
                    let m = (c - lo).max(hi - c);
                    [c - m, c + m]
                }
            }
        });
        if hi > lo {
            [lo, hi]
        } else {
            let pad = if lo == 0.0 { 1.0 } else { 1e-6 * lo.abs() };
            [lo - pad, hi + pad]
        }
    }

    /// Colour of `v` within the resolved `range`; NaN gives [`Colour::NO_DATA`].
    pub fn colour(&self, range: [f64; 2], v: f64) -> Colour {
        if v.is_nan() {
            return Colour::NO_DATA;
        }
        self.map.at((v - range[0]) / (range[1] - range[0]))
    }
}

/// Entries of the colour table a scale is sampled into for drawing: the colour of a value is
/// that of the nearest of `LUT_SIZE` equally spaced values of the range (a change of at most
/// 1/2046 of the range, below one 8-bit step for the maps here), so that a picture evaluates the
/// colour map 1024 times instead of once per sample.
pub const LUT_SIZE: usize = 1024;

/// A colour scale sampled over a resolved range.
#[derive(Clone, Debug)]
pub(crate) struct Lut {
    lo: f64,
    per_value: f64,
    table: Vec<Rgb>,
}

impl Lut {
    pub fn new(scale: &ColourScale, range: [f64; 2]) -> Self {
        let n = LUT_SIZE - 1;
        Self {
            lo: range[0],
            per_value: n as f64 / (range[1] - range[0]),
            table: (0..=n)
                .map(|k| scale.map.at(k as f64 / n as f64).rgb())
                .collect(),
        }
    }

    /// The colour of `v` (clamped to the range; NaN: [`Colour::NO_DATA`]).
    #[inline]
    pub fn rgb(&self, v: f64) -> Rgb {
        if v.is_nan() {
            return Colour::NO_DATA.rgb();
        }
        let k = ((v - self.lo) * self.per_value).round();
        self.table[k.clamp(0.0, (LUT_SIZE - 1) as f64) as usize]
    }
}

/// Tick values for a colour bar over `[lo, hi]` (display units): multiples of a step of 1, 2 or 5
/// times a power of ten giving 3 to about 6 ticks, with the number of decimals to print them.
pub fn ticks(lo: f64, hi: f64) -> (Vec<f64>, usize) {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return (vec![lo], 0);
    }
    let raw = (hi - lo) / 4.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|s| (hi - lo) / s <= 6.0)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    let values = (first..=last).map(|k| k as f64 * step).collect();
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    (values, decimals)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_ends_map_to_the_colour_map_ends() {
        let s = ColourScale::new("x").map(ColourMap::Viridis);
        let r = s.resolve(&[3.0, -1.0, f64::NAN, 2.0]);
        assert_eq!(r, [-1.0, 3.0]);
        assert_eq!(s.colour(r, -1.0), ColourMap::Viridis.at(0.0));
        assert_eq!(s.colour(r, 3.0), ColourMap::Viridis.at(1.0));
        assert_ne!(s.colour(r, -1.0), s.colour(r, 3.0));
        assert_eq!(s.colour(r, f64::NAN), Colour::NO_DATA);
        // outside the range: clamped
        assert_eq!(s.colour(r, 10.0), ColourMap::Viridis.at(1.0));
        // the drawing table has the same ends and NaN colour
        let lut = Lut::new(&s, r);
        assert_eq!(lut.rgb(-1.0), ColourMap::Viridis.at(0.0).rgb());
        assert_eq!(lut.rgb(3.0), ColourMap::Viridis.at(1.0).rgb());
        assert_eq!(lut.rgb(f64::NAN), Colour::NO_DATA.rgb());
    }

    #[test]
    fn centred_range_holds_the_data_symmetrically() {
        let s = ColourScale::new("J").centred_on(1.0);
        assert_eq!(s.resolve(&[0.7, 1.1]), [0.7, 1.3]);
        assert_eq!(s.colour(s.resolve(&[0.7, 1.1]), 1.0), s.map.at(0.5));
    }

    #[test]
    fn maps_are_found_by_name() {
        for m in ColourMap::ALL {
            assert_eq!(m.name().parse::<ColourMap>().unwrap(), m);
        }
        assert!(matches!(
            "jet".parse::<ColourMap>(),
            Err(crate::RenderError::UnknownName {
                what: "colour map",
                ..
            })
        ));
    }

    #[test]
    fn constant_data_gets_a_non_empty_range() {
        let s = ColourScale::new("x");
        let [lo, hi] = s.resolve(&[2.0, 2.0]);
        assert!(lo < 2.0 && 2.0 < hi && (lo + hi - 4.0).abs() < 1e-12);
    }

    #[test]
    fn ticks_are_round_and_inside_the_range() {
        let (t, d) = ticks(0.0, 7.3);
        assert_eq!(t, vec![0.0, 2.0, 4.0, 6.0]);
        assert_eq!(d, 0);
        let (t, d) = ticks(0.97, 1.04);
        assert_eq!(d, 2);
        assert!(t.len() >= 3 && t.iter().all(|v| (0.97 - 1e-12..=1.04 + 1e-12).contains(v)));
    }
}
