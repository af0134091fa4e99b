//! The elasticity block of the non-pressure system (docs/model.md §3, Eq. 5;
//! implicit corotated linear elasticity of Peer et al. 2018), on the
//! solid-solid slots of the unknowns.
//!
//! With `g_ij = R_i L_i ∇W(x⁰_ij)` and the rest neighbours and volumes `V̄`:
//! - product (velocity part, `A v`): `∇u_i = Δt Σ_j V̄_j (v_j - v_i) ⊗ g_ij`,
//!   `ε = sym(∇u)`, `P_i = 2μ(S) ε + λ(S) tr(ε) I`,
//!   `f_i = Σ_j V̄_i V̄_j (P_i g_ij - P_j g_ji)`; `A` contains `Δt` itself;
//! - right-hand side (present deformation, `b`):
//!   `F_i = I + Σ_j V̄_j ((x_j - x_i) - R_i (x⁰_j - x⁰_i)) ⊗ g_ij`,
//!   `ε = sym(F) - I`, `P_i = 2μ(S) ε + λ(S) tr(ε) I - λ β S_i I` (dry `λ` in
//!   the bloating term), same force sum;
//! - Lamé `μ = E / (2(1+ν))`, `λ = Eν / ((1+ν)(1-2ν))`, softened
//!   `μ(S) = max(1 + S σ_shear, 1e-3) μ`, `λ(S) = max(1 + S σ_vol, 1e-3) λ`.
//!   The `λ tr(ε)` term carries `λ` (the public reference code drops it).
//!
//! Energy form of the operator: write `∇u_i = Δt Σ_k v_k ⊗ a_ik` with
//! `a_ik = V̄_k g_ik` for a rest neighbour `k` and `a_ii = -Σ_j V̄_j g_ij`, i.e.
//! `∇u_i = Δt G_i v` with `G_i` built from 9×3 pieces `w ↦ vec(w ⊗ a_ik)`, and
//! `D_i` the isotropic map `X ↦ μ_i (X + Xᵀ) + λ_i tr(X) I`. Then
//! `A = -Δt Σ_i V̄_i G_iᵀ D_i G_i` (symmetric, negative semi-definite; the
//! force sum above is this form because rest neighbourhoods are symmetric).
//! Its 3×3 entry `(k, l)` is `-Δt Σ_i V̄_i [μ_i ((a_ik·a_il) I + a_il a_ikᵀ) +
//! λ_i a_ik a_ilᵀ]`; the diagonal uses this closed form, the entries are
//! assembled from the explicit 9×3 pieces, and the product from the force
//! sum, so the tests compare three derivations.
//!
//! Fixed particles need nothing here: the solver masks their slots.

use crate::params::ElasticParams;
use crate::rest::{ElasticSolids, RestTopology};
use nalgebra::{Matrix3, SMatrix, Vector3};
use rayon::prelude::*;
use sph_core::arena::{Lent, StepArena};
use sph_core::block::{Block, BlockEntry, MemStack, StackReq, SymmetricSum};
use sph_core::context::StepContext;
use std::sync::Arc;

/// Softened moduli never drop below this fraction of the dry ones.
pub const MIN_SOFTENING_FACTOR: f64 = 1e-3;

/// Lamé parameters `(μ, λ)` from Young's modulus and Poisson's ratio.
pub fn lame(youngs_modulus: f64, poissons_ratio: f64) -> (f64, f64) {
    let e = youngs_modulus;
    let nu = poissons_ratio;
    let mu = e / (2.0 * (1.0 + nu));
    let lambda = e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
    (mu, lambda)
}

