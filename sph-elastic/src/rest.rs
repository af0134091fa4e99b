//! Persistent state of the elastic solids (docs/model.md §3, implicit corotated
//! linear elasticity of Peer et al. 2018), built once at t = 0.
//!
//! For every solid particle `i` (solid-local index `s = k - n_fluid` of
//! dynamic particle `k`; solids are never reordered):
//! - its rest neighbours: the solid particles of the same object within `h`
//!   at t = 0, itself excluded, as a symmetric compressed-row list (row `j`
//!   holds `i` whenever row `i` holds `j`, which the sums below rely on);
//! - its rest position `x⁰_i` and rest SPH volume
//!   `V̄_i = m_i / (m_i W_0 + Σ_j m_j W⁰_ij)`;
//! - per pair the rest kernel gradient `w_ij = ∇W(x⁰_ij)` with
//!   `x⁰_ij = x⁰_i - x⁰_j`, in single precision (`∇W` is odd and negation is
//!   exact, so row `j` holds exactly `-w_ij` for the pair `(j, i)`: one array
//!   serves both directions);
//! - its kernel correction `L_i = (Σ_j V̄_j w_ij ⊗ x⁰_ji)⁻¹` (identity when
//!   singular or not finite), computed from the stored (rounded) `w`, so
//!   that the identities below hold to double-precision rounding; the
//!   weighted corrected rest gradient of a pair is `c_ij = V̄_j L_i w_ij`;
//! - per particle `σ_i = Σ_j V̄_j w_ij` (so `Σ_j c_ij = L_i σ_i`) and
//!   `E_i = Σ_j x⁰_ji ⊗ c_ij` (`I` wherever `L_i` is invertible);
//! - its rotation `R_i`, extracted each step from
//!   `F_i = Σ_j (x_j - x_i) ⊗ c_ij` by the method of Müller et
//!   al. 2016, warm-started from the previous step.
//!
//! Every such sum is `B_i(u) Lᵢᵀ` with the one row sum
//! `B_i(u) = Σ_j V̄_j u_ij ⊗ w_ij` ([`RestTopology::outer_sum`]).
//!
//! Sign check: the matrix inside `L_i` is `B_i(x⁰)ᵀ`, so for positions
//! `x = A x⁰ + t` the sum in `F_i` is `A B_i(x⁰) L_iᵀ = A B_i(x⁰) B_i(x⁰)⁻¹ = A`
//! at every particle whose correction is invertible (tested).

use crate::frames::{RestFrame, RestFrames};
use crate::gradients::{RestGradients, RowGradients};
use crate::rotation::{extract_rotation, DEFAULT_ROTATION_ITERATIONS};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use rayon::prelude::*;
use sph_core::kernel::CubicKernel;
use sph_core::lanes::{row_sum, Lanes, RowSum};
use sph_core::neighbors::{NeighborList, NeighborSearch, SearchKind};
use sph_core::particles::ParticleSystem;
use sph_core::reduce::{interleaved_fold, Interleave};
use std::marker::PhantomData;
use std::sync::{Arc, OnceLock};

/// A kernel correction whose matrix has `|det| ≤` this is singular (the
/// matrix is dimensionless and close to `I` in a full neighbourhood).
pub const SINGULAR_CORRECTION_DETERMINANT: f64 = 1e-9;

/// The rest neighbourhoods, volumes and corrected gradients: immutable
/// after t = 0, shared with each step's block without copying. With them
/// the current weighted gradient of a pair is `V̄_j g_ij = R_i c_ij`, so a
/// step needs the rotations and nothing per pair.
#[derive(Debug, Default)]
pub(crate) struct RestTopology {
    /// Rest neighbours by solid-local index, rows sorted, symmetric.
    pub(crate) list: NeighborList,
    /// Rest SPH volume `V̄_i`.
    pub(crate) volume: Vec<f64>,
    /// `w_ij = ∇W(x⁰_i - x⁰_j)` per pair `(i, j)` of `list` (single
    /// precision; a palette and 2 bytes per pair on a lattice: the only
    /// per-pair data).
    pub(crate) kernel_gradient: RestGradients,
    /// `L_i` and `E_i = Σ_j (x⁰_j - x⁰_i) ⊗ c_ij` per particle (a palette
    /// on a lattice: `frames.rs`).
    pub(crate) frames: RestFrames,
    /// `σ_i = Σ_j V̄_j w_ij` per particle (read in every product: one
    /// vector per particle, in order).
    pub(crate) volume_gradient_sum: Vec<Vector3<f64>>,
}

