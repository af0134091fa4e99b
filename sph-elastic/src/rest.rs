//! Persistent state of the elastic solids (MODEL.md §3, implicit corotated
//! linear elasticity of Peer et al. 2018), built once at t = 0.
//!
//! For every solid particle `i` (solid-local index `s = k - n_fluid` of
//! dynamic particle `k`; solids are never reordered):
//! - its rest neighbours: the solid particles of the same object within `h`
//!   at t = 0, itself excluded, as a symmetric compressed-row list with a
//!   reverse index (the flat position of pair `(j, i)` for pair `(i, j)`);
//! - its rest position `x⁰_i` and rest SPH volume
//!   `V̄_i = m_i / (m_i W_0 + Σ_j m_j W⁰_ij)`;
//! - its kernel correction `L_i = (-Σ_j V̄_j ∇W(x⁰_j - x⁰_i) ⊗ (x⁰_j - x⁰_i))⁻¹`
//!   (identity when singular or not finite) and, per pair, the weighted
//!   corrected rest gradient `c_ij = V̄_j L_i ∇W(x⁰_ij)` with
//!   `x⁰_ij = x⁰_i - x⁰_j`, and the same of the reverse pair, `c_ji`, stored
//!   in row `i` (so that a pass over row `i` never looks up row `j`);
//! - per particle the rest sums `Σ_j c_ij` and `E_i = Σ_j x⁰_ji ⊗ c_ij`
//!   (`I` wherever `L_i` is invertible);
//! - its rotation `R_i`, extracted each step from
//!   `F_i = Σ_j (x_j - x_i) ⊗ c_ij` by the method of Müller et
//!   al. 2016, warm-started from the previous step.
//!
//! Sign check: `∇W` is odd, so the matrix inside `L_i` equals
//! `-Σ_j V̄_j ∇W(x⁰_ij) ⊗ x⁰_ij`; for positions `x = A x⁰ + t` the sum in `F_i`
//! is `-A Σ_j V̄_j x⁰_ij ∇W(x⁰_ij)ᵀ L_iᵀ = A (L_i⁻¹)ᵀ L_iᵀ = A` exactly, at every
//! particle whose correction is invertible (tested).

use crate::rotation::{extract_rotation, DEFAULT_ROTATION_ITERATIONS};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use rayon::prelude::*;
use sph_core::kernel::CubicKernel;
use sph_core::neighbors::{NeighborList, NeighborSearch, SearchKind};
use sph_core::particles::{gather, ParticleSystem};
use std::sync::Arc;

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
    /// `c_ij = V̄_j L_i ∇W(x⁰_ij)` per pair `(i, j)` of `list`.
    pub(crate) gradient: Vec<Vector3<f64>>,
    /// `c_ji = V̄_i L_j ∇W(x⁰_ji)` per pair `(i, j)` of `list` (the reverse
    /// pair's gradient, in row `i`'s order).
    pub(crate) back_gradient: Vec<Vector3<f64>>,
    /// `Σ_j c_ij` per particle.
    pub(crate) gradient_sum: Vec<Vector3<f64>>,
    /// `E_i = Σ_j (x⁰_j - x⁰_i) ⊗ c_ij` per particle.
    pub(crate) rest_frame: Vec<Matrix3<f64>>,
}

/// Rest state and rotations of all elastic solid particles.
#[derive(Debug)]
pub struct ElasticSolids {
    pub(crate) topology: Arc<RestTopology>,
    rest_position: Vec<Vector3<f64>>,
    /// `L_i`.
    correction: Vec<Matrix3<f64>>,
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
        let reverse: Vec<u32> = (0..n)
            .into_par_iter()
            .flat_map_iter(|i| {
                let list = &list;
                list.row(i).iter().map(move |&j| {
                    let j = j as usize;
                    let k = list
                        .row(j)
                        .binary_search(&(i as u32))
                        .expect("rest neighbourhoods are symmetric by construction");
                    (list.row_start(j) + k) as u32
                })
            })
            .collect();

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

