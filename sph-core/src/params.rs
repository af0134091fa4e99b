//! Scene keys that a physics term declares for itself: [`ParamSpec`] (where
//! the key sits under `Configuration` or in a material, its default, unit,
//! allowed range and a one-line description), [`TermKeys`] (the keys of one
//! term, the modes that read them and the term's cross-key checks) and
//! [`TermParams`] (the values a scene gives, read back through the specs).
//! The scene loader reads whatever keys it is handed; this crate names no
//! term's keys.

use crate::material::Materials;
use crate::world::SolveMode;
use std::ops::Bound;

/// A key's value: a number (in the spec's unit), a number the scene may
/// leave out (no default), a flag, or one of the names its spec's
/// [`ParamRange::OneOf`] allows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParamValue {
    Number(f64),
    OptionalNumber(Option<f64>),
    Flag(bool),
    Choice(&'static str),
}

/// The values a number key may take; outside them a scene is refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParamRange {
    Any,
    /// `v ≥ 0`.
    NonNegative,
    /// `v > 0`.
    Positive,
    /// `0 ≤ v ≤ 1`.
    UnitInterval,
    /// Between `min` and `max` (each open, closed or absent), with the
    /// message for a value below `min` and the one for a value above `max`.
    Within {
        min: Bound<f64>,
        max: Bound<f64>,
        below: &'static str,
        above: &'static str,
    },
    /// The names a choice key may take (numbers: any).
    OneOf(&'static [&'static str]),
}

impl ParamRange {
    /// The error message for `v` outside the range, or None.
    pub fn problem(self, v: f64) -> Option<&'static str> {
        let (ok, message) = match self {
            ParamRange::Any | ParamRange::OneOf(_) => (true, ""),
            ParamRange::NonNegative => (v >= 0.0, "must not be negative"),
            ParamRange::Positive => (v > 0.0, "must be positive"),
            ParamRange::UnitInterval => ((0.0..=1.0).contains(&v), "must be in [0, 1]"),
            ParamRange::Within {
                min,
                max,
                below,
                above,
            } => {
                let above_min = match min {
                    Bound::Included(m) => v >= m,
                    Bound::Excluded(m) => v > m,
                    Bound::Unbounded => true,
                };
                let below_max = match max {
                    Bound::Included(m) => v <= m,
                    Bound::Excluded(m) => v < m,
                    Bound::Unbounded => true,
                };
                match (above_min, below_max) {
                    (false, _) => (false, below),
                    (true, false) => (false, above),
                    (true, true) => (true, ""),
                }
            }
        };
        (!ok).then_some(message)
    }
}

/// One scene key of a term.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamSpec {
    /// The object the key sits in, as a dotted path below `Configuration`
    /// (e.g. `PIISPH` or `PIISPH.ren2021`), or, for a key of a material
    /// ([`TermKeys::material_params`]), below the material's object (e.g.
    /// `PIISPH`).
    pub section: &'static str,
    pub key: &'static str,
    /// The value when the scene does not give the key; its variant is the
    /// key's type.
    pub default: ParamValue,
    /// SI unit of a number ("" for dimensionless numbers and flags).
    pub unit: &'static str,
    /// Allowed values of a number or names of a choice (flags:
    /// [`ParamRange::Any`]).
    pub range: ParamRange,
    /// What the key sets, in one line.
    pub doc: &'static str,
}

impl ParamSpec {
    /// A key of `section` of the type and default of `default`.
    pub const fn new(
        section: &'static str,
        key: &'static str,
        default: ParamValue,
        unit: &'static str,
        range: ParamRange,
        doc: &'static str,
    ) -> Self {
        Self {
            section,
            key,
            default,
            unit,
            range,
            doc,
        }
    }

    /// A number key of `section`.
    pub const fn number(
        section: &'static str,
        key: &'static str,
        default: f64,
        unit: &'static str,
        range: ParamRange,
        doc: &'static str,
    ) -> Self {
        Self::new(section, key, ParamValue::Number(default), unit, range, doc)
    }

    /// A number key of `section` with no default: the scene may leave it out.
    pub const fn optional_number(
        section: &'static str,
        key: &'static str,
        unit: &'static str,
        range: ParamRange,
        doc: &'static str,
    ) -> Self {
        Self::new(
            section,
            key,
            ParamValue::OptionalNumber(None),
            unit,
            range,
            doc,
        )
    }

