//! The `Materials` array: fluids (kinematic or dynamic viscosity, docs/model.md
//! §3) and porous elastic solids (porosity, Young's modulus, Poisson's ratio,
//! saturation effects, fixed boxes, explicit `Standard viscosity`; §3, §6).

use super::config::limits;
use super::error::{quoted, SceneError, SceneErrorKind};
use super::json::{Notes, Obj};
use crate::material::{
    Aabb, ExplicitViscosity, FluidParams, Material, MaterialKind, Materials, SolidParams,
    ViscosityOperator,
};

type Result<T> = std::result::Result<T, SceneError>;

const MATERIAL_KEYS: &[&str] = &[
    "id",
    "density0",
    "viscosityMethod",
    "Standard viscosity",
    "PIISPH",
];
const FLUID_KEYS: &[&str] = &[
    "isFluid",
    "viscosity",
    "dynamicViscosity",
    "boundaryViscosity",
    "viscosityOperator",
];
const SOLID_KEYS: &[&str] = &[
    "isFluid",
    "porosity",
    "youngsModulus",
    "poissonsRatio",
    "isCompressible",
    "bloating",
    "softeningVolume",
    "softeningShear",
    "fixedBoxMin",
    "fixedBoxMax",
];
const STANDARD_VISCOSITY_KEYS: &[&str] = &["viscosity", "viscosityBoundary"];

/// SPlisHSPlasH's default rest density.
const DEFAULT_DENSITY: f64 = 1000.0;

/// Parse every material of `root` (none if `Materials` is absent).
pub(crate) fn parse_materials(root: &Obj, notes: &mut Notes) -> Result<Materials> {
    let items = root.array("Materials")?;
    if items.len() >= u16::MAX as usize {
        return Err(SceneError::unsupported(
            "Materials",
            items.len(),
            "too many materials",
        ));
    }
    let mut list: Vec<Material> = Vec::with_capacity(items.len());
    for item in items {
        let m = item.obj()?;
        let material = parse_material(&m, notes)?;
        if list.iter().any(|o| o.name == material.name) {
            return Err(SceneError::new(
                SceneErrorKind::Invalid,
                &m.key_path("id"),
                "a material of this id is already defined",
            )
            .with_value(quoted(&material.name)));
        }
        list.push(material);
    }
    Ok(Materials::new(list))
}

fn parse_material(m: &Obj, notes: &mut Notes) -> Result<Material> {
    notes.unused.note(m, MATERIAL_KEYS);
    let name = m.req_string("id")?.to_string();
    if name.trim().is_empty() {
        return Err(SceneError::invalid(
            &m.key_path("id"),
            quoted(&name),
            "must not be empty",
        ));
    }
    let density0 = m.num_or("density0", DEFAULT_DENSITY)?;
    m.ensure(density0 > 0.0, "density0", density0, "must be positive")?;
    m.ensure(
        (limits::MIN_DENSITY..=limits::MAX_DENSITY).contains(&density0),
        "density0",
        density0,
        &format!(
            "must be in [{}, {}] kg/m³",
            limits::MIN_DENSITY,
            limits::MAX_DENSITY
        ),
    )?;
    let viscosity_method = m.int_or("viscosityMethod", 0)?;
    if !(0..=1).contains(&viscosity_method) {
        return Err(SceneError::unsupported(
            &m.key_path("viscosityMethod"),
            viscosity_method,
            "only 0 (none) and 1 (Standard, solids only) are supported",
        ));
    }
    let piisph = m.object("PIISPH")?;
    let is_fluid = match &piisph {
        Some(p) => p.boolean_or("isFluid", true)?,
        None => true,
    };
    let kind = if is_fluid {
        if viscosity_method == 1 || m.has("Standard viscosity") {
            notes.warnings.push(format!(
                "{}: viscosityMethod / Standard viscosity apply to solids only; \
                 the fluid uses PIISPH.viscosity",
                m.path()
            ));
        }
        MaterialKind::Fluid(match &piisph {
            Some(p) => fluid_params(p, density0, notes)?,
            None => FluidParams::default(),
        })
    } else {
        let mut solid = match &piisph {
            Some(p) => solid_params(p, notes)?,
            None => SolidParams::default(),
        };
        solid.explicit_viscosity = explicit_viscosity(m, viscosity_method, notes)?;
        MaterialKind::PorousSolid(solid)
    };
    Ok(Material {
        name,
        density0,
        kind,
    })
}

/// Keys of `p` known only for the other kind of material: warn that they are ignored.
fn note_other_kind(p: &Obj, own: &[&str], other: &[&str], what: &str, notes: &mut Notes) {
    let misplaced: Vec<&str> = p
        .unknown_keys(own)
        .into_iter()
        .filter(|k| other.contains(k))
        .collect();
    if !misplaced.is_empty() {
        notes.warnings.push(format!(
            "{}: {} apply to {what} only and are ignored",
            p.path(),
            misplaced.join(", ")
        ));
    }
    let all: Vec<&str> = own.iter().chain(other).copied().collect();
    notes.unused.note(p, &all);
}

