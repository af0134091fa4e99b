//! Zero-energy-mode control of the elasticity (docs/model.md §3,
//! "Zero-energy modes"), after the idea of Ganzenmüller 2015: a stiffness
//! against the part of each pair's separation that the particle's own
//! deformation gradient does not predict.
//!
//! The elasticity block sees a particle's neighbourhood only through its
//! first-order deformation gradient `F_i = Σ_j (x_j - x_i) ⊗ c_ij`
//! (`c_ij = V̄_j L_i ∇W(x⁰_ij)`), and a field that alternates from particle
//! to particle (a checkerboard on a lattice) has `F_i - I = 0`: it costs no
//! elastic energy. Such motions are held by the particles' mass alone, so
//! for a stiff solid they are the smallest eigenvalues of `M - Δt A`
//! besides the rigid motions, and block-Jacobi's CG needs many iterations to
//! resolve them. This block gives them a stiffness of their own.
//!
//! Per rest pair, with `y_ij = x⁰_j - x⁰_i` and the displacement `u = x - x⁰`,
//! the pair's error `e_ij = (u_j - u_i) - G_i(u) y_ij` with
//! `G_i(u) = Σ_k (u_k - u_i) ⊗ c_ik` (zero for every affine `u`, rigid
//! motions and uniform strains included, wherever `L_i` is invertible), and
//! the energy
//!
//! `E = ½ Σ_i Σ_j κ_ij |e_ij|²`, `κ_ij = α_i μ_i(S) V̄_i V̄_j W(x⁰_ij) / |x⁰_ij|²`
//!
//! with `α` the material's `hourglassStiffness` and `μ(S)` its softened
//! shear modulus (`block.rs`). `E` is quadratic in `u`: its force
//! `f = -∂E/∂u = -H u` is linear and `H` symmetric positive semi-definite,
//! so the block keeps the system symmetric positive definite. With
//! `s_i = Σ_j κ_ij e_ij`, `M_i = Σ_j κ_ij e_ij ⊗ y_ij` and `ĉ_i = Σ_j c_ij`:
//!
//! `f_k = s_k - M_k ĉ_k + Σ_{i∈N(k)} (M_i c_ik - κ_ik e_ik)`.
//!
//! In `A` (velocity part) the force of the displacement `Δt v`; in `b` the
//! force of the present displacement. `e` is a scalar combination of the
//! particles' vectors, so every 3×3 entry of `H` is a multiple of `I`.
//! Rows whose correction is singular (`L_i = I` though `E_i ≠ I`) hold no
//! energy: there an affine field has an error of its own.

use crate::block::add_solid_forces;
use crate::params::{ElasticParams, HOURGLASS_STIFFNESS};
use crate::rest::{ElasticSolids, RestTopology};
use crate::saturated_lame;
use nalgebra::{DMatrix, Matrix3, Vector3};
use rayon::prelude::*;
use sph_core::block::{Block, BlockEntry, MemStack, StackReq};
use sph_core::context::StepContext;
use std::sync::Arc;

/// A row's correction is invertible when its rest frame `E_i` is the
/// identity to this (dimensionless) tolerance.
const INVERTIBLE_FRAME: f64 = 1e-9;

/// Whether any material of the step asks for the control.
pub fn needs_hourglass_control(ctx: &StepContext) -> bool {
    ctx.materials.iter().any(|m| {
        m.solid_params()
            .is_some_and(|s| s.params.number(&HOURGLASS_STIFFNESS) > 0.0)
    })
}

/// One step's zero-energy-mode block over the solid slots.
pub struct HourglassBlock {
    topology: Arc<RestTopology>,
    rest_position: Arc<[Vector3<f64>]>,
    /// Slot of solid 0.
    offset: usize,
    dt: f64,
    /// `α_i μ_i(S)` per solid (0 where the row holds no energy).
    stiffness: Vec<f64>,
    /// `φ_ij = V̄_i V̄_j W(x⁰_ij) / |x⁰_ij|²` per rest pair, in row order
    /// (symmetric: row `k` holds `φ_ki = φ_ik`), so that `κ_ij = α_i μ_i φ_ij`;
    /// a rest quantity, made once ([`ElasticSolids`] keeps it).
    weight: Arc<[f64]>,
    /// Forces of the present displacement per solid.
    rhs: Vec<Vector3<f64>>,
}

