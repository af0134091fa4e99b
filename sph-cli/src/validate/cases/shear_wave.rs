//! Decaying shear wave: the fluid's bulk viscosity alone, with no wall.
//! A weightless block of water moves with `u_y = U cos(k x)`, `k = 2π/L`
//! over its length `L` in x. The field is divergence free, so no pressure
//! acts, and it solves the Stokes equations exactly as `U e^{-ν k² t}
//! cos(k x)` with stress-free faces at `x = ±L/2` (`∂u_y/∂x = 0` there).
//! Backward Euler, which the implicit viscosity solve is, turns the decay
//! into `A_{n+1} = A_n / (1 + ν k² Δt)` a step, so the viscosity the
//! particles act with is measured exactly from two amplitudes:
//! `ν_eff = (A_n/A_{n+1} - 1) / (k² Δt)`. The amplitude is the projection
//! of `u_y` on `cos(k x)` over the particles farther than `h` from the
//! faces across the flow (they have all their neighbours) and `L` from
//! the faces at either end.

use super::super::scene::{advance, block, configuration, simulation, world};
use super::super::{CaseContext, CaseOutcome, Check, Plot, Series, Tolerance};
use crate::error::CliError;
use nalgebra::Vector3;
use serde_json::json;
use sph_core::kernel::CubicKernel;
use sph_solve::Simulation;
use sph_solve::ViscosityOperator;

const NU: f64 = 0.01;
/// The block's length in x (m): one wavelength.
const L: f64 = 0.2;
/// Its size across (m), in z.
const W: f64 = 0.1;
/// Its height (m), along the flow: the flow runs through the faces at
/// either end, which push back; measured at least `L` from them, that push
/// has decayed as `e^{-k L}` (a harmonic pressure of wavenumber `k`).
const H: f64 = 3.0 * L;
/// The initial amplitude (m/s): small, so that particles move far less
/// than their spacing and advection is negligible.
const U: f64 = 0.01;
const DT: f64 = 1e-3;

/// What the viscosity operator (docs/model.md §3) gives for this wave on
/// the particles' sampling lattice, over its exact `-ν k²`: the kernel sum
/// at a particle with every neighbour on the cubic lattice of spacing 2r,
/// computed here by brute force over the lattice. Weiler 2018
/// (`d = 2 (3 + 2) = 10`, the pair term along `x_ij`) is below 1 because
/// the kernel's support holds two spacings: it weighs a pair by the
/// neighbour set's fourth moment, and the shear reaches a particle through
/// few neighbours off its own lattice plane. Morris 1997 (the pair term
/// along `v_ij`) weighs it by the second moment, which the lattice holds
/// as the continuum does.
pub fn lattice_factor(r: f64, operator: ViscosityOperator) -> f64 {
    let (h, s) = (4.0 * r, 2.0 * r);
    let kernel = CubicKernel::new(h);
    let k = wavenumber();
    let n = (h / s).ceil() as i32;
    let sites = || {
        (-n..=n).flat_map(move |a| {
            (-n..=n)
                .flat_map(move |b| (-n..=n).map(move |c| Vector3::new(a, b, c).cast::<f64>() * s))
        })
    };
    let volume = s * s * s;
    let density: f64 = sites().map(|x| volume * kernel.w(x.norm())).sum();
    // Particle i at x_i = (x0, 0, 0) with u_y = cos(k x); x_j = x_i - x_ij.
    let x0 = 0.3 * s;
    let laplacian: f64 = sites()
        .map(|x_ij| {
            let u_ij = (k * x0).cos() - (k * (x0 - x_ij.x)).cos();
            let regularised = x_ij.norm_squared() + 0.01 * h * h;
            let grad = kernel.grad(&x_ij);
            let term = match operator {
                ViscosityOperator::Weiler2018 => 10.0 * u_ij * x_ij.y / regularised * grad.y,
                ViscosityOperator::Morris1997 => 2.0 * u_ij * x_ij.dot(&grad) / regularised,
            };
            volume / (density * density) * term
        })
        .sum();
    laplacian / (-k * k * (k * x0).cos())
}

fn wavenumber() -> f64 {
    2.0 * std::f64::consts::PI / L
}

/// The mode's amplitude over the particles away from the faces (module doc).
fn amplitude(sim: &Simulation, h: f64) -> f64 {
    let set = &sim.particles.dynamic;
    let k = wavenumber();
    let (mut uc, mut cc) = (0.0, 0.0);
    for (x, v) in set.position[..sim.particles.n_fluid]
        .iter()
        .zip(&set.velocity)
    {
        let inside = x.x.abs() < 0.5 * L - h
            && (x.y - 0.5 * H).abs() < 0.5 * H - L
            && x.z.abs() < 0.5 * W - h;
        if inside {
            let c = (k * x.x).cos();
            uc += v.y * c;
            cc += c * c;
        }
    }
    uc / cc
}

/// A measured decay: the viscosity the particles act with (m²/s), the
/// amplitude after every step and the number of particles.
pub struct Decay {
    pub nu_eff: f64,
    pub amplitudes: Vec<(f64, f64)>,
    pub particles: usize,
}

