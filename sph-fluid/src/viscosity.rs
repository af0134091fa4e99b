//! Viscosity in two kernel forms (docs/model.md §3), as blocks of the
//! non-pressure system: Weiler et al. 2018 (the paper's, [`Weiler2018`]) and
//! Morris et al. 1997 ([`Morris1997`]).
//!
//! Particles `i`, `j` of the same material, `μ = ν ρ⁰`, `m/ρ = V⁰/ρ̂`:
//! - Weiler 2018: `f_i = (m_i/ρ_i) Σ_j d μ (m_j/ρ_j) ((v_i - v_j)·x_ij) / (|x_ij|² + 0.01h²) ∇W_ij`,
//!   `d = 10`, so `K_ij = d μ (V⁰/ρ̂_i)(V⁰/ρ̂_j) w_ij x_ij x_ijᵀ`
//!   (`CubicKernel::viscous_weight`);
//! - Morris 1997: `f_i = (m_i/ρ_i) Σ_j 2 μ (m_j/ρ_j) (x_ij·∇W_ij) / (|x_ij|² + 0.01h²) (v_i - v_j)`,
//!   so `K_ij = 2 μ (V⁰/ρ̂_i)(V⁰/ρ̂_j) w_ij |x_ij|² I`.
//!
//! Both are symmetric in `i, j`, so the blocks are symmetric and conserve
//! momentum. Against boundaries the same forms with `V_b`: the `v_i` part
//! in `A`, the boundary velocity in `b`.
//!
//! The same two blocks serve the implicit fluid viscosity (fluid rows, the
//! material's `viscosity` and `viscosityOperator`) and the explicit
//! `Standard viscosity` of solids (solid rows, Weiler 2018, see
//! [`crate::explicit_viscosity`]).

use crate::params::{FluidViscosity, ViscosityOperator};
use rayon::prelude::*;
use sph_core::arena::StepArena;
use sph_core::block::{
    add_streamed_product, AnisoScale, Block, BlockEntry, CoefficientScale, IsoScale, MemStack,
    PairCoefficient, PairRows, StackReq,
};
use sph_core::context::StepContext;
use sph_core::kernel::CubicKernel;
use sph_core::neighbors::RowValues;
use sph_core::pair_chunk::PairChunk;
use sph_core::{Matrix3, Vector3};
use std::marker::PhantomData;
use std::ops::Range;

/// `d` of the Weiler et al. 2018 form in 3D.
pub const VISCOSITY_DIMENSION_FACTOR: f64 = 10.0;

/// A discrete viscosity operator: the pair coefficient `K_ij` of
/// `f_i = Σ_j K_ij (v_j - v_i)` (module doc), as `s g(x)` with
/// `s = FACTOR μ (V⁰/ρ̂_i) V_j` and `g` the form's kernel weight.
pub trait ViscousForm: Send + Sync + 'static {
    /// What a stored pair keeps of `K_ij`.
    type Scale: CoefficientScale;
    /// The form's constant factor.
    const FACTOR: f64;
    /// `K_ij` at `x = x_i - x_j` for the pair's `s`.
    fn coefficient(kernel: &CubicKernel, s: f64, x: Vector3<f64>) -> PairCoefficient;
    /// `K_ij` as a stored pair keeps it, from the pair's `s`, its kernel
    /// weight `w` ([`CubicKernel::viscous_weight`]) and `r2 = |x_ij|²`.
    fn stored(s: f64, w: f64, r2: f64) -> Self::Scale;
    /// The factor on the wall term of fluid particle `i` (whose viscous
    /// neighbours are the `rows` of its material): 1, the wall particles'
    /// own velocity, unless the form extrapolates it.
    fn wall_factor(_ctx: &StepContext, _rows: &Range<usize>, _i: usize) -> f64 {
        1.0
    }
}

/// Weiler et al. 2018: `K_ij = s w_ij x_ij x_ijᵀ`, `s = d μ V_i V_j`.
pub struct Weiler2018;

