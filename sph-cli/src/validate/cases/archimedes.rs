//! Archimedes: a porous elastic block floats in a water tank; once it rests,
//! the submerged fraction of its height is the ratio of its weight to the
//! buoyancy of its solid phase.
//!
//! The exact fraction in the model's continuum (MODEL.md §2-§4): the block
//! weighs `ρ⁰_s V g` (`ρ⁰_s` the volume-averaged density of the solid
//! material). The fluid particles inside the pores fill the fraction `φ`
//! of the volume (their density counts the solid's `1 - φ`, §2), so the
//! fluid-fluid pressure sum there is `φ ∇p` and pore water at rest needs
//! `∇p = ρ_w g / φ`. The buoyancy term `-Σ_j m_j (1-φ) V⁰ p̃_j ∇W_sj`
//! (§3) is then `-(1-φ) V⁰ φ ∇p = (1-φ) ρ_w g V⁰` on each submerged solid
//! particle: the water lifts the solid phase only, its pores' water carries
//! its own weight. At rest `ρ⁰_s V g = (1-φ) ρ_w g V_sub`, so for a block of
//! uniform cross-section the submerged fraction of its height is
//! `ρ⁰_s / ((1-φ) ρ_w)`, the solid phase's density over the water's.

use super::super::scene::{
    advance, block, centred_block, configuration, container, simulation, world,
};
use super::super::{CaseContext, CaseOutcome, Check, Plot, Series, Tolerance};
use crate::error::CliError;
use serde_json::json;
use sph_solve::Simulation;
use std::collections::HashSet;

const RHO_W: f64 = 1000.0;
const G: f64 = 9.81;
/// Volume-averaged density of the block (kg/m³).
const RHO_S: f64 = 300.0;
const POROSITY: f64 = 0.4;
/// Block width and depth (m) and height (m): wide enough to float upright
/// (a flat box is stable when `W²/H² > 6 f (1 - f)`, 1.5 at f = 0.5).
const BLOCK_W: f64 = 0.24;
const BLOCK_H: f64 = 0.12;
const TANK: f64 = 0.4;
const WATER: f64 = 0.2;
/// The two starts: the fraction of the block's height below the water
/// block's upper end at t = 0, below and above the expected equilibrium.
const STARTS: [f64; 2] = [0.35, 0.65];

/// One sample of a floating run: the block's outline (its outermost
/// particle centres ± r in x and z; the mean height of its lowest and
/// highest layer of t = 0, followed by id, ∓ r in y), the water surface away
/// from it and the water inside the outline.
struct Levels {
    bottom: f64,
    top: f64,
    surface: f64,
    /// The outline's horizontal area (m²).
    footprint: f64,
    /// Water particles inside the outline below and above the surface.
    pore_water_below: usize,
    pore_water_above: usize,
    /// Mean pressure (Pa) of the water inside the outline within 2r of its
    /// bottom.
    bottom_pore_pressure: f64,
}

impl Levels {
    /// The submerged fraction of the height.
    fn fraction(&self) -> f64 {
        (self.surface - self.bottom) / (self.top - self.bottom)
    }

    /// The water inside the outline as a fraction of the outline's volume
    /// below the surface (flooded pores: `φ`).
    fn water_below_fraction(&self, v0: f64) -> f64 {
        self.pore_water_below as f64 * v0 / (self.footprint * (self.surface - self.bottom))
    }

    /// The same above the surface (drained pores: 0).
    fn water_above_fraction(&self, v0: f64) -> f64 {
        self.pore_water_above as f64 * v0 / (self.footprint * (self.top - self.surface))
    }

    /// The weight (N) of the block and of the water inside its outline.
    fn weight(&self, v0: f64, solid: usize) -> f64 {
        let water = (self.pore_water_below + self.pore_water_above) as f64 * v0;
        (RHO_S * v0 * solid as f64 + RHO_W * water) * G
    }

    /// The submerged fraction at which the water the outline displaces
    /// weighs as much as the block and the water inside it: Archimedes for
    /// the block with the water its pores hold. With the pores below the
    /// surface holding `φ` of their volume and those above dry it is
    /// `ρ⁰_s / ((1 - φ) ρ_w)`.
    fn balance(&self, v0: f64, solid: usize) -> f64 {
        self.weight(v0, solid) / (RHO_W * G * self.footprint * (self.top - self.bottom))
    }

