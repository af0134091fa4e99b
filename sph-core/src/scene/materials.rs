//! The `Materials` array: fluids and porous elastic solids (porosity,
//! compressible pores, fixed boxes, explicit `Standard viscosity`;
//! docs/model.md §2, §3, §6), each with the material keys the physics
//! terms declare for its kind (e.g. a fluid's viscosity, a solid's elastic
//! moduli: [`TermKeys`]).

use super::config::limits;
use super::error::{quoted, SceneError, SceneErrorKind};
use super::json::{Notes, Obj};
use super::term_keys::{
    known_keys, read_term_keys, read_term_sections, section_obj, Level, ModeKeys,
};
use crate::material::{
    Aabb, ExplicitViscosity, FluidParams, Material, MaterialKind, Materials, SolidParams,
};
use crate::params::{ParamAt, ParamError, TermKeys};

type Result<T> = std::result::Result<T, SceneError>;

const MATERIAL_KEYS: &[&str] = &[
    "id",
    "density0",
    "viscosityMethod",
    "Standard viscosity",
    "PIISPH",
];
/// A fluid's own keys in `PIISPH`; the terms' fluid material keys add to them.
const FLUID_KEYS: &[&str] = &["isFluid"];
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

/// Parse every material of `root` (none if `Materials` is absent), each
/// with the material keys of `keys` for its kind; also the paths of the material keys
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
    let mut material_keys = known_keys(MATERIAL_KEYS, "", Level::Material, keys);
    for key in known_keys(&[], "", Level::FluidMaterial, keys) {
        if !material_keys.contains(&key) {
            material_keys.push(key);
        }
    }
    notes.unused.note(m, &material_keys);
    let solid_keys = known_keys(SOLID_KEYS, "PIISPH", Level::Material, keys);
    let fluid_keys = known_keys(FLUID_KEYS, "PIISPH", Level::FluidMaterial, keys);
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
        let mut fluid = FluidParams::default();
        if let Some(p) = &piisph {
            note_other_kind(p, &fluid_keys, &solid_keys, "solid materials", notes);
            read_term_keys(
                p,
                "PIISPH",
                Level::FluidMaterial,
                keys,
                &mut fluid.params,
                mode_keys,
            )?;
        }
        read_term_sections(
            m,
            "PIISPH",
            Level::FluidMaterial,
            keys,
            &mut fluid.params,
            mode_keys,
            notes,
        )?;
        for check in keys.iter().filter_map(|t| t.check_fluid_material) {
            check(&fluid.params, density0).map_err(|e| material_param_error(m, e))?;
        }
        MaterialKind::Fluid(fluid)
    } else {
        let mut solid = match &piisph {
            Some(p) => solid_params(p, &solid_keys, &fluid_keys, keys, mode_keys, notes)?,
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

/// The scene error for a fluid material check's error `e`; `m` is the
/// material's object.
fn material_param_error(m: &Obj, e: ParamError) -> SceneError {
    match e.at {
        ParamAt::Path(path) => SceneError::invalid(&path, e.value, &e.message),
        ParamAt::Key(section, key) => match section_obj(m, section) {
            Ok(Some(o)) => o
                .ensure(false, key, e.value, &e.message)
                .expect_err("ensure(false) is an error"),
            _ => SceneError::invalid(
                &format!("{}.{section}.{key}", m.path()),
                e.value,
                &e.message,
            ),
        },
    }
}

/// Porous elastic solid (docs/model.md §2, §6): porosity, compressible
/// pores, fixed boxes and the material keys of `keys` that sit in `PIISPH`
/// (`solid_keys` are all the keys it may hold, `fluid_keys` those of a
/// fluid's `PIISPH`).
fn solid_params(
    p: &Obj,
    solid_keys: &[&str],
    fluid_keys: &[&str],
    keys: &[TermKeys],
    mode_keys: &mut ModeKeys,
    notes: &mut Notes,
) -> Result<SolidParams> {
    note_other_kind(p, solid_keys, fluid_keys, "fluid materials", notes);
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
