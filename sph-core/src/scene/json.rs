//! Typed getters on `serde_json` values that know their JSON path, so that
//! every error names the key (`Materials[1].PIISPH.porosity`) and its value;
//! and the collector of keys this project does not use.

use super::error::{escape_controls, quoted, SceneError, SceneErrorKind};
use nalgebra::Vector3;
use serde_json::{Map, Value};

type Result<T> = std::result::Result<T, SceneError>;

/// Short name of a JSON value's type, for messages.
fn type_name(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

fn wrong_type(path: &str, v: &Value, expected: &str) -> SceneError {
    SceneError::new(
        SceneErrorKind::Type,
        path,
        format!("expected {expected}, found {}", type_name(v)),
    )
    .with_value(v)
}

/// Spellings of NaN and infinity that people write as strings.
fn is_non_finite_word(s: &str) -> bool {
    let t = s.trim().trim_start_matches(['+', '-']).to_ascii_lowercase();
    matches!(t.as_str(), "nan" | "inf" | "infinity" | "infinite")
}

/// A finite number at `path`.
pub(crate) fn number(v: &Value, path: &str) -> Result<f64> {
    match v {
        Value::Number(n) => match n.as_f64() {
            Some(x) if x.is_finite() => Ok(x),
            _ => Err(SceneError::invalid(path, v, "not a finite number")),
        },
        Value::String(s) if is_non_finite_word(s) => Err(SceneError::invalid(
            path,
            v,
            "not a finite number (NaN and infinity are not allowed)",
        )),
        _ => Err(wrong_type(path, v, "a number")),
    }
}

/// A JSON object together with its path.
pub(crate) struct Obj<'a> {
    map: &'a Map<String, Value>,
    path: String,
}

/// A value reached by index or key, with its path.
pub(crate) struct Located<'a> {
    pub value: &'a Value,
    pub path: String,
}

impl<'a> Located<'a> {
    /// The value as an object.
    pub fn obj(self) -> Result<Obj<'a>> {
        Obj::new(self.value, self.path)
    }
}

impl<'a> Obj<'a> {
    /// `value` as an object at `path` (empty for the root).
    pub fn new(value: &'a Value, path: String) -> Result<Self> {
        match value {
            Value::Object(map) => Ok(Self { map, path }),
            _ => Err(wrong_type(
                if path.is_empty() { "(root)" } else { &path },
                value,
                "an object",
            )),
        }
    }

    pub fn path(&self) -> &str {
        &self.path
    }