    /// The block's and its pore water's weight over the weight of the water
    /// the outline displaces below the surface: the lift of the water around
    /// them, at rest, in units of Archimedes' (1 in the continuum).
    fn lift_ratio(&self, v0: f64, solid: usize) -> f64 {
        self.balance(v0, solid) / self.fraction()
    }

    /// [`Levels::bottom_pore_pressure`] over `ρ_w g d` at the bottom's depth
    /// (the model's static balance in flooded pores: `1/φ`).
    fn bottom_pore_pressure_ratio(&self) -> f64 {
        self.bottom_pore_pressure / (RHO_W * G * (self.surface - self.bottom))
    }
}

fn levels(sim: &Simulation, bottom_ids: &HashSet<u32>, top_ids: &HashSet<u32>) -> Levels {
    let r = sim.particle_radius;
    let set = &sim.particles.dynamic;
    let nf = sim.particles.n_fluid;
    let mean_y = |ids: &HashSet<u32>| {
        let (s, n) = (nf..set.len())
            .filter(|&k| ids.contains(&set.id[k]))
            .fold((0.0, 0usize), |(s, n), k| (s + set.position[k].y, n + 1));
        s / n as f64
    };
    // The top particle of each column of water more than 4r outside the
    // block's footprint, plus r, averaged.
    let mut columns = std::collections::HashMap::<(i64, i64), f64>::new();
    let clear = 0.5 * BLOCK_W + 4.0 * r;
    for x in &set.position[..nf] {
        if x.x.abs() < clear && x.z.abs() < clear {
            continue;
        }
        let key = (
            (x.x / (2.0 * r)).round() as i64,
            (x.z / (2.0 * r)).round() as i64,
        );
        let top = columns.entry(key).or_insert(f64::MIN);
        *top = top.max(x.y);
    }
    let (bottom, top) = (mean_y(bottom_ids) - r, mean_y(top_ids) + r);
    let surface = columns.values().sum::<f64>() / columns.len() as f64 + r;
    let span = |axis: usize| {
        set.position[nf..]
            .iter()
            .map(|p| p[axis])
            .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)))
    };
    let ((x0, x1), (z0, z1)) = (span(0), span(2));
    let inside = |k: &usize| {
        let p = &set.position[*k];
        p.x > x0 - r && p.x < x1 + r && p.z > z0 - r && p.z < z1 + r && p.y > bottom && p.y < top
    };
    let pore: Vec<usize> = (0..nf).filter(inside).collect();
    let below = pore
        .iter()
        .filter(|&&k| set.position[k].y < surface)
        .count();
    let at_bottom: Vec<f64> = pore
        .iter()
        .filter(|&&k| set.position[k].y < bottom + 2.0 * r)
        .map(|&k| sim.pressure_pa(k))
        .collect();
    Levels {
        bottom,
        top,
        surface,
        footprint: (x1 - x0 + 2.0 * r) * (z1 - z0 + 2.0 * r),
        pore_water_below: below,
        pore_water_above: pore.len() - below,
        bottom_pore_pressure: at_bottom.iter().sum::<f64>() / at_bottom.len().max(1) as f64,
    }
}

/// One floating run: its samples every 0.05 s and the particle counts.
struct Float {
    samples: Vec<(f64, Levels)>,
    fluid: usize,
    solid: usize,
}

impl Float {
    /// The mean of `f` over the samples from `from` s on.
    fn mean_from(&self, from: f64, f: impl Fn(&Levels) -> f64) -> f64 {
        let late: Vec<f64> = self
            .samples
            .iter()
            .filter(|(t, _)| *t >= from - 1e-9)
            .map(|(_, l)| f(l))
            .collect();
        late.iter().sum::<f64>() / late.len() as f64
    }

    fn series(&self, f: impl Fn(&Levels) -> f64) -> Vec<(f64, f64)> {
        self.samples.iter().map(|(t, l)| (*t, f(l))).collect()
    }
}

