//! What slows the non-pressure CG on a stiff body (docs/model.md §3,
//! "Zero-energy modes"; docs/performance.md, "Stiff bodies"): the solid
//! rows of the coupled system of the capillary block, assembled densely,
//! with
//! - its block-Jacobi-preconditioned spectrum: the lowest modes, how much
//!   of each is a rigid motion, and how rough it is (the mean squared
//!   difference of nearest neighbours' values over the mean squared value:
//!   0 for a constant, 4 for a perfect checkerboard);
//! - the preconditioned CG's iterations to 1e-4 on one right-hand side with
//!   block-Jacobi alone and with an exact coarse solve over piecewise rigid
//!   motions: the whole body (what `rigid-bodies` does) and a split of its
//!   box into 2³ and 3³ aggregates.
//!
//! `cargo run --release -p sph-tests --example stiff_spectrum -- RADIUS STIFFER ALPHA [--spectrum]`
//! (particle radius in m, the factor on the scene's Young's modulus, the
//! solid's `hourglassStiffness`). The spectrum is a dense eigendecomposition:
//! keep the block under about a thousand particles (r ≥ 0.05).

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use serde_json::json;
use sph_core::scene::SceneOverrides;
use sph_solve::assemble::assemble;
use sph_solve::SystemOperator;
use sph_tests::{run_until, scene_json, scene_path, simulation_from_json};

/// The solid rows and columns of the system, their positions and spacing.
struct SolidSystem {
    matrix: DMatrix<f64>,
    position: Vec<Vector3<f64>>,
    spacing: f64,
}

fn solid_system(radius: f64, stiffer: f64, alpha: f64) -> SolidSystem {
    let mut scene = scene_json(&scene_path("capillary"));
    let modulus = &mut scene["Materials"][1]["PIISPH"]["youngsModulus"];
    *modulus = json!(modulus.as_f64().expect("a solid's modulus") * stiffer);
    scene["Materials"][1]["PIISPH"]["hourglassStiffness"] = json!(alpha);
    let overrides = SceneOverrides {
        particle_radius: Some(radius),
        ..Default::default()
    };
    let mut sim = simulation_from_json("capillary", &scene, overrides);
    run_until(&mut sim, 0.02);
    let dt = 1e-3;
    let terms = sim.coupled_terms(dt);
    let set = &sim.particles.dynamic;
    let op = SystemOperator::new(terms.blocks(), &set.mass, dt, Some(&set.fixed));
    let full = assemble(&op).to_dense();
    let solids: Vec<usize> = (sim.particles.n_fluid..set.len())
        .filter(|&k| !set.fixed[k])
        .collect();
    let n = solids.len();
    let matrix = DMatrix::from_fn(3 * n, 3 * n, |r, c| {
        full[(3 * solids[r / 3] + r % 3, 3 * solids[c / 3] + c % 3)]
    });
    SolidSystem {
        matrix,
        position: solids.iter().map(|&k| set.position[k]).collect(),
        spacing: 2.0 * radius,
    }
}

/// The inverse 3×3 diagonal blocks.
fn block_jacobi(a: &DMatrix<f64>) -> Vec<Matrix3<f64>> {
    (0..a.nrows() / 3)
        .map(|i| {
            Matrix3::from_fn(|p, q| a[(3 * i + p, 3 * i + q)])
                .try_inverse()
                .expect("a positive definite diagonal block")
        })
        .collect()
}

/// The six rigid motions of the particles `members` about their centre,
/// as columns over all of `position`.
fn rigid_motions(position: &[Vector3<f64>], members: &[usize]) -> Vec<DVector<f64>> {
    let centre = members.iter().map(|&i| position[i]).sum::<Vector3<f64>>() / members.len() as f64;
    (0..6)
        .map(|l| {
            let axis = Vector3::from_fn(|i, _| if i == l % 3 { 1.0 } else { 0.0 });
            let mut v = DVector::zeros(3 * position.len());
            for &i in members {
                let m = if l < 3 {
                    axis
                } else {
                    axis.cross(&(position[i] - centre))
                };
                v.fixed_rows_mut::<3>(3 * i).copy_from(&m);
            }
            v
        })
        .collect()
}

/// The rigid motions of each of the `per_axis³` boxes the body's bounding
/// box splits into (none for 0); None when a box's block is singular.
fn aggregate_basis(position: &[Vector3<f64>], per_axis: usize) -> Option<DMatrix<f64>> {
    if per_axis == 0 {
        return Some(DMatrix::zeros(3 * position.len(), 0));
    }
    let lo = position
        .iter()
        .fold(Vector3::repeat(f64::MAX), |m, p| m.inf(p));
    let hi = position
        .iter()
        .fold(Vector3::repeat(f64::MIN), |m, p| m.sup(p));
    let extent = hi - lo + Vector3::repeat(1e-9);
    let cell = |p: &Vector3<f64>| {
        let c = (p - lo)
            .component_div(&extent)
            .map(|f| ((f * per_axis as f64) as usize).min(per_axis - 1));
        c.x + per_axis * (c.y + per_axis * c.z)
    };
    let mut columns = Vec::new();
    for box_index in 0..per_axis.pow(3) {
        let members: Vec<usize> = (0..position.len())
            .filter(|&i| cell(&position[i]) == box_index)
            .collect();
        if members.len() < 4 {
            return None;
        }
        columns.extend(rigid_motions(position, &members));
    }
    Some(DMatrix::from_columns(&columns))
}

