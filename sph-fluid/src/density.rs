//! Normalised densities with overlapping phases (docs/model.md §2), and the walk
//! over a row's pairs that the pressure solve's pair data
//! ([`crate::pressure_pairs`]) share.
//!
//! `ρ̂_i = c_i V⁰ W_0 + Σ_j f(i,j) V⁰ W_ij + Σ_b V_b W_ib`, over the pairs a
//! particle sees (all of a fluid particle's, a solid's solid neighbours).
//! The volume factors `f(i,j)` of a pair come from [`DensityParams`], the
//! one place the pressure solve's pair data take them from too. In the
//! porous model of Ren et al. 2021 a fluid particle's volume is `α V⁰`
//! (its free fraction): `c_i = α_i` and `f(i,j) = α_j` between fluid
//! particles (docs/ren2021.md).

use rayon::prelude::*;
use sph_core::kernel::CubicKernel;
use sph_core::material::{Materials, VolumeFactors};
use sph_core::neighborhoods::Neighborhoods;
use sph_core::pair_chunk::{PairChunk, PAIR_CHUNK};
use sph_core::particles::ParticleSystem;
use sph_core::Vector3;

/// What the density walk needs besides the particles.
#[derive(Clone, Debug)]
pub struct DensityParams {
    pub kernel: CubicKernel,
    /// Sampling volume `V⁰ = (2r)³`.
    pub volume0: f64,
    pub factors: VolumeFactors,
    /// `ρ⁰_b/ρ⁰_a` at `a · materials + b`: a table lookup instead of a
    /// division per pair.
    density_ratio: Vec<f64>,
    materials: usize,
}

impl DensityParams {
    pub fn new(kernel: CubicKernel, particle_radius: f64, materials: &Materials) -> Self {
        Self {
            kernel,
            volume0: (2.0 * particle_radius).powi(3),
            factors: materials.volume_factors(),
            density_ratio: materials
                .iter()
                .flat_map(|a| materials.iter().map(move |b| b.density0 / a.density0))
                .collect(),
            materials: materials.len(),
        }
    }

    /// Whether `f(j,i) ρ⁰_j/ρ⁰_i` ([`Self::pair_factors`]) is 1 for every
    /// pair of `particles`: all of them fluid (`f = 1`), none with a free
    /// fraction, and every material of one rest density. The pressure's
    /// pair terms then need no lookup per pair.
    pub fn back_factors_are_one(&self, particles: &ParticleSystem) -> bool {
        particles.n_fluid == particles.n_dynamic()
            && particles.dynamic.free_fraction.is_empty()
            && self.density_ratio.iter().all(|&ratio| ratio == 1.0)
    }

    /// `f(i,j)` and `f(j,i) ρ⁰_j/ρ⁰_i` for dynamic particles `i`, `j` (docs/model.md §2),
    /// a fluid neighbour's `f` times its free fraction `α_j` where the
    /// particles have one (docs/ren2021.md).
    #[inline]
    pub fn pair_factors(&self, particles: &ParticleSystem, i: usize, j: usize) -> (f64, f64) {
        let set = &particles.dynamic;
        let (mi, mj) = (set.material[i], set.material[j]);
        let nf = particles.n_fluid;
        let ratio = self.density_ratio[mi as usize * self.materials + mj as usize];
        match (i < nf, j < nf) {
            // Fluid volumes scaled by their free fractions (REN2021 step 4).
            (true, true) if !set.free_fraction.is_empty() => {
                (set.free_fraction[j], set.free_fraction[i] * ratio)
            }
            (true, true) => (1.0, ratio),
            (true, false) => (self.factors.fluid_sees(mj), 0.0),
            (false, true) => (
                self.factors.solid_sees_fluid(),
                self.factors.fluid_sees(mi) * ratio,
            ),
            (false, false) => {
                let same = set.object[i] == set.object[j];
                (
                    self.factors.solid_sees_solid(mi, same),
                    self.factors.solid_sees_solid(mj, same) * ratio,
                )
            }
        }
    }
}