    /// A choice key of `section`: one of `names`, `default` where absent.
    pub const fn choice(
        section: &'static str,
        key: &'static str,
        default: &'static str,
        names: &'static [&'static str],
        doc: &'static str,
    ) -> Self {
        let range = ParamRange::OneOf(names);
        Self::new(section, key, ParamValue::Choice(default), "", range, doc)
    }

    /// The key's JSON path in a scene file, for a key below `Configuration`.
    pub fn path(&self) -> String {
        format!("Configuration.{}.{}", self.section, self.key)
    }

    /// The key's JSON path in a scene file, for a key of the materials.
    pub fn material_path(&self) -> String {
        format!("Materials[].{}.{}", self.section, self.key)
    }

    fn is(&self, section: &str, key: &str) -> bool {
        self.section == section && self.key == key
    }
}

/// The term parameters of a scene (or of one material), by the specs that
/// declare them; a key the scene did not give reads as its spec's default.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TermParams {
    values: Vec<(&'static str, &'static str, ParamValue)>,
}

impl TermParams {
    /// The value of `spec` (its default where none was set).
    pub fn value(&self, spec: &ParamSpec) -> ParamValue {
        self.values
            .iter()
            .find(|(section, key, _)| spec.is(section, key))
            .map_or(spec.default, |&(_, _, v)| v)
    }

    /// The value of the number key `spec`.
    ///
    /// # Panics
    /// If `spec` declares no number with a default.
    pub fn number(&self, spec: &ParamSpec) -> f64 {
        match self.value(spec) {
            ParamValue::Number(v) => v,
            _ => panic!("{}.{} is not a number", spec.section, spec.key),
        }
    }

    /// The value of the optional number key `spec`, if the scene gives it.
    ///
    /// # Panics
    /// If `spec` declares no optional number.
    pub fn optional_number(&self, spec: &ParamSpec) -> Option<f64> {
        match self.value(spec) {
            ParamValue::OptionalNumber(v) => v,
            _ => panic!("{}.{} is not an optional number", spec.section, spec.key),
        }
    }

    /// The value of the flag key `spec`.
    ///
    /// # Panics
    /// If `spec` declares no flag.
    pub fn flag(&self, spec: &ParamSpec) -> bool {
        match self.value(spec) {
            ParamValue::Flag(b) => b,
            _ => panic!("{}.{} is not a flag", spec.section, spec.key),
        }
    }

    /// The name the choice key `spec` takes.
    ///
    /// # Panics
    /// If `spec` declares no choice.
    pub fn choice(&self, spec: &ParamSpec) -> &'static str {
        match self.value(spec) {
            ParamValue::Choice(name) => name,
            _ => panic!("{}.{} is not a choice", spec.section, spec.key),
        }
    }

    /// Set `spec` to `value` (unchecked: the loader checks ranges).
    pub fn set(&mut self, spec: &ParamSpec, value: ParamValue) {
        match self.values.iter_mut().find(|(s, k, _)| spec.is(s, k)) {
            Some(entry) => entry.2 = value,
            None => self.values.push((spec.section, spec.key, value)),
        }
    }

    /// Set the number key `spec` to `v`.
    pub fn set_number(&mut self, spec: &ParamSpec, v: f64) {
        self.set(spec, ParamValue::Number(v));
    }
}

/// Where a [`ParamError`] points.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamAt {
    /// A term key: the error shows its value as the scene writes it.
    Key(&'static str, &'static str),
    /// Any other JSON path of the scene (e.g. a material's key).
    Path(String),
}

/// A term's cross-key check failed: the key or path, its value and what is wrong.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamError {
    pub at: ParamAt,
    pub value: f64,
    pub message: String,
}

impl ParamError {
    /// An error on the term key `spec` with value `value`.
    pub fn key(spec: &ParamSpec, value: f64, message: impl Into<String>) -> Self {
        Self {
            at: ParamAt::Key(spec.section, spec.key),
            value,
            message: message.into(),
        }
    }

    /// An error on the scene's JSON path `path`.
    pub fn path(path: impl Into<String>, value: f64, message: impl Into<String>) -> Self {
        Self {
            at: ParamAt::Path(path.into()),
            value,
            message: message.into(),
        }
    }
}

