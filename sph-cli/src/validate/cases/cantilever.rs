//! Cantilever: an elastic beam clamped at one end bends under its own
//! weight. Its tip deflection against Euler–Bernoulli, its 1/E scaling
//! (two Young's moduli), and Poisson's ratio from the lateral expansion of
//! a block standing on the floor under its own weight.

use super::super::scene::{advance, centred_block, configuration, container, simulation, world};
use super::super::{CaseContext, CaseOutcome, Check, Plot, Series, Tolerance};
use crate::error::CliError;
use serde_json::{json, Value};
use sph_solve::Simulation;
use std::collections::HashMap;

const G: f64 = 9.81;
/// Volume-averaged density of the solid (kg/m³).
const RHO: f64 = 1000.0;
/// Porosity of the solid with `isCompressible` (MODEL.md §2, Eq. 20): only
/// its solid phase is held incompressible, so bending and compression may
/// change its volume by up to `φ / (1 - φ)` as the elasticity decides. With
/// the incompressible solid (Eq. 22) the pressure solve also resists every
/// volume decrease, which stiffens the compressed side of a bent beam and
/// drives the block's lateral strain towards ν = 0.5.
const POROSITY: f64 = 0.2;
const POISSON: f64 = 0.3;
/// Free length (m) from the clamp's face to the tip, thickness (y) and
/// width (z) of the beam, and the clamped length behind the face.
const LENGTH: f64 = 1.0;
const THICK: f64 = 0.1;
const CLAMP: f64 = 0.1;
/// The two Young's moduli (Pa) of the beam: tip deflections of 7 and 4 %
/// of the length, within small deflections.
const E_BEAMS: [f64; 2] = [2e7, 4e7];
/// The standing block: width (x, z), height (m) and Young's modulus (Pa)
/// (mean axial strain `ρ g H / (2E)` = 0.8 %).
const BLOCK_W: f64 = 0.2;
const BLOCK_H: f64 = 0.4;
const E_BLOCK: f64 = 2.5e5;

fn solid(e: f64, fixed_below_x: Option<f64>) -> Value {
    let mut piisph = json!({
        "isFluid": false,
        "isCompressible": true,
        "porosity": POROSITY,
        "youngsModulus": e,
        "poissonsRatio": POISSON
    });
    if let Some(x) = fixed_below_x {
        piisph["fixedBoxMin"] = json!([-10.0, -10.0, -10.0]);
        piisph["fixedBoxMax"] = json!([x, 10.0, 10.0]);
    }
    json!({ "id": "solid", "density0": RHO, "PIISPH": piisph })
}

/// Euler–Bernoulli deflection of a cantilever of length `l` under the
/// uniform load `q` at distance `x` from the clamp:
/// `w(x) = q x² (6 l² - 4 l x + x²) / (24 E I)` (Timoshenko & Gere,
/// Mechanics of Materials, Table of beam deflections, cantilever with
/// uniform load), `w(l) = q l⁴ / (8 E I)`.
fn euler_bernoulli(q: f64, l: f64, e: f64, i: f64, x: f64) -> f64 {
    q * x * x * (6.0 * l * l - 4.0 * l * x + x * x) / (24.0 * e * i)
}

/// Mean of `f(position)` over the dynamic particles whose id is in `ids`
/// (a map id → initial position).
fn mean_over(
    sim: &Simulation,
    ids: &HashMap<u32, sph_core::nalgebra::Vector3<f64>>,
    f: impl Fn(&sph_core::nalgebra::Vector3<f64>, &sph_core::nalgebra::Vector3<f64>) -> f64,
) -> f64 {
    let set = &sim.particles.dynamic;
    let (s, n) = (0..set.len())
        .filter_map(|k| ids.get(&set.id[k]).map(|x0| f(&set.position[k], x0)))
        .fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    s / n as f64
}

/// The particles (id → initial position) for which `keep` holds.
fn select(
    sim: &Simulation,
    keep: impl Fn(&sph_core::nalgebra::Vector3<f64>) -> bool,
) -> HashMap<u32, sph_core::nalgebra::Vector3<f64>> {
    let set = &sim.particles.dynamic;
    (0..set.len())
        .filter(|&k| keep(&set.position[k]))
        .map(|k| (set.id[k], set.position[k]))
        .collect()
}

/// Mean of the samples `(t, y)` from the first to the last local maximum
/// at `t ≥ from` (the last excluded): the mean over whole cycles of an
/// oscillation, free of the bias that a part cycle gives; the plain mean
/// from `from` where fewer than two maxima lie there.
fn cycle_mean(samples: &[(f64, f64)], from: f64) -> f64 {
    let maxima: Vec<usize> = (1..samples.len().saturating_sub(1))
        .filter(|&k| {
            samples[k].0 >= from
                && samples[k].1 > samples[k - 1].1
                && samples[k].1 >= samples[k + 1].1
        })
        .collect();
    let span = match (maxima.first(), maxima.last()) {
        (Some(&a), Some(&b)) if b > a => &samples[a..b],
        _ => {
            let k = samples.partition_point(|s| s.0 < from);
            &samples[k..]
        }
    };
    span.iter().map(|s| s.1).sum::<f64>() / span.len() as f64
}