/// Per-row sums of one evaluation of the force that its neighbours read.
#[derive(Clone, Copy, Default)]
struct RowSums {
    /// `G_i(u)`.
    gradient: Matrix3<f64>,
    /// `M_i L_i` (so that `M_i c_ik = V̄_k (M_i L_i) w_ik`).
    moment: Matrix3<f64>,
}

impl ElasticSolids {
    /// This step's zero-energy-mode block from the present positions,
    /// materials and saturations; None when no solid holds such an energy.
    pub fn hourglass_block(&self, ctx: &StepContext) -> Option<HourglassBlock> {
        let n = self.len();
        let particles = ctx.particles;
        assert_eq!(
            particles.n_solid(),
            n,
            "the solid particles changed since the elastic rest state was built"
        );
        let topology = &self.topology;
        // Per material: α and the elastic law (None for fluids).
        let laws: Vec<Option<(f64, ElasticParams)>> = ctx
            .materials
            .iter()
            .map(|m| {
                m.solid_params().map(|s| {
                    (
                        s.params.number(&HOURGLASS_STIFFNESS),
                        ElasticParams::of(&s.params),
                    )
                })
            })
            .collect();
        let stiffness: Vec<f64> = (0..n)
            .into_par_iter()
            .map(|s| {
                let k = particles.n_fluid + s;
                let Some((alpha, law)) = &laws[particles.dynamic.material[k] as usize] else {
                    return 0.0;
                };
                let invertible =
                    (topology.rest_frame(s) - Matrix3::identity()).abs().max() <= INVERTIBLE_FRAME;
                if *alpha == 0.0 || !invertible || topology.list.row(s).is_empty() {
                    return 0.0;
                }
                let saturation = ctx.porous.map_or(0.0, |p| p.saturation[k]);
                let (mu, _, _) = saturated_lame(law, saturation);
                alpha * mu
            })
            .collect();
        if stiffness.iter().all(|&k| k == 0.0) {
            return None;
        }
        let weight = Arc::clone(self.pair_weight.get_or_init(|| {
            let rest = &self.rest_position;
            let (kernel, volume) = (ctx.kernel, &topology.volume);
            (0..n)
                .into_par_iter()
                .flat_map_iter(|i| {
                    topology.list.row(i).iter().map(move |&j| {
                        let j = j as usize;
                        let r2 = (rest[j] - rest[i]).norm_squared();
                        volume[i] * volume[j] * kernel.w(r2.sqrt()) / r2
                    })
                })
                .collect::<Vec<f64>>()
                .into()
        }));
        let mut block = HourglassBlock {
            topology: Arc::clone(topology),
            rest_position: Arc::clone(&self.rest_position),
            offset: particles.n_fluid,
            dt: ctx.dt,
            stiffness,
            weight,
            rhs: Vec::new(),
        };
        let solids = particles.solid_range();
        let displacement: Vec<Vector3<f64>> = particles.dynamic.position[solids]
            .par_iter()
            .zip(self.rest_position.par_iter())
            .map(|(x, x0)| x - x0)
            .collect();
        let mut rows = vec![RowSums::default(); n];
        let mut rhs = vec![Vector3::zeros(); n];
        block.add_forces(&displacement, &mut rows, &mut rhs, 1.0);
        block.rhs = rhs;
        Some(block)
    }
}

impl HourglassBlock {
    /// Number of solid slots.
    pub fn len(&self) -> usize {
        self.stiffness.len()
    }

    pub fn is_empty(&self) -> bool {
        self.stiffness.is_empty()
    }

    /// The right-hand side forces per solid (solid-local index).
    pub fn rhs_forces(&self) -> &[Vector3<f64>] {
        &self.rhs
    }

    /// `y_ij = x⁰_j - x⁰_i`.
    #[inline]
    fn arm(&self, i: usize, j: usize) -> Vector3<f64> {
        self.rest_position[j] - self.rest_position[i]
    }

