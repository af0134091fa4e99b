//! Scene names: resolving `SCENE` to a file (a path, or a built-in scene in
//! the repository's `scenes/` directory), loading it, and `sph scenes`.
//!
//! Built-in scenes live in `$SPH_SCENES_DIR`, else in `scenes/` next to the
//! workspace root. A name is a file's path below that directory without
//! `.json` (`dam_break`, `capillary/c2500-eta0.7`); a directory name stands
//! for its `default.json` (`capillary` -> `capillary/default.json`, or
//! `capillary.json` if that exists).

use crate::error::CliError;
use sph_core::scene::{load_scene_file, LoadedScene, SceneOverrides};
use sph_core::world::TimeStepControl;
use std::io::Write;
use std::path::{Component, Path, PathBuf};

/// Environment variable that replaces the built-in scene directory.
pub const SCENES_DIR_ENV: &str = "SPH_SCENES_DIR";

/// A scene argument resolved to a file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ResolvedScene {
    /// The name used for output directories and reports.
    pub name: String,
    pub path: PathBuf,
}

/// The directory of the built-in scenes.
pub fn scenes_dir() -> PathBuf {
    match std::env::var_os(SCENES_DIR_ENV) {
        Some(dir) if !dir.is_empty() => PathBuf::from(dir),
        _ => {
            let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("..")
                .join("scenes");
            dir.canonicalize().unwrap_or(dir)
        }
    }
}

/// Resolve `arg`: an existing file (or a directory with a `default.json`)
/// first, else a built-in scene name.
pub fn resolve(arg: &str) -> Result<ResolvedScene, CliError> {
    resolve_in(arg, &scenes_dir())
}

fn resolve_in(arg: &str, dir: &Path) -> Result<ResolvedScene, CliError> {
    let given = Path::new(arg);
    if given.is_file() {
        let name = given
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| arg.to_string());
        return Ok(ResolvedScene {
            name,
            path: given.to_path_buf(),
        });
    }
    if given.is_dir() && given.join("default.json").is_file() {
        let name = given
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "default".to_string());
        return Ok(ResolvedScene {
            name,
            path: given.join("default.json"),
        });
    }
    if let Some(name) = builtin_name(arg) {
        let candidates = [
            dir.join(format!("{name}.json")),
            dir.join(&name).join("default.json"),
        ];
        if let Some(path) = candidates.into_iter().find(|p| p.is_file()) {
            return Ok(ResolvedScene { name, path });
        }
    }
    // Something is there, but not a scene file: say what.
    let bad = |why: String| Err(CliError::input(format!("scene `{arg}`: {why}")));
    match std::fs::metadata(given) {
        Ok(m) if m.is_dir() => return bad("a directory without a default.json".into()),
        Ok(m) => {
            use std::os::unix::fs::FileTypeExt;
            let t = m.file_type();
            let kind = if t.is_fifo() {
                "a FIFO"
            } else if t.is_socket() {
                "a socket"
            } else {
                "a device"
            };
            return bad(format!("not a regular file ({kind})"));
        }
        Err(e) if std::fs::symlink_metadata(given).is_ok() => {
            return bad(format!("cannot follow the symlink: {e}"))
        }
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            return bad(format!("cannot read it: {e}"))
        }
        Err(_) => {}
    }
    Err(CliError::input(format!(
        "scene `{arg}` not found: no such file, and no built-in scene of that name in {} (see `sph scenes`)",
        dir.display()
    )))
}

/// `arg` as a built-in name (relative, no `..`, no `.json`), if it can be one.
fn builtin_name(arg: &str) -> Option<String> {
    let trimmed = arg.trim().trim_end_matches(['/', '\\']);
    let trimmed = trimmed.strip_suffix(".json").unwrap_or(trimmed);
    if trimmed.is_empty() {
        return None;
    }
    let path = Path::new(trimmed);
    let mut parts = Vec::new();
    for c in path.components() {
        match c {
            Component::Normal(s) => parts.push(s.to_str()?.to_string()),
            Component::CurDir => {}
            _ => return None,
        }
    }
    (!parts.is_empty()).then(|| parts.join("/"))
}

/// Load a resolved scene; the world is named after the resolved name.
pub fn load(scene: &ResolvedScene, overrides: &SceneOverrides) -> Result<LoadedScene, CliError> {
    let mut loaded = load_scene_file(&scene.path, overrides, &sph_solve::terms::scene_keys())
        .map_err(|e| CliError::input(e.to_string()))?;
    loaded.world.name = scene.name.clone();
    Ok(loaded)
}

/// One built-in scene for `sph scenes`.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneEntry {
    pub name: String,
    pub description: Option<String>,
}

/// Every built-in scene below `dir`, sorted by name.
pub fn builtin_scenes(dir: &Path) -> Result<Vec<SceneEntry>, CliError> {
    let mut files = Vec::new();
    collect_json(dir, dir, &mut files)
        .map_err(|e| CliError::io("cannot read the scene directory", dir, &e))?;
    let mut entries: Vec<SceneEntry> = files
        .into_iter()
        .map(|(rel, path)| SceneEntry {
            name: entry_name(&rel),
            description: read_description(&path),
        })
        .collect();
    entries.sort_by(|a, b| a.name.cmp(&b.name));
    entries.dedup_by(|a, b| a.name == b.name);
    Ok(entries)
}

