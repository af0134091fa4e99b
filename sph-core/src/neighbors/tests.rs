//! Tests of the fast neighbour searches against brute force, and of the
//! Morton ordering.
//!
//! Every case compares whole neighbour lists with [`BruteForce`], so the fast
//! searches must agree with it pair for pair, including pairs at a distance
//! exactly equal to the radius (which the strict `<` contract excludes).

use super::morton::morton_code;
use super::*;
use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};

fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
    Vector3::new(x, y, z)
}

/// `n` points uniform in the box `[lo, hi]^3`.
fn random_points(rng: &mut StdRng, n: usize, lo: f64, hi: f64) -> Vec<Vector3<f64>> {
    (0..n)
        .map(|_| {
            v(
                rng.gen_range(lo..hi),
                rng.gen_range(lo..hi),
                rng.gen_range(lo..hi),
            )
        })
        .collect()
}

/// A lattice of `n^3` points with the given spacing from `origin`.
fn lattice(n: usize, spacing: f64, origin: Vector3<f64>) -> Vec<Vector3<f64>> {
    let mut pts = Vec::with_capacity(n * n * n);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                pts.push(origin + v(i as f64, j as f64, k as f64) * spacing);
            }
        }
    }
    pts
}

fn fast_searches() -> Vec<Box<dyn NeighborSearch>> {
    vec![
        Box::new(UniformGrid::default()),
        Box::new(KdTreeSearch::default()),
    ]
}

/// Rows must be sorted ascending and free of duplicates.
fn assert_rows_sorted(list: &NeighborList) {
    for i in 0..list.rows() {
        assert!(
            list.row(i).windows(2).all(|w| w[0] < w[1]),
            "row {i} not strictly ascending: {:?}",
            list.row(i)
        );
    }
}

/// Compares both fast searches with brute force: on the indexed set itself
/// (`same_set`) and, if given, on a separate query set. Returns the number
/// of pairs of the same-set list, so that cases can check they test something.
fn check(points: &[Vector3<f64>], queries: Option<&[Vector3<f64>]>, radius: f64) -> usize {
    let mut brute = BruteForce::default();
    brute.build(points, radius);
    let expect_same = brute.find(points, true);
    let expect_other = queries.map(|q| brute.find(q, false));
    assert_rows_sorted(&expect_same);
    for mut search in fast_searches() {
        search.build(points, radius);
        let got = search.find(points, true);
        assert_rows_sorted(&got);
        assert_eq!(got.rows(), points.len());
        if got != expect_same {
            let bad = (0..got.rows())
                .find(|&i| got.row(i) != expect_same.row(i))
                .unwrap_or(0);
            panic!(
                "{} differs from brute force (same set), first at row {bad}: {:?} vs {:?}",
                search.name(),
                got.row(bad),
                expect_same.row(bad)
            );
        }
        if let (Some(q), Some(expect)) = (queries, &expect_other) {
            let got = search.find(q, false);
            assert_eq!(got.rows(), q.len());
            assert_rows_sorted(&got);
            assert!(
                got == *expect,
                "{} differs from brute force (other queries)",
                search.name()
            );
        }
    }
    expect_same.pairs()
}

#[test]
fn random_set_matches_brute_force() {
    let mut rng = StdRng::seed_from_u64(7);
    let points = random_points(&mut rng, 2000, 0.0, 1.0);
    // 2000 (4/3) pi r^3 = 30 neighbours per point in the unit box.
    let radius = (30.0 / (2000.0 * 4.0 / 3.0 * std::f64::consts::PI)).cbrt();
    let queries = random_points(&mut rng, 700, -0.2, 1.2);
    let pairs = check(&points, Some(&queries), radius);
    // Fewer than 30 per point: points near the faces have fewer neighbours.
    assert!(pairs > 2000 * 20, "only {pairs} pairs");
}