/// The material law of a solid at saturation `s`: softened `(μ(S), λ(S))`
/// and the bloating stress `λ β S` (dry `λ`).
pub fn saturated_lame(params: &ElasticParams, saturation: f64) -> (f64, f64, f64) {
    let (mu, lambda) = lame(params.youngs_modulus, params.poissons_ratio);
    let shear = (1.0 + saturation * params.softening_shear).max(MIN_SOFTENING_FACTOR);
    let volume = (1.0 + saturation * params.softening_volume).max(MIN_SOFTENING_FACTOR);
    (
        shear * mu,
        volume * lambda,
        lambda * params.bloating * saturation,
    )
}

/// The isotropic stress of a displacement (or velocity) gradient `X`:
/// `2μ sym(X) + λ tr(X) I`.
#[inline]
fn isotropic_stress(x: &Matrix3<f64>, mu: f64, lambda: f64) -> Matrix3<f64> {
    (x + x.transpose()) * mu + Matrix3::identity() * (lambda * x.trace())
}

/// One step's elasticity block over the solid slots.
///
/// With `V̄_j g_ij = K_i V̄_j w_ij`, `K_i = R_i L_i` (rest kernel gradients
/// `w`, [`crate::rest`]), every per-pair sum factors the rotation and the
/// correction out: `∇u_i = Δt B_i(v) K_iᵀ` with `B_i(v) = Σ_j V̄_j (v_j -
/// v_i) ⊗ w_ij`, and, as `w_ji = -w_ij`, `f_i = Z_i σ_i + V̄_i Σ_j Z_j w_ij`
/// with `Z_j = V̄_j P_j K_j` and `σ_i = Σ_j V̄_j w_ij`. So a step builds
/// nothing per pair, and both passes of a product read one stored
/// gradient per pair, in row order (2 bytes on a lattice: `gradients.rs`).
///
/// Its frames may be lent by a [`StepArena`] for `'a`.
pub struct ElasticityBlock<'a> {
    topology: Arc<RestTopology>,
    /// Slot of solid 0 (the number of fluid particles).
    offset: usize,
    dt: f64,
    /// `K_i = R_i L_i` per solid.
    frame: Lent<'a, Matrix3<f64>>,
    /// Softened Lamé parameters per solid.
    mu: Vec<f64>,
    lambda: Vec<f64>,
    /// Forces of the present deformation per solid.
    rhs: Vec<Vector3<f64>>,
}