/// PCG iterations to a relative residual of 1e-4 with `P⁻¹ = B⁻¹ + Z
/// (Zᵀ A Z)⁻¹ Zᵀ`; None when `Zᵀ A Z` is singular.
fn pcg_iterations(a: &DMatrix<f64>, z: &DMatrix<f64>) -> Option<usize> {
    let inverse = block_jacobi(a);
    let coarse = (z.transpose() * a * z).try_inverse()?;
    let precondition = |r: &DVector<f64>| {
        let mut out = DVector::zeros(r.len());
        for (i, b) in inverse.iter().enumerate() {
            let ri = b * r.fixed_rows::<3>(3 * i);
            out.fixed_rows_mut::<3>(3 * i).copy_from(&ri);
        }
        if z.ncols() > 0 {
            out += z * (&coarse * (z.transpose() * r));
        }
        out
    };
    let mut r = DVector::from_fn(a.nrows(), |k, _| (k * 7919 % 1000) as f64 / 500.0 - 1.0);
    let stop = 1e-4 * r.norm();
    let mut z_r = precondition(&r);
    let mut p = z_r.clone();
    let mut rz = r.dot(&z_r);
    let mut iterations = 0;
    while r.norm() > stop && iterations < 10_000 {
        let ap = a * &p;
        let step = rz / p.dot(&ap);
        r -= &ap * step;
        z_r = precondition(&r);
        let next = r.dot(&z_r);
        p = &z_r + &p * (next / rz);
        rz = next;
        iterations += 1;
    }
    Some(iterations)
}

/// The lowest modes of `D^{-1/2} A D^{-1/2}` (`D` the 3×3 diagonal blocks).
fn print_spectrum(system: &SolidSystem, shown: usize) {
    let a = &system.matrix;
    let n = system.position.len();
    // A = L⁻¹ A L⁻ᵀ with D = L Lᵀ per block.
    let mut l_inverse = DMatrix::<f64>::zeros(3 * n, 3 * n);
    for i in 0..n {
        let d = Matrix3::from_fn(|p, q| a[(3 * i + p, 3 * i + q)]);
        let l = (d + d.transpose()) * 0.5;
        let li = l
            .cholesky()
            .expect("a positive definite diagonal block")
            .l()
            .try_inverse()
            .expect("invertible");
        l_inverse.view_mut((3 * i, 3 * i), (3, 3)).copy_from(&li);
    }
    let b = &l_inverse * a * l_inverse.transpose();
    let eigen = ((&b + b.transpose()) * 0.5).symmetric_eigen();
    let mut order: Vec<usize> = (0..3 * n).collect();
    order.sort_by(|&x, &y| eigen.eigenvalues[x].total_cmp(&eigen.eigenvalues[y]));
    let smallest = eigen.eigenvalues[order[0]];
    let largest = eigen.eigenvalues[order[3 * n - 1]];
    println!(
        "preconditioned eigenvalues {smallest:.3e} to {largest:.3e} (ratio {:.3e})",
        largest / smallest
    );
    // The rigid motions, orthonormalised.
    let all: Vec<usize> = (0..n).collect();
    let mut rigid: Vec<DVector<f64>> = Vec::new();
    for mut v in rigid_motions(&system.position, &all) {
        for u in &rigid {
            v -= u * u.dot(&v);
        }
        rigid.push(v.normalize());
    }
    let neighbours: Vec<(usize, usize)> = (0..n)
        .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
        .filter(|&(i, j)| (system.position[i] - system.position[j]).norm() < 1.1 * system.spacing)
        .collect();
    println!("eigenvalue / smallest, rigid fraction, roughness:");
    for &k in order.iter().take(shown) {
        let mode = (l_inverse.transpose() * eigen.eigenvectors.column(k)).normalize();
        let rigid_fraction: f64 = rigid.iter().map(|u| u.dot(&mode).powi(2)).sum();
        let difference: f64 = neighbours
            .iter()
            .map(|&(i, j)| {
                (mode.fixed_rows::<3>(3 * i) - mode.fixed_rows::<3>(3 * j)).norm_squared()
            })
            .sum();
        let roughness = difference / neighbours.len() as f64 * n as f64;
        println!(
            "{:10.3} {rigid_fraction:8.3} {roughness:8.3}",
            eigen.eigenvalues[k] / smallest
        );
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let number =
        |k: usize, default: f64| args.get(k).and_then(|s| s.parse().ok()).unwrap_or(default);
    let (radius, stiffer, alpha) = (number(1, 0.05), number(2, 1e4), number(3, 0.0));
    let system = solid_system(radius, stiffer, alpha);
    println!(
        "capillary block at r = {radius} m: {} free solids, E × {stiffer}, hourglassStiffness {alpha}",
        system.position.len()
    );
    if args.iter().any(|a| a == "--spectrum") {
        print_spectrum(&system, 30);
    }
    let all: Vec<usize> = (0..system.position.len()).collect();
    let whole = DMatrix::from_columns(&rigid_motions(&system.position, &all));
    let report = |name: &str, z: Option<DMatrix<f64>>| match z
        .and_then(|z| pcg_iterations(&system.matrix, &z))
    {
        Some(it) => println!("{name:32} {it} CG iterations"),
        None => println!("{name:32} (aggregates too small)"),
    };
    report("block-Jacobi", aggregate_basis(&system.position, 0));
    report("+ rigid motions of the body", Some(whole));
    for per_axis in [2, 3] {
        report(
            &format!("+ rigid motions of {per_axis}³ boxes"),
            aggregate_basis(&system.position, per_axis),
        );
    }
}