/// A beam's tip deflection (m, downward positive) over time and its mean
/// over whole cycles in the last `window` seconds.
struct Bending {
    history: Vec<(f64, f64)>,
    mean: f64,
    particles: usize,
}

fn beam(r: f64, dt: f64, e: f64, end: f64, window: f64) -> Result<Bending, CliError> {
    let n_len = ((LENGTH + CLAMP) / (2.0 * r)).round() as usize;
    let n_t = (THICK / (2.0 * r)).round() as usize;
    let scene = json!({
        "Configuration": configuration(r, dt, 0.05),
        "Materials": [solid(e, Some(0.0))],
        "RigidBodies": [container([-CLAMP - 0.1, -0.4, -0.2], [LENGTH + 0.1, 0.2, 0.2])],
        "FluidBlocks": [centred_block(
            "solid",
            [0.5 * (LENGTH - CLAMP), 0.0, 0.0],
            [n_len, n_t, n_t],
            r
        )]
    });
    let mut sim = simulation(world("cantilever", &scene)?);
    let tip = select(&sim, |x| x.x > LENGTH - 2.0 * r);
    let mut history = Vec::new();
    let mut next = 0.01;
    advance(&mut sim, end, |sim| {
        if sim.time >= next - 1e-9 {
            next += 0.01;
            history.push((sim.time, mean_over(sim, &tip, |x, x0| x0.y - x.y)));
        }
    })?;
    Ok(Bending {
        mean: cycle_mean(&history, end - window),
        history,
        particles: sim.particles.dynamic.len(),
    })
}

/// Mean axial and lateral strain of the standing block over the last
/// `window` seconds.
struct Standing {
    axial: f64,
    lateral: f64,
    particles: usize,
}

fn standing(r: f64, dt: f64, end: f64, window: f64) -> Result<Standing, CliError> {
    let n_w = (BLOCK_W / (2.0 * r)).round() as usize;
    let n_h = (BLOCK_H / (2.0 * r)).round() as usize;
    let scene = json!({
        "Configuration": configuration(r, dt, 0.05),
        "Materials": [solid(E_BLOCK, None)],
        "RigidBodies": [container([-0.2, 0.0, -0.2], [0.2, 0.6, 0.2])],
        // The lowest layer 3r above the floor (scenes/README.md).
        "FluidBlocks": [centred_block("solid", [0.0, 2.0 * r + BLOCK_H * 0.5, 0.0], [n_w, n_h, n_w], r)]
    });
    let mut sim = simulation(world("poisson", &scene)?);
    let all = select(&sim, |_| true);
    let (lo, hi) = all
        .values()
        .fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x.y), b.max(x.y)));
    let bottom = select(&sim, |x| x.y < lo + r);
    let top = select(&sim, |x| x.y > hi - r);
    let mut sums = (0.0, 0.0, 0usize);
    advance(&mut sim, end, |sim| {
        if sim.time >= end - window {
            // Axial: the distance of the top and bottom layers against its
            // initial value; lateral: least-squares stretch of the particles'
            // horizontal offsets from the axis against their initial ones.
            let height = mean_over(sim, &top, |x, _| x.y) - mean_over(sim, &bottom, |x, _| x.y);
            let cx = mean_over(sim, &all, |x, _| x.x);
            let cz = mean_over(sim, &all, |x, _| x.z);
            let cross = mean_over(sim, &all, |x, x0| (x.x - cx) * x0.x + (x.z - cz) * x0.z);
            let square = mean_over(sim, &all, |_, x0| x0.x * x0.x + x0.z * x0.z);
            sums.0 += height / (hi - lo) - 1.0;
            sums.1 += cross / square - 1.0;
            sums.2 += 1;
        }
    })?;
    Ok(Standing {
        axial: sums.0 / sums.2 as f64,
        lateral: sums.1 / sums.2 as f64,
        particles: all.len(),
    })
}