        let correction: Vec<Matrix3<f64>> = (0..n)
            .into_par_iter()
            .map(|i| {
                let mut m = Matrix3::zeros();
                for &j in list.row(i) {
                    let j = j as usize;
                    let xji = rest_position[j] - rest_position[i];
                    m -= kernel.grad(&xji) * xji.transpose() * volume[j];
                }
                invert_correction(&m)
            })
            .collect();

        let gradient: Vec<Vector3<f64>> = (0..n)
            .into_par_iter()
            .flat_map_iter(|i| {
                let (list, rest_position, correction, volume) =
                    (&list, &rest_position, &correction, &volume);
                list.row(i).iter().map(move |&j| {
                    let j = j as usize;
                    correction[i] * kernel.grad(&(rest_position[i] - rest_position[j])) * volume[j]
                })
            })
            .collect();
        let back_gradient = gather(&gradient, &reverse);
        let gradient_sum: Vec<Vector3<f64>> = (0..n)
            .into_par_iter()
            .map(|i| row_values(&list, &gradient, i).iter().sum())
            .collect();
        let rest_frame: Vec<Matrix3<f64>> = (0..n)
            .into_par_iter()
            .map(|i| {
                let c = row_values(&list, &gradient, i);
                list.row(i)
                    .iter()
                    .zip(c)
                    .map(|(&j, c)| (rest_position[j as usize] - rest_position[i]) * c.transpose())
                    .sum()
            })
            .collect();

        Self {
            topology: Arc::new(RestTopology {
                list,
                volume,
                gradient,
                back_gradient,
                gradient_sum,
                rest_frame,
            }),
            rest_position,
            correction,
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

    /// Kernel correction `L` per solid.
    pub fn corrections(&self) -> &[Matrix3<f64>] {
        &self.correction
    }

    /// `c_ij = V̄_j L_i ∇W(x⁰_i - x⁰_j)` per pair of [`Self::rest_neighbors`].
    pub fn weighted_rest_gradients(&self) -> &[Vector3<f64>] {
        &self.topology.gradient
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

    /// `F_s = Σ_j (x_j - x_s) ⊗ c_sj` from the current positions.
    pub fn deformation_gradient(&self, particles: &ParticleSystem, s: usize) -> Matrix3<f64> {
        let x = &particles.dynamic.position[particles.n_fluid..];
        let list = &self.topology.list;
        let c = row_values(list, &self.topology.gradient, s);
        let mut f = Matrix3::zeros();
        for (&j, c) in list.row(s).iter().zip(c) {
            f += (x[j as usize] - x[s]) * c.transpose();
        }
        f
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
    /// from the last ones (MODEL.md §5: before the right-hand side is assembled).
    pub fn update_rotations(&mut self, particles: &ParticleSystem) {
        self.check(particles);
        let iterations = self.rotation_iterations;
        let mut rotation = std::mem::take(&mut self.rotation);
        rotation.par_iter_mut().enumerate().for_each(|(s, r)| {
            let f = self.deformation_gradient(particles, s);
            extract_rotation(&f, r, iterations);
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
        let matrix = std::mem::size_of::<Matrix3<f64>>();
        t.list.memory_bytes()
            + t.volume.capacity() * 8
            + (t.gradient.capacity() + t.back_gradient.capacity() + t.gradient_sum.capacity())
                * vector
            + t.rest_frame.capacity() * matrix
            + self.rest_position.capacity() * vector
            + self.correction.capacity() * matrix
            + self.rotation.capacity() * std::mem::size_of::<UnitQuaternion<f64>>()
    }
}

/// The values of row `i` of a per-pair array of `list`.
#[inline]
pub(crate) fn row_values<'a, T>(list: &NeighborList, values: &'a [T], i: usize) -> &'a [T] {
    &values[list.row_start(i)..list.row_start(i + 1)]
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