impl ElasticSolids {
    /// This step's block from the current rotations (call
    /// [`ElasticSolids::update_rotations`] first), the deformation
    /// gradients `F` of the current positions (what `update_rotations`
    /// returned, or [`ElasticSolids::deformation_gradients`]), materials
    /// and saturations. None when there is no solid pair.
    pub fn block(
        &self,
        ctx: &StepContext,
        deformation: &[Matrix3<f64>],
    ) -> Option<ElasticityBlock<'static>> {
        let mut stress = deformation.to_vec();
        self.present_stresses(ctx, &mut stress);
        self.block_of_stresses(ctx, &stress)
    }

    /// The weighted stresses `Z_i = V̄_i P_i K_i` of the present (corotated)
    /// deformation, written over the deformation gradients `F_i` they are
    /// made from (each reads only its own): with
    /// `H_i = Σ_j ((x_j - x_i) - R_i x⁰_ji) ⊗ R_i c_ij = F_i R_iᵀ - R_i E_i R_iᵀ`,
    /// `ε = sym(I + H) - I = sym(H)` and
    /// `P_i = 2μ(S) ε + λ(S) tr(ε) I - λ β S_i I`.
    pub fn present_stresses(&self, ctx: &StepContext, deformation: &mut [Matrix3<f64>]) {
        let n = self.len();
        assert_eq!(
            ctx.particles.n_solid(),
            n,
            "the solid particles changed since the elastic rest state was built"
        );
        assert_eq!(deformation.len(), n, "one deformation gradient per solid");
        let topology = &self.topology;
        let laws = material_laws(ctx);
        deformation.par_iter_mut().enumerate().for_each(|(i, f)| {
            let r = self.rotation(i);
            let displacement_gradient = (*f - r * topology.rest_frame(i)) * r.transpose();
            let (mu, lambda, bloating) = self.law(ctx, &laws, i);
            let p = isotropic_stress(&displacement_gradient, mu, lambda)
                - Matrix3::identity() * bloating;
            let frame = r * topology.correction(i);
            *f = weighted_stress(&p, &frame, topology.volume[i]);
        });
    }

    /// This step's block from the current rotations and the weighted
    /// stresses of the present deformation ([`ElasticSolids::present_stresses`]),
    /// materials and saturations. None when there is no solid pair.
    pub fn block_of_stresses(
        &self,
        ctx: &StepContext,
        stress: &[Matrix3<f64>],
    ) -> Option<ElasticityBlock<'static>> {
        self.block_of_stresses_in(ctx, stress, &mut StepArena::heap())
    }

    /// What [`ElasticSolids::block_of_stresses_in`] takes from its arena:
    /// a frame per solid.
    pub fn block_arena_bound(&self) -> StackReq {
        StackReq::new::<Matrix3<f64>>(self.len())
    }

    /// [`ElasticSolids::block_of_stresses`] with the per-solid frames from
    /// `arena`.
    pub fn block_of_stresses_in<'a>(
        &self,
        ctx: &StepContext,
        stress: &[Matrix3<f64>],
        arena: &mut StepArena<'a>,
    ) -> Option<ElasticityBlock<'a>> {
        let n = self.len();
        let topology = &self.topology;
        if n == 0 || topology.list.pairs() == 0 {
            return None;
        }
        let particles = ctx.particles;
        assert_eq!(
            particles.n_solid(),
            n,
            "the solid particles changed since the elastic rest state was built"
        );
        assert_eq!(stress.len(), n, "one stress per solid");
        let laws = material_laws(ctx);
        let (mu, lambda): (Vec<f64>, Vec<f64>) = (0..n)
            .into_par_iter()
            .map(|s| {
                let (mu, lambda, _) = self.law(ctx, &laws, s);
                (mu, lambda)
            })
            .unzip();
        let mut frame = arena.uninit(n);
        frame
            .slots()
            .par_iter_mut()
            .enumerate()
            .for_each(|(s, slot)| {
                slot.write(self.rotation(s) * topology.correction(s));
            });
        let mut block = ElasticityBlock {
            topology: Arc::clone(topology),
            offset: particles.n_fluid,
            dt: ctx.dt,
            // SAFETY: every solid's frame was written above.
            frame: unsafe { frame.assume_init() },
            mu,
            lambda,
            rhs: Vec::new(),
        };
        // Right-hand side: the forces of the present deformation's stresses.
        block.rhs = (0..n)
            .into_par_iter()
            .map(|i| block.force(stress, i))
            .collect();
        Some(block)
    }

    /// Softened Lamé parameters and bloating of solid `s` ([`saturated_lame`])
    /// with the elastic laws of the materials (`laws`, [`material_laws`]),
    /// evaluated where they are used rather than stored per solid.
    fn law(&self, ctx: &StepContext, laws: &[Option<ElasticParams>], s: usize) -> (f64, f64, f64) {
        let k = ctx.particles.n_fluid + s;
        let saturation = ctx.porous.map_or(0.0, |p| p.saturation[k]);
        match &laws[ctx.particles.dynamic.material[k] as usize] {
            Some(params) => saturated_lame(params, saturation),
            None => (0.0, 0.0, 0.0),
        }
    }
}

/// The elastic law of each material of the step (None for fluids).
fn material_laws(ctx: &StepContext) -> Vec<Option<ElasticParams>> {
    ctx.materials
        .iter()
        .map(|m| m.solid_params().map(|s| ElasticParams::of(&s.params)))
        .collect()
}

/// `out[offset + s] += forces[s]`: a solid block's right-hand side over
/// the slots.
pub(crate) fn add_solid_forces(forces: &[Vector3<f64>], offset: usize, out: &mut [Vector3<f64>]) {
    out[offset..offset + forces.len()]
        .par_iter_mut()
        .zip(forces.par_iter())
        .for_each(|(o, r)| *o += r);
}

