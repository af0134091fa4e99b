//! The material keys of the elasticity (docs/model.md §3, §6): in each
//! porous solid material's `PIISPH` object, Young's modulus, Poisson's
//! ratio and the saturation effects (bloating, softening of the shear and
//! volume moduli). [`ElasticParams`] holds a material's values.

use sph_core::params::{ParamRange, ParamSpec, TermParams};
use std::ops::Bound;

/// The object of a material the keys sit in.
const SECTION: &str = "PIISPH";

/// Largest Young's modulus in Pa.
pub const MAX_YOUNGS_MODULUS: f64 = 1e13;

/// `0 < E ≤` [`MAX_YOUNGS_MODULUS`].
pub const YOUNGS_MODULUS: ParamSpec = ParamSpec::number(
    SECTION,
    "youngsModulus",
    1e5,
    "Pa",
    ParamRange::Within {
        min: Bound::Excluded(0.0),
        max: Bound::Included(MAX_YOUNGS_MODULUS),
        below: "must be positive (Pa)",
        above: "must be at most 10000000000000 Pa",
    },
    "Young's modulus E",
);
/// `-1 < ν < 0.5`: both Lamé parameters finite and `μ > 0`.
pub const POISSONS_RATIO: ParamSpec = ParamSpec::number(
    SECTION,
    "poissonsRatio",
    0.3,
    "",
    ParamRange::Within {
        min: Bound::Excluded(-1.0),
        max: Bound::Excluded(0.5),
        below: "must be in (-1, 0.5)",
        above: "must be in (-1, 0.5)",
    },
    "Poisson's ratio ν",
);
pub const BLOATING: ParamSpec = ParamSpec::number(
    SECTION,
    "bloating",
    0.0,
    "",
    ParamRange::Any,
    "β: the stress-free volumetric strain at full saturation",
);
pub const SOFTENING_SHEAR: ParamSpec = ParamSpec::number(
    SECTION,
    "softeningShear",
    0.0,
    "",
    ParamRange::Any,
    "σ_shear: the relative change of the shear modulus at full saturation",
);
pub const SOFTENING_VOLUME: ParamSpec = ParamSpec::number(
    SECTION,
    "softeningVolume",
    0.0,
    "",
    ParamRange::Any,
    "σ_vol: the relative change of the volume modulus at full saturation",
);

/// `0 ≤ α ≤` [`MAX_HOURGLASS_STIFFNESS`]: the stiffness of the
/// zero-energy-mode control relative to the shear modulus (`hourglass.rs`).
pub const HOURGLASS_STIFFNESS: ParamSpec = ParamSpec::number(
    SECTION,
    "hourglassStiffness",
    0.0,
    "",
    ParamRange::Within {
        min: Bound::Included(0.0),
        max: Bound::Included(MAX_HOURGLASS_STIFFNESS),
        below: "must not be negative",
        above: "must be at most 100",
    },
    "α: the stiffness against the deformations the elasticity cannot see (zero-energy modes), relative to the shear modulus; 0 leaves them free",
);

/// Largest [`HOURGLASS_STIFFNESS`]: beyond it the control outweighs the
/// elasticity it stabilises by orders of magnitude.
pub const MAX_HOURGLASS_STIFFNESS: f64 = 100.0;

/// The material keys of the zero-energy-mode control.
pub const HOURGLASS_MATERIAL_PARAMS: &[ParamSpec] = &[HOURGLASS_STIFFNESS];

/// Every material key of the elasticity, in the order they are read.
pub const ELASTIC_MATERIAL_PARAMS: &[ParamSpec] = &[
    YOUNGS_MODULUS,
    POISSONS_RATIO,
    BLOATING,
    SOFTENING_SHEAR,
    SOFTENING_VOLUME,
];

/// The elastic law of one material: the values of its keys.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElasticParams {
    /// Young's modulus E in Pa.
    pub youngs_modulus: f64,
    /// Poisson's ratio ν in (-1, 0.5).
    pub poissons_ratio: f64,
    /// Stress-free volumetric strain at full saturation β.
    pub bloating: f64,
    /// Relative change of the shear modulus at full saturation.
    pub softening_shear: f64,
    /// Relative change of the volume modulus at full saturation.
    pub softening_volume: f64,
}

impl ElasticParams {
    /// The values of a material's keys (`SolidParams::params`).
    pub fn of(params: &TermParams) -> Self {
        Self {
            youngs_modulus: params.number(&YOUNGS_MODULUS),
            poissons_ratio: params.number(&POISSONS_RATIO),
            bloating: params.number(&BLOATING),
            softening_shear: params.number(&SOFTENING_SHEAR),
            softening_volume: params.number(&SOFTENING_VOLUME),
        }
    }

    /// The material keys with these values, as the scene loader gives them.
    pub fn params(&self) -> TermParams {
        let mut p = TermParams::default();
        p.set_number(&YOUNGS_MODULUS, self.youngs_modulus);
        p.set_number(&POISSONS_RATIO, self.poissons_ratio);
        p.set_number(&BLOATING, self.bloating);
        p.set_number(&SOFTENING_SHEAR, self.softening_shear);
        p.set_number(&SOFTENING_VOLUME, self.softening_volume);
        p
    }
}

impl Default for ElasticParams {
    /// The keys' defaults.
    fn default() -> Self {
        Self::of(&TermParams::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_refuse_what_gives_no_elastic_law() {
        let e = YOUNGS_MODULUS.range;
        assert_eq!(e.problem(0.0), Some("must be positive (Pa)"));
        assert_eq!(e.problem(-1e5), Some("must be positive (Pa)"));
        let too_stiff = format!("must be at most {MAX_YOUNGS_MODULUS} Pa");
        assert_eq!(e.problem(1e20), Some(too_stiff.as_str()));
        assert_eq!(e.problem(MAX_YOUNGS_MODULUS), None);
        let nu = POISSONS_RATIO.range;
        for bad in [-1.0, 0.5, 0.7, -2.5] {
            assert_eq!(nu.problem(bad), Some("must be in (-1, 0.5)"), "{bad}");
        }
        assert_eq!(nu.problem(0.49), None);
    }

    #[test]
    fn values_round_trip_and_default_to_the_specs() {
        let d = ElasticParams::default();
        assert_eq!(
            (d.youngs_modulus, d.poissons_ratio, d.bloating),
            (1e5, 0.3, 0.0)
        );
        assert_eq!((d.softening_shear, d.softening_volume), (0.0, 0.0));
        let e = ElasticParams {
            youngs_modulus: 2e6,
            poissons_ratio: 0.45,
            bloating: 0.1,
            softening_shear: -0.5,
            softening_volume: 0.3,
        };
        assert_eq!(ElasticParams::of(&e.params()), e);
    }
}
