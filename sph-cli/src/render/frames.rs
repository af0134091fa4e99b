//! Reading the CSV frames of `sph run --format csv` for the renderer.
//!
//! Columns are found by name in the header, so only `phase`, `x`, `y`, `z`
//! are required; `saturation` is used when present (empty means dry).
//! Every problem is reported as `FILE:LINE: what`.

use super::RenderParticle;
use crate::error::CliError;
use crate::output::frame_files;
use nalgebra::Vector3;
use sph_core::particles::Phase;
use std::path::{Path, PathBuf};

/// Read and parse one CSV frame.
pub fn read_frame(path: &Path) -> Result<Vec<RenderParticle>, CliError> {
    let text = std::fs::read_to_string(path).map_err(|e| CliError::io("cannot read", path, &e))?;
    parse_frame(&text, path)
}

/// Parse the text of a CSV frame; `path` only names it in errors.
pub fn parse_frame(text: &str, path: &Path) -> Result<Vec<RenderParticle>, CliError> {
    let at =
        |line: usize, msg: String| CliError::input(format!("{}:{line}: {msg}", path.display()));
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((header_line, header)) = lines.next() else {
        return Err(at(1, "empty file, expected a CSV header".into()));
    };
    let columns: Vec<&str> = header.split(',').map(str::trim).collect();
    let column = |name: &str| columns.iter().position(|c| *c == name);
    let mut required = [0usize; 4];
    for (slot, name) in required.iter_mut().zip(["phase", "x", "y", "z"]) {
        *slot = column(name).ok_or_else(|| {
            at(
                header_line,
                format!("the header has no `{name}` column (is this a frame of `sph run --format csv`?)"),
            )
        })?;
    }
    let [phase_col, x_col, y_col, z_col] = required;
    let saturation_col = column("saturation");

    let mut particles = Vec::new();
    for (line, row) in lines {
        let fields: Vec<&str> = row.split(',').map(str::trim).collect();
        if fields.len() != columns.len() {
            return Err(at(
                line,
                format!(
                    "{} fields, expected {} as in the header",
                    fields.len(),
                    columns.len()
                ),
            ));
        }
        let phase = match fields[phase_col] {
            "fluid" => Phase::Fluid,
            "solid" => Phase::Solid,
            "boundary" => Phase::Boundary,
            other => {
                return Err(at(
                    line,
                    format!("phase `{other}` is not fluid, solid or boundary"),
                ))
            }
        };
        let number = |col: usize, name: &str| -> Result<f64, CliError> {
            let s = fields[col];
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| at(line, format!("{name} `{s}` is not a finite number")))
        };
        let position = Vector3::new(
            number(x_col, "x")?,
            number(y_col, "y")?,
            number(z_col, "z")?,
        );
        let saturation = match saturation_col {
            Some(c) if !fields[c].is_empty() => number(c, "saturation")?,
            _ => 0.0,
        };
        particles.push(RenderParticle {
            position,
            phase,
            saturation,
        });
    }
    Ok(particles)
}

/// The CSV frames `args` name: files as given, directories expanded to their
/// `frame_NNNNN.csv` files in name order.
pub fn expand(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, CliError> {
    frame_files(inputs, "csv")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::is_frame_name;

    const HEADER: &str = "phase,id,x,y,z,vx,vy,vz,density,pressure,saturation,porosity";

    fn parse(text: &str) -> Result<Vec<RenderParticle>, CliError> {
        parse_frame(text, Path::new("f.csv"))
    }

    #[test]
    fn reads_rows_of_every_phase() {
        let text = format!(
            "{HEADER}\nfluid,0,1,2,3,0,0,0,1000,0,,0.9\nsolid,1,-1,0.5,0,0,0,0,400,1,0.25,\nboundary,0,0,0,-2,0,0,0,,,,\n\n"
        );
        let ps = parse(&text).unwrap();
        assert_eq!(ps.len(), 3);
        assert_eq!(ps[0].phase, Phase::Fluid);
        assert_eq!(ps[0].position, Vector3::new(1.0, 2.0, 3.0));
        assert_eq!(ps[0].saturation, 0.0);
        assert_eq!(ps[1].phase, Phase::Solid);
        assert_eq!(ps[1].saturation, 0.25);
        assert_eq!(ps[2].phase, Phase::Boundary);
    }

    #[test]
    fn columns_by_name() {
        let ps = parse("z,y,x,phase\n3,2,1,fluid\n").unwrap();
        assert_eq!(ps[0].position, Vector3::new(1.0, 2.0, 3.0));
    }

    #[test]
    fn errors_name_file_and_line() {
        let msg = |t: &str| parse(t).unwrap_err().to_string();
        let m = msg(&format!("{HEADER}\nfluid,0,1,2,3,0,0,0,1,0,,\nfluid,1,2\n"));
        assert!(m.starts_with("f.csv:3: 3 fields, expected 12"), "{m}");
        let m = msg(&format!("{HEADER}\nfluid,0,1,abc,3,0,0,0,1,0,,\n"));
        assert!(
            m.starts_with("f.csv:2: y `abc` is not a finite number"),
            "{m}"
        );
        let m = msg(&format!("{HEADER}\ngas,0,1,2,3,0,0,0,1,0,,\n"));
        assert!(m.starts_with("f.csv:2: phase `gas`"), "{m}");
        let m = msg(&format!("{HEADER}\nsolid,0,1,2,3,0,0,0,1,0,NaN,\n"));
        assert!(m.starts_with("f.csv:2: saturation `NaN`"), "{m}");
        let m = msg("a,b,c\n1,2,3\n");
        assert!(
            m.starts_with("f.csv:1: the header has no `phase` column"),
            "{m}"
        );
        let m = msg("");
        assert!(m.starts_with("f.csv:1: empty file"), "{m}");
    }

    #[test]
    fn frame_names() {
        assert!(is_frame_name("frame_00000.csv", "csv"));
        assert!(!is_frame_name("frame_.csv", "csv"));
        assert!(!is_frame_name("frame_00000.vtk", "csv"));
        assert!(!is_frame_name("frame_00000csv", "csv"));
        assert!(!is_frame_name("summary.csv", "csv"));
    }
}
