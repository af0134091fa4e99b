//! A running simulation: the particles, the solvers' state and the time step
//! of docs/model.md §5 (Algorithm 2; Algorithm 1 behind [`SolveMode::Split`];
//! the porous model of Ren et al. 2021 behind [`SolveMode::Ren2021`],
//! docs/ren2021.md).

mod observables;

use crate::cg::{solve_change_with, solve_scratch, CgFailure, CgReport, CgSettings};
use crate::fields::FIELDS;
use crate::operator::SystemOperator;
use crate::precond::ForceDiagonal;
use crate::precond::PreconditionerKind;
use crate::rigid_bodies::RigidBodies;
use crate::stats::{RunStats, StepReport};
use crate::terms::{step_terms, step_terms_arena_bound, System, TermInputs};
use crate::timers::{PhaseClock, PhaseKind};
use crate::warm_start::ChangeHistory;
use crate::workspace::StepWorkspace;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use rayon::prelude::*;
use sph_core::arena::StepArena;
use sph_core::block::Terms;
use sph_core::boundary::{boundary_volumes_indexed, update_boundary_volumes, KinematicBoundary};
use sph_core::context::{PorousFields, StepContext};
use sph_core::kernel::CubicKernel;
use sph_core::material::{Aabb, Materials};
use sph_core::neighborhoods::Neighborhoods;
use sph_core::neighbors::{morton_order, NeighborSearch, SearchKind, SkinnedSearch};
use sph_core::particles::{ParticleSet, ParticleSystem};
use sph_core::reduce::sum_indexed;
use sph_core::world::{CgPreconditioner, Settings, SolveMode, TimeStepControl, World};
use sph_core::{Matrix3, Vector3};
use sph_elastic::ElasticSolids;
use sph_fluid::{densities, DensityParams, ExplicitViscosity, PressureScratch, PressureSettings};
use sph_porous::ren2021::{ExchangeInputs, Ren2021Params, Ren2021State};
use sph_porous::{needs_porous_fields, porous_fields_for, porous_fields_into_for};

/// Time constant in s of the soft start that removes initial compression.
pub const SOFT_START_TIME: f64 = 0.05;

/// Default [`SimulationOptions::neighbor_skin`].
pub const DEFAULT_NEIGHBOR_SKIN: f64 = sph_core::neighbors::DEFAULT_SKIN;

/// Default [`SimulationOptions::preconditioner_refresh`].
pub const DEFAULT_PRECONDITIONER_REFRESH: usize = 8;

/// Default [`SimulationOptions::pressure_pairs_held_bytes`]: 64 MiB, about
/// 16 million pairs. The small scenes, whose steps are short, keep the one
/// walk (Porous_Float: 1.7 MB of pressure pair data; built by a walk of
/// their own, its density phase took 0.65-1.07 ms more per 12-16 ms step);
/// the large ones, whose memory matters, do not hold 4 bytes per pair
/// through the CG (docs/performance.md, "Pair data").
pub const DEFAULT_PRESSURE_PAIRS_HELD_BYTES: usize = 64 << 20;

/// Choices that are not part of the scene.
#[derive(Clone, Debug, PartialEq)]
pub struct SimulationOptions {
    pub search: SearchKind,
    pub cg: CgSettings,
    /// Start the CG from the change `v* - v` extrapolated from the last two
    /// steps instead of 0.
    pub cg_warm_start: bool,
    /// Recompute the preconditioner's diagonal blocks of the operator every
    /// this many solves (1: every step); in between, the last ones are
    /// combined with the step's masses and `Δt`.
    pub preconditioner_refresh: usize,
    /// Reorder fluid particles along a Morton curve every this many steps (0: never).
    pub reorder_every: usize,
    /// Skin of the neighbour lists as a multiple of the support radius `h`:
    /// candidates within `h (1 + skin)` are searched once and reused while
    /// the particles stay within the skin (0: search every step). The lists
    /// are exact either way; the skin trades search time for memory.
    pub neighbor_skin: f64,
    /// Largest skin candidates held between steps, in bytes, per list
    /// (among dynamic particles, against the boundary): a scene whose
    /// candidates would be larger searches at `h` every step
    /// ([`SkinnedSearch::with_candidate_budget`]).
    pub neighbor_candidates_held_bytes: usize,
    /// Largest pressure pair data, in bytes ([`PressurePairs::bytes_at_most`]),
    /// built in the density walk and held through the non-pressure solve;
    /// larger ones are built after it by a walk of their own (a second
    /// kernel evaluation per pair), so that the step's memory peak, in the
    /// CG, does not hold them. 0: always after.
    pub pressure_pairs_held_bytes: usize,
    /// Keep each step's pressure acceleration for
    /// [`Simulation::pressure_acceleration`] (24 bytes per particle between
    /// steps; for analyses of the force balance).
    pub keep_pressure_acceleration: bool,
}

impl Default for SimulationOptions {
    fn default() -> Self {
        Self {
            search: SearchKind::default(),
            cg: CgSettings::default(),
            cg_warm_start: true,
            preconditioner_refresh: DEFAULT_PRECONDITIONER_REFRESH,
            reorder_every: 25,
            neighbor_skin: DEFAULT_NEIGHBOR_SKIN,
            neighbor_candidates_held_bytes: sph_core::neighbors::DEFAULT_CANDIDATE_BUDGET,
            pressure_pairs_held_bytes: DEFAULT_PRESSURE_PAIRS_HELD_BYTES,
            keep_pressure_acceleration: false,
        }
    }
}

/// Why a step could not be completed.
#[derive(Clone, Debug, PartialEq)]
pub enum StepError {
    NonPressure {
        block_names: Vec<&'static str>,
        failure: CgFailure,
    },
    NotFinite {
        phase: &'static str,
        particle: usize,
    },
}

