//! Diagnostic: run a scene file through the library as `sph bench --from`
//! does through the binary, and print what the run cost: ms per step and
//! minor page faults per step over the measured steps (after the warm-up
//! to `from`), and the peak resident set (Linux's `/proc/self`).
//!
//! `cargo run --release -p sph-tests --example library_run -- SCENE.json [from] [steps] [threads] [radius|-]`

use std::time::Instant;

/// Minor page faults of this process so far (field 10 of `/proc/self/stat`).
fn minor_faults() -> u64 {
    let stat = std::fs::read_to_string("/proc/self/stat").expect("/proc/self/stat");
    // The command name (field 2) may hold spaces: count from after its ')'.
    let after = &stat[stat.rfind(')').expect("stat format") + 2..];
    after
        .split(' ')
        .nth(7)
        .and_then(|f| f.parse().ok())
        .expect("minflt field")
}

/// Peak resident set in KiB (`VmHWM` of `/proc/self/status`).
fn peak_rss_kib() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status");
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .expect("VmHWM")
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let scene = args.get(1).expect("a scene file");
    let from: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0.0);
    let steps: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(10);
    let threads: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(2);
    let radius = args.get(5).and_then(|s| s.parse().ok());
    let overrides = sph_core::scene::SceneOverrides {
        particle_radius: radius,
        ..Default::default()
    };
    let world = sph_core::scene::load_scene_file(
        std::path::Path::new(scene),
        &overrides,
        &sph_solve::terms::scene_keys(),
    )
    .unwrap_or_else(|e| panic!("{e}"))
    .world;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    // The steps run on a thread of the pool, as in the binary.
    pool.install(|| {
        let mut sim = sph_solve::Simulation::new(world, sph_solve::SimulationOptions::default());
        while sim.time < from - 1e-12 {
            sim.step().expect("warm-up step");
        }
        let (faults, start) = (minor_faults(), Instant::now());
        for _ in 0..steps {
            sim.step().expect("step");
        }
        let seconds = start.elapsed().as_secs_f64();
        let faults = minor_faults() - faults;
        println!(
            "{scene}: {} particles; {steps} steps from t = {from} s: {:.1} ms/step, \
             {:.1} minor faults/step; peak RSS {} KiB ({:.0} B per particle); \
             kinetic energy {:e} J",
            sim.particles.n_dynamic(),
            1e3 * seconds / steps as f64,
            faults as f64 / steps as f64,
            peak_rss_kib(),
            1024.0 * peak_rss_kib() as f64 / sim.particles.n_dynamic() as f64,
            sim.kinetic_energy()
        );
    });
}
