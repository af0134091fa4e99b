//! The worker threads of one simulation: a rayon pool of its own, so that
//! simulations in one process can use different thread counts and the
//! steps run on pool threads (which split the parallel loops themselves)
//! rather than on the caller's.

use crate::errors::SceneError;
use pyo3::PyResult;

/// A pool of `threads` workers (None: one per core), at most 8 per core.
pub fn pool(threads: Option<usize>) -> PyResult<rayon::ThreadPool> {
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    let max = (8 * cores).max(64);
    let n = match threads {
        Some(0) => return Err(SceneError::new_err("threads = 0: at least 1")),
        Some(n) if n > max => {
            return Err(SceneError::new_err(format!(
                "threads = {n}: at most {max} (8 per core on {cores} cores)"
            )))
        }
        Some(n) => n,
        None => cores,
    };
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .map_err(|e| SceneError::new_err(format!("cannot start {n} worker threads: {e}")))
}
