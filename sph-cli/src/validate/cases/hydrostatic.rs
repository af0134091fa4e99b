//! Hydrostatic tank: water at rest in a closed tank must carry its weight
//! with `p = ρ g (H - y)`: the slope of pressure against depth is `ρ g`,
//! the floor pressure `ρ g H`, and neither drifts while the pool rests.

use super::super::scene::{advance, block, configuration, container, fit_line, simulation, world};
use super::super::{CaseContext, CaseOutcome, Check, Plot, Series, Tolerance};
use crate::error::CliError;
use serde_json::json;
use sph_solve::Simulation;

const RHO: f64 = 1000.0;
const G: f64 = 9.81;
/// The tolerance of the pressure solve, % of ρ⁰. The pressure field is
/// the lowest mode of the pressure solve, which Jacobi iterations converge
/// last: at the Table 2 tolerance (0.05 %) the densities are within it
/// while the pressure swings around the hydrostatic one (docs/validation.md).
const MAX_ERROR: f64 = 0.001;

/// Pressure (Pa) against height (m) of the fluid particles below the
/// surface layers and above the floor's layer, the free-surface height
/// (the mean of the highest particle of each column, plus r) and the
/// fluid's largest and mean speed.
struct Profile {
    points: Vec<(f64, f64)>,
    surface: f64,
    mean_speed: f64,
}

fn profile(sim: &Simulation) -> Profile {
    let r = sim.particle_radius;
    let set = &sim.particles.dynamic;
    let nf = sim.particles.n_fluid;
    let mut columns = std::collections::HashMap::<(i64, i64), f64>::new();
    for x in &set.position[..nf] {
        let key = (
            (x.x / (2.0 * r)).round() as i64,
            (x.z / (2.0 * r)).round() as i64,
        );
        let top = columns.entry(key).or_insert(f64::MIN);
        *top = top.max(x.y);
    }
    let surface = columns.values().sum::<f64>() / columns.len() as f64 + r;
    // Within h of the surface the kernel is cut off; within h of the floor
    // the wall's single layer stands in for the missing fluid.
    let h = 4.0 * r;
    let points = (0..nf)
        .filter(|&k| set.position[k].y > h && set.position[k].y < surface - h)
        .map(|k| (set.position[k].y, sim.pressure_pa(k)))
        .collect();
    let mean_speed = set.velocity[..nf].iter().map(|v| v.norm()).sum::<f64>() / nf as f64;
    Profile {
        points,
        surface,
        mean_speed,
    }
}

pub fn run(ctx: &CaseContext) -> Result<CaseOutcome, CliError> {
    let r = ctx.resolution.radius(0.02, 0.01);
    let end = 10.0;
    let scene = json!({
        "Configuration": configuration(r, 1e-3, MAX_ERROR),
        "Materials": [{ "id": "water", "density0": RHO, "PIISPH": { "viscosity": 0.01 } }],
        "RigidBodies": [container([-0.25, 0.0, -0.25], [0.25, 1.0, 0.25])],
        "FluidBlocks": [block("water", [-0.24, 0.01, -0.24], [0.24, 0.41, 0.24])]
    });
    let mut sim = simulation(world("hydrostatic", &scene)?);
    let mut history: Vec<(f64, f64, f64, f64)> = Vec::new();
    let mut next = 0.5;
    advance(&mut sim, end, |sim| {
        if sim.time >= next - 1e-9 {
            next += 0.5;
            let p = profile(sim);
            let (a, b) = fit_line(&p.points);
            history.push((sim.time, -b / (RHO * G), a, p.surface));
        }
    })?;
    let last = profile(&sim);
    let settled: Vec<&(f64, f64, f64, f64)> = history.iter().filter(|h| h.0 >= 2.0).collect();
    let late: Vec<&(f64, f64, f64, f64)> = history.iter().filter(|h| h.0 >= end / 2.0).collect();
    let mean = |v: &[&(f64, f64, f64, f64)], f: fn(&(f64, f64, f64, f64)) -> f64| {
        v.iter().map(|h| f(h)).sum::<f64>() / v.len() as f64
    };
    let slope = mean(&late, |h| h.1);
    let floor = mean(&late, |h| h.2);
    let surface = mean(&late, |h| h.3);
    let drift = settled
        .iter()
        .map(|h| (h.1 - slope).abs())
        .fold(0.0, f64::max);
    let checks = vec![
        Check::new(
            "pressure slope / (ρ g), t ≥ 5 s",
            slope,
            1.0,
            Tolerance::Relative(0.03),
            "",
        ),
        Check::new(
            "floor pressure (fit at y = 0), t ≥ 5 s",
            floor,
            RHO * G * surface,
            // The fitted line reaches zero about 0.8 r above the top
            // particles' edge (the free surface's kernel deficit): an
            // error of ~0.8 r / H in the floor pressure.
            Tolerance::Relative(ctx.resolution.pick(0.10, 0.05)),
            "Pa",
        ),
        Check::new(
            "largest slope deviation from its mean, t ≥ 2 s",
            drift,
            0.0,
            Tolerance::Absolute(0.03),
            "",
        ),
        Check::new(
            "mean fluid speed at 10 s",
            last.mean_speed,
            0.0,
            Tolerance::Absolute(0.01),
            "m/s",
        ),
    ];
    let exact: Vec<(f64, f64)> = [0.0, surface]
        .iter()
        .map(|&y| (RHO * G * (surface - y), y))
        .collect();
    let plots = vec![
        Plot {
            title: format!("Hydrostatic tank at 10 s, r = {} cm", r * 100.0),
            x_label: "pressure (Pa)".into(),
            y_label: "height (m)".into(),
            series: vec![
                Series::points(
                    "particles",
                    last.points.iter().map(|(y, p)| (*p, *y)).collect(),
                ),
                Series::line("rho g (H - y)", exact),
            ],
        },
        Plot {
            title: "Pressure slope over time".into(),
            x_label: "time (s)".into(),
            y_label: "slope / (rho g)".into(),
            series: vec![
                Series::points("simulation", history.iter().map(|h| (h.0, h.1)).collect()),
                Series::line("exact", vec![(0.0, 1.0), (end, 1.0)]),
            ],
        },
    ];
    let notes = vec![
        format!(
            "{} water particles (r = {r} m) in a 0.5 x 1 x 0.5 m tank, 0.48 x 0.40 x 0.48 m \
             block at t = 0, Δt 1 ms, pressure tolerance {MAX_ERROR} %, run to {end} s",
            sim.particles.n_fluid
        ),
        "slope: least-squares line of pressure against height over the particles more than \
         h above the floor and below the surface, every 0.5 s; H: mean height of each \
         column's top particle plus r"
            .into(),
    ];
    Ok(CaseOutcome {
        checks,
        plots,
        notes,
    })
}