#[test]
fn grid_covers_dense_and_sparse_tables() {
    let mut rng = StdRng::seed_from_u64(8);
    let mut points = random_points(&mut rng, 500, 0.0, 1.0);
    let mut grid = UniformGrid::default();
    grid.build(&points, 0.1);
    assert!(grid.is_dense());
    points.push(v(1e6, 1e6, 1e6));
    grid.build(&points, 0.1);
    assert!(grid.is_sparse());
    // Rebuilding with fewer points must not keep anything of the old index.
    grid.build(&points[..3], 0.1);
    assert_eq!(grid.find(&points[..3], true).rows(), 3);
}

#[test]
fn a_grid_rebuilt_in_its_own_arrays_finds_what_a_fresh_search_finds() {
    // Dense, sparse (an outlier), released, then dense again over fewer
    // and more points: every build refills the arrays of the last.
    let mut rng = StdRng::seed_from_u64(9);
    let mut grid = UniformGrid::default();
    let mut sets = vec![random_points(&mut rng, 800, 0.0, 1.0)];
    let mut with_outlier = random_points(&mut rng, 300, 0.0, 1.0);
    with_outlier.push(v(-5e5, 2e5, 1e6));
    sets.push(with_outlier);
    sets.push(random_points(&mut rng, 100, 0.2, 0.5));
    sets.push(random_points(&mut rng, 1200, -1.0, 0.0));
    for (k, points) in sets.iter().enumerate() {
        if k == 2 {
            grid.release();
            assert_eq!(grid.find(&points[..5], true).pairs(), 0);
        }
        grid.build(points, 0.12);
        assert_eq!(grid.is_sparse(), k == 1);
        assert_eq!(grid.find(points, true), brute_lists(points, None, 0.12));
    }
}

#[test]
fn all_points_in_one_cell() {
    let mut rng = StdRng::seed_from_u64(9);
    let radius = 0.5;
    let points = random_points(&mut rng, 300, 0.1, 0.1 + radius / 10.0);
    let pairs = check(
        &points,
        Some(&random_points(&mut rng, 50, 0.0, 0.3)),
        radius,
    );
    assert_eq!(pairs, 300 * 299);
}

#[test]
fn coincident_points() {
    // Many points at exactly one position: degenerate for a k-d tree split.
    let mut points = vec![v(0.3, -0.2, 0.7); 200];
    points.extend(vec![v(0.3, -0.2, 1.7); 50]);
    let pairs = check(&points, Some(&[v(0.3, -0.2, 1.2), v(0.3, -0.2, 0.7)]), 1.0);
    assert_eq!(pairs, 200 * 199 + 50 * 49);
}

#[test]
fn lattice_spacing_equal_to_radius() {
    // Axis neighbours are exactly one radius apart and must be excluded; with
    // a dyadic spacing the distances are exact, with 0.1 they round either way.
    for &h in &[0.25, 0.1, 1.0 / 3.0] {
        let points = lattice(8, h, v(0.0, 0.0, 0.0));
        let queries = lattice(5, h, v(h / 2.0, 0.0, h));
        let pairs = check(&points, Some(&queries), h);
        if h == 0.25 {
            assert_eq!(pairs, 0);
        }
    }
}

#[test]
fn lattice_spacing_half_the_radius() {
    for &r in &[0.5, 0.2, 0.3] {
        let h = r / 2.0;
        let points = lattice(9, h, v(-1.0, 0.5, -0.25));
        let pairs = check(&points, Some(&lattice(4, h, v(-1.0, 0.5, -0.25))), r);
        if r == 0.5 {
            // Distances below 2h: the 6 axis neighbours at h, 12 at h sqrt 2
            // and 8 at h sqrt 3; those at 2h are excluded. Interior points of
            // a 9^3 lattice have all 26.
            assert!(pairs > 7 * 7 * 7 * 26);
        }
    }
}

#[test]
fn empty_indexed_set() {
    let queries = vec![v(0.0, 0.0, 0.0), v(1.0, 2.0, 3.0)];
    for mut search in fast_searches() {
        search.build(&[], 0.5);
        let list = search.find(&queries, false);
        assert_eq!(list.rows(), 2);
        assert_eq!(list.pairs(), 0);
        assert_eq!(search.find(&[], true).rows(), 0);
    }
}

