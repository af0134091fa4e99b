//! Diagnostic: run a scene and print speed and density error over time.
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map(String::as_str).unwrap_or("tank");
    let radius = args.get(2).and_then(|s| s.parse().ok());
    let until: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1.5);
    let mode = match args.get(4).map(String::as_str) {
        Some("split") => Some(sph_core::world::SolveMode::Split),
        _ => None,
    };
    let mut sim = sph_tests::simulation_with(
        name,
        sph_core::scene::SceneOverrides {
            particle_radius: radius,
            mode,
        },
    );
    println!(
        "fluid {} solid {} boundary {}",
        sim.particles.n_fluid,
        sim.particles.n_solid(),
        sim.particles.boundary.len()
    );
    let mut next = 0.0;
    while sim.time < until {
        let r = sim.step().unwrap().clone();
        if sim.time >= next {
            next += 0.05;
            let set = &sim.particles.dynamic;
            let (k, v) = set
                .velocity
                .iter()
                .enumerate()
                .map(|(k, v)| (k, v.norm()))
                .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
            let sat = sim.porous.as_ref().map_or(0.0, |p| {
                let s = &p.saturation[sim.particles.n_fluid..];
                s.iter().sum::<f64>() / s.len().max(1) as f64
            });
            let ys = &set.position[sim.particles.n_fluid..];
            let solid_y = ys.iter().map(|p| p.y).sum::<f64>() / ys.len().max(1) as f64;
            print!("sat {sat:.3} solid_y {solid_y:.3} ");
            println!("t {:.3} vmax {:.4} at {:?} rho_hat {:.4} | cg {} res {:.1e} | p it {} err {:.4} max {:.3} | ke {:.3e}", sim.time, v, set.position[k].as_slice(), sim.density_hat[k], r.cg_iterations(), r.force_residual(), r.pressure.iterations, r.pressure.density_error_avg_percent, r.pressure.density_error_max_percent, sim.kinetic_energy());
        }
    }
}