impl ViscousForm for Weiler2018 {
    type Scale = AnisoScale;
    const FACTOR: f64 = VISCOSITY_DIMENSION_FACTOR;

    #[inline]
    fn coefficient(kernel: &CubicKernel, s: f64, x: Vector3<f64>) -> PairCoefficient {
        PairCoefficient {
            iso: 0.0,
            aniso: s * kernel.viscous_weight(&x),
            x,
        }
    }

    #[inline]
    fn stored(s: f64, w: f64, _r2: f64) -> AnisoScale {
        AnisoScale::new(s * w)
    }
}

/// Morris et al. 1997: `K_ij = s w_ij |x_ij|² I`, `s = 2 μ V_i V_j`
/// (`-(x·∇W)/(|x|² + 0.01h²) = w |x|²`).
pub struct Morris1997;

impl ViscousForm for Morris1997 {
    type Scale = IsoScale;
    const FACTOR: f64 = 2.0;

    #[inline]
    fn coefficient(kernel: &CubicKernel, s: f64, x: Vector3<f64>) -> PairCoefficient {
        PairCoefficient {
            iso: s * kernel.viscous_weight(&x) * x.norm_squared(),
            aniso: 0.0,
            x,
        }
    }

    #[inline]
    fn stored(s: f64, w: f64, r2: f64) -> IsoScale {
        IsoScale::new(s * w * r2)
    }

    fn wall_factor(ctx: &StepContext, rows: &Range<usize>, i: usize) -> f64 {
        no_slip_wall_factor(ctx, rows, i)
    }
}

/// Morris et al. 1997's no-slip wall on a wall sampled by one layer of
/// particles on its surface (docs/model.md §3, "No-slip wall"): the factor
/// `c_i` on the wall term `Σ_b K_ib (v_b - v_i)` for which a shear that
/// vanishes on the wall, `u = γ n·(x - x_w)`, feels no viscous force at
/// `i`: `c_i = Σ_j g_ij V_j n·x_ji / Σ_b g_ib V_b n·x_ib`, `g = w |x|²`
/// the form's pair weight, `n = -Σ_b V_b ∇W_ib / |·|` the wall's normal
/// into the fluid. It is the wall particles' velocity extrapolated through
/// the wall, `v_b' = v_b - (c_i - 1)(v_i - v_b)`, as Morris et al. extrapolate
/// the fluid's velocity to their boundary particles, so that the velocity
/// vanishes on the wall at any resolution and any distance the fluid
/// keeps from it. 1 (the wall particles' own velocity) where the
/// particle has no wall neighbour or no viscous neighbour towards the fluid.
fn no_slip_wall_factor(ctx: &StepContext, rows: &Range<usize>, i: usize) -> f64 {
    let set = &ctx.particles.dynamic;
    let boundary = &ctx.particles.boundary;
    let xi = set.position[i];
    let walls = ctx.neighborhoods.boundary.row(i);
    let gradient: Vector3<f64> = walls
        .iter()
        .map(|&b| {
            boundary.volume[b as usize] * ctx.kernel.grad(&(xi - boundary.position[b as usize]))
        })
        .sum();
    let length = gradient.norm();
    if length == 0.0 {
        return 1.0;
    }
    let n = -gradient / length;
    let weight = |x: &Vector3<f64>| ctx.kernel.viscous_weight(x) * x.norm_squared();
    let wall: f64 = walls
        .iter()
        .map(|&b| {
            let x = xi - boundary.position[b as usize];
            boundary.volume[b as usize] * weight(&x) * n.dot(&x)
        })
        .sum();
    let material = set.material[i];
    let fluid: f64 = ctx
        .neighborhoods
        .dynamic
        .row(i)
        .iter()
        .map(|&j| j as usize)
        .filter(|&j| rows.contains(&j) && set.material[j] == material)
        .map(|j| {
            let x = xi - set.position[j];
            ctx.volume0 / ctx.density_hat[j] * weight(&x) * -n.dot(&x)
        })
        .sum();
    if wall > 0.0 && fluid > 0.0 {
        fluid / wall
    } else {
        1.0
    }
}

