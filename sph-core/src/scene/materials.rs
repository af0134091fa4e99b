//! The `Materials` array: fluids (kinematic or dynamic viscosity, docs/model.md
//! §3) and porous elastic solids (porosity, compressible pores, fixed boxes,
//! explicit `Standard viscosity`; §2, §3, §6, and the material keys the
//! physics terms declare, e.g. the elasticity's moduli: [`TermKeys`]).

use super::config::limits;
use super::error::{quoted, SceneError, SceneErrorKind};
use super::json::{Notes, Obj};
use super::term_keys::{known_keys, read_term_keys, read_term_sections, Level, ModeKeys};
use crate::material::{
    Aabb, ExplicitViscosity, FluidParams, Material, MaterialKind, Materials, SolidParams,
    ViscosityOperator,
};
use crate::params::TermKeys;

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
/// A solid's own keys in `PIISPH`; the terms' material keys add to them.
const SOLID_KEYS: &[&str] = &[
    "isFluid",
    "porosity",
    "isCompressible",
    "fixedBoxMin",
    "fixedBoxMax",
];
const STANDARD_VISCOSITY_KEYS: &[&str] = &["viscosity", "viscosityBoundary"];

/// SPlisHSPlasH's default rest density.
const DEFAULT_DENSITY: f64 = 1000.0;

/// Parse every material of `root` (none if `Materials` is absent), a solid
/// with the material keys of `keys`; also the paths of the material keys
/// the scene gives, with the modes that read them.
pub(crate) fn parse_materials(
    root: &Obj,
    keys: &[TermKeys],
    notes: &mut Notes,
) -> Result<(Materials, ModeKeys)> {
    let items = root.array("Materials")?;
    if items.len() >= u16::MAX as usize {
        return Err(SceneError::unsupported(
            "Materials",
            items.len(),
            "too many materials",
        ));
    }
    let mut list: Vec<Material> = Vec::with_capacity(items.len());
    let mut mode_keys = ModeKeys::new();
    for item in items {
        let m = item.obj()?;
        let material = parse_material(&m, keys, &mut mode_keys, notes)?;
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
    Ok((Materials::new(list), mode_keys))
}

fn parse_material(
    m: &Obj,
    keys: &[TermKeys],
    mode_keys: &mut ModeKeys,
    notes: &mut Notes,
) -> Result<Material> {
    notes
        .unused
        .note(m, &known_keys(MATERIAL_KEYS, "", Level::Material, keys));
    let solid_keys = known_keys(SOLID_KEYS, "PIISPH", Level::Material, keys);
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
            Some(p) => fluid_params(p, density0, &solid_keys, notes)?,
            None => FluidParams::default(),
        })
    } else {
        let mut solid = match &piisph {
            Some(p) => solid_params(p, &solid_keys, keys, mode_keys, notes)?,
            None => SolidParams::default(),
        };
        read_term_sections(
            m,
            "PIISPH",
            Level::Material,
            keys,
            &mut solid.params,
            mode_keys,
            notes,
        )?;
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
/// `viscosityOperator` both are applied with; `solid_keys` are those a
/// solid's `PIISPH` may hold.
fn fluid_params(
    p: &Obj,
    density0: f64,
    solid_keys: &[&str],
    notes: &mut Notes,
) -> Result<FluidParams> {
    note_other_kind(p, FLUID_KEYS, solid_keys, "solid materials", notes);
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

/// Porous elastic solid (docs/model.md §2, §6): porosity, compressible
/// pores, fixed boxes and the material keys of `keys` that sit in `PIISPH`
/// (`solid_keys` are all the keys it may hold).
fn solid_params(
    p: &Obj,
    solid_keys: &[&str],
    keys: &[TermKeys],
    mode_keys: &mut ModeKeys,
    notes: &mut Notes,
) -> Result<SolidParams> {
    note_other_kind(p, solid_keys, FLUID_KEYS, "fluid materials", notes);
    let d = SolidParams::default();
    let porosity = p.num_or("porosity", d.porosity)?;
    p.ensure(
        (0.0..1.0).contains(&porosity),
        "porosity",
        porosity,
        "must be in [0, 1)",
    )?;
    let mut params = d.params;
    read_term_keys(p, "PIISPH", Level::Material, keys, &mut params, mode_keys)?;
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
        compressible: p.boolean_or("isCompressible", d.compressible)?,
        fixed_boxes,
        explicit_viscosity: None,
        params,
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