impl std::fmt::Display for StepError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StepError::NonPressure {
                block_names,
                failure,
            } => {
                write!(f, "{failure} (blocks: {})", block_names.join(", "))
            }
            StepError::NotFinite { phase, particle } => {
                write!(
                    f,
                    "non-finite value after the {phase} in particle {particle}"
                )
            }
        }
    }
}

impl std::error::Error for StepError {}

/// [`Simulation::speed_limit`] for the energy budget `e` (J), mass `m`
/// (kg) and fastest body speed `vb` (m/s).
fn speed_limit_of(e: f64, m: f64, vb: f64) -> f64 {
    (2.0 * e / m).sqrt() + 2.0 * vb
}

/// A simulation in progress.
pub struct Simulation {
    pub name: String,
    pub particle_radius: f64,
    pub materials: Materials,
    pub settings: Settings,
    pub domain: Option<Aabb>,
    pub particles: ParticleSystem,
    pub options: SimulationOptions,
    pub kernel: CubicKernel,
    density_params: DensityParams,
    /// The solids' explicit viscosity (None when no solid material has one).
    explicit_viscosity: Option<ExplicitViscosity>,
    /// The lists among dynamic particles and against the boundary, reused
    /// across steps within the skin.
    dynamic_lists: SkinnedSearch,
    boundary_lists: SkinnedSearch,
    /// The boundary indexed at radius `h`, for its volumes.
    boundary_search: Box<dyn NeighborSearch>,
    /// The boundary bodies with a prescribed motion (None: the boundary is
    /// static, and nothing of it is recomputed during the run).
    kinematic: Option<KinematicBoundary>,
    /// How often the boundary index and volumes were rebuilt because
    /// kinematic bodies moved (by this object: a resumed run counts its own).
    boundary_rebuilds: usize,
    /// The memory the steps work in, kept from step to step.
    workspace: StepWorkspace,
    /// The last step's pressure acceleration, if the scene carries it into
    /// the next solve (`pressureInSolve`) or
    /// [`SimulationOptions::keep_pressure_acceleration`] asks for it.
    pub(crate) pressure_acceleration: Vec<Vector3<f64>>,
    /// Rest state and rotations of the porous solids (None without solids).
    elastic: Option<ElasticSolids>,
    /// Porosity and saturation of the last step (None without porous coupling).
    pub porous: Option<PorousFields>,
    /// Absorbed fractions, fluid content and pore pressure of the porous
    /// model of Ren et al. 2021 (its mode only; the free fractions are
    /// `particles.dynamic.free_fraction`).
    pub ren2021: Option<Ren2021State>,
    /// `v* - v` of the last two non-pressure solves (the CG's warm start).
    pub(crate) changes: ChangeHistory,
    /// The operator's diagonal blocks of each system of the step (coupled:
    /// the first; split: fluid, solid), for the preconditioner.
    pub(crate) diagonals: [ForceDiagonal; 2],
    /// `ρ̂` of the last step, per dynamic particle.
    pub density_hat: Vec<f64>,
    pub time: f64,
    /// Ids of particles that were ever faster than the scene's energy
    /// allows ([`Simulation::speed_limit`]): ejected by the solver, not by physics.
    pub(crate) ejected: std::collections::BTreeSet<u32>,
    /// [`Simulation::available_energy`] of the scene at t = 0.
    energy_budget: Option<f64>,
    pub stats: RunStats,
    pub last: StepReport,
}

impl Simulation {
    pub fn new(world: World, options: SimulationOptions) -> Self {
        let kernel = CubicKernel::for_particle_radius(world.particle_radius);
        let density_params = DensityParams::new(kernel, world.particle_radius, &world.materials);
        let explicit_viscosity = ExplicitViscosity::new(&world.materials);
        let mut particles = ParticleSystem::new(world.fluid, world.solid, world.boundary);
        let mut boundary_search = options.search.create();
        // Sort the boundary once for locality and index it; a static
        // boundary keeps that index for the whole run. Kinematic bodies
        // (their poses at t = 0 are the sampled positions) are re-placed,
        // re-indexed and get new volumes after every step in which they move.
        if !particles.boundary.is_empty() {
            let order = morton_order(&particles.boundary.position, kernel.h());
            particles.boundary.permute(&order);
            boundary_search.build(&particles.boundary.position, kernel.h());
        }
        let kinematic = KinematicBoundary::new(&particles.boundary);
        if kinematic.is_some() {
            // Volumes as the moves will recompute them (from this index, in
            // its order), so that updating only the part a body reaches
            // leaves every volume as a full recomputation has it, and a
            // resumed run gets the same bits.
            let b = &mut particles.boundary;
            b.volume = boundary_volumes_indexed(&b.position, &kernel, boundary_search.as_ref());
        }
        let n = particles.n_dynamic();
        let ren2021 =
            (world.settings.mode == SolveMode::Ren2021).then(|| Ren2021State::new(&mut particles));
        let mut sim = Self {
            name: world.name,
            particle_radius: world.particle_radius,
            materials: world.materials,
            settings: world.settings,
            domain: world.domain,
            particles,
            dynamic_lists: SkinnedSearch::new(options.search, options.neighbor_skin)
                .with_candidate_budget(options.neighbor_candidates_held_bytes),
            boundary_lists: SkinnedSearch::new(options.search, options.neighbor_skin)
                .with_candidate_budget(options.neighbor_candidates_held_bytes),
            boundary_search,
            kinematic,
            boundary_rebuilds: 0,
            options,
            kernel,
            density_params,
            explicit_viscosity,
            workspace: StepWorkspace::default(),
            pressure_acceleration: Vec::new(),
            elastic: None,
            porous: None,
            ren2021,
            changes: ChangeHistory::default(),
            diagonals: Default::default(),
            density_hat: vec![1.0; n],
            time: 0.0,
            ejected: Default::default(),
            energy_budget: None,
            stats: RunStats::default(),
            last: StepReport::default(),
        };
        sim.energy_budget = sim.available_energy();
        sim.reorder_fluid();
        if sim.particles.n_solid() > 0 {
            sim.elastic = Some(ElasticSolids::new(&sim.particles, kernel));
        }
        sim.refresh_fields();
        // Soft start: compression the particles were sampled with (next to
        // walls, inside porous solids) is tolerated at first and removed
        // over SOFT_START_TIME instead of in the first step.
        let excess: Vec<f64> = sim.density_hat.iter().map(|r| (r - 1.0).max(0.0)).collect();
        sim.particles.dynamic.compression_allowance = excess;
        sim
    }

