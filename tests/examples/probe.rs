//! Diagnostic: run a scene and print speed and density error over time.
use sph_tests::simulation;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map(String::as_str).unwrap_or("tank");
    let radius = args.get(2).and_then(|s| s.parse().ok());
    let until: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1.5);
    let mut sim = simulation(name, radius);
    println!("fluid {} boundary {}", sim.particles.n_fluid, sim.particles.boundary.len());
    let mut next = 0.0;
    while sim.time < until {
        let r = sim.step().unwrap().clone();
        if sim.time >= next {
            next += 0.05;
            let set = &sim.particles.dynamic;
            let (k, v) = set.velocity.iter().enumerate().map(|(k, v)| (k, v.norm())).fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
            println!("t {:.3} vmax {:.4} at {:?} rho_hat {:.4} | cg {} res {:.1e} | p it {} err {:.4} max {:.3} | ke {:.3e}", sim.time, v, set.position[k].as_slice(), sim.density_hat[k], r.cg_iterations(), r.force_residual(), r.pressure.iterations, r.pressure.density_error_avg_percent, r.pressure.density_error_max_percent, sim.kinetic_energy());
        }
    }
}
