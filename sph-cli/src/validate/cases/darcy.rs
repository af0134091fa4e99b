//! Darcy: water seeping through a fixed, saturated porous block (no pond
//! above it, free outflow below). In steady seepage the drag balances the
//! weight and the pressure force, supplement Eq. 23-25: `m_i (g + a^p_i) =
//! K_i v`, `K_i = Σ_s K_is` the drag law's pair coefficients (docs/model.md
//! §3), so the fluid seeps at `v_D = Σ_i m_i (g + a^p_i)_y / Σ_i K_i,yy` over
//! the seeping particles. Gravity and the last step's pressure acceleration
//! are known forces of the implicit solve, so its steady state is the drag
//! law's. Two runs show the orders that leave them out: with
//! `gravityAfterSolve` (the reference implementation's order) the speed is
//! `g Δt` above Darcy's; with `pressureInSolve: false` it is Darcy's speed
//! plus `-Δt a^p_y`, the first-order lag of a pressure acceleration that
//! comes after the drag solve.

use super::super::scene::{advance, block, configuration, container, world};
use super::super::{CaseContext, CaseOutcome, Check, Plot, Series, Tolerance};
use crate::error::CliError;
use serde_json::json;
use sph_core::particles::ParticleSet;
use sph_core::Matrix3;
use sph_solve::{Simulation, SimulationOptions};

const G: f64 = 9.81;
const POROSITY: f64 = 0.5;
/// Half the tank's width in m; the block spans it.
const HALF: f64 = 0.1;
/// The block's bottom and top in m.
const BLOCK: (f64, f64) = (0.3, 0.6);

/// The fluid particles inside the block away from its faces (by h) and the
/// walls: the seeping ones whose neighbourhoods are all pores.
fn seeping(sim: &Simulation) -> Vec<usize> {
    let h = 4.0 * sim.particle_radius;
    let set = &sim.particles.dynamic;
    (0..sim.particles.n_fluid)
        .filter(|&k| {
            let x = set.position[k];
            x.y > BLOCK.0 + h
                && x.y < BLOCK.1 - 2.0 * h
                && x.x.abs() < HALF - h
                && x.z.abs() < HALF - h
        })
        .collect()
}

/// For the particles `which` at the current state: their drag-weighted
/// downward speed `Σ_i K_i,yy v_i / Σ_i K_i,yy` and Darcy's law in the drag
/// law's terms (supplement Eq. 25), `Σ_i m_i (g - a_i,y) / Σ_i K_i,yy`, with
/// `a_i` the step's pressure acceleration and `K_i` the drag block's
/// diagonal (the operator's diagonal is `-K_i`). Weighting by `K_i` makes
/// both sides sums of forces, so particles that pass the solid lattice at
/// different speeds are compared as a whole.
fn speeds(sim: &mut Simulation, which: &[usize], dt: f64) -> (f64, f64, f64) {
    let pressure = sim
        .pressure_acceleration()
        .map(<[_]>::to_vec)
        .unwrap_or_default();
    let terms = sim.coupled_terms(dt);
    let mut diagonal = vec![Matrix3::zeros(); sim.particles.n_dynamic()];
    for b in terms.blocks().iter().filter(|b| b.name() == "drag") {
        b.add_diagonal(&mut diagonal);
    }
    let set = &sim.particles.dynamic;
    let push: f64 = which
        .iter()
        .map(|&k| set.mass[k] * (G - pressure.get(k).map_or(0.0, |a| a.y)))
        .sum();
    let drag: f64 = which.iter().map(|&k| -diagonal[k][(1, 1)]).sum();
    let flux: f64 = which
        .iter()
        .map(|&k| -diagonal[k][(1, 1)] * -set.velocity[k].y)
        .sum();
    let lag: f64 = which
        .iter()
        .map(|&k| -diagonal[k][(1, 1)] * -dt * pressure.get(k).map_or(0.0, |a| a.y))
        .sum();
    (flux / drag, push / drag, lag / drag)
}