impl RestTopology {
    /// `L_i`.
    #[inline]
    pub(crate) fn correction(&self, i: usize) -> &Matrix3<f64> {
        &self.frames.get(i).correction
    }

    /// `E_i`.
    #[inline]
    pub(crate) fn rest_frame(&self, i: usize) -> &Matrix3<f64> {
        &self.frames.get(i).rest_frame
    }

    /// `f(j, w_ij)` for the rest neighbours `j` of row `i`, in row order.
    #[inline]
    pub(crate) fn for_each_pair(&self, i: usize, mut f: impl FnMut(usize, Vector3<f64>)) {
        let row = self.list.row(i);
        match self.kernel_gradient.row(self.list.row_start(i), row.len()) {
            RowGradients::Palette { values, index } => {
                for (&j, &k) in row.iter().zip(index) {
                    f(j as usize, values[k as usize]);
                }
            }
            RowGradients::PerPair(w) => {
                for (&j, w) in row.iter().zip(w) {
                    f(j as usize, w.cast());
                }
            }
        }
    }

    /// `Σ_j term(j, w_ij)` over the rest neighbours of row `i`, in two
    /// interleaved partial sums ([`sph_core::reduce::interleaved_sum`]): the sums of the
    /// elastic passes wait on their running sum, not on their terms (on
    /// Porous_Climb, timed in one run against one running sum, the
    /// outer-product pass took 9-18 % less time, the force pass 2-20 %).
    #[inline]
    fn pair_sum<T>(&self, i: usize, term: impl Fn(usize, Vector3<f64>) -> T) -> T
    where
        T: Clone + Default + std::ops::Add<Output = T>,
    {
        self.row_pairs(i).fold(&Terms(term))
    }

    /// `B_i(u) = Σ_j V̄_j u(j) ⊗ w_ij`: every rest-gradient sum of row `i`
    /// before its correction (`Σ_j u(j) ⊗ c_ij = B_i(u) L_iᵀ`).
    #[inline]
    pub(crate) fn outer_sum(&self, i: usize, u: impl Fn(usize) -> Vector3<f64>) -> Matrix3<f64> {
        self.pair_sum(i, |j, w| (u(j) * self.volume[j]) * w.transpose())
    }

    /// `Σ_j u_j ⊗ w_ij` over row `i` for values already weighted by their
    /// volume (`u_j = V̄_j v_j`): with `σ_i`, `B_i(v) = Σ_j u_j ⊗ w_ij -
    /// v_i ⊗ σ_i` needs no per-pair volume or difference.
    /// In vector registers ([`sph_core::lanes`]): the CG's product runs it
    /// every iteration, bit for bit `pair_sum` of `u_j wᵀ`.
    #[inline]
    pub(crate) fn weighted_outer_sum(&self, i: usize, u: &[Vector3<f64>]) -> Matrix3<f64> {
        row_sum(&OuterRow {
            pairs: self.row_pairs(i),
            u,
        })
    }

    /// `Σ_j Z_j w_ij` over row `i`, in vector registers as
    /// [`RestTopology::weighted_outer_sum`] (bit for bit `pair_sum` of
    /// `Z_j w`).
    #[inline]
    pub(crate) fn weighted_sum(&self, i: usize, z: &[Matrix3<f64>]) -> Vector3<f64> {
        row_sum(&StressRow {
            pairs: self.row_pairs(i),
            z,
        })
    }

    /// Row `i`'s rest neighbours and their stored gradients.
    #[inline]
    fn row_pairs(&self, i: usize) -> RowPairs<'_> {
        let row = self.list.row(i);
        RowPairs {
            row,
            gradients: self.kernel_gradient.row(self.list.row_start(i), row.len()),
        }
    }
}

/// A row's rest neighbours with their gradients `w_ij`, as stored.
struct RowPairs<'a> {
    row: &'a [u32],
    gradients: RowGradients<'a>,
}