    /// Path of `key` inside this object.
    pub fn key_path(&self, key: &str) -> String {
        if self.path.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.path)
        }
    }

    /// `Ok` if `ok`, else an [`SceneErrorKind::Invalid`] error on `key` that
    /// shows the value as written (or `value` where the key was absent).
    pub fn ensure(&self, ok: bool, key: &str, value: f64, message: &str) -> Result<()> {
        if ok {
            return Ok(());
        }
        let path = self.key_path(key);
        Err(match self.raw(key) {
            Some(raw) => SceneError::invalid(&path, raw, message),
            None => SceneError::invalid(&path, value, message),
        })
    }

    pub fn has(&self, key: &str) -> bool {
        self.map.contains_key(key)
    }

    pub fn raw(&self, key: &str) -> Option<&'a Value> {
        self.map.get(key)
    }

    /// Keys of this object not in `known`, in file order.
    pub fn unknown_keys(&self, known: &[&str]) -> Vec<&'a str> {
        self.map
            .keys()
            .filter(|k| !known.contains(&k.as_str()))
            .map(String::as_str)
            .collect()
    }

    pub fn num(&self, key: &str) -> Result<Option<f64>> {
        self.raw(key)
            .map(|v| number(v, &self.key_path(key)))
            .transpose()
    }

    pub fn num_or(&self, key: &str, default: f64) -> Result<f64> {
        Ok(self.num(key)?.unwrap_or(default))
    }

    /// A whole number (written as `3` or `3.0`).
    pub fn int(&self, key: &str) -> Result<Option<i64>> {
        let Some(v) = self.raw(key) else {
            return Ok(None);
        };
        let path = self.key_path(key);
        let x = number(v, &path)?;
        if x.fract() != 0.0 {
            return Err(SceneError::invalid(&path, v, "must be a whole number"));
        }
        if x.abs() > 9.0e15 {
            return Err(SceneError::invalid(
                &path,
                v,
                "is out of range: a whole number of magnitude at most 9e15",
            ));
        }
        Ok(Some(x as i64))
    }

    pub fn int_or(&self, key: &str, default: i64) -> Result<i64> {
        Ok(self.int(key)?.unwrap_or(default))
    }

    /// A boolean; `0` and `1` are accepted as SPlisHSPlasH files sometimes use them.
    pub fn boolean_or(&self, key: &str, default: bool) -> Result<bool> {
        match self.raw(key) {
            None => Ok(default),
            Some(Value::Bool(b)) => Ok(*b),
            Some(v @ Value::Number(n)) => match n.as_f64() {
                Some(0.0) => Ok(false),
                Some(1.0) => Ok(true),
                _ => Err(wrong_type(&self.key_path(key), v, "a boolean")),
            },
            Some(v) => Err(wrong_type(&self.key_path(key), v, "a boolean")),
        }
    }

    pub fn string(&self, key: &str) -> Result<Option<&'a str>> {
        match self.raw(key) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s)),
            Some(v) => Err(wrong_type(&self.key_path(key), v, "a string")),
        }
    }

    /// The value of the string `key` among `choices` (name, value), or
    /// `default` when the key is absent; another string is an error that
    /// names the allowed ones.
    pub fn choice<T: Copy>(&self, key: &str, choices: &[(&str, T)], default: T) -> Result<T> {
        let Some(given) = self.string(key)? else {
            return Ok(default);
        };
        if let Some(&(_, value)) = choices.iter().find(|(name, _)| *name == given) {
            return Ok(value);
        }
        let names: Vec<String> = choices.iter().map(|(n, _)| format!("\"{n}\"")).collect();
        let allowed = match names.split_last() {
            Some((last, [])) => last.clone(),
            Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
            None => String::new(),
        };
        Err(SceneError::invalid(
            &self.key_path(key),
            quoted(given),
            &format!("must be {allowed}"),
        ))
    }

    pub fn req_string(&self, key: &str) -> Result<&'a str> {
        self.string(key)?
            .ok_or_else(|| SceneError::missing(&self.key_path(key)))
    }

    /// An array of three finite numbers.
    pub fn vec3(&self, key: &str) -> Result<Option<Vector3<f64>>> {
        let Some(v) = self.raw(key) else {
            return Ok(None);
        };
        let path = self.key_path(key);
        let items = match v {
            Value::Array(items) if items.len() == 3 => items,
            _ => return Err(wrong_type(&path, v, "an array of 3 numbers")),
        };
        let mut out = Vector3::zeros();
        for (a, item) in items.iter().enumerate() {
            out[a] = number(item, &format!("{path}[{a}]"))?;
        }
        Ok(Some(out))
    }

    pub fn vec3_or(&self, key: &str, default: Vector3<f64>) -> Result<Vector3<f64>> {
        Ok(self.vec3(key)?.unwrap_or(default))
    }

    pub fn req_vec3(&self, key: &str) -> Result<Vector3<f64>> {
        self.vec3(key)?
            .ok_or_else(|| SceneError::missing(&self.key_path(key)))
    }

    /// A nested object (None if absent).
    pub fn object(&self, key: &str) -> Result<Option<Obj<'a>>> {
        self.raw(key)
            .map(|v| Obj::new(v, self.key_path(key)))
            .transpose()
    }

    /// The elements of an array (empty if absent), each with its path `key[i]`.
    pub fn array(&self, key: &str) -> Result<Vec<Located<'a>>> {
        match self.raw(key) {
            None => Ok(Vec::new()),
            Some(Value::Array(items)) => {
                let base = self.key_path(key);
                Ok(items
                    .iter()
                    .enumerate()
                    .map(|(i, value)| Located {
                        value,
                        path: format!("{base}[{i}]"),
                    })
                    .collect())
            }
            Some(v) => Err(wrong_type(&self.key_path(key), v, "an array")),
        }
    }
}

/// What the loader has to say besides errors.
#[derive(Default, Debug)]
pub(crate) struct Notes {
    pub unused: Unused,
    pub warnings: Vec<String>,
}

/// Keys the scene gives that this project does not use, each listed once.
#[derive(Default, Debug)]
pub(crate) struct Unused {
    names: Vec<String>,
}

impl Unused {
    /// Note every key of `obj` that is not in `known`.
    pub fn note(&mut self, obj: &Obj, known: &[&str]) {
        for k in obj.unknown_keys(known) {
            self.add(k);
        }
    }

