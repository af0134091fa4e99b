//! The non-pressure CG's starting guess: the velocity change `δ = v* - v`
//! of the coming solve predicted from the last two solves by linear
//! extrapolation, `2 δ_n - δ_(n-1)` (after one solve, `δ_n`; before any,
//! zero). The solution does not depend on the guess (the CG stops on the
//! same residual), only the iteration count does: measured with `sph bench`
//! on Porous_Seep and Porous_Climb at r = 1.5 cm from 0.1 s (20 steps) and
//! Porous_Float from 0.5 s (200 steps), 4.05 → 3.60, 4.95 → 4.70 and
//! 6.16 → 5.96 CG iterations per step against the last change alone.

use rayon::prelude::*;
use sph_core::Vector3;

/// `2 δ_n - δ_(n-1)`.
#[inline]
fn extrapolate(last: &Vector3<f64>, before_last: &Vector3<f64>) -> Vector3<f64> {
    last * 2.0 - before_last
}

/// A slot's starting guess: zero where it is no unknown or without a warm
/// start, else the prediction.
#[inline]
fn starting_guess(
    excluded: bool,
    warm: bool,
    predicted: impl FnOnce() -> Vector3<f64>,
) -> Vector3<f64> {
    if excluded || !warm {
        Vector3::zeros()
    } else {
        predicted()
    }
}

/// The last two velocity changes per slot (empty until solved).
#[derive(Clone, Debug, Default)]
pub struct ChangeHistory {
    last: Vec<Vector3<f64>>,
    before_last: Vec<Vector3<f64>>,
}

impl ChangeHistory {
    /// The last change (empty until solved).
    pub fn last(&self) -> &[Vector3<f64>] {
        &self.last
    }

    /// The change before the last (empty until solved twice).
    pub fn before_last(&self) -> &[Vector3<f64>] {
        &self.before_last
    }

    pub(crate) fn last_mut(&mut self) -> &mut Vec<Vector3<f64>> {
        &mut self.last
    }

    pub(crate) fn before_last_mut(&mut self) -> &mut Vec<Vector3<f64>> {
        &mut self.before_last
    }

    /// The predicted change of slot `k`.
    #[inline]
    pub fn predict(&self, k: usize) -> Vector3<f64> {
        match (self.last.get(k), self.before_last.get(k)) {
            (Some(last), Some(before)) => extrapolate(last, before),
            (Some(last), None) => *last,
            _ => Vector3::zeros(),
        }
    }

    /// The starting guesses of a solve over `slots`: the predicted change,
    /// zero where `excluded` (and everywhere without `warm`).
    pub fn guess(&self, slots: usize, excluded: &[bool], warm: bool) -> Vec<Vector3<f64>> {
        (0..slots)
            .into_par_iter()
            .map(|k| starting_guess(excluded[k], warm, || self.predict(k)))
            .collect()
    }

    /// [`ChangeHistory::guess`] written over the change before last, which
    /// no later prediction needs: one vector fewer held while the solve
    /// runs (the step's memory peak). The history then holds only the last
    /// change until [`ChangeHistory::record`] gets this guess solved in place.
    pub fn take_guess(&mut self, slots: usize, excluded: &[bool], warm: bool) -> Vec<Vector3<f64>> {
        if self.before_last.len() != slots || self.last.len() != slots {
            return self.guess(slots, excluded, warm);
        }
        let mut guess = std::mem::take(&mut self.before_last);
        guess
            .par_iter_mut()
            .zip(self.last.par_iter())
            .zip(excluded.par_iter())
            .for_each(|((g, last), &excluded)| {
                *g = starting_guess(excluded, warm, || extrapolate(last, g));
            });
        guess
    }

    /// Record the change of the solve just done.
    pub fn record(&mut self, change: Vec<Vector3<f64>>) {
        self.before_last = std::mem::replace(&mut self.last, change);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extrapolates_linearly_after_two_solves() {
        let mut history = ChangeHistory::default();
        assert_eq!(history.predict(0), Vector3::zeros());
        history.record(vec![Vector3::new(1.0, 2.0, 3.0)]);
        assert_eq!(history.predict(0), Vector3::new(1.0, 2.0, 3.0));
        history.record(vec![Vector3::new(2.0, 2.0, 1.0)]);
        assert_eq!(history.predict(0), Vector3::new(3.0, 2.0, -1.0));
        // Out of range (a slot the history never had): no guess.
        assert_eq!(history.predict(5), Vector3::zeros());
    }

    /// The guesses, fresh and written in place over the change before last,
    /// against the extrapolation written out: zero before any solve, the
    /// last change after one, `2 δ_n - δ_(n-1)` after two; zero in
    /// excluded slots and without a warm start.
    #[test]
    fn guesses_are_the_extrapolated_changes() {
        let changes = |c: f64| -> Vec<Vector3<f64>> {
            (0..5)
                .map(|k| Vector3::new(k as f64 * c, 1.0 - c, c * c))
                .collect()
        };
        let (first, second) = (changes(0.3), changes(0.7));
        let excluded = [false, true, false, false, true];
        let expected = |warm: bool, extrapolated: &dyn Fn(usize) -> Vector3<f64>| {
            (0..5)
                .map(|k| {
                    if excluded[k] || !warm {
                        Vector3::zeros()
                    } else {
                        extrapolated(k)
                    }
                })
                .collect::<Vec<_>>()
        };
        let mut history = ChangeHistory::default();
        assert_eq!(
            history.take_guess(5, &excluded, true),
            vec![Vector3::zeros(); 5]
        );
        history.record(first.clone());
        for warm in [true, false] {
            let after_one = expected(warm, &|k| first[k]);
            assert_eq!(history.guess(5, &excluded, warm), after_one);
            assert_eq!(history.clone().take_guess(5, &excluded, warm), after_one);
        }
        history.record(second.clone());
        for warm in [true, false] {
            // 2 (0.7 k) - 0.3 k, 2 (0.3) - 0.7, 2 (0.49) - 0.09.
            let after_two = expected(warm, &|k| Vector3::new(1.1 * k as f64, -0.1, 0.89));
            let close = |a: &[Vector3<f64>]| {
                a.iter()
                    .zip(&after_two)
                    .all(|(a, b)| (a - b).norm() <= 1e-14)
            };
            assert!(close(&history.guess(5, &excluded, warm)));
            let mut recycled = history.clone();
            let guess = recycled.take_guess(5, &excluded, warm);
            assert!(close(&guess), "{guess:?}");
            // The solution goes back in: the history shifts as with a fresh vector.
            recycled.record(guess.clone());
            assert_eq!(recycled.last(), &guess[..]);
            assert_eq!(recycled.before_last(), &second[..]);
        }
    }
}
