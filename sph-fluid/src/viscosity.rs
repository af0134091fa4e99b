//! Viscosity in the kernel form of Weiler et al. 2018 (docs/model.md §3), as
//! blocks of the non-pressure system.
//!
//! Particles `i`, `j` of the same material:
//! `f_i = (m_i/ρ_i) Σ_j d μ (m_j/ρ_j) ((v_i - v_j)·x_ij) / (|x_ij|² + 0.01h²) ∇W_ij`,
//! `d = 10`, `μ = ν ρ⁰`. With `m/ρ = V⁰/ρ̂` the pair coefficient is
//! `K_ij = d μ (V⁰/ρ̂_i)(V⁰/ρ̂_j) w_ij x_ij x_ijᵀ` (`CubicKernel::viscous_weight`),
//! symmetric in `i, j`, so the block is symmetric and conserves momentum.
//! Against boundaries the same form with `V_b`: the `v_i` part in `A`, the
//! boundary velocity in `b`.
//!
//! The same two blocks serve the implicit fluid viscosity (fluid rows, the
//! material's `viscosity`) and the explicit `Standard viscosity` of solids
//! (solid rows, see [`crate::explicit_viscosity`]).

use rayon::prelude::*;
use sph_core::block::{
    add_streamed_product, AnisoScale, Block, BlockEntry, MemStack, PairCoefficient, PairRows,
};
use sph_core::context::StepContext;
use sph_core::{Matrix3, Vector3};
use std::ops::Range;

/// `d` of the Weiler et al. 2018 form in 3D.
pub const VISCOSITY_DIMENSION_FACTOR: f64 = 10.0;

/// Viscosity between dynamic particles of the same material.
pub struct ViscosityBlock {
    /// `K_ij = aniso x xᵀ`: the form has no isotropic part.
    rows: PairRows<AnisoScale>,
}

impl ViscosityBlock {
    /// Pairs among the dynamic particles `rows` of the same material, with
    /// kinematic viscosity `nu[material]` (pairs with `ν = 0` are dropped).
    pub fn new(ctx: &StepContext, rows: Range<usize>, nu: &[f64]) -> Self {
        let viscous = ViscousPairs::new(ctx, rows.clone(), nu);
        // Columns are dynamic indices (the list's), so they start at 0; only
        // those up to the rows' end can be kept.
        let pairs = PairRows::build(
            rows.clone(),
            0..rows.end,
            &ctx.neighborhoods.dynamic,
            &ctx.neighborhoods.positions,
            |i, j| viscous.sees(i, j),
            |i, j, x| viscous.scale(i, j, x),
        );
        Self { rows: pairs }
    }
}

/// The pair coefficients `K_ij` of one step among the dynamic particles
/// `rows` (docs/model.md §3): the one place both the stored block and the
/// streamed explicit force take them from.
struct ViscousPairs<'a> {
    ctx: &'a StepContext<'a>,
    rows: Range<usize>,
    /// `μ = ν ρ⁰` per material.
    mu: Vec<f64>,
    /// `V⁰/ρ̂` per dynamic particle up to the rows' end, once per particle
    /// instead of twice per pair (a division is most of a pair's cost here).
    volume: Vec<f64>,
}

impl<'a> ViscousPairs<'a> {
    fn new(ctx: &'a StepContext<'a>, rows: Range<usize>, nu: &[f64]) -> Self {
        Self {
            mu: dynamic_viscosities(ctx, nu),
            volume: particle_volumes(ctx.volume0, &ctx.density_hat[..rows.end]),
            ctx,
            rows,
        }
    }

    /// Whether `i`, `j` are rows of the same viscous material (a pair).
    #[inline]
    fn sees(&self, i: usize, j: usize) -> bool {
        let material = &self.ctx.particles.dynamic.material;
        self.rows.contains(&j) && material[i] == material[j] && self.mu[material[i] as usize] > 0.0
    }

    /// `K_ij = d μ (V⁰/ρ̂_i)(V⁰/ρ̂_j) w_ij x xᵀ` for a pair `i`, `j`
    /// ([`Self::sees`]) at `x = x_i - x_j`.
    #[inline]
    fn scale(&self, i: usize, j: usize, x: &Vector3<f64>) -> AnisoScale {
        let mu = self.mu[self.ctx.particles.dynamic.material[i] as usize];
        let scale = VISCOSITY_DIMENSION_FACTOR * mu * self.volume[i] * self.volume[j];
        AnisoScale::new(scale * self.ctx.kernel.viscous_weight(x))
    }
}

