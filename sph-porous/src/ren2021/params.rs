//! The scene keys of the porous model of Ren, Xu, Li 2021 (docs/ren2021.md),
//! in SI units (`Configuration.PIISPH.ren2021`), read only in the ren2021
//! mode; [`Ren2021Params`] holds their values, and [`check_moduli`] and
//! [`check_biot_modulus`] refuse values that give no Biot coefficient or
//! modulus (REN2021 step 3).

use sph_core::material::Materials;
use sph_core::params::{ParamError, ParamRange, ParamSpec, ParamValue, TermParams};

const SECTION: &str = "PIISPH.ren2021";

pub const PERMEABILITY: ParamSpec = ParamSpec::number(
    SECTION,
    "permeability",
    1e-10,
    "m²",
    ParamRange::Positive,
    "permeability κ",
);
pub const FLUID_VISCOSITY: ParamSpec = ParamSpec::number(
    SECTION,
    "fluidViscosity",
    1e-3,
    "Pa s",
    ParamRange::Positive,
    "the fluid's dynamic viscosity μ in Darcy's law",
);
pub const ABSORPTION_RATE: ParamSpec = ParamSpec::number(
    SECTION,
    "absorptionRate",
    10.0,
    "",
    ParamRange::NonNegative,
    "absorption rate c_abs (the original's \"capillary\")",
);
pub const PRESSURE_RATIO: ParamSpec = ParamSpec::number(
    SECTION,
    "pressureRatio",
    1.0,
    "",
    ParamRange::NonNegative,
    "π: free fluid is held at π φ⁰ M (caps the fluid content)",
);
pub const POROUS_BULK_MODULUS: ParamSpec = ParamSpec::number(
    SECTION,
    "porousBulkModulus",
    2e5,
    "Pa",
    ParamRange::Positive,
    "drained bulk modulus of the porous skeleton K_porous",
);
pub const GRAIN_BULK_MODULUS: ParamSpec = ParamSpec::number(
    SECTION,
    "grainBulkModulus",
    1e6,
    "Pa",
    ParamRange::Positive,
    "bulk modulus of the grains K_grain",
);
pub const SOLID_BULK_MODULUS: ParamSpec = ParamSpec::number(
    SECTION,
    "solidBulkModulus",
    1e6,
    "Pa",
    ParamRange::Positive,
    "bulk modulus of the solid K_s in Biot's modulus",
);
pub const FLUID_BULK_MODULUS: ParamSpec = ParamSpec::number(
    SECTION,
    "fluidBulkModulus",
    1e6,
    "Pa",
    ParamRange::Positive,
    "bulk modulus of the pore fluid K_f",
);
pub const CAPILLARY_FORCE: ParamSpec = ParamSpec::number(
    SECTION,
    "capillaryForce",
    0.0,
    "m²/s²",
    ParamRange::NonNegative,
    "capillary attraction c_cap of absorbed fluid toward the solid",
);
pub const DEFORMATION_COUPLING: ParamSpec = ParamSpec::number(
    SECTION,
    "deformationCoupling",
    0.0,
    "",
    ParamRange::NonNegative,
    "b: the solid's stress gets - b α_B p I",
);
pub const DARCY_GRAVITY: ParamSpec = ParamSpec {
    section: SECTION,
    key: "darcyGravity",
    default: ParamValue::Flag(false),
    unit: "",
    range: ParamRange::Any,
    doc: "gravity drives the Darcy flow inside the solid (ρ_f g beside ∇p)",
};

/// Every key of `Configuration.PIISPH.ren2021`, in the order they are read.
pub const REN2021_PARAMS: &[ParamSpec] = &[
    PERMEABILITY,
    FLUID_VISCOSITY,
    ABSORPTION_RATE,
    PRESSURE_RATIO,
    POROUS_BULK_MODULUS,
    GRAIN_BULK_MODULUS,
    SOLID_BULK_MODULUS,
    FLUID_BULK_MODULUS,
    CAPILLARY_FORCE,
    DEFORMATION_COUPLING,
    DARCY_GRAVITY,
];

