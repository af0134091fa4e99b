//! Reading the keys the physics terms declare ([`TermKeys`]) out of the
//! objects their sections name: below `Configuration` ([`Level::Configuration`])
//! or below a porous solid's or a fluid's material object
//! ([`Level::Material`], [`Level::FluidMaterial`]). Each key is a number
//! in its spec's range, a flag or one of its spec's names, its spec's
//! default where absent; the objects know the declared keys for the
//! unused-key warning.

use super::error::SceneError;
use super::json::{Notes, Obj};
use crate::params::{ParamRange, ParamSpec, ParamValue, TermKeys, TermParams};
use crate::world::SolveMode;

type Result<T> = std::result::Result<T, SceneError>;

/// Paths of the mode-specific keys a scene gives, with the modes that read them.
pub(crate) type ModeKeys = Vec<(String, &'static [SolveMode])>;

/// Which of a term's specs a reader uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Level {
    /// [`TermKeys::params`], sections below `Configuration`.
    Configuration,
    /// [`TermKeys::material_params`], sections below a porous solid
    /// material's object.
    Material,
    /// [`TermKeys::fluid_material_params`], sections below a fluid
    /// material's object.
    FluidMaterial,
}

impl Level {
    fn of(self, term: &TermKeys) -> &'static [ParamSpec] {
        match self {
            Level::Configuration => term.params,
            Level::Material => term.material_params,
            Level::FluidMaterial => term.fluid_material_params,
        }
    }

    /// Every spec of `keys` at this level.
    fn specs(self, keys: &[TermKeys]) -> impl Iterator<Item = &'static ParamSpec> + '_ {
        keys.iter().flat_map(move |t| self.of(t))
    }
}

/// The names of the objects directly inside `section` (a dotted path below
/// the level's root, "" for the root itself) that hold term keys.
pub(crate) fn term_sections_in(
    section: &str,
    level: Level,
    keys: &[TermKeys],
) -> Vec<&'static str> {
    let mut names = Vec::new();
    for spec in level.specs(keys) {
        let rest = if section.is_empty() {
            Some(spec.section)
        } else {
            spec.section
                .strip_prefix(section)
                .and_then(|r| r.strip_prefix('.'))
        };
        if let Some(name) = rest.and_then(|r| r.split('.').next()) {
            if !names.contains(&name) {
                names.push(name);
            }
        }
    }
    names
}

/// The keys the object at `section` may hold: `own`, the term keys of the
/// section and the objects holding term keys further in.
pub(crate) fn known_keys<'k>(
    own: &[&'k str],
    section: &str,
    level: Level,
    keys: &[TermKeys],
) -> Vec<&'k str> {
    let mut known = own.to_vec();
    for spec in level.specs(keys) {
        if spec.section == section && !known.contains(&spec.key) {
            known.push(spec.key);
        }
    }
    for name in term_sections_in(section, level, keys) {
        if !known.contains(&name) {
            known.push(name);
        }
    }
    known
}

/// Read the term keys that sit in `obj` (at `section`): each a number in
/// its spec's range, a flag or one of its spec's names, its spec's default
/// where absent (an optional number stays unset).
pub(crate) fn read_term_keys(
    obj: &Obj,
    section: &str,
    level: Level,
    keys: &[TermKeys],
    params: &mut TermParams,
    mode_keys: &mut ModeKeys,
) -> Result<()> {
    for term in keys {
        for spec in level.of(term).iter().filter(|s| s.section == section) {
            let value = match spec.default {
                ParamValue::Number(default) => {
                    let v = obj.num_or(spec.key, default)?;
                    if let Some(problem) = spec.range.problem(v) {
                        obj.ensure(false, spec.key, v, problem)?;
                    }
                    ParamValue::Number(v)
                }
                ParamValue::OptionalNumber(_) => match obj.num(spec.key)? {
                    Some(v) => {
                        if let Some(problem) = spec.range.problem(v) {
                            obj.ensure(false, spec.key, v, problem)?;
                        }
                        ParamValue::OptionalNumber(Some(v))
                    }
                    None => ParamValue::OptionalNumber(None),
                },
                ParamValue::Flag(default) => ParamValue::Flag(obj.boolean_or(spec.key, default)?),
                ParamValue::Choice(default) => {
                    let names = match spec.range {
                        ParamRange::OneOf(names) => names,
                        _ => &[],
                    };
                    let choices: Vec<(&str, &'static str)> =
                        names.iter().map(|&n| (n, n)).collect();
                    ParamValue::Choice(obj.choice(spec.key, &choices, default)?)
                }
            };
            params.set(spec, value);
            if obj.has(spec.key) {
                mode_keys.push((obj.key_path(spec.key), term.modes));
            }
        }
    }
    Ok(())
}

/// The object at `section` (a dotted path) inside `root`, if the scene gives it.
pub(crate) fn section_obj<'a>(root: &Obj<'a>, section: &str) -> Result<Option<Obj<'a>>> {
    let mut parts = section.split('.');
    let Some(first) = parts.next() else {
        return Ok(None);
    };
    let mut obj = root.object(first)?;
    for part in parts {
        obj = match obj {
            Some(o) => o.object(part)?,
            None => return Ok(None),
        };
    }
    Ok(obj)
}

/// Read the term keys of the objects inside `root` (the level's root
/// object) other than `skip` (which its caller reads), outer objects
/// before inner.
pub(crate) fn read_term_sections(
    root: &Obj,
    skip: &str,
    level: Level,
    keys: &[TermKeys],
    params: &mut TermParams,
    mode_keys: &mut ModeKeys,
    notes: &mut Notes,
) -> Result<()> {
    let mut sections: Vec<String> = Vec::new();
    for spec in level.specs(keys) {
        let mut prefix = String::new();
        for part in spec.section.split('.') {
            if !prefix.is_empty() {
                prefix.push('.');
            }
            prefix.push_str(part);
            if !sections.contains(&prefix) {
                sections.push(prefix.clone());
            }
        }
    }
    for section in sections.iter().filter(|s| *s != skip) {
        if let Some(obj) = section_obj(root, section)? {
            notes
                .unused
                .note(&obj, &known_keys(&[], section, level, keys));
            read_term_keys(&obj, section, level, keys, params, mode_keys)?;
        }
    }
    Ok(())
}

/// One line for each set of modes naming the keys of `mode_keys` that
/// `mode` ignores and those modes read, if any.
pub(crate) fn ignored_by_mode(mode_keys: &ModeKeys, mode: SolveMode) -> Vec<String> {
    let mut groups: Vec<(&[SolveMode], Vec<&str>)> = Vec::new();
    for (path, modes) in mode_keys {
        if modes.contains(&mode) {
            continue;
        }
        match groups.iter_mut().find(|(m, _)| m == modes) {
            Some((_, paths)) => paths.push(path),
            None => groups.push((modes, vec![path])),
        }
    }
    groups
        .into_iter()
        .map(|(modes, paths)| {
            format!(
                "mode {} ignores {} (parameters of {})",
                mode.name(),
                paths.join(", "),
                readers(modes)
            )
        })
        .collect()
}

/// "the coupled and split modes", "the ren2021 mode".
fn readers(modes: &[SolveMode]) -> String {
    let names: Vec<&str> = modes.iter().map(|m| m.name()).collect();
    let list = match names.split_last() {
        Some((last, [])) => last.to_string(),
        Some((last, rest)) => format!("{} and {last}", rest.join(", ")),
        None => String::new(),
    };
    let noun = if names.len() == 1 { "mode" } else { "modes" };
    format!("the {list} {noun}")
}