    /// Densities (and porous fields) of the current state without stepping,
    /// so that output at t = 0 shows real values.
    pub fn refresh_fields(&mut self) {
        let neighborhoods = self.find_neighborhoods();
        let density_hat = densities(&self.particles, &neighborhoods, &self.density_params);
        let (porous, deformation) = self.porous_fields(&neighborhoods, &density_hat, 0.0);
        self.porous = porous;
        self.ren2021_after_fields(&deformation);
        self.keep_step_arrays(neighborhoods, density_hat);
    }

    /// Δt for the next step (docs/model.md §5). The CFL speed is the largest of
    /// the dynamic particles' speeds and the kinematic boundary's during the
    /// step: `Δt = cfl(max(v_dyn, v_b(t, t + cfl(v_dyn))))`, where `v_b` is
    /// the largest speed the prescribed motions reach in that interval, so
    /// a blade or plate moves no farther per step than a particle may.
    pub fn next_dt(&self) -> f64 {
        match self.settings.time_step {
            TimeStepControl::Fixed(dt) => dt,
            TimeStepControl::Cfl {
                factor, min, max, ..
            } => {
                let cfl = |v: f64| {
                    if v <= 0.0 {
                        max
                    } else {
                        (factor * 0.4 * 2.0 * self.particle_radius / v).clamp(min, max)
                    }
                };
                let vmax = self.max_speed();
                let dt = cfl(vmax);
                // The boundary speed over a shorter interval is no larger,
                // so the shorter step still satisfies the condition.
                let vb = self.boundary_speed_during(self.time, self.time + dt);
                if vb > vmax {
                    cfl(vb)
                } else {
                    dt
                }
            }
        }
    }

    /// Largest speed of a kinematic boundary particle during `(t0, t1)`
    /// (0 for a static boundary).
    pub fn boundary_speed_during(&self, t0: f64, t1: f64) -> f64 {
        self.kinematic
            .as_ref()
            .map_or(0.0, |k| k.max_speed_during(t0, t1))
    }

    /// Has the scene bodies with a prescribed motion?
    pub fn has_kinematic_boundary(&self) -> bool {
        self.kinematic.is_some()
    }

    /// How often kinematic bodies moved and the boundary index and volumes
    /// were rebuilt (0 for a static boundary, whatever the run's length).
    pub fn boundary_rebuilds(&self) -> usize {
        self.boundary_rebuilds
    }

    /// Put the kinematic bodies that move during `(t0, t1)` where their
    /// motion has them at `t1`; if any moved, rebuild the boundary index and
    /// recompute the boundary volumes `V_b = 1/(W_0 + Σ_k W_bk)` (docs/model.md
    /// §1) that can have changed: those of the particles within `h` of the
    /// moved particles' old or new positions (a box around both). Where a
    /// plate nears a wall, both lose volume; the rest of the tank keeps its
    /// volumes, bit for bit what a full recomputation would give them.
    fn move_boundary(&mut self, t0: f64, t1: f64) {
        let Some(kinematic) = self.kinematic.as_ref() else {
            return;
        };
        let boundary = &mut self.particles.boundary;
        let Some(reach) = kinematic.place(boundary, t0, t1) else {
            return;
        };
        let h = self.kernel.h();
        self.boundary_search.build(&boundary.position, h);
        let pad = Vector3::repeat(h);
        let region = Aabb::new(reach.min - pad, reach.max + pad);
        let which: Vec<u32> = (0..boundary.len() as u32)
            .filter(|&b| region.contains(&boundary.position[b as usize]))
            .collect();
        update_boundary_volumes(
            &boundary.position,
            &self.kernel,
            self.boundary_search.as_ref(),
            &which,
            &mut boundary.volume,
        );
        self.boundary_rebuilds += 1;
    }

    /// After a checkpoint set the time: the kinematic bodies where their
    /// motions have them then (positions are functions of time, so this is
    /// bit for bit where the interrupted run had them).
    pub(crate) fn place_boundary_at_current_time(&mut self) {
        self.move_boundary(0.0, self.time);
    }

    /// Of the lists among dynamic particles asked for so far (the third
    /// number): how many were searched afresh, and how many of those
    /// searches kept candidates within the skin; the rest were filtered
    /// from reused candidates.
    pub fn neighbor_searches(&self) -> [usize; 3] {
        let l = &self.dynamic_lists;
        [l.searches(), l.skinned_searches(), l.calls()]
    }