    /// `φ` of the rest pairs of row `i`, in row order.
    #[inline]
    fn weights(&self, i: usize) -> &[f64] {
        let start = self.topology.list.row_start(i);
        &self.weight[start..start + self.topology.list.row(i).len()]
    }

    /// `f(i, w_ki, κ_i, φ_ik, y_ik)` for the pairs `(i, k)` of the rows `i`
    /// that have `k` as a rest neighbour and hold an energy (`κ_i =
    /// α_i μ_i`), walked along row `k`: the stored gradient of `(k, i)` is
    /// `w_ki = -w_ik`.
    #[inline]
    fn for_each_reverse_pair(
        &self,
        k: usize,
        mut f: impl FnMut(usize, Vector3<f64>, f64, f64, Vector3<f64>),
    ) {
        let mut weights = self.weights(k).iter();
        self.topology.for_each_pair(k, |i, w_ki| {
            let phi = *weights.next().expect("one weight per pair");
            let kappa = self.stiffness[i];
            if kappa != 0.0 {
                f(i, w_ki, kappa, phi, self.arm(i, k));
            }
        });
    }

    /// `c_ij = V̄_j L_i w_ij` from the stored `w_ij`.
    #[inline]
    fn corrected(&self, i: usize, j: usize, w: &Vector3<f64>) -> Vector3<f64> {
        self.topology.correction(i) * w * self.topology.volume[j]
    }

    /// `out += scale · f(u)`, `f = -H u` (module doc), over solid-local
    /// arrays, with the per-row sums in `rows`.
    fn add_forces(
        &self,
        u: &[Vector3<f64>],
        rows: &mut [RowSums],
        out: &mut [Vector3<f64>],
        scale: f64,
    ) {
        let t = &self.topology;
        // Each row's own part `s_i - M_i ĉ_i` goes straight to `out`.
        rows.par_iter_mut()
            .zip(out.par_iter_mut())
            .enumerate()
            .for_each(|(i, (row, o))| {
                let kappa = self.stiffness[i];
                if kappa == 0.0 {
                    *row = RowSums::default();
                    return;
                }
                // G_i(u) = B_i(u) L_iᵀ.
                let gradient = t.outer_sum(i, |k| u[k] - u[i]) * t.correction(i).transpose();
                let (mut sum, mut moment) = (Vector3::zeros(), Matrix3::zeros());
                for (&j, &phi) in t.list.row(i).iter().zip(self.weights(i)) {
                    let j = j as usize;
                    let y = self.arm(i, j);
                    let e = (u[j] - u[i]) - gradient * y;
                    sum += e * (kappa * phi);
                    moment += e * (kappa * phi) * y.transpose();
                }
                let corrected_moment = moment * t.correction(i);
                // ĉ_i = L_i σ_i.
                *o += (sum - corrected_moment * t.volume_gradient_sum[i]) * scale;
                *row = RowSums {
                    gradient,
                    moment: corrected_moment,
                };
            });
        let rows = &*rows;
        out.par_iter_mut().enumerate().for_each(|(k, o)| {
            let (mut f, mut moment_sum) = (Vector3::zeros(), Vector3::zeros());
            self.for_each_reverse_pair(k, |i, w_ki, kappa, phi, y| {
                let e = (u[k] - u[i]) - rows[i].gradient * y;
                // M_i c_ik with c_ik = -V̄_k L_i w_ki.
                moment_sum += rows[i].moment * w_ki;
                f -= e * (kappa * phi);
            });
            *o += (f - moment_sum * t.volume[k]) * scale;
        });
    }

    /// The scalar coefficients of `e_ij` over the row's slots: `(i, -1 +
    /// ĉ_i·y)`, `(k, -c_ik·y)` per neighbour `k` and `+1` at `j`, in the
    /// order of `[i, row i...]`.
    fn coefficients(&self, i: usize, j: usize, y: &Vector3<f64>) -> Vec<f64> {
        let t = &self.topology;
        let own = t.correction(i) * t.volume_gradient_sum[i];
        let mut c = vec![own.dot(y) - 1.0];
        t.for_each_pair(i, |k, w| {
            c.push(-self.corrected(i, k, &w).dot(y) + if k == j { 1.0 } else { 0.0 });
        });
        c
    }
}