/// A check of a term's values against each other, run when they are read.
pub type ParamsCheck = fn(&TermParams) -> Result<(), ParamError>;
/// A check of the values of one fluid material's keys against each other
/// and its rest density (kg/m³), run when they are read; a
/// [`ParamAt::Key`] is a key of the material.
pub type FluidMaterialCheck = fn(&TermParams, f64) -> Result<(), ParamError>;
/// A check of a term's values against the scene's materials, run after
/// `Materials` is read in the modes that read the term.
pub type MaterialsCheck = fn(&TermParams, &Materials) -> Result<(), ParamError>;

/// The scene keys of one term, as the scene loader is handed them.
#[derive(Clone, Copy, Debug)]
pub struct TermKeys {
    /// The term's name.
    pub term: &'static str,
    /// Keys below `Configuration`, read into `Settings::params`.
    pub params: &'static [ParamSpec],
    /// Keys of each porous solid material, sections relative to the
    /// material's object, read into that material's `SolidParams::params`.
    pub material_params: &'static [ParamSpec],
    /// Keys of each fluid material, sections relative to the material's
    /// object, read into that material's `FluidParams::params`.
    pub fluid_material_params: &'static [ParamSpec],
    /// The modes that read the keys; a scene in another mode that gives
    /// them is warned that its mode ignores them.
    pub modes: &'static [SolveMode],
    pub check: Option<ParamsCheck>,
    pub check_materials: Option<MaterialsCheck>,
    pub check_fluid_material: Option<FluidMaterialCheck>,
}

#[cfg(test)]
mod tests {
    use super::*;

    const N: ParamSpec = ParamSpec {
        section: "PIISPH",
        key: "n",
        default: ParamValue::Number(2.0),
        unit: "m",
        range: ParamRange::Positive,
        doc: "a number",
    };
    const F: ParamSpec = ParamSpec {
        section: "PIISPH.sub",
        key: "f",
        default: ParamValue::Flag(false),
        unit: "",
        range: ParamRange::Any,
        doc: "a flag",
    };

    #[test]
    fn values_fall_back_to_defaults_and_ranges_name_the_problem() {
        let mut p = TermParams::default();
        assert_eq!(p.number(&N), 2.0);
        assert!(!p.flag(&F));
        p.set_number(&N, 3.0);
        p.set(&F, ParamValue::Flag(true));
        p.set_number(&N, 4.0);
        assert_eq!((p.number(&N), p.flag(&F)), (4.0, true));
        assert_eq!(N.path(), "Configuration.PIISPH.n");
        assert_eq!(
            ParamRange::NonNegative.problem(-1.0),
            Some("must not be negative")
        );
        assert_eq!(ParamRange::Positive.problem(0.0), Some("must be positive"));
        assert_eq!(
            ParamRange::UnitInterval.problem(1.5),
            Some("must be in [0, 1]")
        );
        assert_eq!(ParamRange::UnitInterval.problem(1.0), None);
        assert_eq!(ParamRange::Any.problem(-1.0), None);
        let open = ParamRange::Within {
            min: Bound::Excluded(-1.0),
            max: Bound::Excluded(0.5),
            below: "low",
            above: "high",
        };
        assert_eq!(open.problem(-1.0), Some("low"));
        assert_eq!(open.problem(0.5), Some("high"));
        assert_eq!(open.problem(f64::NAN), Some("low"));
        assert_eq!(open.problem(0.0), None);
        let closed = ParamRange::Within {
            min: Bound::Unbounded,
            max: Bound::Included(2.0),
            below: "low",
            above: "high",
        };
        assert_eq!(closed.problem(2.0), None);
        assert_eq!(closed.problem(-1e300), None);
        assert_eq!(closed.problem(2.5), Some("high"));
        assert_eq!(F.material_path(), "Materials[].PIISPH.sub.f");
        const O: ParamSpec =
            ParamSpec::optional_number("PIISPH", "o", "m", ParamRange::Any, "an optional number");
        const C: ParamSpec = ParamSpec::choice("PIISPH", "c", "a", &["a", "b"], "a choice");
        assert_eq!((p.optional_number(&O), p.choice(&C)), (None, "a"));
        p.set(&O, ParamValue::OptionalNumber(Some(1.5)));
        p.set(&C, ParamValue::Choice("b"));
        assert_eq!((p.optional_number(&O), p.choice(&C)), (Some(1.5), "b"));
        assert_eq!(C.range.problem(-1.0), None);
    }
}