    /// Advance one step.
    pub fn step(&mut self) -> Result<&StepReport, StepError> {
        let dt = self.next_dt();
        let mut clock = PhaseClock::start();
        // Kinematic bodies are at their positions of time t (placed after
        // the last step); their velocity for this step carries them to
        // those of t + Δt.
        if let Some(kinematic) = self.kinematic.as_mut() {
            kinematic.set_velocities(&mut self.particles.boundary, self.time, dt);
        }
        if self.options.reorder_every > 0
            && self.stats.steps > 0
            && self.stats.steps % self.options.reorder_every == 0
        {
            self.reorder_fluid();
        }
        let searches = self.dynamic_lists.searches();
        let neighborhoods = self.find_neighborhoods();
        let fresh_neighbor_search = self.dynamic_lists.searches() > searches;
        clock.lap(PhaseKind::Neighbors);

        // REN2021 steps 1-3 and 8: the free fractions the densities read.
        if self.ren2021.is_some() {
            self.ren2021_exchange(&neighborhoods, dt);
            clock.lap(PhaseKind::Porous);
        }

        let density_hat = self.workspace.densities(
            &self.particles,
            &neighborhoods,
            &self.density_params,
            self.options.pressure_pairs_held_bytes,
        );
        clock.lap(PhaseKind::Density);

        let (cg, solve_seconds) =
            self.nonpressure_phase(&neighborhoods, &density_hat, dt, &mut clock)?;

        if self.settings.gravity_after_solve {
            self.apply_gravity(dt);
        }
        // The pressure solve adds the whole `Δt a^p` of this step.
        self.add_carried_pressure(-dt);
        let pressure =
            self.solve_pressure_and_integrate(&neighborhoods, &density_hat, dt, &mut clock);
        self.relax_compression_allowance(dt);
        self.record_ejected(dt);
        self.keep_step_arrays(neighborhoods, density_hat);
        if let Some(particle) = self.first_non_finite() {
            return Err(StepError::NotFinite {
                phase: "integration",
                particle,
            });
        }
        clock.lap(PhaseKind::Integration);

        // The boundary at t + Δt, indexed for the next step's search.
        let t1 = self.time + dt;
        self.move_boundary(self.time, t1);
        clock.lap(PhaseKind::Neighbors);

        self.time = t1;
        self.last = StepReport {
            dt,
            cg,
            pressure,
            times: clock.finish(),
            fresh_neighbor_search,
            solve_seconds,
        };
        self.stats.record(&self.last);
        Ok(&self.last)
    }

    /// The porous fields and the non-pressure solve of a step (docs/model.md
    /// §3): porosity and saturation (over the last step's arrays) and
    /// rotations where the scene has solids, then the blocks it needs solved
    /// as one system (or one by one), and the explicit solid viscosity after
    /// it. The deformation gradients, and the elastic stresses made from them
    /// in their place, live on the scratch stack, which the solve takes only
    /// once the blocks are built.
    fn nonpressure_phase(
        &mut self,
        neighborhoods: &Neighborhoods,
        density_hat: &[f64],
        dt: f64,
        clock: &mut PhaseClock,
    ) -> Result<SolveReports, StepError> {
        if needs_porous_fields(&self.particles) {
            let mut fields = self.porous.take().unwrap_or_default();
            let ctx = self.context(neighborhoods, density_hat, None, dt);
            porous_fields_into_for(&ctx, &mut fields);
            self.porous = Some(fields);
        } else {
            self.porous = None;
        }
        let solids = if self.elastic.is_some() {
            self.particles.n_solid()
        } else {
            0
        };
        // The blocks' arena at the start of the buffer, sized before they
        // are built, the deformation gradients above it while they are
        // built, then the solve's scratch in their place.
        let blocks_bound = {
            let ctx = self.context(neighborhoods, density_hat, self.porous.as_ref(), dt);
            let inputs = TermInputs {
                step: &ctx,
                elastic: self.elastic.as_ref().map(|e| (e, &[][..])),
                ren2021: self.ren2021.as_ref(),
            };
            step_terms_arena_bound(&inputs, None)
        };
        let slots = self.particles.n_dynamic();
        let (mut scratch, blocks_room) = self.workspace.lend_nonpressure(
            blocks_bound,
            StackReq::new::<Matrix3<f64>>(solids),
            StackReq::new::<Vector3<f64>>(slots).array(FIRST_SOLVE_VECTORS),
        );
        let (room, above) = MemStack::new(&mut scratch)
            .make_aligned_uninit::<u8>(blocks_room.size_bytes(), blocks_room.align_bytes());
        let mut arena = StepArena::new(MemStack::new(room));
        let (mut gradients, _) = above.make_with(solids, |_| Matrix3::zeros());
        if let Some(elastic) = self.elastic.as_mut() {
            elastic.update_rotations_into(&self.particles, &mut gradients);
        }
        if let (Some(state), Some(fields)) = (self.ren2021.as_mut(), self.porous.as_mut()) {
            state.record_strain(&gradients);
            set_ren2021_saturation(state, fields, &self.particles, &self.materials);
        }
        let plan = {
            let ctx = self.context(neighborhoods, density_hat, self.porous.as_ref(), dt);
            clock.lap(PhaseKind::Porous);
            if let Some(elastic) = &self.elastic {
                elastic.present_stresses(&ctx, &mut gradients);
            }
            let inputs = TermInputs {
                step: &ctx,
                elastic: self.elastic.as_ref().map(|e| (e, &gradients[..])),
                ren2021: self.ren2021.as_ref(),
            };
            SolvePlan::build(&inputs, &mut arena)
        };
        drop(gradients);
        let blocks_took = arena.needed();
        let solved = self.solve_nonpressure(plan, dt, !self.settings.gravity_after_solve, above);
        self.workspace.return_scratch(scratch);
        let (reports, solve_took) = solved?;
        self.workspace.record_nonpressure(blocks_took, solve_took);
        if let Some(explicit) = &self.explicit_viscosity {
            // Streamed from the neighbourhoods after the solve, at the solved
            // velocities.
            let ctx = self.context(neighborhoods, density_hat, self.porous.as_ref(), dt);
            let change = explicit.velocity_change(&ctx);
            let solids = self.particles.solid_range();
            let velocity = &mut self.particles.dynamic.velocity[solids];
            velocity
                .par_iter_mut()
                .zip(&change)
                .for_each(|(v, dv)| *v += dv);
        }
        clock.lap(PhaseKind::NonPressure);
        Ok(reports)
    }