/// Viscosity between dynamic particles of the same material, in form `F`.
/// Its coefficients may be lent by a [`StepArena`] for `'a`.
pub struct ViscosityBlock<'a, F: ViscousForm = Weiler2018> {
    rows: PairRows<'a, F::Scale>,
}

impl<'a, F: ViscousForm> ViscosityBlock<'a, F> {
    /// Pairs among the dynamic particles `rows` of the same material, with
    /// kinematic viscosity `nu[material]` (pairs with `ν = 0` are dropped),
    /// their coefficients from `arena`.
    pub fn new(
        ctx: &StepContext,
        rows: Range<usize>,
        nu: &[f64],
        arena: &mut StepArena<'a>,
    ) -> Self {
        let viscous = ViscousPairs::<F>::new(ctx, rows.clone(), nu);
        // Columns are dynamic indices (the list's), so they start at 0; only
        // those up to the rows' end can be kept.
        let pairs = PairRows::build_by_chunks(
            rows.clone(),
            0..rows.end,
            &ctx.neighborhoods.dynamic,
            &ctx.neighborhoods.positions,
            |i, j| viscous.sees(i, j),
            |i, columns, chunk, out| viscous.scales(i, columns, chunk, out),
            arena,
        );
        Self { rows: pairs }
    }
}

/// The pair coefficients `K_ij` of one step among the dynamic particles
/// `rows` (docs/model.md §3): the one place both the stored block and the
/// streamed explicit force take them from.
struct ViscousPairs<'a, F: ViscousForm> {
    ctx: &'a StepContext<'a>,
    rows: Range<usize>,
    /// `μ = ν ρ⁰` per material.
    mu: Vec<f64>,
    /// `V⁰/ρ̂` per dynamic particle up to the rows' end, once per particle
    /// instead of twice per pair (a division is most of a pair's cost here).
    volume: Vec<f64>,
    form: PhantomData<F>,
}

impl<'a, F: ViscousForm> ViscousPairs<'a, F> {
    fn new(ctx: &'a StepContext<'a>, rows: Range<usize>, nu: &[f64]) -> Self {
        Self {
            mu: dynamic_viscosities(ctx, nu),
            volume: particle_volumes(ctx.volume0, &ctx.density_hat[..rows.end]),
            ctx,
            rows,
            form: PhantomData,
        }
    }

    /// Whether `i`, `j` are rows of the same viscous material (a pair).
    #[inline]
    fn sees(&self, i: usize, j: usize) -> bool {
        let material = &self.ctx.particles.dynamic.material;
        self.rows.contains(&j) && material[i] == material[j] && self.mu[material[i] as usize] > 0.0
    }

    /// `K_ij` for a pair `i`, `j` ([`Self::sees`]) at `x = x_i - x_j`.
    #[inline]
    fn scale(&self, i: usize, j: usize, x: &Vector3<f64>) -> F::Scale {
        let s = self.row_factor(i) * self.volume[j];
        F::stored(s, self.ctx.kernel.viscous_weight(x), x.norm_squared())
    }

    /// [`Self::scale`] for a chunk of row `i`'s pairs with the particles
    /// `columns`, whose directions `chunk` holds, their kernel weights in
    /// vector lanes ([`PairChunk::viscous_weights`]): the same coefficients
    /// bit for bit.
    fn scales(
        &self,
        i: usize,
        columns: &[u32],
        chunk: &mut PairChunk,
        out: &mut RowValues<F::Scale>,
    ) {
        let factor = self.row_factor(i);
        let (r2, weights) = chunk.viscous_weights(&self.ctx.kernel);
        for ((&j, &w), &r2) in columns.iter().zip(weights).zip(r2) {
            out.push(F::stored(factor * self.volume[j as usize], w, r2));
        }
    }

