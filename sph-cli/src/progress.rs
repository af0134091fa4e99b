//! The progress bar of `sph run` (indicatif, on stderr): simulated time or
//! steps against the end, and the last step's CG and pressure iterations
//! and density error. Hidden with `-q`; indicatif draws nothing when stderr
//! is not a terminal.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use sph_solve::Simulation;
use std::time::{Duration, Instant};

/// When a run ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum End {
    Steps(usize),
    /// Simulated time in s.
    Time(f64),
}

impl End {
    /// Has `sim` reached the end?
    pub fn reached(self, sim: &Simulation) -> bool {
        match self {
            End::Steps(n) => sim.stats.steps >= n,
            // A relative slack so that summed Δt round-off does not add a step.
            End::Time(t) => sim.time >= t * (1.0 - 1e-9),
        }
    }
}

/// Resolution of the bar in time mode.
const TIME_TICKS: u64 = 10_000;

pub struct Progress {
    bar: ProgressBar,
    end: End,
    last_draw: Instant,
}

impl Progress {
    pub fn new(end: End, quiet: bool) -> Self {
        let len = match end {
            End::Steps(n) => n as u64,
            End::Time(_) => TIME_TICKS,
        };
        let bar = if quiet {
            ProgressBar::hidden()
        } else {
            ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr())
        };
        let template = "{elapsed_precise} [{bar:28.cyan/blue}] {msg} (eta {eta})";
        if let Ok(style) = ProgressStyle::with_template(template) {
            bar.set_style(style.progress_chars("=> "));
        }
        Self {
            bar,
            end,
            last_draw: Instant::now() - Duration::from_secs(1),
        }
    }

    /// Show the state after a step (at most ~20 times a second).
    pub fn update(&mut self, sim: &Simulation) {
        if self.bar.is_hidden() || self.last_draw.elapsed() < Duration::from_millis(50) {
            return;
        }
        self.last_draw = Instant::now();
        let pos = match self.end {
            End::Steps(_) => sim.stats.steps as u64,
            End::Time(t) => ((sim.time / t).clamp(0.0, 1.0) * TIME_TICKS as f64) as u64,
        };
        let at = match self.end {
            End::Time(t) => format!("t {:.3}/{t:.3} s  step {}", sim.time, sim.stats.steps),
            End::Steps(n) => format!("step {}/{n}  t {:.3} s", sim.stats.steps, sim.time),
        };
        let last = &sim.last;
        self.bar.set_message(format!(
            "{at}  cg {}  p {}  ρ err {:.3}%",
            last.cg_iterations(),
            last.pressure.iterations,
            last.pressure.density_error_avg_percent,
        ));
        self.bar.set_position(pos);
    }

    /// A warning on stderr that does not tear the bar (printed even with -q).
    pub fn warn(&self, message: &str) {
        if self.bar.is_hidden() {
            eprintln!("warning: {message}");
        } else {
            self.bar.suspend(|| eprintln!("warning: {message}"));
        }
    }

    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