    /// The pressure solve of the step (docs/model.md §4) from the
    /// velocities after the non-pressure forces, then `v ← v + Δt a_p`,
    /// `x ← x + Δt v`.
    fn solve_pressure_and_integrate(
        &mut self,
        neighborhoods: &Neighborhoods,
        density_hat: &[f64],
        dt: f64,
        clock: &mut PhaseClock,
    ) -> sph_fluid::PressureReport {
        let settings = PressureSettings {
            min_iterations: self.settings.pressure_min_iterations,
            max_iterations: self.settings.pressure_max_iterations,
            max_error_percent: self.settings.pressure_max_error_percent,
            ..Default::default()
        };
        let n = self.particles.n_dynamic();
        let materials = self.materials.len();
        let (particles, kept) = (&mut self.particles, &mut self.pressure_acceleration);
        let keep = self.options.keep_pressure_acceleration || self.settings.pressure_in_solve;
        self.workspace.with_pressure_pairs(
            particles,
            neighborhoods,
            &self.density_params,
            pressure_scratch(n),
            |pairs, particles, stack| {
                clock.lap(PhaseKind::Density);
                let (mut source, stack) = stack.make_with(n, |_| 0.0);
                let (mut alpha, stack) = stack.make_with(n, |_| 0.0);
                let (mut ap, stack) = stack.make_with(n, |_| 0.0);
                let (mut gradient_sum, stack) = stack.make_with(n, |_| Vector3::zeros());
                let (mut acceleration, _) = stack.make_with(n, |_| Vector3::zeros());
                let mut scratch = PressureScratch {
                    source: &mut source,
                    alpha: &mut alpha,
                    ap: &mut ap,
                    gradient_sum: &mut gradient_sum,
                    acceleration: &mut acceleration,
                };
                let report = scratch.solve(particles, pairs, density_hat, dt, &settings, materials);
                clock.lap(PhaseKind::Pressure);
                integrate(&mut particles.dynamic, &acceleration, dt);
                if keep {
                    kept.clear();
                    kept.extend_from_slice(&acceleration);
                }
                report
            },
        )
    }

    /// Make `density_hat` the last step's, and give the workspace back the
    /// arrays of the step's neighbour lists and the densities before.
    fn keep_step_arrays(&mut self, neighborhoods: Neighborhoods, density_hat: Vec<f64>) {
        let last = std::mem::replace(&mut self.density_hat, density_hat);
        self.workspace.recycle_densities(last);
        self.workspace.neighborhoods = neighborhoods;
    }

    /// The neighbour lists of the current positions, in the arrays of the
    /// last ones (the workspace's).
    fn find_neighborhoods(&mut self) -> Neighborhoods {
        let mut neighborhoods = std::mem::take(&mut self.workspace.neighborhoods);
        neighborhoods.refill(
            &self.particles,
            self.kernel.h(),
            &mut self.dynamic_lists,
            &mut self.boundary_lists,
        );
        neighborhoods
    }

    /// Porosity and saturation (when the scene has fluid and solids), and
    /// the solids' rotations brought up to date, with the elastic solids'
    /// deformation gradients they were extracted from (none without them).
    fn porous_fields(
        &mut self,
        neighborhoods: &Neighborhoods,
        density_hat: &[f64],
        dt: f64,
    ) -> (Option<PorousFields>, Vec<Matrix3<f64>>) {
        let porous = needs_porous_fields(&self.particles)
            .then(|| porous_fields_for(&self.context(neighborhoods, density_hat, None, dt)));
        let deformation = match self.elastic.as_mut() {
            Some(elastic) => elastic.update_rotations(&self.particles),
            None => Vec::new(),
        };
        (porous, deformation)
    }

    /// REN2021 steps 1-3 and 8 at the start of a step (after the
    /// neighbour search, before the densities): emission reset, fluid
    /// content, pore pressure and the exchange of free and absorbed fluid.
    fn ren2021_exchange(&mut self, neighborhoods: &Neighborhoods, dt: f64) {
        let Some(state) = self.ren2021.as_mut() else {
            return;
        };
        let params = Ren2021Params::from_params(&self.settings.params);
        let inputs = ExchangeInputs {
            neighborhoods,
            kernel: self.kernel,
            volume0: self.density_params.volume0,
            materials: &self.materials,
            params: &params,
            dt,
        };
        state.exchange(&mut self.particles, &inputs);
    }

    /// In the ren2021 mode: keep the strains of `deformation` and show the
    /// model's saturation in the porous fields.
    fn ren2021_after_fields(&mut self, deformation: &[Matrix3<f64>]) {
        if let (Some(state), Some(fields)) = (self.ren2021.as_mut(), self.porous.as_mut()) {
            state.record_strain(deformation);
            set_ren2021_saturation(state, fields, &self.particles, &self.materials);
        }
    }

