//! Laminar flow down a square duct: viscous water falls between four
//! walls, and once the profile has developed (after a few `a²/ν`) every
//! slice carries its weight by wall friction alone. The velocity is then
//! the exact solution of `μ ∇²u = -ρ g` with `u = 0` on the walls (White,
//! Viscous Fluid Flow, 3rd ed., Eq. 3-48):
//! `u(x, z) = 16 ρ g b²/(μ π³) Σ_{n odd} (-1)^((n-1)/2) [1 - cosh(nπz/2b)/cosh(nπ/2)] cos(nπx/2b)/n³`
//! for the square `-b ≤ x, z ≤ b`. The no-slip wall is the fluid–wall
//! viscosity (`boundaryViscosity` = ν) with the wall's velocity mirrored.
//! The exact speed scales as 1/ν, so the case also compares at the
//! viscosity the bulk acts with (the shear wave at the same r): that
//! ratio is the wall's share of the error.

use super::super::scene::{advance, block, configuration, container, simulation, world};
use super::super::{CaseContext, CaseOutcome, Check, Plot, Series, Tolerance};
use super::shear_wave;
use crate::error::CliError;
use serde_json::json;
use sph_solve::ViscosityOperator;

const NU: f64 = 0.05;
const G: f64 = 9.81;
/// Half the duct's width in m.
const B: f64 = 0.05;

/// The exact speed (down the duct) at `(x, z)`, White Eq. 3-48 with 40 odd terms.
pub fn exact_speed(x: f64, z: f64) -> f64 {
    let pi = std::f64::consts::PI;
    let mut sum = 0.0;
    for k in 0..40 {
        let n = (2 * k + 1) as f64;
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        let arg = n * pi / 2.0;
        // cosh(arg z/b)/cosh(arg) without overflow for large n.
        let ratio = ((arg * (z.abs() / B - 1.0)).exp() + (-arg * (z.abs() / B + 1.0)).exp())
            / (1.0 + (-2.0 * arg).exp());
        sum += sign * (1.0 - ratio) * (n * pi * x / (2.0 * B)).cos() / (n * n * n);
    }
    16.0 * G * B * B / (NU * pi.powi(3)) * sum
}

/// One developed duct flow: the mean and centreline speeds over the exact
/// ones, the profile across the middle at the end, and the bulk's
/// viscosity (the shear wave at the same r and operator).
struct Flow {
    ratio: f64,
    centre_ratio: f64,
    profile: Vec<(f64, f64)>,
    nu_eff: f64,
    particles: usize,
    samples: usize,
}

/// Developed after ~10 diffusion times of the slowest mode, (2b/π)²/ν = 0.02 s.
const WINDOW: (f64, f64) = (0.2, 0.3);

fn flow(r: f64, operator: ViscosityOperator) -> Result<Flow, CliError> {
    let (bottom, height) = (0.6, HEIGHT);
    let scene = json!({
        "Configuration": configuration(r, 5e-4, 0.05),
        "Materials": [{ "id": "water", "density0": 1000.0,
            "PIISPH": { "viscosity": NU, "boundaryViscosity": NU,
                        "viscosityOperator": operator.name() } }],
        "RigidBodies": [container([-B, 0.0, -B], [B, 1.0, B])],
        "FluidBlocks": [block("water", [-B, bottom, -B], [B, bottom + height, B])]
    });
    let mut sim = simulation(world("duct", &scene)?);
    let (from, to) = WINDOW;
    let (mut measured, mut exact) = (0.0, 0.0);
    let mut centre = (0.0, 0.0);
    let mut samples = 0usize;
    let mut profile: Vec<(f64, f64)> = Vec::new();
    advance(&mut sim, to, |sim| {
        if sim.time < from {
            return;
        }
        let set = &sim.particles.dynamic;
        let nf = sim.particles.n_fluid;
        let ys = set.position[..nf].iter().map(|x| x.y);
        let (lo, hi) = ys.fold((f64::MAX, f64::MIN), |(lo, hi), y| (lo.min(y), hi.max(y)));
        // The middle third of the column: away from its free ends.
        let third = (hi - lo) / 3.0;
        for k in 0..nf {
            let x = set.position[k];
            if x.y < lo + third || x.y > hi - third {
                continue;
            }
            let u = exact_speed(x.x, x.z);
            measured += -set.velocity[k].y;
            exact += u;
            if x.x.abs() < r && x.z.abs() < r {
                centre.0 += -set.velocity[k].y;
                centre.1 += u;
            }
            if sim.time >= to - 1e-9 && x.z.abs() < r {
                profile.push((x.x, -set.velocity[k].y));
            }
        }
        samples += 1;
    })?;
    Ok(Flow {
        ratio: measured / exact,
        centre_ratio: centre.0 / centre.1,
        profile,
        nu_eff: shear_wave::decay(r, NU, operator)?.nu_eff,
        particles: sim.particles.n_fluid,
        samples,
    })
}