/// `ρ̂_i` per dynamic particle (docs/model.md §2), in parallel over rows, without
/// pair data (see [`crate::PairData::fill`] for the walk that
/// stores them too).
pub fn densities(
    particles: &ParticleSystem,
    neighborhoods: &Neighborhoods,
    params: &DensityParams,
) -> Vec<f64> {
    let mut density_hat = vec![0.0; particles.n_dynamic()];
    densities_into(particles, neighborhoods, params, &mut density_hat);
    density_hat
}

/// [`densities`] written into `density_hat` (one per dynamic particle).
pub fn densities_into(
    particles: &ParticleSystem,
    neighborhoods: &Neighborhoods,
    params: &DensityParams,
    density_hat: &mut [f64],
) {
    assert_eq!(density_hat.len(), particles.n_dynamic());
    density_hat
        .par_iter_mut()
        .with_min_len(ROWS_PER_TASK)
        .enumerate()
        .for_each_init(PairChunk::default, |chunk, (i, out)| {
            let pairs = row_pairs(particles, neighborhoods, params, i, chunk, |_, _, _| {});
            *out = row_boundary(particles, neighborhoods, params, i, pairs, chunk).0;
        });
}

/// `c_i V⁰ W_0 + Σ_j f(i,j) V⁰ W_ij` over row `i`'s seen pairs, handing
/// each pair's place in the row, `f(i,j)` and gradient scale `c_ij`
/// (`∇W_ij = c_ij x_ij`,
/// [`CubicKernel::w_and_grad_scale`]) to `visit`: the one place a pair's
/// factors and kernel are evaluated. (What a caller ignores, the sum or
/// the gradient scales, costs little: a chunk's kernels are computed in
/// vector lanes.)
#[inline(always)]
pub(crate) fn row_pairs(
    particles: &ParticleSystem,
    neighborhoods: &Neighborhoods,
    params: &DensityParams,
    i: usize,
    chunk: &mut PairChunk,
    mut visit: impl FnMut(usize, f64, f64),
) -> f64 {
    let set = &particles.dynamic;
    let kernel = params.kernel;
    let v0 = params.volume0;
    let xi = set.position[i];
    let c_i = if i < particles.n_fluid {
        set.free_fraction_of(i)
    } else {
        params.factors.self_factor(set.material[i])
    };
    let mut rho = c_i * v0 * kernel.w0();
    let seen = seen_neighbors(particles, neighborhoods, i);
    for (columns, first) in seen.chunks(PAIR_CHUNK).zip((0..).step_by(PAIR_CHUNK)) {
        chunk.fill(columns.iter().map(|&j| xi - set.position[j as usize]));
        let (w, c) = chunk.w_and_grad_scales(&kernel);
        for (k, &j) in columns.iter().enumerate() {
            let j = j as usize;
            let f = params.pair_factors(particles, i, j).0;
            rho += f * v0 * w[k];
            visit(first + k, f, c[k]);
        }
    }
    rho
}

/// `ρ̂_i` from `pairs` (the sum of [`row_pairs`]) plus the boundary's
/// `Σ_b V_b W_ib`, with `Σ_b V_b ∇W_ib` and `Σ_b V_b v_b·∇W_ib`.
#[inline]
pub(crate) fn row_boundary(
    particles: &ParticleSystem,
    neighborhoods: &Neighborhoods,
    params: &DensityParams,
    i: usize,
    pairs: f64,
    chunk: &mut PairChunk,
) -> (f64, Vector3<f64>, f64) {
    let boundary = &particles.boundary;
    let kernel = params.kernel;
    let xi = particles.dynamic.position[i];
    let mut rho = pairs;
    let mut grad_sum = Vector3::zeros();
    let mut flux = 0.0;
    for walls in neighborhoods.boundary.row(i).chunks(PAIR_CHUNK) {
        chunk.fill(walls.iter().map(|&b| xi - boundary.position[b as usize]));
        let (w, c) = chunk.w_and_grad_scales(&kernel);
        for (k, b) in walls.iter().enumerate() {
            let volume = boundary.volume[*b as usize];
            rho += volume * w[k];
            let x = xi - boundary.position[*b as usize];
            let g = x * c[k] * volume;
            grad_sum += g;
            flux += boundary.velocity[*b as usize].dot(&g);
        }
    }
    (rho, grad_sum, flux)
}