impl RowPairs<'_> {
    /// The interleaved sum ([`interleaved_fold`]) of `fold`'s terms over
    /// `(j, w_ij)` in row order: the sums' one reading of the stored
    /// gradients, matched once per row, not per pair (each form its own
    /// loop).
    #[inline(always)]
    fn fold<F: Interleave<(usize, Vector3<f64>)>>(&self, fold: &F) -> F::Sum {
        match self.gradients {
            RowGradients::Palette { values, index } => interleaved_fold(
                self.row
                    .iter()
                    .zip(index)
                    .map(|(&j, &k)| (j as usize, values[k as usize])),
                fold,
            ),
            RowGradients::PerPair(w) => interleaved_fold(
                self.row.iter().zip(w).map(|(&j, w)| (j as usize, w.cast())),
                fold,
            ),
        }
    }
}

/// `term(j, w_ij)` added with `+` ([`RestTopology::pair_sum`]).
struct Terms<F>(F);

impl<T, F> Interleave<(usize, Vector3<f64>)> for Terms<F>
where
    T: Clone + Default + std::ops::Add<Output = T>,
    F: Fn(usize, Vector3<f64>) -> T,
{
    type Sum = T;

    #[inline(always)]
    fn zero(&self) -> T {
        T::default()
    }

    #[inline(always)]
    fn term(&self, (j, w): (usize, Vector3<f64>)) -> T {
        (self.0)(j, w)
    }

    #[inline(always)]
    fn add(&self, a: T, b: T) -> T {
        a + b
    }
}

/// `Σ_j u_j ⊗ w_ij`, column by column, in two interleaved partial sums.
struct OuterRow<'a> {
    pairs: RowPairs<'a>,
    u: &'a [Vector3<f64>],
}

impl RowSum for OuterRow<'_> {
    type Output = Matrix3<f64>;

    #[inline(always)]
    fn sum<L: Lanes>(&self) -> Matrix3<f64> {
        let [c0, c1, c2] = self.pairs.fold(&OuterTerms::<L> {
            u: self.u,
            lanes: PhantomData,
        });
        Matrix3::from_columns(&[c0.to_vector(), c1.to_vector(), c2.to_vector()])
    }
}

/// [`OuterRow`]'s terms in lanes `L`: `u_j ⊗ w` as the columns `u_j w_c`.
struct OuterTerms<'a, L> {
    u: &'a [Vector3<f64>],
    lanes: PhantomData<L>,
}

impl<L: Lanes> Interleave<(usize, Vector3<f64>)> for OuterTerms<'_, L> {
    type Sum = [L; 3];

    #[inline(always)]
    fn zero(&self) -> [L; 3] {
        [L::zero(); 3]
    }

    #[inline(always)]
    fn term(&self, (j, w): (usize, Vector3<f64>)) -> [L; 3] {
        let u = L::load(&self.u[j]);
        [u.scale(w.x), u.scale(w.y), u.scale(w.z)]
    }

    #[inline(always)]
    fn add(&self, a: [L; 3], b: [L; 3]) -> [L; 3] {
        [a[0].add(b[0]), a[1].add(b[1]), a[2].add(b[2])]
    }
}

/// `Σ_j Z_j w_ij` in two interleaved partial sums.
struct StressRow<'a> {
    pairs: RowPairs<'a>,
    z: &'a [Matrix3<f64>],
}

impl RowSum for StressRow<'_> {
    type Output = Vector3<f64>;

    #[inline(always)]
    fn sum<L: Lanes>(&self) -> Vector3<f64> {
        let terms = StressTerms::<L> {
            z: self.z,
            lanes: PhantomData,
        };
        self.pairs.fold(&terms).to_vector()
    }
}

/// [`StressRow`]'s terms in lanes `L`: `Z_j w = (z₀ w₀ + z₁ w₁) + z₂ w₂`
/// by the columns `z_c` of `Z_j`.
struct StressTerms<'a, L> {
    z: &'a [Matrix3<f64>],
    lanes: PhantomData<L>,
}

impl<L: Lanes> Interleave<(usize, Vector3<f64>)> for StressTerms<'_, L> {
    type Sum = L;

    #[inline(always)]
    fn zero(&self) -> L {
        L::zero()
    }

    #[inline(always)]
    fn term(&self, (j, w): (usize, Vector3<f64>)) -> L {
        let z = &self.z[j];
        let first = L::load_column(z, 0).scale(w.x);
        let second = L::load_column(z, 1).scale(w.y);
        first.add(second).add(L::load_column(z, 2).scale(w.z))
    }

    #[inline(always)]
    fn add(&self, a: L, b: L) -> L {
        a.add(b)
    }
}