    fn context<'a>(
        &'a self,
        neighborhoods: &'a Neighborhoods,
        density_hat: &'a [f64],
        porous: Option<&'a PorousFields>,
        dt: f64,
    ) -> StepContext<'a> {
        StepContext {
            particles: &self.particles,
            neighborhoods,
            density_hat,
            kernel: self.kernel,
            volume0: self.density_params.volume0,
            materials: &self.materials,
            settings: &self.settings,
            dt,
            porous,
        }
    }

    /// Every term of the coupled non-pressure system (Eq. 5) for the
    /// current state and the given Δt: for tests and diagnostics of the
    /// operator a step would solve.
    pub fn coupled_terms(&mut self, dt: f64) -> Terms<'static> {
        self.coupled_terms_in_arena(dt).0
    }

    /// [`Simulation::coupled_terms`], with what their construction took
    /// from its arena and the bound a step sizes the arena by before it
    /// builds them ([`crate::terms::step_terms_arena_bound`]): for tests
    /// that the bound holds.
    pub fn coupled_terms_in_arena(&mut self, dt: f64) -> (Terms<'static>, StackReq, StackReq) {
        let neighborhoods = self.find_neighborhoods();
        let density_hat = densities(&self.particles, &neighborhoods, &self.density_params);
        let (porous, deformation) = self.porous_fields(&neighborhoods, &density_hat, dt);
        let ctx = self.context(&neighborhoods, &density_hat, porous.as_ref(), dt);
        let mut stress = deformation;
        if let Some(elastic) = &self.elastic {
            elastic.present_stresses(&ctx, &mut stress);
        }
        let inputs = TermInputs {
            step: &ctx,
            elastic: self.elastic.as_ref().map(|e| (e, &stress[..])),
            ren2021: self.ren2021.as_ref(),
        };
        let mut arena = StepArena::heap();
        let terms = step_terms(&inputs, None, &mut arena);
        (terms, arena.needed(), step_terms_arena_bound(&inputs, None))
    }

    /// The non-pressure solves of a step: one system of all blocks
    /// (coupled), or the fluid and solid systems on their own with the porous
    /// coupling evaluated explicitly (split), docs/model.md §5.
    ///
    /// With `gravity_in_solve` the systems solve Eq. 5 with `b += M g`: the
    /// velocities get `Δt g` first and the CG solves for the change from
    /// `v + Δt g`, the same system (`(M - Δt A)(v + Δt g + δ) = M v + Δt
    /// (b + M g)` for `δ` from `Δt (A (v + Δt g) + b)`), whose residual is
    /// still measured against the forces other than gravity. So implicit
    /// drag and gravity balance exactly in steady seepage (Darcy's law).
    ///
    /// The solves take their scratch from `stack`; returned with the
    /// reports is the most scratch a solve took (from a buffer of its own
    /// where `stack` could not hold it).
    fn solve_nonpressure(
        &mut self,
        plan: SolvePlan,
        dt: f64,
        gravity_in_solve: bool,
        stack: &mut MemStack,
    ) -> Result<(SolveReports, StackReq), StepError> {
        let n = self.particles.n_dynamic();
        let warm = self.options.cg_warm_start;
        let mut reports = Vec::new();
        let mut seconds = Vec::new();
        let mut scratch = StackReq::EMPTY;
        if !matches!(plan, SolvePlan::Split { .. }) {
            self.apply_known_accelerations(dt, gravity_in_solve);
        }
        let change = match plan {
            SolvePlan::Coupled(terms) if terms.is_empty() => vec![Vector3::zeros(); n],
            SolvePlan::Coupled(terms) => {
                let excluded = self.particles.dynamic.fixed.clone();
                // Solved in place of the guess, which reuses the change before last.
                let mut change = self.changes.take_guess(n, &excluded, warm);
                let start = std::time::Instant::now();
                let (report, took) =
                    self.solve_system(0, &terms, None, &excluded, dt, &mut change, stack)?;
                scratch = scratch.or(took);
                seconds.push(("coupled", start.elapsed().as_secs_f64()));
                reports.push(("coupled", report));
                change
            }
            SolvePlan::Split {
                fluid,
                solid,
                explicit,
            } => {
                // Drag and the capillary operator part at the start-of-step
                // velocities, plus their right-hand sides (Algorithm 1).
                let v0 = &self.particles.dynamic.velocity;
                let mut coupling = vec![Vector3::zeros(); n];
                for block in explicit.blocks() {
                    block.add_product(v0, &mut coupling);
                    block.add_rhs(&mut coupling);
                }
                for force in explicit.forces() {
                    force.add_rhs(&mut coupling);
                }
                self.apply_known_accelerations(dt, gravity_in_solve);
                let mut change = vec![Vector3::zeros(); n];
                let nf = self.particles.n_fluid;
                let fixed = self.particles.dynamic.fixed.clone();
                let systems = [("fluid", &fluid, 0..nf), ("solid", &solid, nf..n)];
                for (system, (name, terms, range)) in systems.into_iter().enumerate() {
                    if range.is_empty() {
                        continue;
                    }
                    // The other phase and fixed particles are not unknowns of this system.
                    let excluded: Vec<bool> =
                        (0..n).map(|k| fixed[k] || !range.contains(&k)).collect();
                    if terms.is_empty() {
                        for k in range.clone() {
                            if !excluded[k] {
                                change[k] = coupling[k] * (dt / self.particles.dynamic.mass[k]);
                            }
                        }
                        continue;
                    }
                    // The operator's row of an excluded slot is `m_k δ_k = 0`,
                    // which would undo the other system's solution in a
                    // shared vector: each system solves a guess of its own.
                    let mut delta = self.changes.guess(n, &excluded, warm);
                    let start = std::time::Instant::now();
                    let (report, took) = self.solve_system(
                        system,
                        terms,
                        Some(&coupling),
                        &excluded,
                        dt,
                        &mut delta,
                        stack,
                    )?;
                    scratch = scratch.or(took);
                    for k in range.filter(|&k| !excluded[k]) {
                        change[k] = delta[k];
                    }
                    seconds.push((name, start.elapsed().as_secs_f64()));
                    reports.push((name, report));
                }
                change
            }
        };
        let velocity = &mut self.particles.dynamic.velocity;
        velocity
            .par_iter_mut()
            .zip(change.par_iter())
            .for_each(|(v, d)| *v += d);
        self.changes.record(change);
        Ok(((reports, seconds), scratch))
    }

    /// Solve `(M - Δt A) δ = Δt (A v + b + extra)` for the slots not
    /// `excluded` (their rows and columns leave the system), in place of
    /// the starting guess `delta`, which is zero at the excluded slots and
    /// stays so. `system` picks the preconditioner's kept diagonal blocks
    /// (`diagonals`). The scratch comes from `stack`, or from a buffer of
    /// its own if `stack` cannot hold it; returned with the report is what
    /// it took.
    #[allow(clippy::too_many_arguments)]
    fn solve_system(
        &mut self,
        system: usize,
        terms: &Terms,
        extra_force: Option<&[Vector3<f64>]>,
        excluded: &[bool],
        dt: f64,
        delta: &mut [Vector3<f64>],
        stack: &mut MemStack,
    ) -> Result<(CgReport, StackReq), StepError> {
        let set = &self.particles.dynamic;
        let op = SystemOperator::new(terms.blocks(), &set.mass, dt, Some(excluded));
        let v0 = &set.velocity;
        let n = v0.len();
        let req = nonpressure_scratch(&op);
        let mut own = None;
        let stack = if stack.can_hold(req) {
            stack
        } else {
            MemStack::new(own.insert(MemBuffer::new(req)))
        };
        let (mut rhs, stack) = stack.make_with(n, |_| Vector3::zeros());
        let momentum = right_hand_side(terms, extra_force, excluded, set, dt, &mut rhs, stack);
        let mut settings = CgSettings {
            tolerance: self.settings.cg_tolerance,
            max_iterations: self.settings.cg_max_iterations,
            ..self.options.cg
        };
        if self.settings.cg_preconditioner == CgPreconditioner::RigidBodies {
            settings.preconditioner = PreconditionerKind::RigidBodies;
        }
        let bodies = (settings.preconditioner == PreconditionerKind::RigidBodies).then(|| {
            RigidBodies::new(&set.position, &set.object, self.particles.n_fluid, excluded)
        });
        let report = solve_change_with(
            &op,
            &mut rhs,
            delta,
            momentum,
            &settings,
            &mut self.diagonals[system],
            self.options.preconditioner_refresh,
            bodies.as_ref(),
            stack,
        )
        .map_err(|failure| StepError::NonPressure {
            block_names: terms.names(),
            failure,
        })?;
        Ok((report, req))
    }

    fn record_ejected(&mut self, dt: f64) {
        let Some(e) = self.energy_budget else {
            return;
        };
        let vb = self.boundary_speed_during(0.0, self.time + dt);
        let set = &self.particles.dynamic;
        let fast: Vec<u32> = (0..set.len())
            .into_par_iter()
            .filter(|&k| set.velocity[k].norm() > speed_limit_of(e, set.mass[k], vb))
            .map(|k| set.id[k])
            .collect();
        self.ejected.extend(fast);
    }

    /// Let the soft start's allowance decay: `a ← a·exp(-Δt/τ)`, zero below 1e-7.
    fn relax_compression_allowance(&mut self, dt: f64) {
        let factor = (-dt / SOFT_START_TIME).exp();
        self.particles
            .dynamic
            .compression_allowance
            .par_iter_mut()
            .for_each(|a| {
                *a = if *a * factor < 1e-7 { 0.0 } else { *a * factor };
            });
    }

    /// `v ← v + Δt g` (with `gravity`) and `v ← v + Δt a^p` of the last
    /// step (with `pressureInSolve`): the known accelerations the
    /// non-pressure system solves with in its right-hand side.
    fn apply_known_accelerations(&mut self, dt: f64, gravity: bool) {
        if gravity {
            self.apply_gravity(dt);
        }
        self.add_carried_pressure(dt);
    }

    /// `v ← v + τ a^p` of the fluid particles with the last step's
    /// pressure acceleration, where `pressureInSolve` carries it (nothing
    /// before the first pressure solve, or after a change of the particle
    /// count). The fluid is what the drag must balance against its pressure
    /// (Darcy's law); the solids keep the pressure after their elastic
    /// solve, where carrying it would shift a loaded solid's balance of
    /// stress and pressure (docs/model.md §4). The ren2021 mode keeps its
    /// original's order (docs/ren2021.md).
    fn add_carried_pressure(&mut self, tau: f64) {
        let nf = self.particles.n_fluid;
        let set = &mut self.particles.dynamic;
        let carried = &self.pressure_acceleration;
        let carries = self.settings.pressure_in_solve && self.settings.mode != SolveMode::Ren2021;
        if !carries || carried.len() != set.velocity.len() {
            return;
        }
        set.velocity[..nf]
            .par_iter_mut()
            .zip(set.fixed[..nf].par_iter())
            .zip(carried[..nf].par_iter())
            .for_each(|((v, &fixed), a)| {
                if !fixed {
                    *v += a * tau;
                }
            });
    }

    fn apply_gravity(&mut self, dt: f64) {
        let g = self.settings.gravity * dt;
        let set = &mut self.particles.dynamic;
        set.velocity
            .par_iter_mut()
            .zip(set.fixed.par_iter())
            .for_each(|(v, &fixed)| {
                if !fixed {
                    *v += g;
                }
            });
    }

    /// Sort fluid particles along a Morton curve (solids keep their order:
    /// their rest neighbourhoods refer to it), with every field the
    /// registry marks as permuted.
    pub(crate) fn reorder_fluid(&mut self) {
        let nf = self.particles.n_fluid;
        if nf < 2 {
            return;
        }
        let mut order = morton_order(&self.particles.dynamic.position[..nf], self.kernel.h());
        order.extend(nf as u32..self.particles.n_dynamic() as u32);
        for field in FIELDS.iter().filter(|f| f.permuted) {
            field.permute(self, &order);
        }
    }

    fn first_non_finite(&self) -> Option<usize> {
        let set = &self.particles.dynamic;
        (0..set.len()).into_par_iter().find_first(|&k| {
            !(set.position[k].iter().all(|v| v.is_finite())
                && set.velocity[k].iter().all(|v| v.is_finite()))
        })
    }
}