/// The parameters of the ren2021 mode in SI units, as the steps read them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ren2021Params {
    /// Permeability κ in m².
    pub permeability: f64,
    /// Dynamic viscosity μ in Pa s of the fluid in Darcy's law.
    pub fluid_viscosity: f64,
    /// Absorption rate `c_abs` (dimensionless; the original's "capillary").
    pub absorption_rate: f64,
    /// Pressure ratio π: free fluid is held at `π φ⁰ M` (caps the fluid content).
    pub pressure_ratio: f64,
    /// Drained bulk modulus of the porous skeleton `K_porous` in Pa.
    pub porous_bulk_modulus: f64,
    /// Bulk modulus of the grains `K_grain` in Pa.
    pub grain_bulk_modulus: f64,
    /// Bulk modulus of the solid `K_s` in Biot's modulus, Pa.
    pub solid_bulk_modulus: f64,
    /// Bulk modulus of the pore fluid `K_f` in Pa.
    pub fluid_bulk_modulus: f64,
    /// Capillary attraction `c_cap` in m²/s².
    pub capillary_force: f64,
    /// Deformation coupling `b`: the solid's stress gets `- b α_B p I`.
    pub deformation_coupling: f64,
    /// Gravity drives the Darcy flow inside the solid (`ρ_f g` beside `∇p`).
    pub darcy_gravity: bool,
}

impl Default for Ren2021Params {
    /// The specs' defaults.
    fn default() -> Self {
        Self::from_params(&TermParams::default())
    }
}

impl Ren2021Params {
    /// The values of a scene's [`REN2021_PARAMS`].
    pub fn from_params(p: &TermParams) -> Self {
        Self {
            permeability: p.number(&PERMEABILITY),
            fluid_viscosity: p.number(&FLUID_VISCOSITY),
            absorption_rate: p.number(&ABSORPTION_RATE),
            pressure_ratio: p.number(&PRESSURE_RATIO),
            porous_bulk_modulus: p.number(&POROUS_BULK_MODULUS),
            grain_bulk_modulus: p.number(&GRAIN_BULK_MODULUS),
            solid_bulk_modulus: p.number(&SOLID_BULK_MODULUS),
            fluid_bulk_modulus: p.number(&FLUID_BULK_MODULUS),
            capillary_force: p.number(&CAPILLARY_FORCE),
            deformation_coupling: p.number(&DEFORMATION_COUPLING),
            darcy_gravity: p.flag(&DARCY_GRAVITY),
        }
    }

    /// Biot's coefficient `α_B = 1 - K_porous/K_grain` (REN2021 step 3).
    pub fn biot_coefficient(&self) -> f64 {
        1.0 - self.porous_bulk_modulus / self.grain_bulk_modulus
    }

    /// Biot's modulus `M = K_s K_f / ((α_B - φ⁰) K_f + φ⁰ K_s)` in Pa for
    /// rest porosity `phi0` (REN2021 step 3).
    pub fn biot_modulus(&self, phi0: f64) -> f64 {
        let (ks, kf) = (self.solid_bulk_modulus, self.fluid_bulk_modulus);
        ks * kf / ((self.biot_coefficient() - phi0) * kf + phi0 * ks)
    }
}

/// Biot's coefficient `1 - K_porous/K_grain` must be positive:
/// `porousBulkModulus < grainBulkModulus` (checked in every mode).
pub fn check_moduli(p: &TermParams) -> Result<(), ParamError> {
    let (porous, grain) = (
        p.number(&POROUS_BULK_MODULUS),
        p.number(&GRAIN_BULK_MODULUS),
    );
    if porous < grain {
        return Ok(());
    }
    Err(ParamError::key(
        &POROUS_BULK_MODULUS,
        porous,
        "must be below grainBulkModulus (Biot's coefficient 1 - K_porous/K_grain must be positive)",
    ))
}

/// Biot's modulus `M` (REN2021 step 3) must be positive and finite for
/// every porous material: `(α_B - φ⁰) K_f + φ⁰ K_s > 0`.
pub fn check_biot_modulus(p: &TermParams, materials: &Materials) -> Result<(), ParamError> {
    let params = Ren2021Params::from_params(p);
    for (k, m) in materials.iter().enumerate() {
        if m.solid_params().is_none() {
            continue;
        }
        let modulus = params.biot_modulus(m.porosity0());
        if !(modulus.is_finite() && modulus > 0.0) {
            return Err(ParamError::path(
                format!("Materials[{k}].PIISPH.porosity"),
                m.porosity0(),
                format!(
                    "gives Biot modulus M = {modulus} Pa with Configuration.PIISPH.ren2021's \
                     bulk moduli; M = K_s K_f / ((α_B - φ⁰) K_f + φ⁰ K_s) must be positive"
                ),
            ));
        }
    }
    Ok(())
}
