//! Scene-file description of a law: [`MaterialSpec`].

use serde::{Deserialize, Serialize};

use crate::laws::{Exponential, MooneyRivlin, NeoHookean, VerondaWestmann, Yeoh};
use crate::{Hyperelastic, MaterialError};

/// A hyperelastic law as written in a scene file: internally tagged by `law` (kebab-case
/// names), unknown fields rejected. Parameters as in the corresponding constructors
/// (`c1`, `c2`, `c3` in Pa except the dimensionless exponential rates `c2` of
/// `veronda-westmann` and `exponential`).
///
/// ```toml
/// law = "neo-hookean"
/// c1 = 426.0
/// ```
///
/// Deserialisation checks only the structure and types; [`MaterialSpec::build`] validates
/// the values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "law", rename_all = "kebab-case", deny_unknown_fields)]
pub enum MaterialSpec {
    /// [`NeoHookean`]: `W = c1 (I1_bar - 3)`.
    NeoHookean {
        /// \[Pa\], `> 0`.
        c1: f64,
    },
    /// [`MooneyRivlin`]: `W = c1 (I1_bar - 3) + c2 (I2_bar - 3)`.
    MooneyRivlin {
        /// \[Pa\], `> 0`.
        c1: f64,
        /// \[Pa\], `>= 0`.
        c2: f64,
    },
    /// [`Yeoh`]: `W = c1 x + c2 x^2 + c3 x^3`, `x = I1_bar - 3`.
    Yeoh {
        /// \[Pa\], `> 0`.
        c1: f64,
        /// \[Pa\], `>= 0`.
        c2: f64,
        /// \[Pa\], `>= 0`.
        c3: f64,
    },
    /// [`VerondaWestmann`]: `W = c1 (exp(c2 (I1_bar - 3)) - 1) - c1 c2/2 (I2_bar - 3)`.
    VerondaWestmann {
        /// \[Pa\], `> 0`.
        c1: f64,
        /// \[-\], `> 0`.
        c2: f64,
    },
    /// [`Exponential`]: `W = c1/c2 (exp(c2 (I1_bar - 3)) - 1)`.
    Exponential {
        /// \[Pa\], `> 0`.
        c1: f64,
        /// \[-\], `> 0`.
        c2: f64,
    },
}

impl MaterialSpec {
    /// The law's scene-file name (the `law` tag).
    pub fn name(&self) -> &'static str {
        match self {
            Self::NeoHookean { .. } => NeoHookean::NAME,
            Self::MooneyRivlin { .. } => MooneyRivlin::NAME,
            Self::Yeoh { .. } => Yeoh::NAME,
            Self::VerondaWestmann { .. } => VerondaWestmann::NAME,
            Self::Exponential { .. } => Exponential::NAME,
        }
    }

    /// Validates the parameters and builds the law.
    ///
    /// # Errors
    /// [`MaterialError::InvalidParameter`] from the law's constructor.
    pub fn build(&self) -> Result<Box<dyn Hyperelastic>, MaterialError> {
        Ok(match *self {
            Self::NeoHookean { c1 } => Box::new(NeoHookean::new(c1)?),
            Self::MooneyRivlin { c1, c2 } => Box::new(MooneyRivlin::new(c1, c2)?),
            Self::Yeoh { c1, c2, c3 } => Box::new(Yeoh::new(c1, c2, c3)?),
            Self::VerondaWestmann { c1, c2 } => Box::new(VerondaWestmann::new(c1, c2)?),
            Self::Exponential { c1, c2 } => Box::new(Exponential::new(c1, c2)?),
        })
    }
}

impl From<NeoHookean> for MaterialSpec {
    fn from(l: NeoHookean) -> Self {
        Self::NeoHookean { c1: l.c1() }
    }
}

impl From<MooneyRivlin> for MaterialSpec {
    fn from(l: MooneyRivlin) -> Self {
        Self::MooneyRivlin {
            c1: l.c1(),
            c2: l.c2(),
        }
    }
}

impl From<Yeoh> for MaterialSpec {
    fn from(l: Yeoh) -> Self {
        Self::Yeoh {
            c1: l.c1(),
            c2: l.c2(),
            c3: l.c3(),
        }
    }
}

impl From<VerondaWestmann> for MaterialSpec {
    fn from(l: VerondaWestmann) -> Self {
        Self::VerondaWestmann {
            c1: l.c1(),
            c2: l.c2(),
        }
    }
}

impl From<Exponential> for MaterialSpec {
    fn from(l: Exponential) -> Self {
        Self::Exponential {
            c1: l.c1(),
            c2: l.c2(),
        }
    }
}