#[test]
fn empty_query_set() {
    let mut rng = StdRng::seed_from_u64(10);
    let points = random_points(&mut rng, 100, 0.0, 1.0);
    for mut search in fast_searches() {
        search.build(&points, 0.3);
        let list = search.find(&[], false);
        assert_eq!(list.rows(), 0);
        assert_eq!(list.pairs(), 0);
    }
}

#[test]
fn one_point() {
    let points = [v(-4.0, 2.0, 1e-3)];
    let queries = [v(-4.0, 2.0, 1e-3), v(-4.4, 2.0, 0.0), v(-3.0, 2.0, 0.0)];
    check(&points, Some(&queries), 0.5);
    let mut grid = UniformGrid::default();
    grid.build(&points, 0.5);
    let list = grid.find(&queries, false);
    assert_eq!(list.row(0), &[0]);
    assert_eq!(list.row(1), &[0]);
    assert!(list.row(2).is_empty());
}

#[test]
fn far_outliers() {
    let mut rng = StdRng::seed_from_u64(11);
    let mut points = random_points(&mut rng, 1500, 0.0, 1.0);
    points.push(v(1e6, 1e6, 1e6));
    points.push(v(1e6 + 0.05, 1e6, 1e6));
    points.push(v(-1e6, 3.0, 0.5));
    points.swap(10, 1500);
    let mut queries = random_points(&mut rng, 300, -0.5, 1.5);
    queries.push(v(1e6, 1e6 + 0.01, 1e6));
    queries.push(v(-1e6, 3.0, 0.5));
    queries.push(v(5e5, 5e5, 5e5));
    check(&points, Some(&queries), 0.12);
}

#[test]
fn cells_beyond_packable_range() {
    // A second cluster 1e10 cells away: the sparse table's keys keep only the
    // low bits of the cell coordinates, so far cells share keys, which must
    // not lose or add neighbours.
    let mut rng = StdRng::seed_from_u64(12);
    let mut points = random_points(&mut rng, 400, 0.0, 1.0);
    points.extend(
        random_points(&mut rng, 400, 0.0, 1.0)
            .iter()
            .map(|p| p + v(1e9, 2e9, -1e9)),
    );
    let queries: Vec<_> = points
        .iter()
        .step_by(7)
        .map(|p| p + v(0.01, -0.02, 0.03))
        .collect();
    let pairs = check(&points, Some(&queries), 0.1);
    assert!(pairs > 0);
}

#[test]
fn negative_coordinates() {
    let mut rng = StdRng::seed_from_u64(13);
    let points = random_points(&mut rng, 1200, -3.0, -1.0);
    let queries = random_points(&mut rng, 300, -3.5, -0.5);
    let pairs = check(&points, Some(&queries), 0.3);
    assert!(pairs > 0);
}

#[test]
fn degenerate_radii() {
    let mut rng = StdRng::seed_from_u64(14);
    let points = random_points(&mut rng, 200, 0.0, 1.0);
    // Zero radius: no pair; infinite radius: every pair.
    assert_eq!(check(&points, Some(&points[..20]), 0.0), 0);
    assert_eq!(
        check(&points, Some(&points[..20]), f64::INFINITY),
        200 * 199
    );
    // A radius much larger than the set.
    assert_eq!(check(&points, None, 10.0), 200 * 199);
}

#[test]
fn planar_set() {
    // All points in the plane z = 0, in a long thin strip.
    let mut rng = StdRng::seed_from_u64(15);
    let points: Vec<_> = (0..1000)
        .map(|_| v(rng.gen_range(0.0..50.0), rng.gen_range(0.0..0.5), 0.0))
        .collect();
    check(&points, None, 0.2);
}

#[test]
fn morton_code_interleaves_bits() {
    let mut rng = StdRng::seed_from_u64(16);
    for _ in 0..1000 {
        let c = [0; 3].map(|_: u64| rng.gen_range(0..1u64 << 21));
        let mut naive = 0u64;
        for b in 0..21 {
            for (a, &x) in c.iter().enumerate() {
                naive |= ((x >> b) & 1) << (3 * b + a);
            }
        }
        assert_eq!(morton_code(c), naive);
    }
}