/// Rest state and rotations of all elastic solid particles.
#[derive(Debug)]
pub struct ElasticSolids {
    pub(crate) topology: Arc<RestTopology>,
    /// Shared with the steps' zero-energy-mode blocks (`hourglass.rs`).
    pub(crate) rest_position: Arc<[Vector3<f64>]>,
    /// The zero-energy-mode control's rest pair weights (`hourglass.rs`),
    /// made the first time a step asks for the control.
    pub(crate) pair_weight: OnceLock<Arc<[f64]>>,
    rotation: Vec<UnitQuaternion<f64>>,
    /// Iteration budget of the rotation extraction per update.
    pub rotation_iterations: usize,
}

impl ElasticSolids {
    /// Rest state from the solid particles of `particles` at t = 0, with the
    /// default neighbour search.
    pub fn new(particles: &ParticleSystem, kernel: CubicKernel) -> Self {
        let mut search = SearchKind::default().create();
        Self::with_search(particles, kernel, search.as_mut())
    }

    /// Rest state with a given neighbour search (rebuilt on the solids).
    pub fn with_search(
        particles: &ParticleSystem,
        kernel: CubicKernel,
        search: &mut dyn NeighborSearch,
    ) -> Self {
        let set = &particles.dynamic;
        let solids = particles.solid_range();
        let n = solids.len();
        let rest_position: Vec<Vector3<f64>> = set.position[solids.clone()].to_vec();
        let object = &set.object[solids.clone()];
        let material = &set.material[solids.clone()];
        let mass = &set.mass[solids];

        let list = if n == 0 {
            NeighborList::empty(0)
        } else {
            search.build(&rest_position, kernel.h());
            let found = search.find(&rest_position, true);
            // Same object only; symmetrised so that every pair has its reverse
            // even if a search were to answer asymmetrically at exactly `h`.
            let mut rows: Vec<Vec<u32>> = vec![Vec::new(); n];
            for i in 0..n {
                for &j in found.row(i) {
                    let j = j as usize;
                    if j != i && object[i] == object[j] && material[i] == material[j] {
                        rows[i].push(j as u32);
                        rows[j].push(i as u32);
                    }
                }
            }
            rows.par_iter_mut().for_each(|r| {
                r.sort_unstable();
                r.dedup();
            });
            NeighborList::from_rows(&rows)
        };
        let volume: Vec<f64> = (0..n)
            .into_par_iter()
            .map(|i| {
                let sum: f64 = list
                    .row(i)
                    .iter()
                    .map(|&j| {
                        mass[j as usize]
                            * kernel.w_vec(&(rest_position[i] - rest_position[j as usize]))
                    })
                    .sum();
                mass[i] / (mass[i] * kernel.w0() + sum)
            })
            .collect();
        let kernel_gradient: Vec<Vector3<f32>> = (0..n)
            .into_par_iter()
            .flat_map_iter(|i| {
                let (list, rest_position) = (&list, &rest_position);
                list.row(i).iter().map(move |&j| {
                    kernel
                        .grad(&(rest_position[i] - rest_position[j as usize]))
                        .cast()
                })
            })
            .collect();
        let mut topology = RestTopology {
            list,
            volume,
            kernel_gradient: RestGradients::new(kernel_gradient),
            frames: RestFrames::default(),
            volume_gradient_sum: Vec::new(),
        };
        // B_i(x⁰) with x⁰_ji = x⁰_j - x⁰_i; L_i = (B_iᵀ)⁻¹ and E_i = B_i L_iᵀ.
        let rest_sum: Vec<Matrix3<f64>> = (0..n)
            .into_par_iter()
            .map(|i| topology.outer_sum(i, |j| rest_position[j] - rest_position[i]))
            .collect();
        topology.frames = RestFrames::new(
            rest_sum
                .par_iter()
                .map(|b| {
                    let correction = invert_correction(&b.transpose());
                    RestFrame {
                        correction,
                        rest_frame: b * correction.transpose(),
                    }
                })
                .collect(),
        );
        topology.volume_gradient_sum = (0..n)
            .into_par_iter()
            .map(|i| {
                let mut sum = Vector3::zeros();
                topology.for_each_pair(i, |j, w| sum += w * topology.volume[j]);
                sum
            })
            .collect();

        Self {
            topology: Arc::new(topology),
            rest_position: rest_position.into(),
            pair_weight: OnceLock::new(),
            rotation: vec![UnitQuaternion::identity(); n],
            rotation_iterations: DEFAULT_ROTATION_ITERATIONS,
        }
    }