/// What one seepage run measured (m/s, averaged over its window).
struct Seepage {
    /// The drag-weighted downward speed of the seeping particles.
    speed: f64,
    /// Darcy's speed in the drag law's terms.
    darcy: f64,
    /// `-Δt a^p_y` weighted alike. Where the pressure acceleration comes
    /// after the implicit drag solve (`pressureInSolve: false`), the
    /// time-discrete steady state of `(M + Δt K) v* = M v + Δt M g`,
    /// `v = v* + Δt a^p` is `K v = M (g + a^p) + Δt K a^p`: Darcy's speed
    /// plus this term.
    lag: f64,
    particles: usize,
}

/// Which known forces the non-pressure solve carries in its right-hand side.
#[derive(Clone, Copy, PartialEq)]
enum Order {
    /// Gravity and the last step's pressure acceleration (the default).
    Implicit,
    /// Gravity after the solve (`gravityAfterSolve`, the reference's order).
    GravityAfter,
    /// The pressure acceleration only after it (`pressureInSolve: false`).
    PressureAfter,
}

/// Drag-weighted downward speed of the seeping particles and Darcy's speed,
/// each averaged over the steps of `window`, for drag `mu`, step `dt` and
/// pressure tolerance `max_error` (%).
fn seep(
    r: f64,
    mu: f64,
    dt: f64,
    max_error: f64,
    order: Order,
    window: (f64, f64),
) -> Result<Seepage, CliError> {
    let mut config = configuration(r, dt, max_error);
    config["PIISPH"]["drag"] = json!(mu);
    config["gravityAfterSolve"] = json!(order == Order::GravityAfter);
    config["pressureInSolve"] = json!(order != Order::PressureAfter);
    let scene = json!({
        "Configuration": config,
        "Materials": [
            { "id": "water", "density0": 1000.0, "PIISPH": { "viscosity": 1e-3 } },
            { "id": "block", "density0": 1000.0 * (1.0 - POROSITY), "PIISPH": {
                "isFluid": false, "porosity": POROSITY, "youngsModulus": 1e6, "poissonsRatio": 0.3,
                "fixedBoxMin": [-1.0, -1.0, -1.0], "fixedBoxMax": [1.0, 1.0, 1.0] } }
        ],
        "RigidBodies": [container([-HALF, 0.0, -HALF], [HALF, 1.0, HALF])],
        "FluidBlocks": [
            block("block", [-HALF, BLOCK.0, -HALF], [HALF, BLOCK.1, HALF]),
            block("water", [-HALF + r, BLOCK.0 + r, -HALF + r], [HALF + r, BLOCK.1 + r, HALF + r])
        ]
    });
    let mut w = world("darcy", &scene)?;
    // The pores hold water at the porosity's volume fraction: every second
    // site of the water lattice (the centres of the solid lattice's cells).
    // The fluid's SPH density swings about 1 as it passes the solid lattice,
    // and the pressure that keeps it at 1 takes part in the balance: Darcy's
    // law with its pressure term.
    let spacing = 2.0 * r;
    let mut fluid = ParticleSet::default();
    for k in 0..w.fluid.len() {
        let x = w.fluid.position[k];
        let parity = [x.x, x.y, x.z]
            .iter()
            .map(|c| (c / spacing).floor() as i64)
            .sum::<i64>();
        if parity.rem_euclid(2) == 0 && x.x.abs() < HALF && x.z.abs() < HALF && x.y < BLOCK.1 {
            fluid.push(w.fluid.material[k], w.fluid.object[k], x, w.fluid.mass[k]);
        }
    }
    w.fluid = fluid;
    let mut sim = Simulation::new(
        w,
        SimulationOptions {
            keep_pressure_acceleration: true,
            ..SimulationOptions::default()
        },
    );
    advance(&mut sim, window.0, |_| {})?;
    let (mut speed, mut stationary, mut lag, mut samples) = (0.0, 0.0, 0.0, 0usize);
    let mut count = 0;
    while sim.time < window.1 - 1e-3 * dt {
        let next = sim.time + dt;
        advance(&mut sim, next, |_| {})?;
        let which = seeping(&sim);
        count = which.len();
        let (v, v_d, l) = speeds(&mut sim, &which, dt);
        speed += v;
        stationary += v_d;
        lag += l;
        samples += 1;
    }
    let n = samples as f64;
    Ok(Seepage {
        speed: speed / n,
        darcy: stationary / n,
        lag: lag / n,
        particles: count,
    })
}