/// The shear wave's decay at particle radius `r` (m) and viscosity `nu`
/// (m²/s) with the viscosity operator `operator`.
pub fn decay(r: f64, nu: f64, operator: ViscosityOperator) -> Result<Decay, CliError> {
    let h = 4.0 * r;
    let mut configuration = configuration(r, DT, 0.01);
    configuration["gravitation"] = json!([0.0, 0.0, 0.0]);
    let scene = json!({
        "Configuration": configuration,
        "Materials": [{ "id": "water", "density0": 1000.0,
            "PIISPH": { "viscosity": nu, "viscosityOperator": operator.name() } }],
        "FluidBlocks": [block("water", [-0.5 * L - r, -r, -0.5 * W - r], [0.5 * L + r, H + r, 0.5 * W + r])]
    });
    let mut sim = simulation(world("shear-wave", &scene)?);
    let k = wavenumber();
    let particles = sim.particles.n_fluid;
    let set = &mut sim.particles.dynamic;
    for i in 0..particles {
        set.velocity[i].y = U * (k * set.position[i].x).cos();
    }
    // The first e-folding time's fifth.
    let end = 0.2 / (nu * k * k);
    let mut amplitudes = vec![(0.0, amplitude(&sim, h))];
    advance(&mut sim, end, |sim| {
        amplitudes.push((sim.time, amplitude(sim, h)))
    })?;
    let steps = amplitudes.len() - 1;
    let (a0, an) = (amplitudes[0].1, amplitudes[steps].1);
    // The mean rate over the window: A_n = A_0 (1 + ν k² Δt)^-n.
    let nu_eff = ((a0 / an).powf(1.0 / steps as f64) - 1.0) / (k * k * DT);
    Ok(Decay {
        nu_eff,
        amplitudes,
        particles,
    })
}

pub fn run(ctx: &CaseContext) -> Result<CaseOutcome, CliError> {
    let r = ctx.resolution.radius(0.005, 0.0025);
    let weiler = decay(r, NU, ViscosityOperator::Weiler2018)?;
    let morris = decay(r, NU, ViscosityOperator::Morris1997)?;
    let lattice = [
        lattice_factor(r, ViscosityOperator::Weiler2018),
        lattice_factor(r, ViscosityOperator::Morris1997),
    ];
    let checks = vec![
        Check::new(
            "bulk viscosity ν_eff / ν, Weiler 2018 (the default operator)",
            weiler.nu_eff / NU,
            1.0,
            Tolerance::Relative(0.05),
            "",
        ),
        Check::new(
            "ν_eff / the operator's value on the lattice, Weiler 2018",
            weiler.nu_eff / (lattice[0] * NU),
            1.0,
            Tolerance::Relative(0.02),
            "",
        ),
        Check::new(
            "bulk viscosity ν_eff / ν, Morris 1997",
            morris.nu_eff / NU,
            1.0,
            Tolerance::Relative(0.05),
            "",
        ),
        Check::new(
            "ν_eff / the operator's value on the lattice, Morris 1997",
            morris.nu_eff / (lattice[1] * NU),
            1.0,
            Tolerance::Relative(0.02),
            "",
        ),
    ];
    let k = wavenumber();
    let a0 = weiler.amplitudes[0].1;
    let exact: Vec<(f64, f64)> = weiler
        .amplitudes
        .iter()
        .enumerate()
        .map(|(n, &(t, _))| (t, a0 * (1.0 + NU * k * k * DT).powi(-(n as i32))))
        .collect();
    let steps = weiler.amplitudes.len() - 1;
    let nf = weiler.particles;
    let plots = vec![Plot {
        title: format!(
            "Shear wave amplitude away from the faces, r = {:.2} mm",
            r * 1e3
        ),
        x_label: "t (s)".into(),
        y_label: "amplitude (m/s)".into(),
        series: vec![
            Series::points("Weiler 2018", weiler.amplitudes),
            Series::points("Morris 1997", morris.amplitudes),
            Series::line("exact (backward Euler)", exact),
        ],
    }];
    let notes = vec![
        format!(
            "{nf} particles (r = {:.2} mm): a weightless {L} × {H:.2} × {W} m block of water \
         (ν = {NU} m²/s), u_y = {U} cos(2π x/{L}) m/s at t = 0, Δt {DT} s, {steps} steps; \
         the viscosity the particles act with is {:.5} m²/s (Weiler 2018) and {:.5} m²/s \
         (Morris 1997)",
            r * 1e3,
            weiler.nu_eff,
            morris.nu_eff
        ),
        format!(
            "on the sampling lattice the operators give {:.4} (Weiler 2018) and {:.4} \
         (Morris 1997) of the exact -ν k² (brute-force kernel sums, `lattice_factor`): \
         the measured decays are the operators', and Weiler's at two spacings of \
         support is short of ν",
            lattice[0], lattice[1]
        ),
    ];
    Ok(CaseOutcome {
        checks,
        plots,
        notes,
    })
}
