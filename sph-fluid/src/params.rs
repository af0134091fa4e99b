//! The fluid material keys of the viscosity (docs/model.md §3, §6): in
//! each fluid material's `PIISPH` object, the kinematic `viscosity` or the
//! dynamic `dynamicViscosity` (`ν = μ/ρ⁰`), the `boundaryViscosity`
//! against boundaries and the `viscosityOperator` both are applied with.
//! [`FluidViscosity`] holds a material's values.

use sph_core::material::Material;
use sph_core::params::{ParamError, ParamRange, ParamSpec, ParamValue, TermParams};
use std::ops::Bound;

/// The object of a material the keys sit in.
const SECTION: &str = "PIISPH";

/// Largest kinematic viscosity in m²/s (a dynamic one is divided by ρ⁰).
pub const MAX_VISCOSITY: f64 = 1e6;

/// The message for a kinematic viscosity above [`MAX_VISCOSITY`].
const TOO_VISCOUS: &str = "must be at most 1000000 m²/s as kinematic viscosity (ν = μ/ρ⁰)";

/// `0 ≤ ν ≤` [`MAX_VISCOSITY`].
const KINEMATIC_RANGE: ParamRange = ParamRange::Within {
    min: Bound::Included(0.0),
    max: Bound::Included(MAX_VISCOSITY),
    below: "must not be negative",
    above: TOO_VISCOUS,
};

/// Kinematic viscosity ν; the scene gives it or [`DYNAMIC_VISCOSITY`]
/// (neither: 0).
pub const VISCOSITY: ParamSpec = ParamSpec::optional_number(
    SECTION,
    "viscosity",
    "m²/s",
    KINEMATIC_RANGE,
    "kinematic viscosity ν",
);
/// Dynamic viscosity μ, `ν = μ/ρ⁰` at most [`MAX_VISCOSITY`]
/// ([`check_fluid_viscosity`]).
pub const DYNAMIC_VISCOSITY: ParamSpec = ParamSpec::optional_number(
    SECTION,
    "dynamicViscosity",
    "Pa s",
    ParamRange::NonNegative,
    "dynamic viscosity μ (ν = μ/ρ⁰)",
);
pub const BOUNDARY_VISCOSITY: ParamSpec = ParamSpec::number(
    SECTION,
    "boundaryViscosity",
    0.0,
    "m²/s",
    KINEMATIC_RANGE,
    "kinematic viscosity against boundaries (0: free slip)",
);
/// The names of [`ViscosityOperator`], in the order a bad name is told them.
const OPERATOR_NAMES: &[&str] = &["weiler2018", "morris1997"];
pub const VISCOSITY_OPERATOR: ParamSpec = ParamSpec::choice(
    SECTION,
    "viscosityOperator",
    "weiler2018",
    OPERATOR_NAMES,
    "the discrete operator both viscosities are applied with",
);

/// Every fluid material key of the viscosity, in the order they are read.
pub const FLUID_MATERIAL_PARAMS: &[ParamSpec] = &[
    VISCOSITY,
    DYNAMIC_VISCOSITY,
    BOUNDARY_VISCOSITY,
    VISCOSITY_OPERATOR,
];

/// A fluid material's keys against each other and its rest density
/// `density0` (kg/m³): one of the two viscosities, a dynamic one at most
/// [`MAX_VISCOSITY`] as kinematic.
pub fn check_fluid_viscosity(p: &TermParams, density0: f64) -> Result<(), ParamError> {
    match (
        p.optional_number(&VISCOSITY),
        p.optional_number(&DYNAMIC_VISCOSITY),
    ) {
        (Some(_), Some(mu)) => Err(ParamError::key(
            &DYNAMIC_VISCOSITY,
            mu,
            "give either viscosity (kinematic) or dynamicViscosity, not both",
        )),
        (None, Some(mu)) if !(mu / density0 <= MAX_VISCOSITY) => {
            Err(ParamError::key(&DYNAMIC_VISCOSITY, mu, TOO_VISCOUS))
        }
        _ => Ok(()),
    }
}

/// The discrete viscosity operator of a fluid (docs/model.md §3). Both are
/// exact for the continuum; on particles they differ in what they conserve
/// and in how sharply they see a shear between lattice planes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ViscosityOperator {
    /// Weiler et al. 2018: pair forces along `x_ij`, so angular momentum
    /// is conserved; a shear between the planes of the sampling lattice
    /// sees only 0.69 of `ν`, because the operator weighs each pair by the
    /// fourth moment of the neighbour set, which a cubic lattice within
    /// two spacings holds unevenly.
    #[default]
    Weiler2018,
    /// Morris et al. 1997: the SPH Laplacian of each velocity component,
    /// which weighs a pair by the second moment of the neighbour set alone
    /// and so sees 0.98 of `ν` on the lattice in every direction; its pair
    /// forces lie along `v_ij`, so angular momentum is not conserved.
    Morris1997,
}