/// Fluid: kinematic `viscosity` or dynamic `dynamicViscosity` (ν = μ/ρ⁰,
/// docs/model.md §3, §6), optional `boundaryViscosity` (kinematic) and the
/// `viscosityOperator` both are applied with.
fn fluid_params(p: &Obj, density0: f64, notes: &mut Notes) -> Result<FluidParams> {
    note_other_kind(p, FLUID_KEYS, SOLID_KEYS, "solid materials", notes);
    let kinematic = p.num("viscosity")?;
    let dynamic = p.num("dynamicViscosity")?;
    let viscosity = match (kinematic, dynamic) {
        (Some(_), Some(mu)) => {
            return Err(SceneError::invalid(
                &p.key_path("dynamicViscosity"),
                mu,
                "give either viscosity (kinematic) or dynamicViscosity, not both",
            ))
        }
        (Some(nu), None) => {
            p.ensure(nu >= 0.0, "viscosity", nu, "must not be negative")?;
            nu
        }
        (None, Some(mu)) => {
            p.ensure(mu >= 0.0, "dynamicViscosity", mu, "must not be negative")?;
            mu / density0
        }
        (None, None) => 0.0,
    };
    let key = if dynamic.is_some() {
        "dynamicViscosity"
    } else {
        "viscosity"
    };
    let too_viscous = format!(
        "must be at most {} m²/s as kinematic viscosity (ν = μ/ρ⁰)",
        limits::MAX_VISCOSITY
    );
    let raw = dynamic.or(kinematic).unwrap_or(0.0);
    p.ensure(viscosity <= limits::MAX_VISCOSITY, key, raw, &too_viscous)?;
    let boundary_viscosity = p.num_or("boundaryViscosity", 0.0)?;
    p.ensure(
        boundary_viscosity <= limits::MAX_VISCOSITY,
        "boundaryViscosity",
        boundary_viscosity,
        &too_viscous,
    )?;
    p.ensure(
        boundary_viscosity >= 0.0,
        "boundaryViscosity",
        boundary_viscosity,
        "must not be negative",
    )?;
    let viscosity_operator = p.choice(
        "viscosityOperator",
        &[
            ("weiler2018", ViscosityOperator::Weiler2018),
            ("morris1997", ViscosityOperator::Morris1997),
        ],
        ViscosityOperator::default(),
    )?;
    Ok(FluidParams {
        viscosity,
        boundary_viscosity,
        viscosity_operator,
    })
}

/// Porous elastic solid (docs/model.md §3, §6).
fn solid_params(p: &Obj, notes: &mut Notes) -> Result<SolidParams> {
    note_other_kind(p, SOLID_KEYS, FLUID_KEYS, "fluid materials", notes);
    let d = SolidParams::default();
    let porosity = p.num_or("porosity", d.porosity)?;
    p.ensure(
        (0.0..1.0).contains(&porosity),
        "porosity",
        porosity,
        "must be in [0, 1)",
    )?;
    let youngs_modulus = p.num_or("youngsModulus", d.youngs_modulus)?;
    p.ensure(
        youngs_modulus > 0.0,
        "youngsModulus",
        youngs_modulus,
        "must be positive (Pa)",
    )?;
    p.ensure(
        youngs_modulus <= limits::MAX_YOUNGS_MODULUS,
        "youngsModulus",
        youngs_modulus,
        &format!("must be at most {} Pa", limits::MAX_YOUNGS_MODULUS),
    )?;
    let poissons_ratio = p.num_or("poissonsRatio", d.poissons_ratio)?;
    p.ensure(
        poissons_ratio > -1.0 && poissons_ratio < 0.5,
        "poissonsRatio",
        poissons_ratio,
        "must be in (-1, 0.5)",
    )?;
    let fixed_boxes = match (p.vec3("fixedBoxMin")?, p.vec3("fixedBoxMax")?) {
        (None, None) => Vec::new(),
        (Some(min), Some(max)) => {
            if (0..3).any(|a| max[a] < min[a]) {
                return Err(SceneError::invalid(
                    &p.key_path("fixedBoxMax"),
                    format!("[{}, {}, {}]", max.x, max.y, max.z),
                    "must not be below fixedBoxMin on any axis",
                ));
            }
            vec![Aabb::new(min, max)]
        }
        (Some(_), None) => return Err(SceneError::missing(&p.key_path("fixedBoxMax"))),
        (None, Some(_)) => return Err(SceneError::missing(&p.key_path("fixedBoxMin"))),
    };
    Ok(SolidParams {
        porosity,
        youngs_modulus,
        poissons_ratio,
        compressible: p.boolean_or("isCompressible", d.compressible)?,
        bloating: p.num_or("bloating", d.bloating)?,
        softening_shear: p.num_or("softeningShear", d.softening_shear)?,
        softening_volume: p.num_or("softeningVolume", d.softening_volume)?,
        fixed_boxes,
        explicit_viscosity: None,
    })
}

/// `viscosityMethod` 1 with its `Standard viscosity` block (SPlisHSPlasH
/// defaults 0.01 and 0): the explicit solid viscosity of docs/model.md §3.
fn explicit_viscosity(
    m: &Obj,
    method: i64,
    notes: &mut Notes,
) -> Result<Option<ExplicitViscosity>> {
    let block = m.object("Standard viscosity")?;
    if method != 1 {
        if block.is_some() {
            notes.warnings.push(format!(
                "{}.Standard viscosity is ignored: viscosityMethod is not 1",
                m.path()
            ));
        }
        return Ok(None);
    }
    let Some(b) = block else {
        return Ok(Some(ExplicitViscosity {
            viscosity: 0.01,
            boundary_viscosity: 0.0,
        }));
    };
    notes.unused.note(&b, STANDARD_VISCOSITY_KEYS);
    let viscosity = b.num_or("viscosity", 0.01)?;
    b.ensure(
        viscosity >= 0.0,
        "viscosity",
        viscosity,
        "must not be negative",
    )?;
    let boundary_viscosity = b.num_or("viscosityBoundary", 0.0)?;
    b.ensure(
        boundary_viscosity >= 0.0,
        "viscosityBoundary",
        boundary_viscosity,
        "must not be negative",
    )?;
    Ok(Some(ExplicitViscosity {
        viscosity,
        boundary_viscosity,
    }))
}