pub fn run(ctx: &CaseContext) -> Result<CaseOutcome, CliError> {
    let r = ctx.resolution.radius(0.01, 0.005);
    // The implicit elasticity damps the beam's first mode (2.3 Hz at 2e7 Pa,
    // Euler-Bernoulli: f = 1.875² / (2π) √(E I / (ρ A L⁴))) by
    // (1 + ω² Δt²)^(-1/2) per step; at 5 ms its amplitude falls to about a
    // third in 4 s (measured), and the mean over the whole cycles of the
    // last two seconds removes the rest.
    let dt = 5e-3;
    let (end, window) = (4.0, 2.0);
    let b = THICK;
    let area = b * THICK;
    let inertia = b * THICK.powi(3) / 12.0;
    let q = RHO * G * area;
    // The tip layer's centre lies r inside the tip.
    let x_tip = LENGTH - r;
    let bends: Vec<Bending> = E_BEAMS
        .iter()
        .map(|&e| beam(r, dt, e, end, window))
        .collect::<Result<_, _>>()?;
    let exact: Vec<f64> = E_BEAMS
        .iter()
        .map(|&e| euler_bernoulli(q, LENGTH, e, inertia, x_tip))
        .collect();
    let block = standing(r, 1e-3, 2.0, 0.5)?;
    let tol = ctx.resolution.pick(0.10, 0.10);
    let mut checks: Vec<Check> = E_BEAMS
        .iter()
        .zip(&bends)
        .zip(&exact)
        .map(|((e, m), x)| {
            Check::new(
                format!("tip deflection, E = {e:.0e} Pa, mean over the cycles of {window} s"),
                m.mean,
                *x,
                Tolerance::Relative(tol),
                "m",
            )
        })
        .collect();
    checks.push(Check::new(
        format!(
            "deflection ratio E {:.0e} / E {:.0e}",
            E_BEAMS[0], E_BEAMS[1]
        ),
        bends[0].mean / bends[1].mean,
        E_BEAMS[1] / E_BEAMS[0],
        Tolerance::Relative(0.03),
        "",
    ));
    checks.push(Check::new(
        "Poisson's ratio -ε_lateral / ε_axial of the standing block",
        -block.lateral / block.axial,
        POISSON,
        Tolerance::Relative(tol),
        "",
    ));
    checks.push(Check::new(
        "mean axial strain of the standing block",
        block.axial,
        -RHO * G * BLOCK_H / (2.0 * E_BLOCK),
        Tolerance::Relative(tol),
        "",
    ));
    let n_curve = 40;
    let curve = |e: f64| -> Vec<(f64, f64)> {
        (0..=n_curve)
            .map(|k| {
                let t = end * k as f64 / n_curve as f64;
                (t, euler_bernoulli(q, LENGTH, e, inertia, x_tip))
            })
            .collect()
    };
    let plots = vec![Plot {
        title: format!("Cantilever tip deflection, r = {} cm", r * 100.0),
        x_label: "time (s)".into(),
        y_label: "tip deflection (m)".into(),
        series: vec![
            Series::line(format!("E {:.0e}", E_BEAMS[0]), bends[0].history.clone()),
            Series::line(format!("E {:.0e}", E_BEAMS[1]), bends[1].history.clone()),
            Series::line("Euler-Bernoulli", curve(E_BEAMS[0])),
            Series::line("Euler-Bernoulli ", curve(E_BEAMS[1])),
        ],
    }];
    let notes = vec![
        format!(
            "beam: {} solid particles (r = {r} m), {LENGTH} m free from the clamp's face, \
             {THICK} x {THICK} m cross-section, the {CLAMP} m behind the face fixed \
             (fixedBoxMin/Max), ρ⁰ {RHO} kg/m³, ν {POISSON}, φ {POROSITY} with isCompressible, no \
             fluid; Δt {dt} s, run to {end} s, the tip layer's mean downward displacement \
             averaged over the whole cycles of the last {window} s against w(L - r) of Euler-Bernoulli with \
             q = ρ⁰ g A, I = b t³/12 (the shear deflection of Timoshenko's beam adds about 1 %)",
            bends[0].particles
        ),
        format!(
            "standing block: {} particles, {BLOCK_W} x {BLOCK_H} x {BLOCK_W} m on the floor \
             (no friction), E {E_BLOCK} Pa, Δt 1 ms, strains averaged over 1.5-2 s: axial from \
             the top and bottom layers' distance, lateral the least-squares stretch of the \
             horizontal offsets from the axis; under its own weight σ_yy = -ρ g (H - y) and \
             ε_lat = -ν ε_yy at every height, so their means have the ratio -ν",
            block.particles
        ),
    ];
    Ok(CaseOutcome {
        checks,
        plots,
        notes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cycle_mean_of_a_damped_oscillation_is_its_centre() {
        // 0.3 + e^(-t/2) sin(2π t / 0.45), sampled every 0.01 s for 4 s.
        let samples: Vec<(f64, f64)> = (0..=400)
            .map(|k| {
                let t = 0.01 * k as f64;
                let y = 0.3 + (-t / 2.0).exp() * (2.0 * std::f64::consts::PI * t / 0.45).sin();
                (t, y)
            })
            .collect();
        assert!((cycle_mean(&samples, 2.0) - 0.3).abs() < 0.01);
    }
}