/// `Z = V̄ P K` of a stress `P` with the frame `K = R L` and rest volume `V̄`.
#[inline]
fn weighted_stress(p: &Matrix3<f64>, frame: &Matrix3<f64>, volume: f64) -> Matrix3<f64> {
    p * frame * volume
}

impl ElasticityBlock<'_> {
    /// Number of solid slots.
    pub fn len(&self) -> usize {
        self.mu.len()
    }

    pub fn is_empty(&self) -> bool {
        self.mu.is_empty()
    }

    /// Slot of solid 0 in the unknowns.
    pub fn offset(&self) -> usize {
        self.offset
    }

    /// The right-hand side forces per solid (solid-local index).
    pub fn rhs_forces(&self) -> &[Vector3<f64>] {
        &self.rhs
    }

    /// Softened `(μ, λ)` of solid `s` this step.
    pub fn moduli(&self, s: usize) -> (f64, f64) {
        (self.mu[s], self.lambda[s])
    }

    /// `Z_i = V̄_i P_i K_i` of a stress `P_i`.
    #[inline]
    fn weighted_stress(&self, i: usize, p: &Matrix3<f64>) -> Matrix3<f64> {
        weighted_stress(p, &self.frame[i], self.topology.volume[i])
    }

    /// `f_i = Σ_j V̄_i V̄_j (P_i g_ij - P_j g_ji) = Z_i σ_i + V̄_i Σ_j Z_j w_ij`
    /// from `Z_j = V̄_j P_j K_j`.
    #[inline]
    fn force(&self, z: &[Matrix3<f64>], i: usize) -> Vector3<f64> {
        let t = &self.topology;
        z[i] * t.volume_gradient_sum[i] + t.weighted_sum(i, z) * t.volume[i]
    }

    /// The pieces `(k, a_ik)` of `G_i`: `(i, -K_i σ_i)` and `(j, K_i V̄_j w_ij)`.
    fn pieces(&self, i: usize) -> Vec<(usize, Vector3<f64>)> {
        let t = &self.topology;
        let k = self.frame[i];
        let mut pieces = vec![(i, -(k * t.volume_gradient_sum[i]))];
        t.for_each_pair(i, |j, w| pieces.push((j, k * w * t.volume[j])));
        pieces
    }
}

/// The 9×3 piece `w ↦ vec(w ⊗ a)` (row-major `vec`: index `3 r + c`).
fn gradient_piece(a: &Vector3<f64>) -> SMatrix<f64, 9, 3> {
    let mut g = SMatrix::<f64, 9, 3>::zeros();
    for r in 0..3 {
        for c in 0..3 {
            g[(3 * r + c, r)] = a[c];
        }
    }
    g
}

/// The 9×9 isotropic map `vec(X) ↦ vec(μ (X + Xᵀ) + λ tr(X) I)`.
fn constitutive_matrix(mu: f64, lambda: f64) -> SMatrix<f64, 9, 9> {
    let mut d = SMatrix::<f64, 9, 9>::zeros();
    for r in 0..3 {
        for c in 0..3 {
            let row = 3 * r + c;
            d[(row, 3 * r + c)] += mu;
            d[(row, 3 * c + r)] += mu;
            if r == c {
                for t in 0..3 {
                    d[(row, 4 * t)] += lambda;
                }
            }
        }
    }
    d
}