    /// Number of solid particles.
    pub fn len(&self) -> usize {
        self.rest_position.len()
    }

    pub fn is_empty(&self) -> bool {
        self.rest_position.is_empty()
    }

    /// Rest neighbours by solid-local index (row `s` is solid `s`).
    pub fn rest_neighbors(&self) -> &NeighborList {
        &self.topology.list
    }

    /// Rest SPH volume `V̄` per solid.
    pub fn rest_volumes(&self) -> &[f64] {
        &self.topology.volume
    }

    /// Rest positions `x⁰` per solid.
    pub fn rest_positions(&self) -> &[Vector3<f64>] {
        &self.rest_position
    }

    /// How many distinct rest kernel gradients the pairs share when they
    /// are kept as a palette (a lattice sampling); None when each pair
    /// keeps its own.
    pub fn rest_gradient_palette(&self) -> Option<usize> {
        self.topology.kernel_gradient.palette_len()
    }

    /// Kernel correction `L_s` of solid `s`.
    pub fn correction(&self, s: usize) -> Matrix3<f64> {
        *self.topology.correction(s)
    }

    /// How many distinct pairs of correction and rest frame the solids
    /// share when they are kept as a palette (a lattice sampling); None
    /// when each solid keeps its own.
    pub fn rest_frame_palette(&self) -> Option<usize> {
        self.topology.frames.palette_len()
    }

    /// The current rotation `R_s` of solid `s`.
    pub fn rotation(&self, s: usize) -> Matrix3<f64> {
        self.rotation[s].to_rotation_matrix().into_inner()
    }

    /// All current rotations as unit quaternions.
    pub fn rotations(&self) -> &[UnitQuaternion<f64>] {
        &self.rotation
    }

    /// Overwrite the rotations (e.g. when resuming from a saved state).
    pub fn set_rotations(&mut self, rotations: Vec<UnitQuaternion<f64>>) {
        assert_eq!(rotations.len(), self.len());
        self.rotation = rotations;
    }

    /// The rotations to overwrite in place (one per solid particle).
    pub fn rotations_mut(&mut self) -> &mut Vec<UnitQuaternion<f64>> {
        &mut self.rotation
    }

    /// `F_s = Σ_j (x_j - x_s) ⊗ c_sj` from the current positions.
    pub fn deformation_gradient(&self, particles: &ParticleSystem, s: usize) -> Matrix3<f64> {
        let x = &particles.dynamic.position[particles.n_fluid..];
        let t = &self.topology;
        t.outer_sum(s, |j| x[j] - x[s]) * t.correction(s).transpose()
    }

    /// `F` of every solid.
    pub fn deformation_gradients(&self, particles: &ParticleSystem) -> Vec<Matrix3<f64>> {
        self.check(particles);
        (0..self.len())
            .into_par_iter()
            .map(|s| self.deformation_gradient(particles, s))
            .collect()
    }

    /// Extract this step's rotations from the current positions, warm-started
    /// from the last ones (docs/model.md §5: before the right-hand side is
    /// assembled). Returns the deformation gradients `F` it extracted them
    /// from, which [`ElasticSolids::block`] needs for the same positions:
    /// one pass over the rest pairs serves both.
    pub fn update_rotations(&mut self, particles: &ParticleSystem) -> Vec<Matrix3<f64>> {
        let mut deformation = vec![Matrix3::zeros(); self.len()];
        self.update_rotations_into(particles, &mut deformation);
        deformation
    }

    /// [`ElasticSolids::update_rotations`] with the deformation gradients
    /// written into `deformation` (one per solid).
    pub fn update_rotations_into(
        &mut self,
        particles: &ParticleSystem,
        deformation: &mut [Matrix3<f64>],
    ) {
        self.check(particles);
        assert_eq!(deformation.len(), self.len(), "one gradient per solid");
        let iterations = self.rotation_iterations;
        let mut rotation = std::mem::take(&mut self.rotation);
        rotation
            .par_iter_mut()
            .zip(deformation.par_iter_mut())
            .enumerate()
            .for_each(|(s, (r, out))| {
                let f = self.deformation_gradient(particles, s);
                extract_rotation(&f, r, iterations);
                *out = f;
            });
        self.rotation = rotation;
    }