/// The neighbours row `i` sees (`f(i,j)` stored, docs/model.md §2): all of a
/// fluid particle's, a solid's solid ones (a solid does not see fluid,
/// `f(s,i) = 0`), which its ascending row lists last.
#[inline]
pub(crate) fn seen_neighbors<'a>(
    particles: &ParticleSystem,
    neighborhoods: &'a Neighborhoods,
    i: usize,
) -> &'a [u32] {
    let nf = particles.n_fluid;
    if i < nf {
        neighborhoods.dynamic.row(i)
    } else {
        neighborhoods.split_row(i, nf).1
    }
}

/// Rows per parallel task (rayon's split no finer).
const ROWS_PER_TASK: usize = 512;

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use sph_core::material::{Material, MaterialId, MaterialKind, SolidParams};
    use sph_core::neighbors::BruteForce;
    use sph_core::particles::{BoundarySet, ParticleSet};

    const OVERLAP_RADIUS: f64 = 0.05;

    /// Water (material 0), a solid of rest porosity 0.4 with compressible
    /// pores (material 1) and a fully porous solid (material 2).
    fn overlapping_materials() -> Materials {
        let solid = |porosity: f64, compressible: bool| Material {
            name: format!("solid {porosity}"),
            density0: 500.0,
            kind: MaterialKind::PorousSolid(SolidParams {
                porosity,
                compressible,
                ..Default::default()
            }),
        };
        Materials::new(vec![
            Material::fluid("water", 1000.0, sph_core::params::TermParams::default()),
            solid(0.4, true),
            solid(1.0, false),
        ])
    }

    /// Fluid overlapping two touching solid objects, one of a material
    /// with compressible pores and one fully porous (`f = 0` for fluid
    /// seeing it), on a floor moving along x: every kind of pair a density
    /// or pressure pair walk meets. The fluid moves, so that velocity
    /// differences are not zero.
    pub(crate) fn overlapping_phases() -> (ParticleSystem, Neighborhoods, DensityParams) {
        let r = OVERLAP_RADIUS;
        let materials = overlapping_materials();
        let mut fluid = ParticleSet::default();
        let mut solids = ParticleSet::default();
        let lattice = |i: usize, j: usize, k: usize| {
            Vector3::new(i as f64, j as f64 + 1.0, k as f64) * 2.0 * r
        };
        for (i, j, k) in
            (0..6).flat_map(|i| (0..4).flat_map(move |j| (0..4).map(move |k| (i, j, k))))
        {
            // Fluid offset by half a spacing, through both objects.
            fluid.push(0, 0, lattice(i, j, k) + Vector3::repeat(r), 1.0);
            let (material, object) = if i < 3 { (1, 1) } else { (2, 2) };
            solids.push(material, object, lattice(i, j, k), 1.0);
        }
        for (k, v) in fluid.velocity.iter_mut().enumerate() {
            *v = Vector3::new((k % 5) as f64, -((k % 3) as f64), 0.5) * 0.1;
        }
        let mut boundary = BoundarySet::default();
        for (i, k) in (0..6).flat_map(|i| (0..4).map(move |k| (i, k))) {
            boundary
                .position
                .push(lattice(i, 0, k) - Vector3::new(0.0, 2.0 * r, 0.0));
            boundary.velocity.push(Vector3::new(0.1, 0.0, 0.0));
            boundary.volume.push((2.0 * r).powi(3));
            boundary.body.push(0);
        }
        let particles = ParticleSystem::new(fluid, solids, boundary);
        let kernel = CubicKernel::for_particle_radius(r);
        let mut search = BruteForce::default();
        let mut boundary_search = BruteForce::default();
        sph_core::neighbors::NeighborSearch::build(
            &mut boundary_search,
            &particles.boundary.position,
            kernel.h(),
        );
        let neighborhoods =
            Neighborhoods::find(&particles, kernel.h(), &mut search, Some(&boundary_search));
        let params = DensityParams::new(kernel, r, &materials);
        (particles, neighborhoods, params)
    }

    /// The pressure's shortcut holds exactly where every pair's back factor
    /// is 1: water alone, not with solids, two fluids of other rest
    /// densities, or free fractions.
    #[test]
    fn back_factors_are_one_only_for_fluid_of_one_rest_density() {
        let (particles, _, params) = overlapping_phases();
        assert!(!params.back_factors_are_one(&particles));
        let water_only = |densities: &[f64], free_fraction: bool| {
            let mut fluid = ParticleSet::default();
            for (k, _) in densities.iter().enumerate() {
                fluid.push(
                    k as MaterialId,
                    0,
                    Vector3::new(k as f64 * 0.01, 0.0, 0.0),
                    1.0,
                );
            }
            if free_fraction {
                fluid.free_fraction = vec![1.0; densities.len()];
            }
            let particles =
                ParticleSystem::new(fluid, ParticleSet::default(), BoundarySet::default());
            let materials = Materials::new(
                densities
                    .iter()
                    .map(|&d| Material::fluid("fluid", d, sph_core::params::TermParams::default()))
                    .collect(),
            );
            let params =
                DensityParams::new(CubicKernel::for_particle_radius(0.005), 0.005, &materials);
            let all_one = (0..particles.n_dynamic()).all(|i| {
                (0..particles.n_dynamic()).all(|j| params.pair_factors(&particles, i, j).1 == 1.0)
            });
            (params.back_factors_are_one(&particles), all_one)
        };
        assert_eq!(water_only(&[1000.0], false), (true, true));
        assert_eq!(water_only(&[1000.0, 1000.0], false), (true, true));
        assert_eq!(water_only(&[1000.0, 800.0], false), (false, false));
        assert!(!water_only(&[1000.0], true).0);
    }

    /// The densities against `ρ̂_i = c_i V⁰ W_0 + Σ_j f(i,j) V⁰ W_ij +
    /// Σ_b V_b W_ib` summed over every particle of the scene (no neighbour
    /// lists), with the volume factors written out from the materials'
    /// rest porosities: a fluid sees a neighbour's solid fraction `1 - φ⁰_j`
    /// (1 for fluid), a solid sees no fluid and every solid fully, except
    /// the neighbours of its own object where its pores are compressible
    /// (`1 - φ⁰`, with `c_i = 1 - φ⁰`). The scene holds every kind of pair,
    /// and each kind changes the sums (so a wrong factor fails).
    #[test]
    fn densities_are_the_direct_sums_with_the_volume_factors() {
        let (particles, neighborhoods, params) = overlapping_phases();
        let materials = overlapping_materials();
        let kernel = CubicKernel::for_particle_radius(OVERLAP_RADIUS);
        let v0 = (2.0 * OVERLAP_RADIUS).powi(3);
        let density_hat = densities(&particles, &neighborhoods, &params);
        let set = &particles.dynamic;
        let nf = particles.n_fluid;
        let phi0 = |k: usize| materials.get(set.material[k]).porosity0();
        let compressible = |k: usize| {
            materials
                .get(set.material[k])
                .solid_params()
                .is_some_and(|p| p.compressible)
        };
        // Σ over pairs of each kind (fluid-fluid, fluid-solid, solid's own
        // object, other object), to check that each one contributes.
        let mut kinds = [0.0f64; 4];
        for i in 0..particles.n_dynamic() {
            let c_i = if i >= nf && compressible(i) {
                1.0 - phi0(i)
            } else {
                1.0
            };
            let mut rho = c_i * v0 * kernel.w0();
            for j in (0..particles.n_dynamic()).filter(|&j| j != i) {
                let w = kernel.w_vec(&(set.position[i] - set.position[j]));
                let same_object = set.object[i] == set.object[j];
                let (f, kind) = match (i < nf, j < nf) {
                    (true, true) => (1.0, 0),
                    (true, false) => (1.0 - phi0(j), 1),
                    (false, true) => (0.0, 1),
                    (false, false) if same_object && compressible(i) => (1.0 - phi0(i), 2),
                    (false, false) if same_object => (1.0, 2),
                    (false, false) => (1.0, 3),
                };
                rho += f * v0 * w;
                kinds[kind] += f * v0 * w;
            }
            for b in 0..particles.boundary.position.len() {
                rho += particles.boundary.volume[b]
                    * kernel.w_vec(&(set.position[i] - particles.boundary.position[b]));
            }
            approx::assert_relative_eq!(density_hat[i], rho, max_relative = 1e-12);
        }
        assert!(
            kinds.iter().all(|&k| k > 0.0),
            "pair sums by kind {kinds:?}"
        );
    }
}