impl ViscosityOperator {
    /// The scene key's value.
    pub fn name(self) -> &'static str {
        match self {
            ViscosityOperator::Weiler2018 => "weiler2018",
            ViscosityOperator::Morris1997 => "morris1997",
        }
    }

    /// The operator of the scene key's value `name`.
    ///
    /// # Panics
    /// If `name` is none of the operators' names.
    fn of_name(name: &str) -> Self {
        [ViscosityOperator::Weiler2018, ViscosityOperator::Morris1997]
            .into_iter()
            .find(|o| o.name() == name)
            .unwrap_or_else(|| panic!("no viscosity operator {name}"))
    }
}

/// The viscosity of one fluid material: the values of its keys.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct FluidViscosity {
    /// Kinematic viscosity ν in m²/s (`μ = ν ρ⁰`, docs/model.md §3).
    pub viscosity: f64,
    /// Kinematic viscosity against boundaries in m²/s (0: free slip).
    pub boundary_viscosity: f64,
    /// The discrete operator both viscosities are applied with.
    pub operator: ViscosityOperator,
}

impl FluidViscosity {
    /// The values of a fluid material's keys (`FluidParams::params`) for
    /// its rest density `density0`.
    pub fn from_params(params: &TermParams, density0: f64) -> Self {
        let viscosity = match (
            params.optional_number(&VISCOSITY),
            params.optional_number(&DYNAMIC_VISCOSITY),
        ) {
            (Some(nu), _) => nu,
            (None, Some(mu)) => mu / density0,
            (None, None) => 0.0,
        };
        Self {
            viscosity,
            boundary_viscosity: params.number(&BOUNDARY_VISCOSITY),
            operator: ViscosityOperator::of_name(params.choice(&VISCOSITY_OPERATOR)),
        }
    }

    /// The viscosity of `m`, if it is a fluid.
    pub fn of(m: &Material) -> Option<Self> {
        m.fluid_params()
            .map(|f| Self::from_params(&f.params, m.density0))
    }

    /// The fluid material keys with these values (the viscosity as
    /// kinematic), as the scene loader gives them.
    pub fn params(&self) -> TermParams {
        let mut p = TermParams::default();
        p.set(&VISCOSITY, ParamValue::OptionalNumber(Some(self.viscosity)));
        p.set_number(&BOUNDARY_VISCOSITY, self.boundary_viscosity);
        p.set(
            &VISCOSITY_OPERATOR,
            ParamValue::Choice(self.operator.name()),
        );
        p
    }

    /// A fluid material of these values.
    pub fn material(&self, name: &str, density0: f64) -> Material {
        Material::fluid(name, density0, self.params())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_and_check_refuse_what_the_loader_refused() {
        let too_viscous =
            format!("must be at most {MAX_VISCOSITY} m²/s as kinematic viscosity (ν = μ/ρ⁰)");
        for spec in [VISCOSITY, BOUNDARY_VISCOSITY] {
            assert_eq!(spec.range.problem(-0.01), Some("must not be negative"));
            assert_eq!(spec.range.problem(1e100), Some(too_viscous.as_str()));
            assert_eq!(spec.range.problem(MAX_VISCOSITY), None);
            assert_eq!(spec.range.problem(0.0), None);
        }
        let mut p = TermParams::default();
        assert_eq!(check_fluid_viscosity(&p, 1000.0), Ok(()));
        p.set(&DYNAMIC_VISCOSITY, ParamValue::OptionalNumber(Some(2e9)));
        let e = check_fluid_viscosity(&p, 1000.0).expect_err("too viscous");
        assert_eq!((e.value, e.message), (2e9, too_viscous));
        assert_eq!(check_fluid_viscosity(&p, 1e4), Ok(()));
        p.set(&VISCOSITY, ParamValue::OptionalNumber(Some(0.0)));
        let e = check_fluid_viscosity(&p, 1e4).expect_err("both");
        assert!(e.message.contains("not both"), "{}", e.message);
    }

    #[test]
    fn values_round_trip_and_default_to_the_specs() {
        let d = FluidViscosity::from_params(&TermParams::default(), 1000.0);
        assert_eq!(d, FluidViscosity::default());
        let mut p = TermParams::default();
        p.set(&DYNAMIC_VISCOSITY, ParamValue::OptionalNumber(Some(20.0)));
        assert_eq!(
            FluidViscosity::from_params(&p, 1000.0).viscosity,
            20.0 / 1000.0
        );
        let v = FluidViscosity {
            viscosity: 0.05,
            boundary_viscosity: 0.1,
            operator: ViscosityOperator::Morris1997,
        };
        assert_eq!(FluidViscosity::from_params(&v.params(), 1000.0), v);
        assert_eq!(FluidViscosity::of(&v.material("water", 1000.0)), Some(v));
        for o in [ViscosityOperator::Weiler2018, ViscosityOperator::Morris1997] {
            assert_eq!(ViscosityOperator::of_name(o.name()), o);
            assert!(OPERATOR_NAMES.contains(&o.name()));
        }
    }
}