    /// `FACTOR μ V_i` of row `i`: `s = FACTOR μ V_i V_j`.
    #[inline]
    fn row_factor(&self, i: usize) -> f64 {
        let mu = self.mu[self.ctx.particles.dynamic.material[i] as usize];
        F::FACTOR * mu * self.volume[i]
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

impl<F: ViscousForm> Block for ViscosityBlock<'_, F> {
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
/// `D_i = Σ_b K_ib`, `K_ib` the form's coefficient with `μ_b` and `V_b`.
pub struct BoundaryViscosityBlock {
    first: usize,
    /// `D_i` per row.
    diagonal: Vec<Matrix3<f64>>,
    /// `Σ_b K_ib v_b` per row.
    rhs: Vec<Vector3<f64>>,
}

impl BoundaryViscosityBlock {
    /// For the dynamic particles `rows`, with kinematic boundary viscosity
    /// `nu_b[material]`, in form `F`.
    pub fn new<F: ViscousForm>(ctx: &StepContext, rows: Range<usize>, nu_b: &[f64]) -> Self {
        let boundary = BoundaryViscousPairs::<F>::new(ctx, rows.clone(), nu_b);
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
struct BoundaryViscousPairs<'a, F: ViscousForm> {
    ctx: &'a StepContext<'a>,
    /// The rows: the particles whose viscous neighbours they are.
    rows: Range<usize>,
    /// `μ_b = ν_b ρ⁰` per material.
    mu_b: Vec<f64>,
    form: PhantomData<F>,
}

impl<'a, F: ViscousForm> BoundaryViscousPairs<'a, F> {
    fn new(ctx: &'a StepContext<'a>, rows: Range<usize>, nu_b: &[f64]) -> Self {
        Self {
            mu_b: dynamic_viscosities(ctx, nu_b),
            ctx,
            rows,
            form: PhantomData,
        }
    }

    /// `visit(K_ib, v_b)` for every boundary neighbour `b` of dynamic
    /// particle `i`, `K_ib` the form's with `s = FACTOR μ_b c_i (V⁰/ρ̂_i) V_b`,
    /// `c_i` its wall factor; nothing where the material has no boundary
    /// viscosity.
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
        let volume_i = volume0 / density_hat[i] * F::wall_factor(self.ctx, &self.rows, i);
        for &b in neighborhoods.boundary.row(i) {
            let b = b as usize;
            let x = set.position[i] - boundary.position[b];
            let s = F::FACTOR * mu * volume_i * boundary.volume[b];
            visit(F::coefficient(&kernel, s, x), &boundary.velocity[b]);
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
            FluidViscosity::of(m)
                .is_some_and(|f| f.viscosity > 0.0 || (boundary && f.boundary_viscosity > 0.0))
        })
}

/// At most what [`viscosity_blocks_in`] takes from its arena: one scale
/// per pair of fluid neighbours for each operator (the pairs it keeps are
/// among them), so that a step can size the arena before it builds them.
pub fn viscosity_arena_bound(ctx: &StepContext) -> StackReq {
    let n_fluid = ctx.particles.n_fluid;
    let material = &ctx.particles.dynamic.material;
    // The fluid neighbour pairs of the rows whose material is viscous in `operator`.
    // An operator no material uses takes nothing: its rows are not walked.
    let pairs = |operator: ViscosityOperator| -> usize {
        let (nu, _) = operator_viscosities(ctx, operator);
        if nu.iter().all(|&v| v <= 0.0) {
            return 0;
        }
        ctx.particles
            .fluid_range()
            .into_par_iter()
            .filter(|&i| nu[material[i] as usize] > 0.0)
            .map(|i| ctx.neighborhoods.split_row(i, n_fluid).0.len())
            .sum()
    };
    StackReq::all_of(&[
        StackReq::new::<<Weiler2018 as ViscousForm>::Scale>(pairs(ViscosityOperator::Weiler2018)),
        StackReq::new::<<Morris1997 as ViscousForm>::Scale>(pairs(ViscosityOperator::Morris1997)),
    ])
}

/// Per material: the kinematic viscosity among the fluid and against
/// boundaries of the fluid materials whose `viscosityOperator` is
/// `operator` (zero for the others).
fn operator_viscosities(ctx: &StepContext, operator: ViscosityOperator) -> (Vec<f64>, Vec<f64>) {
    let table = |value: fn(&FluidViscosity) -> f64| -> Vec<f64> {
        ctx.materials
            .iter()
            .map(|m| {
                FluidViscosity::of(m)
                    .filter(|f| f.operator == operator)
                    .map_or(0.0, |f| value(&f))
            })
            .collect()
    };
    (table(|f| f.viscosity), table(|f| f.boundary_viscosity))
}

/// The viscosity blocks the fluid needs: none when no fluid material is
/// viscous; per operator the blocks of the materials that use it (pairs
/// join particles of one material only).
pub fn viscosity_blocks(ctx: &StepContext) -> Vec<Box<dyn Block>> {
    viscosity_blocks_in(ctx, &mut StepArena::heap())
}

/// [`viscosity_blocks`] with their pair coefficients from `arena`.
pub fn viscosity_blocks_in<'a>(
    ctx: &StepContext,
    arena: &mut StepArena<'a>,
) -> Vec<Box<dyn Block + 'a>> {
    let rows = ctx.particles.fluid_range();
    let mut blocks =
        viscosity_blocks_of::<Weiler2018>(ctx, rows.clone(), ViscosityOperator::Weiler2018, arena);
    blocks.extend(viscosity_blocks_of::<Morris1997>(
        ctx,
        rows,
        ViscosityOperator::Morris1997,
        arena,
    ));
    blocks
}

