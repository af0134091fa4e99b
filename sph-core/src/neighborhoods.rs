//! The neighbourhoods of one step, found once and shared by every pass.

use crate::neighbors::{NeighborList, NeighborSearch, SkinnedSearch};
use crate::particles::ParticleSystem;
use nalgebra::Vector3;
use std::sync::Arc;

/// Neighbours within the support radius `h` of every dynamic particle:
/// among dynamic particles (rows sorted, so fluid neighbours `j < n_fluid`
/// come before solid ones) and among boundary particles, with the dynamic
/// positions they were found at. The dynamic list is shared with the
/// blocks that read their pairs' indices from it, the positions with the
/// blocks that read their pairs' directions from them: one copy per step
/// for all of them, written over the last step's once no block holds it.
#[derive(Clone, Debug, Default)]
pub struct Neighborhoods {
    pub dynamic: Arc<NeighborList>,
    pub boundary: NeighborList,
    pub positions: Arc<[Vector3<f64>]>,
}

impl Neighborhoods {
    /// Search with `dynamic_search` (rebuilt on the current positions) and an
    /// already built boundary index.
    pub fn find(
        particles: &ParticleSystem,
        h: f64,
        dynamic_search: &mut dyn NeighborSearch,
        boundary_search: Option<&dyn NeighborSearch>,
    ) -> Self {
        let positions = &particles.dynamic.position;
        dynamic_search.build(positions, h);
        let dynamic = dynamic_search.find(positions, true);
        let boundary = match boundary_search {
            Some(b) if !particles.boundary.is_empty() => b.find(positions, false),
            _ => NeighborList::empty(positions.len()),
        };
        Self {
            dynamic: Arc::new(dynamic),
            boundary,
            positions: Arc::from(&positions[..]),
        }
    }

    /// The same lists from searches that reuse their candidates across
    /// steps while the particles stay within the skin
    /// ([`SkinnedSearch`]): exactly what [`Neighborhoods::find`] returns.
    pub fn find_reusing(
        particles: &ParticleSystem,
        h: f64,
        dynamic_lists: &mut SkinnedSearch,
        boundary_lists: &mut SkinnedSearch,
    ) -> Self {
        let mut neighborhoods = Self::default();
        neighborhoods.refill(particles, h, dynamic_lists, boundary_lists);
        neighborhoods
    }

    /// [`Neighborhoods::find_reusing`] written over these lists, whose
    /// arrays are reused (the dynamic list's unless a block still shares it).
    pub fn refill(
        &mut self,
        particles: &ParticleSystem,
        h: f64,
        dynamic_lists: &mut SkinnedSearch,
        boundary_lists: &mut SkinnedSearch,
    ) {
        let positions = &particles.dynamic.position;
        if Arc::get_mut(&mut self.dynamic).is_none() {
            self.dynamic = Arc::default();
        }
        let dynamic = Arc::get_mut(&mut self.dynamic).expect("not shared");
        dynamic_lists.find_into(positions, None, h, dynamic);
        if particles.boundary.is_empty() {
            self.boundary = NeighborList::empty(positions.len());
        } else {
            let boundary = Some(&particles.boundary.position[..]);
            boundary_lists.find_into(positions, boundary, h, &mut self.boundary);
        }
        match Arc::get_mut(&mut self.positions) {
            Some(kept) if kept.len() == positions.len() => kept.copy_from_slice(positions),
            _ => self.positions = Arc::from(&positions[..]),
        }
    }

    /// Split of row `k` of `dynamic` into its fluid and solid neighbours.
    #[inline]
    pub fn split_row(&self, k: usize, n_fluid: usize) -> (&[u32], &[u32]) {
        let row = self.dynamic.row(k);
        let cut = row.partition_point(|&j| (j as usize) < n_fluid);
        row.split_at(cut)
    }
}