fn float(r: f64, dt: f64, f0: f64, end: f64) -> Result<Float, CliError> {
    let nw = (BLOCK_W / (2.0 * r)).round() as usize;
    let nh = (BLOCK_H / (2.0 * r)).round() as usize;
    // The water block fills the tank to WATER, the block's pores included:
    // the water sampled there is pushed out gently (the compression
    // allowance of a block sampled inside a porous solid), so that the pores
    // below the surface start flooded.
    let floating = centred_block(
        "solid",
        [0.0, WATER - f0 * BLOCK_H + nh as f64 * r, 0.0],
        [nw, nh, nw],
        r,
    );
    let h = 0.5 * TANK;
    // Porous drag 1 Pa s (scenes/buoyancy).
    let mut config = configuration(r, dt, 0.05);
    config["PIISPH"]["drag"] = json!(1.0);
    let scene = json!({
        "Configuration": config,
        "Materials": [
            { "id": "water", "density0": RHO_W, "PIISPH": { "viscosity": 0.02 } },
            {
                "id": "solid",
                "density0": RHO_S,
                "viscosityMethod": 1,
                "Standard viscosity": { "viscosity": 0.01, "viscosityBoundary": 0.1 },
                "PIISPH": {
                    "isFluid": false,
                    "porosity": POROSITY,
                    "youngsModulus": 5e5,
                    "poissonsRatio": 0.33
                }
            }
        ],
        "RigidBodies": [container([-h, 0.0, -h], [h, 2.0 * WATER + BLOCK_H, h])],
        "FluidBlocks": [
            block("water", [-h + r, r, -h + r], [h - r, WATER, h - r]),
            floating
        ]
    });
    let mut sim = simulation(world("archimedes", &scene)?);
    let nf = sim.particles.n_fluid;
    let set = &sim.particles.dynamic;
    let layer = |y: f64| -> HashSet<u32> {
        (nf..set.len())
            .filter(|&k| (set.position[k].y - y).abs() < 0.5 * r)
            .map(|k| set.id[k])
            .collect()
    };
    let ys = set.position[nf..].iter().map(|p| p.y);
    let (lo, hi) = ys.fold((f64::MAX, f64::MIN), |(a, b), y| (a.min(y), b.max(y)));
    let (bottom_ids, top_ids) = (layer(lo), layer(hi));
    let solid = set.len() - nf;
    let mut samples = Vec::new();
    let mut next = 0.05;
    advance(&mut sim, end, |sim| {
        if sim.time >= next - 1e-9 {
            next += 0.05;
            samples.push((sim.time, levels(sim, &bottom_ids, &top_ids)));
        }
    })?;
    Ok(Float {
        samples,
        fluid: nf,
        solid,
    })
}