/// The fluid's viscosity blocks in form `F` for the materials whose
/// `viscosityOperator` is `operator`.
fn viscosity_blocks_of<'a, F: ViscousForm>(
    ctx: &StepContext,
    rows: Range<usize>,
    operator: ViscosityOperator,
    arena: &mut StepArena<'a>,
) -> Vec<Box<dyn Block + 'a>> {
    let (nu, nu_b) = operator_viscosities(ctx, operator);
    viscous_blocks::<F>(ctx, rows, &nu, &nu_b, arena)
}

/// Blocks in form `F` for `rows` with per-material kinematic viscosities
/// `nu` (among the rows) and `nu_b` (against boundaries); a zero viscosity
/// builds nothing. The pair coefficients among the rows are taken from `arena`.
pub fn viscous_blocks<'a, F: ViscousForm>(
    ctx: &StepContext,
    rows: Range<usize>,
    nu: &[f64],
    nu_b: &[f64],
    arena: &mut StepArena<'a>,
) -> Vec<Box<dyn Block + 'a>> {
    let mut blocks: Vec<Box<dyn Block + 'a>> = Vec::new();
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
        blocks.push(Box::new(ViscosityBlock::<F>::new(
            ctx,
            rows.clone(),
            nu,
            arena,
        )));
    }
    if !ctx.particles.boundary.is_empty() && used(nu_b) {
        blocks.push(Box::new(BoundaryViscosityBlock::new::<F>(ctx, rows, nu_b)));
    }
    blocks
}

/// The force `f = A v + b` that [`viscous_blocks`] for `rows` would apply at
/// the dynamic velocities `v`, one entry per row, with every pair's
/// coefficient computed as it is used and none stored: for a force applied
/// once per step (the explicit solid viscosity), where blocks would hold
/// their pairs only for one product. The same coefficients as the blocks'.
pub fn viscous_forces<F: ViscousForm>(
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
        let viscous = ViscousPairs::<F>::new(ctx, rows.clone(), nu);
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
        let boundary = BoundaryViscousPairs::<F>::new(ctx, rows.clone(), nu_b);
        force.par_iter_mut().enumerate().for_each(|(k, f)| {
            let i = rows.start + k;
            boundary.for_each(i, |coefficient, v_b| *f += coefficient.apply(&(v_b - v[i])));
        });
    }
    force
}