    pub fn add(&mut self, name: &str) {
        // Keys are the file's: shown quoted where they hold more than a
        // plain name, so that the warning stays one line.
        let plain = !name.is_empty()
            && name
                .chars()
                .all(|c| c == ' ' || !(c.is_control() || c.is_whitespace()));
        let name = if plain {
            name.to_string()
        } else {
            quoted(name)
        };
        let name = escape_controls(&name);
        if !self.names.contains(&name) {
            self.names.push(name);
        }
    }

    /// The single warning line, if any key was unused.
    pub fn warning(&self) -> Option<String> {
        (!self.names.is_empty()).then(|| {
            format!(
                "ignored keys this project does not use: {}",
                self.names.join(", ")
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn getters_name_the_path_and_value() {
        let v = json!({"a": {"x": "NaN", "y": [1, 2], "z": true, "w": 1.5}});
        let root = Obj::new(&v, String::new()).unwrap();
        let a = root.object("a").unwrap().unwrap();
        let e = a.num("x").unwrap_err();
        assert_eq!(e.path, "a.x");
        assert!(e.to_string().contains("NaN"));
        let e = a.vec3("y").unwrap_err();
        assert_eq!(e.kind, SceneErrorKind::Type);
        let e = a.num("z").unwrap_err();
        assert!(e.to_string().contains("a.z = true"), "{e}");
        assert!(a.int("w").is_err());
        assert_eq!(a.num_or("missing", 2.0).unwrap(), 2.0);
        assert_eq!(
            a.req_vec3("missing").unwrap_err().kind,
            SceneErrorKind::Missing
        );
    }
}

/// Parse JSON text as [`serde_json::from_str`] does, noting the path of
/// every key that an object gives twice (`Configuration.timeStepSize`).
pub(crate) fn parse_noting_duplicates(
    text: &str,
) -> std::result::Result<(Value, Vec<String>), serde_json::Error> {
    use serde::de::DeserializeSeed;
    let duplicates = std::cell::RefCell::new(Vec::new());
    let mut de = serde_json::Deserializer::from_str(text);
    let value = Noting {
        path: String::new(),
        duplicates: &duplicates,
    }
    .deserialize(&mut de)?;
    de.end()?;
    Ok((value, duplicates.into_inner()))
}

/// Builds a [`Value`] like serde_json's own visitor, with the path of the
/// value it builds.
struct Noting<'a> {
    path: String,
    duplicates: &'a std::cell::RefCell<Vec<String>>,
}

impl<'de> serde::de::DeserializeSeed<'de> for Noting<'_> {
    type Value = Value;
    fn deserialize<D: serde::Deserializer<'de>>(
        self,
        d: D,
    ) -> std::result::Result<Value, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> serde::de::Visitor<'de> for Noting<'_> {
    type Value = Value;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("any JSON value")
    }
    fn visit_bool<E>(self, v: bool) -> std::result::Result<Value, E> {
        Ok(Value::Bool(v))
    }
    fn visit_i64<E>(self, v: i64) -> std::result::Result<Value, E> {
        Ok(Value::Number(v.into()))
    }
    fn visit_u64<E>(self, v: u64) -> std::result::Result<Value, E> {
        Ok(Value::Number(v.into()))
    }
    fn visit_f64<E>(self, v: f64) -> std::result::Result<Value, E> {
        Ok(serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number))
    }
    fn visit_str<E>(self, v: &str) -> std::result::Result<Value, E> {
        Ok(Value::String(v.to_owned()))
    }
    fn visit_string<E>(self, v: String) -> std::result::Result<Value, E> {
        Ok(Value::String(v))
    }
    fn visit_unit<E>(self) -> std::result::Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(
        self,
        mut seq: A,
    ) -> std::result::Result<Value, A::Error> {
        let mut items = Vec::new();
        loop {
            let path = format!("{}[{}]", self.path, items.len());
            let seed = Noting {
                path,
                duplicates: self.duplicates,
            };
            match seq.next_element_seed(seed)? {
                Some(v) => items.push(v),
                None => return Ok(Value::Array(items)),
            }
        }
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(
        self,
        mut map: A,
    ) -> std::result::Result<Value, A::Error> {
        let mut object = Map::new();
        while let Some(key) = map.next_key::<String>()? {
            let path = if self.path.is_empty() {
                key.clone()
            } else {
                format!("{}.{key}", self.path)
            };
            let seed = Noting {
                path: path.clone(),
                duplicates: self.duplicates,
            };
            let value = map.next_value_seed(seed)?;
            if object.insert(key, value).is_some() {
                self.duplicates.borrow_mut().push(path);
            }
        }
        Ok(Value::Object(object))
    }
}