/// The reports of a step's non-pressure solves and their seconds, by name.
type SolveReports = (Vec<(&'static str, CgReport)>, Vec<(&'static str, f64)>);

/// The terms of a step's non-pressure solve, grouped as the mode solves
/// them; only the terms the scene uses are built (docs/model.md §3).
/// Their largest arrays are lent by a step arena for `'a`.
enum SolvePlan<'a> {
    Coupled(Terms<'a>),
    Split {
        fluid: Terms<'a>,
        solid: Terms<'a>,
        /// Drag and capillary: evaluated at the start-of-step velocities.
        explicit: Terms<'a>,
    },
}

impl<'a> SolvePlan<'a> {
    fn build(inputs: &TermInputs, arena: &mut StepArena<'a>) -> Self {
        match inputs.step.settings.mode {
            SolveMode::Coupled => SolvePlan::Coupled(step_terms(inputs, None, arena)),
            // Ren et al. 2021: viscosity and elasticity on their own, the
            // model's forces explicit, as the split mode solves.
            SolveMode::Split | SolveMode::Ren2021 => SolvePlan::Split {
                fluid: step_terms(inputs, Some(System::Fluid), arena),
                solid: step_terms(inputs, Some(System::Solid), arena),
                explicit: step_terms(inputs, Some(System::Coupling), arena),
            },
        }
    }
}