fn assert_permutation(order: &[u32], n: usize) {
    let mut sorted = order.to_vec();
    sorted.sort_unstable();
    assert!(sorted.iter().copied().eq(0..n as u32));
}

/// Mean distance between points consecutive in `order`.
fn mean_step(points: &[Vector3<f64>], order: &[u32]) -> f64 {
    let total: f64 = order
        .windows(2)
        .map(|w| (points[w[0] as usize] - points[w[1] as usize]).norm())
        .sum();
    total / (order.len() - 1) as f64
}

#[test]
fn morton_order_is_a_permutation_and_improves_locality() {
    let mut rng = StdRng::seed_from_u64(17);
    let points = random_points(&mut rng, 5000, -2.0, 1.0);
    let order = morton_order(&points, 0.05);
    assert_permutation(&order, points.len());
    let mut shuffled: Vec<u32> = (0..points.len() as u32).collect();
    shuffled.shuffle(&mut rng);
    let morton = mean_step(&points, &order);
    let random = mean_step(&points, &shuffled);
    assert!(
        morton < 0.2 * random,
        "morton step {morton} vs random step {random}"
    );
    // Deterministic.
    assert_eq!(order, morton_order(&points, 0.05));
}

#[test]
fn morton_order_ties_and_degenerate_input() {
    assert!(morton_order(&[], 0.1).is_empty());
    assert_eq!(morton_order(&[v(1.0, 2.0, 3.0)], 0.1), vec![0]);
    // Equal points keep their order.
    let same = vec![v(-1.0, -1.0, -1.0); 10];
    assert!(morton_order(&same, 0.1).into_iter().eq(0..10));
    // Cells along x come in order along the curve; a point in a lower cell
    // comes first whatever its index.
    let line = [
        v(3.0, 0.0, 0.0),
        v(1.0, 0.0, 0.0),
        v(2.0, 0.0, 0.0),
        v(1.2, 0.0, 0.0),
    ];
    assert_eq!(morton_order(&line, 1.0), vec![1, 3, 2, 0]);
    // A far outlier (whose cells wrap around) still yields a permutation.
    let mut rng = StdRng::seed_from_u64(18);
    let mut pts = random_points(&mut rng, 100, 0.0, 1.0);
    pts.push(v(1e12, -1e12, 0.0));
    assert_permutation(&morton_order(&pts, 0.01), pts.len());
    // A non-positive cell gives the identity.
    assert!(morton_order(&pts, 0.0).into_iter().eq(0..pts.len() as u32));
}

/// Brute-force lists of `queries` against `points` (None: against themselves).
fn brute_lists(
    queries: &[Vector3<f64>],
    points: Option<&[Vector3<f64>]>,
    radius: f64,
) -> NeighborList {
    let mut brute = BruteForce::default();
    brute.build(points.unwrap_or(queries), radius);
    brute.find(queries, points.is_none())
}

/// Moves every point by a random step of at most `step` per axis.
fn jitter(rng: &mut StdRng, points: &mut [Vector3<f64>], step: f64) {
    for p in points {
        *p += v(
            rng.gen_range(-step..step),
            rng.gen_range(-step..step),
            rng.gen_range(-step..step),
        );
    }
}

#[test]
fn skinned_lists_equal_fresh_lists_while_points_move() {
    // Slow motion (a skin lasts several calls), a jump that exhausts it,
    // and a reordering of the points: every list must be brute force's.
    let mut rng = StdRng::seed_from_u64(21);
    let radius = 0.1;
    let mut points = random_points(&mut rng, 1500, 0.0, 1.0);
    let mut walls = random_points(&mut rng, 400, -0.1, 1.1);
    for kind in [SearchKind::Grid, SearchKind::KdTree] {
        let mut own = SkinnedSearch::new(kind, 0.125);
        let mut other = SkinnedSearch::new(kind, 0.125);
        let mut pairs = 0;
        for call in 0..40 {
            match call {
                // A jump: the skin is exhausted at once.
                20 => jitter(&mut rng, &mut points, 0.02),
                // A permutation, as a reordering of the particles does.
                30 => points.shuffle(&mut rng),
                // The walls move once (a kinematic body).
                35 => jitter(&mut rng, &mut walls, 0.001),
                _ => jitter(&mut rng, &mut points, 0.0008),
            }
            let got = own.find(&points, None, radius);
            assert_rows_sorted(&got);
            assert!(
                got == brute_lists(&points, None, radius),
                "same set, call {call}"
            );
            pairs += got.pairs();
            let got = other.find(&points, Some(&walls), radius);
            assert!(
                got == brute_lists(&points, Some(&walls), radius),
                "other set, call {call}"
            );
        }
        assert!(pairs > 40 * 1500 * 3, "only {pairs} pairs");
        assert_eq!(own.calls(), 40);
        // Reused most of the time, searched again after the jump and the
        // shuffle (and whenever the slow motion used up the skin).
        assert!(
            own.searches() >= 3 && own.searches() <= 20,
            "{} searches",
            own.searches()
        );
        assert!(other.searches() >= 3 && other.searches() <= 20);
    }
}