    /// Forget the rotations (all identity).
    pub fn reset_rotations(&mut self) {
        self.rotation
            .iter_mut()
            .for_each(|r| *r = UnitQuaternion::identity());
    }

    fn check(&self, particles: &ParticleSystem) {
        assert_eq!(
            particles.n_solid(),
            self.len(),
            "the solid particles changed since the elastic rest state was built"
        );
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        let t = &self.topology;
        let vector = std::mem::size_of::<Vector3<f64>>();
        t.list.memory_bytes()
            + t.volume.capacity() * 8
            + t.kernel_gradient.memory_bytes()
            + t.frames.memory_bytes()
            + (t.volume_gradient_sum.capacity() + self.rest_position.len()) * vector
            + self.pair_weight.get().map_or(0, |w| w.len() * 8)
            + self.rotation.capacity() * std::mem::size_of::<UnitQuaternion<f64>>()
    }
}

/// `m⁻¹`, or the identity when `m` is singular or the inverse is not finite.
fn invert_correction(m: &Matrix3<f64>) -> Matrix3<f64> {
    let det = m.determinant();
    if det.is_nan() || det.abs() <= SINGULAR_CORRECTION_DETERMINANT {
        return Matrix3::identity();
    }
    match m.try_inverse() {
        Some(inv) if inv.iter().all(|x| x.is_finite()) => inv,
        _ => Matrix3::identity(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gradients::MAX_PALETTE;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    /// The product's two row sums in vector lanes are [`RestTopology::pair_sum`]
    /// of their terms (`u_j wᵀ`, `Z_j w`) bit for bit, with the gradients kept
    /// as a palette and one per pair, over rows of every length to 40 with
    /// values of no pattern.
    #[test]
    fn elastic_row_sums_in_vector_lanes_are_the_pair_sums_bit_for_bit() {
        let mut rng = StdRng::seed_from_u64(5);
        let n = 300;
        let rows: Vec<Vec<u32>> = (0..n)
            .map(|i| (0..i % 41).map(|_| rng.gen_range(0..n as u32)).collect())
            .collect();
        let pairs: usize = rows.iter().map(Vec::len).sum();
        let list = NeighborList::from_rows(&rows);
        let mut vector = |s: f64| {
            Vector3::new(
                rng.gen_range(-s..s),
                rng.gen_range(-s..s),
                rng.gen_range(-s..s),
            )
        };
        let u: Vec<Vector3<f64>> = (0..n).map(|_| vector(2.0)).collect();
        let z: Vec<Matrix3<f64>> = (0..n)
            .map(|_| Matrix3::from_columns(&[vector(1e3), vector(1.0), vector(1e-2)]))
            .collect();
        let few: Vec<Vector3<f32>> = (0..7).map(|_| vector(50.0).cast()).collect();
        let palette: Vec<Vector3<f32>> = (0..pairs).map(|k| few[k * 5 % 7]).collect();
        let own: Vec<Vector3<f32>> = (0..pairs).map(|_| vector(50.0).cast()).collect();
        assert!(pairs > MAX_PALETTE);
        for (gradients, shared) in [(palette, true), (own, false)] {
            let topology = RestTopology {
                list: list.clone(),
                kernel_gradient: RestGradients::new(gradients),
                ..Default::default()
            };
            assert_eq!(topology.kernel_gradient.palette_len().is_some(), shared);
            let bits3 = |m: Matrix3<f64>| m.map(f64::to_bits);
            let bits = |v: Vector3<f64>| v.map(f64::to_bits);
            for i in 0..n {
                let outer = topology.pair_sum(i, |j, w| u[j] * w.transpose());
                assert_eq!(
                    bits3(topology.weighted_outer_sum(i, &u)),
                    bits3(outer),
                    "row {i}"
                );
                let force = topology.pair_sum(i, |j, w| z[j] * w);
                assert_eq!(bits(topology.weighted_sum(i, &z)), bits(force), "row {i}");
            }
        }
    }
}