pub fn run(ctx: &CaseContext) -> Result<CaseOutcome, CliError> {
    let r = ctx.resolution.radius(0.012, 0.0075);
    let dt = 2e-3;
    let (end, window) = (1.5, 0.5);
    let runs: Vec<Float> = STARTS
        .iter()
        .map(|&f0| float(r, dt, f0, end))
        .collect::<Result<_, _>>()?;
    let exact = RHO_S / ((1.0 - POROSITY) * RHO_W);
    let from = end - window;
    let v0 = (2.0 * r).powi(3);
    let checks: Vec<Check> = STARTS
        .iter()
        .zip(&runs)
        .map(|(f0, run)| {
            Check::new(
                format!("submerged fraction from a start at {f0}, mean over t ≥ {from} s"),
                run.mean_from(from, Levels::fraction),
                exact,
                Tolerance::Absolute(0.02),
                "",
            )
        })
        .collect();
    let mut series: Vec<Series> = STARTS
        .iter()
        .zip(&runs)
        .map(|(f0, run)| Series::line(format!("start {f0}"), run.series(Levels::fraction)))
        .collect();
    for (f0, run) in STARTS.iter().zip(&runs) {
        series.push(Series::points(
            format!("{f0}: with its pore water"),
            run.series(|l| l.balance(v0, run.solid)),
        ));
    }
    series.push(Series::line(
        "rho_s / ((1 - phi) rho_w)",
        vec![(0.0, exact), (end, exact)],
    ));
    series.push(Series::line(
        "rho_s / rho_w",
        vec![(0.0, RHO_S / RHO_W), (end, RHO_S / RHO_W)],
    ));
    let plots = vec![Plot {
        title: format!("Floating porous block, r = {} cm", r * 100.0),
        x_label: "time (s)".into(),
        y_label: "submerged fraction of the height".into(),
        series,
    }];
    let mut notes = vec![
        format!(
            "{} water / {} solid particles (r = {r} m): a {BLOCK_W} x {BLOCK_H} x {BLOCK_W} m \
             porous block (φ {POROSITY}, ρ⁰_s {RHO_S} kg/m³, E 500 kPa, ν 0.33, explicit solid \
             viscosity 0.01 / 0.1 m²/s as scenes/buoyancy) in {WATER} m of water (ν 0.02 m²/s) \
             in a {TANK} x {} x {TANK} m tank, started with the fractions {STARTS:?} of its \
             height below the water block's top and its pores there flooded; drag 1 Pa s, Δt \
             {dt} s, pressure tolerance 0.05 %, run to {end} s",
            runs[0].fluid,
            runs[0].solid,
            2.0 * WATER + BLOCK_H
        ),
        "fraction (surface - bottom) / (top - bottom): bottom and top are the mean height of \
         the block's lowest and highest layer of t = 0 ∓ r, the surface the mean top of the \
         water columns more than 4r outside the block's footprint + r, every 0.05 s"
            .into(),
        format!(
            "ρ⁰_s / ρ_w = {:.3} is the fraction of a body whose whole submerged volume displaces \
             water (pores kept dry)",
            RHO_S / RHO_W
        ),
    ];
    notes.push(
        "the dots: the fraction at which the water the block's outline displaces would weigh \
         as much as the block and the water inside the outline (Archimedes for the block with \
         the water its pores hold); the block rests at that fraction divided by the lift \
         ratio below, the lift of the water around it in units of Archimedes' \
         (docs/validation.md, the Archimedes case)"
            .into(),
    );
    for (f0, run) in STARTS.iter().zip(&runs) {
        let last = &run.samples.last().expect("a run of 1.5 s has samples").1;
        notes.push(format!(
            "start {f0}, means over t ≥ {from} s: water inside the outline {:.3} of its \
             submerged volume (φ {POROSITY}) and {:.3} of the part above; fraction with that \
             water {:.3}; lift ratio {:.3}; pressure of the pore water within 2r of the bottom \
             {:.2} ρ_w g d (the static balance 1/φ = {:.1}); at {end} s bottom {:.4} m, top \
             {:.4} m, surface {:.4} m",
            run.mean_from(from, |l| l.water_below_fraction(v0)),
            run.mean_from(from, |l| l.water_above_fraction(v0)),
            run.mean_from(from, |l| l.balance(v0, run.solid)),
            run.mean_from(from, |l| l.lift_ratio(v0, run.solid)),
            run.mean_from(from, Levels::bottom_pore_pressure_ratio),
            1.0 / POROSITY,
            last.bottom,
            last.top,
            last.surface
        ));
    }
    Ok(CaseOutcome {
        checks,
        plots,
        notes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 0.2 × 0.1 × 0.2 m block of 500 particles (r = 1 cm) half under
    /// water, its pores below the surface holding `φ` of their volume and
    /// those above dry: the continuum's floating state, so the fraction
    /// with its pore water is Archimedes' and the lift ratio 1.
    #[test]
    fn flooded_pores_below_dry_above_float_at_the_solid_phases_density_ratio() {
        let v0 = 0.02f64.powi(3);
        let (footprint, height) = (0.04, 0.1);
        let solid = (footprint * height / v0).round() as usize;
        let flooded = (POROSITY * footprint * 0.5 * height / v0).round() as usize;
        let l = Levels {
            bottom: 0.2,
            top: 0.2 + height,
            surface: 0.2 + 0.5 * height,
            footprint,
            pore_water_below: flooded,
            pore_water_above: 0,
            bottom_pore_pressure: RHO_W * G * 0.5 * height / POROSITY,
        };
        let exact = RHO_S / ((1.0 - POROSITY) * RHO_W);
        assert!((l.fraction() - 0.5).abs() < 1e-12);
        assert!((l.water_below_fraction(v0) - POROSITY).abs() < 1e-12);
        assert_eq!(l.water_above_fraction(v0), 0.0);
        assert!(
            (l.balance(v0, solid) - exact).abs() < 1e-12,
            "{}",
            l.balance(v0, solid)
        );
        assert!((l.lift_ratio(v0, solid) - 1.0).abs() < 1e-12);
        assert!((l.bottom_pore_pressure_ratio() - 1.0 / POROSITY).abs() < 1e-12);
    }
}