#[test]
fn fast_motion_searches_without_skin() {
    // Each call moves the points by about the whole skin: candidates would
    // not outlive a call, so after the first search no skin is used.
    let mut rng = StdRng::seed_from_u64(22);
    let radius = 0.1;
    let mut points = random_points(&mut rng, 800, 0.0, 1.0);
    let mut lists = SkinnedSearch::new(SearchKind::Grid, 0.125);
    for _ in 0..10 {
        jitter(&mut rng, &mut points, 0.01);
        let got = lists.find(&points, None, radius);
        assert!(got == brute_lists(&points, None, radius));
    }
    assert_eq!(lists.searches(), 10);
    assert_eq!(
        lists.skinned_searches(),
        1,
        "only the first search (no history)"
    );
    // At rest the skin is used again and lasts.
    for _ in 0..5 {
        assert!(lists.find(&points, None, radius) == brute_lists(&points, None, radius));
    }
    assert_eq!(lists.skinned_searches(), 2);
    assert_eq!(lists.searches(), 11);
}

#[test]
fn skinned_lists_after_a_non_finite_position_or_a_new_radius() {
    let mut rng = StdRng::seed_from_u64(23);
    let mut points = random_points(&mut rng, 300, 0.0, 1.0);
    let mut lists = SkinnedSearch::new(SearchKind::Grid, 0.125);
    lists.find(&points, None, 0.2);
    // A new radius cannot reuse candidates of the old one.
    assert!(lists.find(&points, None, 0.1) == brute_lists(&points, None, 0.1));
    assert_eq!(lists.searches(), 2);
    points[5] = v(f64::NAN, 0.5, 0.5);
    assert!(lists.find(&points, None, 0.1) == brute_lists(&points, None, 0.1));
    assert_eq!(
        lists.searches(),
        3,
        "a NaN displacement must not pass the skin test"
    );
    // Zero skin: a fresh search every call.
    let mut plain = SkinnedSearch::new(SearchKind::Grid, 0.0);
    for _ in 0..3 {
        plain.find(&points, None, 0.1);
    }
    assert_eq!((plain.searches(), plain.skinned_searches()), (3, 0));
}

#[test]
fn candidates_over_the_budget_are_never_searched_or_held() {
    // Points at rest: a skin would last forever, so only the budget stops it.
    let mut rng = StdRng::seed_from_u64(24);
    let radius = 0.1;
    let points = random_points(&mut rng, 800, 0.0, 1.0);
    let exact = brute_lists(&points, None, radius);
    let mut tight = SkinnedSearch::new(SearchKind::Grid, 0.125).with_candidate_budget(1024);
    let mut ample = SkinnedSearch::new(SearchKind::Grid, 0.125).with_candidate_budget(64 << 20);
    for _ in 0..5 {
        assert!(tight.find(&points, None, radius) == exact);
        assert!(ample.find(&points, None, radius) == exact);
    }
    // Over the budget: a search at `h` every call, no candidates.
    assert_eq!((tight.searches(), tight.skinned_searches()), (5, 0));
    // Within it: the first search at `h` (nothing to estimate from), then
    // one skinned search that serves every later call.
    assert_eq!((ample.searches(), ample.skinned_searches()), (2, 1));
}