/// `a/b/default` -> `a/b`; other names unchanged.
fn entry_name(rel: &str) -> String {
    match rel.strip_suffix("/default") {
        Some(parent) if !parent.is_empty() => parent.to_string(),
        _ => rel.to_string(),
    }
}

/// JSON files below `dir` as (name relative to `root` without `.json`, path).
fn collect_json(root: &Path, dir: &Path, out: &mut Vec<(String, PathBuf)>) -> std::io::Result<()> {
    for entry in std::fs::read_dir(dir)? {
        let entry = entry?;
        let path = entry.path();
        let file_name = entry.file_name();
        let Some(file_name) = file_name.to_str() else {
            continue;
        };
        if file_name.starts_with('.') {
            continue;
        }
        if entry.file_type()?.is_dir() {
            collect_json(root, &path, out)?;
        } else if let Some(stem) = file_name.strip_suffix(".json") {
            let Ok(rel_dir) = dir.strip_prefix(root) else {
                continue;
            };
            let mut parts: Vec<String> = rel_dir
                .components()
                .filter_map(|c| c.as_os_str().to_str().map(str::to_string))
                .collect();
            parts.push(stem.to_string());
            out.push((parts.join("/"), path));
        }
    }
    Ok(())
}

/// The top-level `"Description"` of a scene file, on one line.
fn read_description(path: &Path) -> Option<String> {
    let text = std::fs::read_to_string(path).ok()?;
    let value: serde_json::Value = serde_json::from_str(&text).ok()?;
    let desc = value.get("Description")?.as_str()?;
    let one_line = desc.split_whitespace().collect::<Vec<_>>().join(" ");
    (!one_line.is_empty()).then_some(one_line)
}

/// `sph scenes`: one line per built-in scene, its name and description.
pub fn list() -> Result<(), CliError> {
    let dir = scenes_dir();
    let entries = builtin_scenes(&dir)?;
    let width = entries
        .iter()
        .map(|e| e.name.chars().count())
        .max()
        .unwrap_or(0);
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    if entries.is_empty() {
        let _ = writeln!(out, "no scenes in {}", dir.display());
    }
    for e in &entries {
        let desc = e.description.as_deref().unwrap_or("-");
        // A closed pipe (`sph scenes | head`) is not an error.
        if writeln!(out, "{:<width$}  {desc}", e.name).is_err() {
            break;
        }
    }
    Ok(())
}

/// Check the time step control of a loaded scene before running it.
pub fn check_time_step(control: &TimeStepControl) -> Result<(), CliError> {
    let ok = match *control {
        TimeStepControl::Fixed(dt) => dt.is_finite() && dt > 0.0,
        TimeStepControl::Cfl {
            factor, min, max, ..
        } => [factor, min, max].iter().all(|v| v.is_finite() && *v > 0.0) && min <= max,
    };
    if ok {
        Ok(())
    } else {
        Err(CliError::input(format!(
            "the scene's time step control {control:?} is not usable"
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("sph-cli-scenes-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        dir
    }

    #[test]
    fn names_resolve_to_files_and_variants() {
        let dir = temp_dir("resolve");
        std::fs::write(
            dir.join("dam_break.json"),
            r#"{"Description": "a dam\n breaks"}"#,
        )
        .unwrap();
        std::fs::create_dir_all(dir.join("capillary")).unwrap();
        std::fs::write(dir.join("capillary/default.json"), "{}").unwrap();
        std::fs::write(
            dir.join("capillary/c2500-eta0.7.json"),
            r#"{"Description": "C 2500"}"#,
        )
        .unwrap();

        let r = resolve_in("dam_break", &dir).unwrap();
        assert_eq!(r.name, "dam_break");
        assert_eq!(r.path, dir.join("dam_break.json"));
        let r = resolve_in("capillary", &dir).unwrap();
        assert_eq!(r.name, "capillary");
        assert_eq!(r.path, dir.join("capillary").join("default.json"));
        let r = resolve_in("capillary/c2500-eta0.7", &dir).unwrap();
        assert_eq!(r.name, "capillary/c2500-eta0.7");
        assert!(resolve_in("nope", &dir).is_err());
        assert!(resolve_in("../x", &dir).is_err());
        // A real path wins.
        let file = dir.join("dam_break.json");
        let r = resolve_in(file.to_str().unwrap(), &dir).unwrap();
        assert_eq!(r.path, file);

        let list = builtin_scenes(&dir).unwrap();
        let names: Vec<_> = list.iter().map(|e| e.name.as_str()).collect();
        assert_eq!(names, ["capillary", "capillary/c2500-eta0.7", "dam_break"]);
        assert_eq!(list[2].description.as_deref(), Some("a dam breaks"));
        assert_eq!(list[0].description, None);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
