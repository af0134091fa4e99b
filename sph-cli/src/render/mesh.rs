//! Triangle meshes in pictures: the surface files of `sph run --surface`
//! read back, and one triangle filled into a depth-buffered layer.

use super::Layer;
use crate::error::CliError;
use crate::output::vtk::read_legacy;
use nalgebra::Vector3;
use std::path::{Path, PathBuf};

/// The surface mesh beside the CSV frame `frame_NNNNN.csv`:
/// `surface_NNNNN.vtk` in the same directory.
pub fn surface_beside(frame: &Path) -> Option<PathBuf> {
    let name = frame.file_name()?.to_str()?;
    let digits = name.strip_prefix("frame_")?.strip_suffix(".csv")?;
    Some(frame.with_file_name(format!("surface_{digits}.vtk")))
}

/// Read the triangles of a surface file of `sph run --surface` (legacy
/// binary VTK whose cells are triangles).
pub fn read_surface(path: &Path) -> Result<Vec<[Vector3<f64>; 3]>, CliError> {
    let bad = |why: String| CliError::input(format!("{}: {why}", path.display()));
    let data = read_legacy(path)?;
    let n = data.points.len() / 3;
    let p = &data.points;
    let vertex = |k: u32| -> Result<Vector3<f64>, CliError> {
        let k = k as usize;
        if k < n {
            Ok(Vector3::new(p[3 * k], p[3 * k + 1], p[3 * k + 2]))
        } else {
            Err(bad(format!("vertex index {k} past the {n} points")))
        }
    };
    let mut triangles = Vec::new();
    let mut rest = &data.cells[..];
    while let Some((&count, tail)) = rest.split_first() {
        if count != 3 || tail.len() < 3 {
            return Err(bad(format!(
                "cell {} has {count} points, not a triangle",
                triangles.len()
            )));
        }
        triangles.push([vertex(tail[0])?, vertex(tail[1])?, vertex(tail[2])?]);
        rest = &tail[3..];
    }
    Ok(triangles)
}

/// Fill the triangle with pixel corners `(x, y, depth toward the viewer)`
/// in `colour`: every pixel whose centre lies inside it, at the depth
/// interpolated there, where nothing nearer is drawn yet.
pub(super) fn fill_triangle(
    layer: &mut Layer,
    height: usize,
    corners: [(f64, f64, f64); 3],
    colour: [f32; 3],
) {
    if corners
        .iter()
        .any(|c| !(c.0.is_finite() && c.1.is_finite() && c.2.is_finite()))
    {
        return;
    }
    let [a, b, c] = corners;
    let area = (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0);
    if area == 0.0 {
        return;
    }
    let x0 = a.0.min(b.0).min(c.0).floor().max(0.0);
    let x1 = a.0.max(b.0).max(c.0).ceil().min(layer.width as f64 - 1.0);
    let y0 = a.1.min(b.1).min(c.1).floor().max(0.0);
    let y1 = a.1.max(b.1).max(c.1).ceil().min(height as f64 - 1.0);
    if x0 > x1 || y0 > y1 {
        return;
    }
    // Signed area of (p, q, point) over the triangle's: a barycentric weight.
    let edge = |p: (f64, f64, f64), q: (f64, f64, f64), x: f64, y: f64| {
        ((q.0 - p.0) * (y - p.1) - (q.1 - p.1) * (x - p.0)) / area
    };
    for py in y0 as usize..=y1 as usize {
        let y = py as f64 + 0.5;
        for px in x0 as usize..=x1 as usize {
            let x = px as f64 + 0.5;
            let (wa, wb, wc) = (edge(b, c, x, y), edge(c, a, x, y), edge(a, b, x, y));
            if wa < 0.0 || wb < 0.0 || wc < 0.0 {
                continue;
            }
            let z = (wa * a.2 + wb * b.2 + wc * c.2) as f32;
            let i = py * layer.width + px;
            if z > layer.depth[i] {
                layer.depth[i] = z;
                layer.colour[i] = colour;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_triangle_covers_its_inside_and_the_nearer_one_wins() {
        let mut layer = Layer::new(10, 10);
        fill_triangle(
            &mut layer,
            10,
            [(0.0, 0.0, 0.0), (10.0, 0.0, 0.0), (0.0, 10.0, 0.0)],
            [1.0; 3],
        );
        assert!(layer.covered(0) && layer.covered(3 * 10 + 3));
        assert!(!layer.covered(9 * 10 + 9), "beyond the hypotenuse");
        // Same triangle, nearer, other colour, wound the other way.
        fill_triangle(
            &mut layer,
            10,
            [(0.0, 0.0, 1.0), (0.0, 10.0, 1.0), (10.0, 0.0, 1.0)],
            [2.0; 3],
        );
        assert_eq!(layer.colour[3 * 10 + 3], [2.0; 3]);
        // Farther: hidden.
        fill_triangle(
            &mut layer,
            10,
            [(0.0, 0.0, -1.0), (10.0, 0.0, -1.0), (0.0, 10.0, -1.0)],
            [3.0; 3],
        );
        assert_eq!(layer.colour[3 * 10 + 3], [2.0; 3]);
    }

    #[test]
    fn surface_of_a_frame() {
        assert_eq!(
            surface_beside(Path::new("out/a/frame_00012.csv")),
            Some(PathBuf::from("out/a/surface_00012.vtk"))
        );
        assert_eq!(surface_beside(Path::new("out/a/notes.csv")), None);
    }
}