impl Block for HourglassBlock {
    fn name(&self) -> &'static str {
        "hourglass control"
    }

    fn product_scratch(&self) -> StackReq {
        StackReq::new::<RowSums>(self.len())
    }

    fn add_product_in(&self, v: &[Vector3<f64>], out: &mut [Vector3<f64>], stack: &mut MemStack) {
        let n = self.len();
        let (mut rows, _) = stack.make_with(n, |_| RowSums::default());
        let range = self.offset..self.offset + n;
        // A v: the force of the displacement Δt v.
        self.add_forces(&v[range.clone()], &mut rows, &mut out[range], self.dt);
    }

    fn add_rhs(&self, out: &mut [Vector3<f64>]) {
        add_solid_forces(&self.rhs, self.offset, out);
    }

    fn add_diagonal(&self, out: &mut [Matrix3<f64>]) {
        let n = self.len();
        let t = &self.topology;
        // Q_i = Σ_j κ_ij y_ij ⊗ y_ij and the row's own part
        // Σ_j κ_ij (ĉ_i·y_ij - 1)².
        let (q, own): (Vec<Matrix3<f64>>, Vec<f64>) = (0..n)
            .into_par_iter()
            .map(|i| {
                let kappa = self.stiffness[i];
                let (mut q, mut own) = (Matrix3::zeros(), 0.0);
                if kappa == 0.0 {
                    return (q, own);
                }
                let c = t.correction(i) * t.volume_gradient_sum[i];
                for (&j, &phi) in t.list.row(i).iter().zip(self.weights(i)) {
                    let y = self.arm(i, j as usize);
                    q += y * y.transpose() * (kappa * phi);
                    own += kappa * phi * (c.dot(&y) - 1.0).powi(2);
                }
                (q, own)
            })
            .unzip();
        out[self.offset..self.offset + n]
            .par_iter_mut()
            .enumerate()
            .for_each(|(k, d)| {
                // From the rows i ∋ k: κ_ik (1 - 2 c_ik·y_ik) + c_ikᵀ Q_i c_ik.
                let mut h = own[k];
                self.for_each_reverse_pair(k, |i, w_ki, kappa, phi, y| {
                    let c = -self.corrected(i, k, &w_ki);
                    h += kappa * phi * (1.0 - 2.0 * c.dot(&y)) + c.dot(&(q[i] * c));
                });
                *d -= Matrix3::identity() * (h * self.dt);
            });
    }

    /// Assembled row by row from the explicit coefficients of each pair's
    /// error: `H = Σ_i Σ_j κ_ij a_ij a_ijᵀ ⊗ I`.
    fn add_entries(&self, out: &mut Vec<BlockEntry>) {
        let t = &self.topology;
        let per_row: Vec<Vec<BlockEntry>> = (0..self.len())
            .into_par_iter()
            .map(|i| {
                let kappa = self.stiffness[i];
                if kappa == 0.0 {
                    return Vec::new();
                }
                let slots: Vec<usize> = std::iter::once(i)
                    .chain(t.list.row(i).iter().map(|&j| j as usize))
                    .collect();
                let m = slots.len();
                let mut h = DMatrix::<f64>::zeros(m, m);
                for (&j, &phi) in t.list.row(i).iter().zip(self.weights(i)) {
                    let y = self.arm(i, j as usize);
                    let a = nalgebra::DVector::from_vec(self.coefficients(i, j as usize, &y));
                    h += &a * a.transpose() * (kappa * phi);
                }
                let mut entries = Vec::with_capacity(m * m);
                for (p, &row) in slots.iter().enumerate() {
                    for (q, &col) in slots.iter().enumerate() {
                        entries.push(BlockEntry {
                            row: self.offset + row,
                            col: self.offset + col,
                            value: Matrix3::identity() * (-self.dt * h[(p, q)]),
                        });
                    }
                }
                entries
            })
            .collect();
        for entries in per_row {
            out.extend(entries);
        }
    }
}