/// `μ = ν ρ⁰` per material.
fn dynamic_viscosities(ctx: &StepContext, nu: &[f64]) -> Vec<f64> {
    ctx.materials
        .iter()
        .zip(nu)
        .map(|(m, nu)| nu * m.density0)
        .collect()
}

impl Block for ViscosityBlock {
    fn name(&self) -> &'static str {
        "viscosity"
    }

    fn add_product_in(&self, v: &[Vector3<f64>], out: &mut [Vector3<f64>], _: &mut MemStack) {
        self.rows.add_product(v, out);
    }

    fn add_diagonal(&self, out: &mut [Matrix3<f64>]) {
        self.rows.add_diagonal(out);
    }

    fn add_entries(&self, out: &mut Vec<BlockEntry>) {
        self.rows.add_entries(out);
    }
}

/// `V⁰/ρ̂` per particle (`m/ρ` of docs/model.md §3).
fn particle_volumes(volume0: f64, density_hat: &[f64]) -> Vec<f64> {
    density_hat.par_iter().map(|rho| volume0 / rho).collect()
}

/// Viscosity against boundaries: `f_i = -D_i v_i + Σ_b K_ib v_b` with
/// `D_i = Σ_b K_ib`, `K_ib = d μ_b (V⁰/ρ̂_i) V_b w_ib x_ib x_ibᵀ`.
pub struct BoundaryViscosityBlock {
    first: usize,
    /// `D_i` per row.
    diagonal: Vec<Matrix3<f64>>,
    /// `Σ_b K_ib v_b` per row.
    rhs: Vec<Vector3<f64>>,
}

impl BoundaryViscosityBlock {
    /// For the dynamic particles `rows`, with kinematic boundary viscosity `nu_b[material]`.
    pub fn new(ctx: &StepContext, rows: Range<usize>, nu_b: &[f64]) -> Self {
        let boundary = BoundaryViscousPairs::new(ctx, nu_b);
        let first = rows.start;
        let (diagonal, rhs) = rows
            .into_par_iter()
            .map(|i| {
                let mut d = Matrix3::zeros();
                let mut r = Vector3::zeros();
                boundary.for_each(i, |k, v_b| {
                    d += k.matrix();
                    r += k.apply(v_b);
                });
                (d, r)
            })
            .unzip();
        Self {
            first,
            diagonal,
            rhs,
        }
    }
}

/// The boundary pair coefficients `K_ib` of one step: the one place both
/// the stored block and the streamed explicit force take them from.
struct BoundaryViscousPairs<'a> {
    ctx: &'a StepContext<'a>,
    /// `μ_b = ν_b ρ⁰` per material.
    mu_b: Vec<f64>,
}

impl<'a> BoundaryViscousPairs<'a> {
    fn new(ctx: &'a StepContext<'a>, nu_b: &[f64]) -> Self {
        Self {
            mu_b: dynamic_viscosities(ctx, nu_b),
            ctx,
        }
    }

    /// `visit(K_ib, v_b)` for every boundary neighbour `b` of dynamic
    /// particle `i`, `K_ib = d μ_b (V⁰/ρ̂_i) V_b w_ib x_ib x_ibᵀ`; nothing
    /// where the material has no boundary viscosity.
    #[inline]
    fn for_each(&self, i: usize, mut visit: impl FnMut(PairCoefficient, &Vector3<f64>)) {
        let StepContext {
            particles,
            neighborhoods,
            density_hat,
            kernel,
            volume0,
            ..
        } = *self.ctx;
        let set = &particles.dynamic;
        let boundary = &particles.boundary;
        let mu = self.mu_b[set.material[i] as usize];
        if mu <= 0.0 {
            return;
        }
        let volume_i = volume0 / density_hat[i];
        for &b in neighborhoods.boundary.row(i) {
            let b = b as usize;
            let x = set.position[i] - boundary.position[b];
            let scale = VISCOSITY_DIMENSION_FACTOR * mu * volume_i * boundary.volume[b];
            let k = PairCoefficient {
                iso: 0.0,
                aniso: scale * kernel.viscous_weight(&x),
                x,
            };
            visit(k, &boundary.velocity[b]);
        }
    }
}

