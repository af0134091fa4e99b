//! Implicit viscosity (Weiler et al. 2018, MODEL.md §3) as blocks of the
//! non-pressure system.
//!
//! Fluid `i`, fluid `j` of the same material:
//! `f_i = (m_i/ρ_i) Σ_j d μ (m_j/ρ_j) ((v_i - v_j)·x_ij) / (|x_ij|² + 0.01h²) ∇W_ij`,
//! `d = 10`, `μ = ν ρ⁰`. With `m/ρ = V⁰/ρ̂` the pair coefficient is
//! `K_ij = d μ (V⁰/ρ̂_i)(V⁰/ρ̂_j) w_ij x_ij x_ijᵀ` (`CubicKernel::viscous_weight`),
//! symmetric in `i, j`, so the block is symmetric and conserves momentum.
//! Against boundaries the same form with `V_b`: the `v_i` part in `A`, the
//! boundary velocity in `b`.

use rayon::prelude::*;
use sph_core::block::{Block, BlockEntry, PairCoefficient, PairRows};
use sph_core::context::StepContext;
use sph_core::neighborhoods::filter_rows;
use sph_core::{Matrix3, Vector3};

/// `d` of the Weiler et al. 2018 form in 3D.
pub const VISCOSITY_DIMENSION_FACTOR: f64 = 10.0;

/// Fluid-fluid viscosity.
pub struct ViscosityBlock {
    rows: PairRows,
}

impl ViscosityBlock {
    /// Pairs of fluid particles of the same material with `ν > 0`.
    pub fn new(
        ctx: &StepContext,
    ) -> Self {
        let StepContext { particles, neighborhoods, density_hat, kernel, volume0, materials, .. } = *ctx;
        let set = &particles.dynamic;
        let mu: Vec<f64> = materials
            .iter()
            .map(|m| m.fluid_params().map_or(0.0, |f| f.viscosity * m.density0))
            .collect();
        let n_fluid = particles.n_fluid;
        let list = filter_rows(&neighborhoods.dynamic, 0..n_fluid, |i, j| {
            j < n_fluid && set.material[i] == set.material[j] && mu[set.material[i] as usize] > 0.0
        });
        let rows = PairRows::build(0, 0, &list, |i, j| {
            let x = set.position[i] - set.position[j];
            let scale = VISCOSITY_DIMENSION_FACTOR * mu[set.material[i] as usize] * (volume0 / density_hat[i])
                * (volume0 / density_hat[j]);
            PairCoefficient { iso: 0.0, aniso: scale * kernel.viscous_weight(&x), x }
        });
        Self { rows }
    }
}

impl Block for ViscosityBlock {
    fn name(&self) -> &'static str {
        "viscosity"
    }

    fn add_product(&self, v: &[Vector3<f64>], out: &mut [Vector3<f64>]) {
        self.rows.add_product(v, out);
    }

    fn add_diagonal(&self, out: &mut [Matrix3<f64>]) {
        self.rows.add_diagonal(out);
    }

    fn add_entries(&self, out: &mut Vec<BlockEntry>) {
        self.rows.add_entries(out);
    }
}

/// Fluid-boundary viscosity: `f_i = -D_i v_i + Σ_b K_ib v_b` with
/// `D_i = Σ_b K_ib`, `K_ib = d μ_b (V⁰/ρ̂_i) V_b w_ib x_ib x_ibᵀ`.
pub struct BoundaryViscosityBlock {
    /// `D_i` per fluid particle.
    diagonal: Vec<Matrix3<f64>>,
    /// `Σ_b K_ib v_b` per fluid particle.
    rhs: Vec<Vector3<f64>>,
}

impl BoundaryViscosityBlock {
    pub fn new(
        ctx: &StepContext,
    ) -> Self {
        let StepContext { particles, neighborhoods, density_hat, kernel, volume0, materials, .. } = *ctx;
        let set = &particles.dynamic;
        let boundary = &particles.boundary;
        let mu_b: Vec<f64> = materials
            .iter()
            .map(|m| m.fluid_params().map_or(0.0, |f| f.boundary_viscosity * m.density0))
            .collect();
        let (diagonal, rhs) = (0..particles.n_fluid)
            .into_par_iter()
            .map(|i| {
                let mut d = Matrix3::zeros();
                let mut r = Vector3::zeros();
                let mu = mu_b[set.material[i] as usize];
                if mu > 0.0 {
                    for &b in neighborhoods.boundary.row(i) {
                        let b = b as usize;
                        let x = set.position[i] - boundary.position[b];
                        let scale = VISCOSITY_DIMENSION_FACTOR * mu * (volume0 / density_hat[i]) * boundary.volume[b];
                        let k = PairCoefficient { iso: 0.0, aniso: scale * kernel.viscous_weight(&x), x };
                        d += k.matrix();
                        r += k.apply(&boundary.velocity[b]);
                    }
                }
                (d, r)
            })
            .unzip();
        Self { diagonal, rhs }
    }
}

impl Block for BoundaryViscosityBlock {
    fn name(&self) -> &'static str {
        "boundary viscosity"
    }

    fn add_product(&self, v: &[Vector3<f64>], out: &mut [Vector3<f64>]) {
        out[..self.diagonal.len()]
            .par_iter_mut()
            .zip(self.diagonal.par_iter())
            .enumerate()
            .for_each(|(i, (o, d))| *o -= d * v[i]);
    }

    fn add_rhs(&self, out: &mut [Vector3<f64>]) {
        for (o, r) in out.iter_mut().zip(&self.rhs) {
            *o += r;
        }
    }

    fn add_diagonal(&self, out: &mut [Matrix3<f64>]) {
        for (o, d) in out.iter_mut().zip(&self.diagonal) {
            *o -= d;
        }
    }

    fn add_entries(&self, out: &mut Vec<BlockEntry>) {
        for (i, d) in self.diagonal.iter().enumerate() {
            out.push(BlockEntry { row: i, col: i, value: -d });
        }
    }
}

/// The viscosity blocks a scene needs: none when no fluid material is viscous.
pub fn viscosity_blocks(ctx: &StepContext) -> Vec<Box<dyn Block>> {
    let StepContext { particles, materials, .. } = *ctx;
    let mut blocks: Vec<Box<dyn Block>> = Vec::new();
    if particles.n_fluid == 0 {
        return blocks;
    }
    if materials.iter().any(|m| m.fluid_params().is_some_and(|f| f.viscosity > 0.0)) {
        blocks.push(Box::new(ViscosityBlock::new(ctx)));
    }
    if !particles.boundary.is_empty()
        && materials.iter().any(|m| m.fluid_params().is_some_and(|f| f.boundary_viscosity > 0.0))
    {
        blocks.push(Box::new(BoundaryViscosityBlock::new(ctx)));
    }
    blocks
}