/// The saturation of the porous model of Ren et al. 2021 (`min(1, ζ/φ⁰)`)
/// in the solid rows of `fields`, where frames, the summary and the
/// elastic softening read it.
fn set_ren2021_saturation(
    state: &Ren2021State,
    fields: &mut PorousFields,
    particles: &ParticleSystem,
    materials: &Materials,
) {
    let nf = particles.n_fluid;
    for (out, s) in fields.saturation[nf..]
        .iter_mut()
        .zip(state.saturation(particles, materials))
    {
        *out = s;
    }
}

/// `v ← v + Δt a_p`, `x ← x + Δt v` (docs/model.md §4), fixed particles left.
fn integrate(set: &mut ParticleSet, acceleration: &[Vector3<f64>], dt: f64) {
    set.velocity
        .par_iter_mut()
        .zip(set.position.par_iter_mut())
        .zip(set.fixed.par_iter())
        .zip(acceleration.par_iter())
        .for_each(|(((v, x), &fixed), a)| {
            if !fixed {
                *v += a * dt;
                *x += *v * dt;
            }
        });
}

/// Slot vectors' worth of scratch reserved for the first non-pressure
/// solve, before any has said what it takes: more than any operator here
/// needs (the right-hand side, the preconditioner's inverse blocks, two CG
/// vectors and a product's scratch, at most the elastic product's two
/// per-solid arrays: 192 bytes per slot). The room a solve does not use is
/// never touched, and a solve that needs more takes a buffer of its own.
const FIRST_SOLVE_VECTORS: usize = 8;

/// The scratch of a pressure solve over `n` particles: three scalars and
/// two vectors per particle ([`PressureScratch`]).
fn pressure_scratch(n: usize) -> StackReq {
    StackReq::all_of(&[
        StackReq::new::<f64>(n).array(3),
        StackReq::new::<Vector3<f64>>(n).array(2),
    ])
}

/// The scratch of a non-pressure solve of `op`: the right-hand side, then
/// the product and the known forces it is made from (with the product's
/// own scratch), or the CG's vectors ([`solve_scratch`]).
fn nonpressure_scratch(op: &SystemOperator) -> StackReq {
    let slots = op.slots();
    StackReq::new::<Vector3<f64>>(slots).and(StackReq::any_of(&[
        StackReq::new::<Vector3<f64>>(slots)
            .array(2)
            .and(op.product_scratch()),
        solve_scratch(op),
    ]))
}

/// `rhs = Δt (A v + b + extra)` at the slots not `excluded` (zero at
/// those), with `A v` including the excluded velocities (they are known and
/// move to the right-hand side, docs/model.md §3); returns `‖M v + Δt b‖`
/// over the unknowns, the reference's measure, for the report.
fn right_hand_side(
    terms: &Terms,
    extra_force: Option<&[Vector3<f64>]>,
    excluded: &[bool],
    set: &ParticleSet,
    dt: f64,
    rhs: &mut [Vector3<f64>],
    stack: &mut MemStack,
) -> f64 {
    let v0 = &set.velocity;
    let (mut product, stack) = stack.make_with(v0.len(), |_| Vector3::zeros());
    let (mut known, stack) = stack.make_with(v0.len(), |_| Vector3::zeros());
    for block in terms.blocks() {
        block.add_product_in(v0, &mut product, stack);
    }
    terms.add_rhs(&mut known);
    if let Some(extra) = extra_force {
        known
            .par_iter_mut()
            .zip(extra.par_iter())
            .for_each(|(b, e)| *b += e);
    }
    rhs.par_iter_mut().enumerate().for_each(|(k, r)| {
        *r = if excluded[k] {
            Vector3::zeros()
        } else {
            (product[k] + known[k]) * dt
        }
    });
    sum_indexed(v0.len(), |k| {
        if excluded[k] {
            0.0
        } else {
            (v0[k] * set.mass[k] + known[k] * dt).norm_squared()
        }
    })
    .sqrt()
}