impl Block for BoundaryViscosityBlock {
    fn name(&self) -> &'static str {
        "boundary viscosity"
    }

    fn add_product_in(&self, v: &[Vector3<f64>], out: &mut [Vector3<f64>], _: &mut MemStack) {
        let first = self.first;
        out[first..first + self.diagonal.len()]
            .par_iter_mut()
            .zip(self.diagonal.par_iter())
            .enumerate()
            .for_each(|(k, (o, d))| *o -= d * v[first + k]);
    }

    fn add_rhs(&self, out: &mut [Vector3<f64>]) {
        for (o, r) in out[self.first..].iter_mut().zip(&self.rhs) {
            *o += r;
        }
    }

    fn add_diagonal(&self, out: &mut [Matrix3<f64>]) {
        for (o, d) in out[self.first..].iter_mut().zip(&self.diagonal) {
            *o -= d;
        }
    }

    fn add_entries(&self, out: &mut Vec<BlockEntry>) {
        for (k, d) in self.diagonal.iter().enumerate() {
            let row = self.first + k;
            out.push(BlockEntry {
                row,
                col: row,
                value: -d,
            });
        }
    }
}

/// Whether the scene may need a viscosity block: fluid particles and a
/// fluid material with a viscosity among them or against boundaries (the
/// blocks are built only for the materials the particles use).
pub fn needs_viscosity(ctx: &StepContext) -> bool {
    let boundary = !ctx.particles.boundary.is_empty();
    ctx.particles.n_fluid > 0
        && ctx.materials.iter().any(|m| {
            m.fluid_params()
                .is_some_and(|f| f.viscosity > 0.0 || (boundary && f.boundary_viscosity > 0.0))
        })
}

/// The viscosity blocks the fluid needs: none when no fluid material is viscous.
pub fn viscosity_blocks(ctx: &StepContext) -> Vec<Box<dyn Block>> {
    let StepContext {
        particles,
        materials,
        ..
    } = *ctx;
    let nu: Vec<f64> = materials
        .iter()
        .map(|m| m.fluid_params().map_or(0.0, |f| f.viscosity))
        .collect();
    let nu_b: Vec<f64> = materials
        .iter()
        .map(|m| m.fluid_params().map_or(0.0, |f| f.boundary_viscosity))
        .collect();
    viscous_blocks(ctx, particles.fluid_range(), &nu, &nu_b)
}

/// Blocks for `rows` with per-material kinematic viscosities `nu` (among the
/// rows) and `nu_b` (against boundaries); a zero viscosity builds nothing.
pub fn viscous_blocks(
    ctx: &StepContext,
    rows: Range<usize>,
    nu: &[f64],
    nu_b: &[f64],
) -> Vec<Box<dyn Block>> {
    let mut blocks: Vec<Box<dyn Block>> = Vec::new();
    if rows.is_empty() {
        return blocks;
    }
    let set = &ctx.particles.dynamic;
    let used = |table: &[f64]| {
        set.material[rows.clone()]
            .iter()
            .any(|&m| table[m as usize] > 0.0)
    };
    if used(nu) {
        blocks.push(Box::new(ViscosityBlock::new(ctx, rows.clone(), nu)));
    }
    if !ctx.particles.boundary.is_empty() && used(nu_b) {
        blocks.push(Box::new(BoundaryViscosityBlock::new(ctx, rows, nu_b)));
    }
    blocks
}

/// The force `f = A v + b` that [`viscous_blocks`] for `rows` would apply at
/// the dynamic velocities `v`, one entry per row, with every pair's
/// coefficient computed as it is used and none stored: for a force applied
/// once per step (the explicit solid viscosity), where blocks would hold
/// their pairs only for one product. The same coefficients as the blocks'.
pub fn viscous_forces(
    ctx: &StepContext,
    rows: Range<usize>,
    nu: &[f64],
    nu_b: &[f64],
    v: &[Vector3<f64>],
) -> Vec<Vector3<f64>> {
    let mut force = vec![Vector3::zeros(); rows.len()];
    if rows.is_empty() {
        return force;
    }
    let set = &ctx.particles.dynamic;
    let used = |table: &[f64]| table.iter().any(|&nu| nu > 0.0);
    if used(nu) {
        let viscous = ViscousPairs::new(ctx, rows.clone(), nu);
        add_streamed_product(
            rows.clone(),
            &ctx.neighborhoods.dynamic,
            &set.position,
            |i, j| viscous.sees(i, j),
            |i, j, x| viscous.scale(i, j, x),
            v,
            &mut force,
        );
    }
    if !ctx.particles.boundary.is_empty() && used(nu_b) {
        let boundary = BoundaryViscousPairs::new(ctx, nu_b);
        force.par_iter_mut().enumerate().for_each(|(k, f)| {
            let i = rows.start + k;
            boundary.for_each(i, |coefficient, v_b| *f += coefficient.apply(&(v_b - v[i])));
        });
    }
    force
}