/// The column's height in m.
const HEIGHT: f64 = 0.3;

pub fn run(ctx: &CaseContext) -> Result<CaseOutcome, CliError> {
    let r = ctx.resolution.radius(0.005, 0.0025);
    let aim = || Tolerance::Relative(ctx.resolution.pick(0.10, 0.05));
    let mut checks = Vec::new();
    let mut flows = Vec::new();
    for operator in [ViscosityOperator::Weiler2018, ViscosityOperator::Morris1997] {
        let flow = flow(r, operator)?;
        let (name, label) = match operator {
            ViscosityOperator::Weiler2018 => ("Weiler 2018 (the default operator)", "Weiler 2018"),
            ViscosityOperator::Morris1997 => ("Morris 1997", "Morris 1997"),
        };
        // The exact speed scales as 1/ν: at the viscosity the bulk acts
        // with, what is left is the wall's error.
        let wall_ratio = flow.ratio * flow.nu_eff / NU;
        checks.push(Check::new(
            format!("mean speed / exact mean speed, {name}"),
            flow.ratio,
            1.0,
            aim(),
            "",
        ));
        checks.push(Check::new(
            format!("centreline speed / exact, {name}"),
            flow.centre_ratio,
            1.0,
            aim(),
            "",
        ));
        checks.push(Check::new(
            format!("mean speed / exact at the bulk's viscosity ν_eff, {name}"),
            wall_ratio,
            1.0,
            aim(),
            "",
        ));
        flows.push((name, label, flow));
    }
    let curve: Vec<(f64, f64)> = (0..=100)
        .map(|k| {
            let x = -B + 2.0 * B * k as f64 / 100.0;
            (x, exact_speed(x, 0.0))
        })
        .collect();
    let (from, to) = WINDOW;
    let mut series: Vec<Series> = flows
        .iter()
        .map(|(_, label, f)| Series::points(*label, f.profile.clone()))
        .collect();
    series.push(Series::line("exact (White Eq. 3-48)", curve));
    // The particles within r of the plane z = 0.
    let plots = vec![Plot {
        title: format!(
            "Square duct, profile within r of z = 0 at {to} s, r = {:.2} mm",
            r * 1e3
        ),
        x_label: "x (m)".into(),
        y_label: "speed down the duct (m/s)".into(),
        series,
    }];
    let mut notes = vec![format!(
        "{} particles (r = {:.2} mm): a {HEIGHT} m column of water (ν = {NU} m²/s, \
         boundaryViscosity = ν) in a {} m wide square duct, Δt 0.5 ms",
        flows[0].2.particles,
        r * 1e3,
        2.0 * B
    )];
    for (name, _, f) in &flows {
        notes.push(format!(
            "{name}: the bulk acts with ν_eff = {:.4} ν (the shear wave at the same r); \
             the exact speed scales as 1/ν, so the row at ν_eff is the wall's share",
            f.nu_eff / NU
        ));
    }
    notes.push(format!(
        "speeds summed over the middle third of the column in {} steps \
         between {from} and {to} s, against the exact solution at the same positions",
        flows[0].2.samples
    ));
    Ok(CaseOutcome {
        checks,
        plots,
        notes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The series vanishes on the walls, and its mean over the square is
    /// the square duct's `Q / (4 b²)` with `Q = 0.5623 (ρ g/μ) b⁴`, i.e.
    /// `0.1406 (g/ν) b²` (White, rectangular ducts, c/b = 1).
    #[test]
    fn exact_duct_flow_has_no_slip_walls_and_the_known_mean() {
        assert!(exact_speed(B, 0.3 * B).abs() < 1e-9);
        assert!(exact_speed(0.2 * B, -B).abs() < 1e-9);
        let n = 200;
        let mut mean = 0.0;
        for i in 0..n {
            for j in 0..n {
                let x = -B + (i as f64 + 0.5) * 2.0 * B / n as f64;
                let z = -B + (j as f64 + 0.5) * 2.0 * B / n as f64;
                mean += exact_speed(x, z) / (n * n) as f64;
            }
        }
        let expected = 0.1406 * G / NU * B * B;
        assert!(
            (mean / expected - 1.0).abs() < 2e-3,
            "{mean} against {expected}"
        );
    }
}