impl Block for ElasticityBlock<'_> {
    fn name(&self) -> &'static str {
        "elasticity"
    }

    /// `V̄_j v_j` and the stress `Z_i` per solid.
    fn product_scratch(&self) -> StackReq {
        StackReq::new::<Vector3<f64>>(self.len()).and(StackReq::new::<Matrix3<f64>>(self.len()))
    }

    fn add_product_in(&self, v: &[Vector3<f64>], out: &mut [Vector3<f64>], stack: &mut MemStack) {
        let n = self.len();
        let t = &self.topology;
        let vs = &v[self.offset..self.offset + n];
        let dt = self.dt;
        let (mut weighted_velocity, stack) = stack.make_with(n, |_| Vector3::zeros());
        let (mut stress, _) = stack.make_with(n, |_| Matrix3::zeros());
        weighted_velocity
            .par_iter_mut()
            .zip(vs.par_iter().zip(t.volume.par_iter()))
            .for_each(|(u, (v, volume))| *u = v * *volume);
        let weighted_velocity = &*weighted_velocity;
        stress.par_iter_mut().enumerate().for_each(|(i, z)| {
            // B_i(v) = Σ_j V̄_j (v_j - v_i) ⊗ w_ij = Σ_j V̄_j v_j ⊗ w_ij - v_i ⊗ σ_i.
            let outer = t.weighted_outer_sum(i, weighted_velocity)
                - vs[i] * t.volume_gradient_sum[i].transpose();
            let velocity_gradient = outer * self.frame[i].transpose() * dt;
            let p = isotropic_stress(&velocity_gradient, self.mu[i], self.lambda[i]);
            *z = self.weighted_stress(i, &p);
        });
        out[self.offset..self.offset + n]
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, o)| *o += self.force(&stress, i));
    }

    fn add_rhs(&self, out: &mut [Vector3<f64>]) {
        add_solid_forces(&self.rhs, self.offset, out);
    }

    fn add_diagonal(&self, out: &mut [Matrix3<f64>]) {
        let n = self.len();
        let t = &self.topology;
        let dt = self.dt;
        out[self.offset..self.offset + n]
            .par_iter_mut()
            .enumerate()
            .for_each(|(k, d)| {
                // Σ_i V̄_i [μ_i (a_ik·a_ik) I + (μ_i + λ_i) a_ik a_ikᵀ] as the
                // scalar sum and the six entries of the outer-product sum.
                let mut sum = SymmetricSum::default();
                let mut add = |a: Vector3<f64>, i: usize| {
                    let v = t.volume[i];
                    sum.add_iso(v * self.mu[i] * a.norm_squared());
                    sum.add_outer(&a, v * (self.mu[i] + self.lambda[i]));
                };
                // From i = k: a_kk = -K_k σ_k (the sign cancels).
                add(self.frame[k] * t.volume_gradient_sum[k], k);
                // From every i that has k as a rest neighbour:
                // a_ik = K_i V̄_k w_ik = -V̄_k K_i w_ki.
                t.for_each_pair(k, |i, w| add(self.frame[i] * w * t.volume[k], i));
                *d -= sum.matrix() * dt;
            });
    }

    /// Assembled through the energy form with explicit 9×3 pieces of `G_i`;
    /// entries are not merged (one per `(i, k, l)`), which is fine for the
    /// small systems it is meant for.
    fn add_entries(&self, out: &mut Vec<BlockEntry>) {
        let n = self.len();
        let volume = &self.topology.volume;
        let dt = self.dt;
        let offset = self.offset;
        let per_row: Vec<Vec<BlockEntry>> = (0..n)
            .into_par_iter()
            .map(|i| {
                let d = constitutive_matrix(self.mu[i], self.lambda[i]);
                let pieces: Vec<(usize, SMatrix<f64, 9, 3>)> = self
                    .pieces(i)
                    .into_iter()
                    .map(|(k, a)| (k, gradient_piece(&a)))
                    .collect();
                let scale = -dt * volume[i];
                let mut entries = Vec::with_capacity(pieces.len() * pieces.len());
                for (l, gl) in &pieces {
                    let dgl = d * gl;
                    for (k, gk) in &pieces {
                        entries.push(BlockEntry {
                            row: offset + k,
                            col: offset + l,
                            value: gk.transpose() * dgl * scale,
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
