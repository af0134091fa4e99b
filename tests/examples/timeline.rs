//! Diagnostic: run a scene and print, every `every` seconds of simulated
//! time, the CFL step, the fluid inside the porous solids, their mean
//! saturation and extent, the fastest particle, iterations and the wall
//! time per step (the measurements of scenes/README.md for sponge and
//! propeller).
//!
//! `cargo run --release -p sph-tests --example timeline -- SCENE [radius|-] [until] [every]`

use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map(String::as_str).unwrap_or("sponge/default");
    let radius = args.get(2).and_then(|s| s.parse().ok());
    let until: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1.0);
    let every: f64 = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(0.1);
    let mut sim = sph_tests::simulation(name, radius);
    println!(
        "{name}: fluid {} solid {} boundary {} (moving {}), r = {}",
        sim.particles.n_fluid,
        sim.particles.n_solid(),
        sim.particles.boundary.len(),
        sim.has_kinematic_boundary(),
        sim.particle_radius
    );
    // What a step in which kinematic bodies move adds: rebuilding the
    // boundary index and recomputing every boundary volume (mean of 10).
    {
        let b = &sim.particles.boundary;
        let kernel = sim.kernel;
        let mut search = sim.options.search.create();
        let (mut build, mut volumes) = (0.0, 0.0);
        for _ in 0..10 {
            let t = Instant::now();
            search.build(&b.position, kernel.h());
            build += t.elapsed().as_secs_f64();
            let t = Instant::now();
            let v =
                sph_core::boundary::boundary_volumes_indexed(&b.position, &kernel, search.as_ref());
            volumes += t.elapsed().as_secs_f64();
            assert_eq!(v.len(), b.len());
        }
        // The part a move recomputes: particles within h of the moving
        // bodies' box (here: at t = 0).
        let moving: Vec<_> = (0..b.len())
            .filter(|&k| {
                b.motions
                    .get(b.body[k] as usize)
                    .is_some_and(|m| m.is_some())
            })
            .map(|k| b.position[k])
            .collect();
        let mut part = 0.0;
        let mut count = 0;
        if let Some(reach) = sph_core::material::Aabb::of_points(&moving) {
            let pad = sph_core::Vector3::repeat(kernel.h());
            let region = sph_core::material::Aabb::new(reach.min - pad, reach.max + pad);
            let which: Vec<u32> = (0..b.len() as u32)
                .filter(|&k| region.contains(&b.position[k as usize]))
                .collect();
            count = which.len();
            let mut v = b.volume.clone();
            for _ in 0..10 {
                let t = Instant::now();
                sph_core::boundary::update_boundary_volumes(
                    &b.position,
                    &kernel,
                    search.as_ref(),
                    &which,
                    &mut v,
                );
                part += t.elapsed().as_secs_f64();
            }
        }
        println!(
            "boundary of {} particles ({} moving): index {:.2} ms, all volumes {:.2} ms, \
             the {count} within h of the moving bodies {:.2} ms",
            b.len(),
            moving.len(),
            build * 100.0,
            volumes * 100.0,
            part * 100.0
        );
    }
    let start = Instant::now();
    let mut next = every;
    let (mut steps, mut window_start, mut cg, mut pit) = (0usize, Instant::now(), 0usize, 0usize);
    let mut turned = 0.0;
    while sim.time < until - 1e-9 {
        let t = sim.time;
        let report = match sim.step() {
            Ok(r) => r.clone(),
            Err(e) => {
                println!("step failed at t = {t:.4}: {e}");
                break;
            }
        };
        steps += 1;
        // Mean angular velocity of the solids about the vertical axis
        // through the origin (a propeller's swirl, rad/s), and the angle
        // it has carried them round so far.
        let set = &sim.particles.dynamic;
        let swirl = sim
            .particles
            .solid_range()
            .map(|k| {
                let (x, v) = (set.position[k], set.velocity[k]);
                (x.z * v.x - x.x * v.z) / (x.x * x.x + x.z * x.z).max(1e-6)
            })
            .sum::<f64>()
            / sim.particles.n_solid().max(1) as f64;
        turned += swirl * report.dt;
        cg += report.cg_iterations();
        pit += report.pressure.iterations;
        if sim.time >= next - 1e-9 {
            next += every;
            let solids = &sim.particles.dynamic.position[sim.particles.solid_range()];
            let (lo, hi) = solids.iter().fold(
                (
                    sph_core::Vector3::repeat(f64::INFINITY),
                    sph_core::Vector3::repeat(f64::NEG_INFINITY),
                ),
                |(lo, hi), p| (lo.inf(p), hi.sup(p)),
            );
            let ms = window_start.elapsed().as_secs_f64() * 1e3 / steps as f64;
            println!(
                "t {:.3} dt {:.2}ms in_solid {:.4} sat {:.3} solid [{:.3} {:.3} {:.3}]..[{:.3} {:.3} {:.3}] swirl {:.2} turned {:.2} vmax {:.3} cg {:.1} p {:.1} {:.1}ms/step",
                sim.time,
                report.dt * 1e3,
                sim.fluid_in_solid(),
                sim.saturation_avg(),
                lo.x, lo.y, lo.z, hi.x, hi.y, hi.z,
                swirl,
                turned,
                sim.max_speed(),
                cg as f64 / steps as f64,
                pit as f64 / steps as f64,
                ms
            );
            steps = 0;
            cg = 0;
            pit = 0;
            window_start = Instant::now();
        }
    }
    println!(
        "{} steps in {:.1} s, boundary rebuilt {} times; ejected {}",
        sim.stats.steps,
        start.elapsed().as_secs_f64(),
        sim.boundary_rebuilds(),
        sim.ejected_particles()
    );
}
