//! Fluid-only scenes through the library (MODEL.md §1, §3-§5): a tank of
//! water stays at rest, a dam break stays incompressible and finite.

use sph_tests::simulation;

#[test]
fn tank_at_rest_stays_at_rest() {
    let mut sim = simulation("tank", None);
    let mass0 = sim.fluid_mass();
    let mut max_speed_after_settling: f64 = 0.0;
    while sim.time < 1.5 {
        let report = sim.step().unwrap_or_else(|e| panic!("step failed: {e}"));
        assert!(!report.pressure.hit_limit, "pressure solve hit its limit");
        assert!(report.pressure.density_error_avg_percent <= 0.05);
        if sim.time >= 1.0 {
            max_speed_after_settling = max_speed_after_settling.max(sim.max_speed());
        }
    }
    assert!(
        max_speed_after_settling < 0.1,
        "largest speed after 1 s: {max_speed_after_settling} m/s"
    );
    assert_eq!(sim.fluid_mass(), mass0);
    assert_eq!(sim.particles_outside_domain(), 0);
}

#[test]
fn dam_break_stays_incompressible_and_finite() {
    // Coarse preview of the built-in dam break (r = 2 cm instead of 1 cm).
    let mut sim = simulation("dam_break", Some(0.02));
    let n = sim.particles.n_fluid;
    assert!(n > 1000);
    let mut worst_avg: f64 = 0.0;
    let mut total_pressure_iterations = 0;
    while sim.time < 2.0 - 1e-9 {
        let t = sim.time;
        let report = sim
            .step()
            .unwrap_or_else(|e| panic!("step failed at t = {t}: {e}"));
        assert!(
            !report.pressure.hit_limit,
            "pressure solve hit its limit at t = {t}"
        );
        worst_avg = worst_avg.max(report.pressure.density_error_avg_percent);
        total_pressure_iterations += report.pressure.iterations;
    }
    assert!(
        worst_avg <= 0.05,
        "worst average density error {worst_avg} %"
    );
    assert!(total_pressure_iterations >= 2 * sim.stats.steps);
    assert_eq!(sim.stats.steps, 2000);
    assert_eq!(sim.particles_outside_domain(), 0);
    // A dam-break front runs at up to 2√(g h₀) ≈ 4.4 m/s, as fast as a free
    // fall from the top of this 1 m tank, so only far faster is suspicious.
    assert!(
        sim.max_speed() < 2.0 * sim.free_fall_speed(),
        "{} m/s",
        sim.max_speed()
    );
    // The water has spread along the floor: its front passed the middle of the tank.
    let front = sim
        .particles
        .dynamic
        .position
        .iter()
        .map(|p| p.x)
        .fold(f64::MIN, f64::max);
    assert!(front > 0.3, "front at x = {front}");
    assert!(sim.max_speed() < 10.0);
}