pub fn run(ctx: &CaseContext) -> Result<CaseOutcome, CliError> {
    let r = ctx.resolution.radius(0.01, 0.005);
    // After the soft start (50 ms) has let the pore water expand to rest density.
    let window = ctx.resolution.pick((0.2, 0.25), (0.25, 0.3));
    // Two time steps a factor two apart. At r = 1 cm the steady seepage is
    // the same from Δt 0.25 to 2 ms (docs/validation.md, speed against
    // error), so the coarse resolution takes the cheaper pair.
    let (dt_large, dt_small) = ctx.resolution.pick((2e-3, 1e-3), (1e-3, 5e-4));
    let max_error = ctx.max_error(0.05);
    let mut outcome = CaseOutcome::default();
    let mut points = Vec::new();
    let mut exact = Vec::new();
    for mu in [2.0, 6.0] {
        for dt in [dt_large, dt_small] {
            let dt = ctx.dt(dt);
            let run = seep(r, mu, dt, max_error, Order::Implicit, window)?;
            let (v, v_d, n) = (run.speed, run.darcy, run.particles);
            outcome.checks.push(Check::new(
                format!("seepage speed, drag {mu} Pa s, Δt {} ms", dt * 1e3),
                v,
                v_d,
                Tolerance::Relative(0.03),
                "m/s",
            ));
            points.push((dt * 1e3, v / v_d));
            exact.push((dt * 1e3, 1.0));
            outcome.notes.push(format!(
                "drag {mu} Pa s, Δt {} ms: {n} seeping particles, v = {v:.5} m/s, v_D = {v_d:.5} m/s",
                dt * 1e3,
            ));
        }
    }
    // The orders that leave a known force out of the solve, for comparison.
    let dt = ctx.dt(dt_large);
    let run = seep(r, 6.0, dt, max_error, Order::GravityAfter, window)?;
    let (v, v_d) = (run.speed, run.darcy);
    outcome.checks.push(Check::new(
        format!(
            "gravityAfterSolve: excess over Darcy / (g Δt), drag 6 Pa s, Δt {} ms",
            dt * 1e3
        ),
        (v - v_d) / (G * dt),
        1.0,
        Tolerance::Relative(0.25),
        "",
    ));
    outcome.notes.push(format!(
        "gravityAfterSolve (the reference's order), drag 6 Pa s, Δt {} ms: v = {v:.5} m/s \
         against v_D = {v_d:.5} m/s ({:+.1} %; g Δt = {:.5} m/s)",
        dt * 1e3,
        100.0 * (v / v_d - 1.0),
        G * dt
    ));
    let run = seep(r, 6.0, dt, max_error, Order::PressureAfter, window)?;
    let (v, v_d) = (run.speed, run.darcy);
    outcome.checks.push(Check::new(
        format!(
            "pressureInSolve false: speed / (Darcy - Δt a^p), drag 6 Pa s, Δt {} ms",
            dt * 1e3
        ),
        v / (v_d + run.lag),
        1.0,
        Tolerance::Relative(0.02),
        "",
    ));
    outcome.notes.push(format!(
        "pressureInSolve false, drag 6 Pa s, Δt {} ms: v = {v:.5} m/s against v_D = {v_d:.5} m/s \
         ({:+.1} %; the lag -Δt a^p = {:.5} m/s)",
        dt * 1e3,
        100.0 * (v / v_d - 1.0),
        run.lag
    ));
    outcome.notes.insert(
        0,
        format!(
            "a fixed porous block (φ {POROSITY}, r = {r} m) spanning a {} m wide tank, \
             its pores filled with water at t = 0; speeds of the water more than h inside \
             the block, averaged over the steps from {} to {} s",
            2.0 * HALF,
            window.0,
            window.1
        ),
    );
    outcome.plots.push(Plot {
        title: format!(
            "Seepage speed over the drag law's stationary speed, r = {} cm",
            r * 100.0
        ),
        x_label: "time step (ms)".into(),
        y_label: "v / v_D".into(),
        series: vec![
            Series::points("simulation (drag 2 and 6 Pa s)", points),
            Series::line("Darcy", exact),
        ],
    });
    Ok(outcome)
}
