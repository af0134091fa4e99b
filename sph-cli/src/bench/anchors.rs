//! The published numbers a bench row is set beside.
//!
//! - The paper's Table 2: Böttcher, Westhofen, Jeske, Bender, "Implicit
//!   Incompressible Porous Flow using SPH", ACM TOG 44(6), 2025,
//!   supplement Table 2 (averages over each whole simulation on the
//!   authors' machine, which the supplement does not name). Absolute times
//!   from another machine are not comparable, so a report compares them
//!   only per particle and per iteration.
//! - The reference implementation (the authors' C++ code, method "PIISPH")
//!   run on its three shipped scene files (`tests/data/reference-scenes/`)
//!   on a 2-core machine of the kind `sph bench` is run on here, with 2
//!   threads, over the first 0.3 s (1 s for Float): these are comparable
//!   directly. On the water-only dam break (`dam_break`, the same 16,128
//!   particles at r = 1 cm) it was run with its IISPH ("PIISPH") and with
//!   DFSPH, whose ms per step are all that were taken, and its
//!   CompactNSearch's neighbour search.

/// One published row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Anchor {
    /// Where the numbers come from, for the report.
    pub source: &'static str,
    pub fluid: f64,
    pub solid: f64,
    pub dt_ms: f64,
    pub step_ms: f64,
    /// The phases' ms and iterations per step, where they were taken.
    pub nonpressure_ms: Option<f64>,
    pub cg_iterations: Option<f64>,
    pub pressure_ms: Option<f64>,
    pub pressure_iterations: Option<f64>,
    /// Neighbour search ms per step, where it was published.
    pub neighbor_ms: Option<f64>,
    /// Measured on a machine like this one (absolute times comparable).
    pub same_machine: bool,
}

impl Anchor {
    pub fn particles(&self) -> f64 {
        self.fluid + self.solid
    }
}

const TABLE_2: &str = "paper, Table 2";

#[allow(clippy::too_many_arguments)]
const fn paper(
    fluid_k: f64,
    solid_k: f64,
    dt_ms: f64,
    step_ms: f64,
    nonpressure_ms: f64,
    cg_iterations: f64,
    pressure_ms: f64,
    pressure_iterations: f64,
) -> Anchor {
    Anchor {
        source: TABLE_2,
        fluid: fluid_k * 1e3,
        solid: solid_k * 1e3,
        dt_ms,
        step_ms,
        nonpressure_ms: Some(nonpressure_ms),
        cg_iterations: Some(cg_iterations),
        pressure_ms: Some(pressure_ms),
        pressure_iterations: Some(pressure_iterations),
        neighbor_ms: None,
        same_machine: false,
    }
}

/// Table 2 by `family/variant` (the catalogue's names in `scenes/`). The
/// supplement's text is OCR: capillary C 2500's pressure iterations read
/// "438", taken as 4.8 (its 152.8 ms at the ~32 ms per iteration of its
/// siblings). The comparison and dam rows are "Ours"; the `ren-*` rows are
/// Ren et al. 2021's (their non-pressure columns are the elasticity solve
/// alone, as the caption says); the Ren dam's pressure iterations read
/// "34", taken as 3.4 (its 8.1 ms against the gravity row's 15.5 ms for 7.0).
const PAPER_ROWS: &[(&str, Anchor)] = &[
    (
        "comparison/ren-slow",
        paper(84.9, 104.0, 1.0, 125.8, 40.8, 8.7, 54.2, 7.6),
    ),
    (
        "comparison/ren-fast",
        paper(84.9, 104.0, 1.0, 186.5, 42.7, 8.6, 111.3, 16.3),
    ),
    (
        "dam/ren",
        paper(32.0, 15.5, 1.0, 32.5, 10.1, 14.0, 8.1, 3.4),
    ),
    (
        "dam/ren-gravity",
        paper(32.0, 15.5, 1.0, 41.0, 10.3, 14.0, 15.5, 7.0),
    ),
    ("sponge", paper(61.5, 21.3, 0.37, 43.6, 7.1, 0.6, 24.8, 2.2)),
    (
        "porosity/phi0.4",
        paper(110.6, 110.6, 1.0, 210.6, 55.4, 7.2, 127.4, 4.5),
    ),
    (
        "porosity/phi0.6",
        paper(110.6, 110.6, 1.0, 204.3, 59.2, 7.4, 115.5, 4.3),
    ),
    (
        "porosity/phi0.8",
        paper(110.6, 110.6, 1.0, 245.2, 64.3, 7.2, 148.8, 4.5),
    ),
    (
        "capillary/c0-eta0",
        paper(84.9, 104.7, 1.0, 156.2, 48.2, 4.9, 75.0, 2.0),
    ),
    (
        "capillary/c2500-eta0.7",
        paper(84.9, 104.7, 1.0, 245.1, 56.9, 5.8, 152.8, 4.8),
    ),
    (
        "capillary/c500-eta1.0",
        paper(84.9, 104.7, 1.0, 193.2, 53.5, 5.8, 105.0, 3.3),
    ),
    (
        "capillary/c500-eta0.5",
        paper(84.9, 104.7, 1.0, 187.3, 51.1, 4.9, 101.3, 3.0),
    ),
    (
        "comparison/slow",
        paper(84.9, 104.0, 1.0, 194.1, 60.8, 8.0, 100.3, 2.6),
    ),
    (
        "comparison/fast",
        paper(84.9, 104.0, 1.0, 187.4, 46.7, 4.7, 107.2, 3.3),
    ),
    ("dam", paper(32.0, 15.5, 1.0, 38.3, 15.8, 10.2, 13.3, 2.3)),
    (
        "buoyancy/light",
        paper(242.0, 18.4, 1.0, 407.4, 83.3, 16.5, 282.8, 5.0),
    ),
    (
        "buoyancy/medium",
        paper(242.0, 18.4, 1.0, 403.1, 85.5, 16.2, 274.2, 4.9),
    ),
    (
        "buoyancy/heavy",
        paper(242.0, 18.4, 1.0, 400.1, 68.4, 12.7, 287.1, 4.9),
    ),
    (
        "seepage/drag10",
        paper(110.6, 110.6, 1.0, 304.8, 71.4, 6.7, 192.6, 5.0),
    ),
    (
        "seepage/drag50",
        paper(110.6, 110.6, 1.0, 334.7, 72.4, 6.8, 221.1, 5.3),
    ),
    (
        "seepage/c2500",
        paper(110.6, 110.6, 1.0, 373.7, 75.6, 7.1, 256.2, 6.0),
    ),
    (
        "fusilli",
        paper(1000.0, 78.7, 1.0, 949.0, 119.5, 13.6, 723.1, 4.9),
    ),
    (
        "propeller",
        paper(875.0, 16.5, 0.53, 1218.8, 292.8, 14.6, 763.1, 4.4),
    ),
    (
        "siggraph",
        paper(425.3, 240.4, 0.5, 565.0, 42.2, 0.2, 453.6, 5.5),
    ),
];

/// The variant each family's `default.json` and `paper.json` are.
const DEFAULT_VARIANTS: &[(&str, &str)] = &[
    ("porosity", "phi0.6"),
    ("capillary", "c500-eta0.5"),
    ("comparison", "slow"),
    ("buoyancy", "light"),
    ("seepage", "drag10"),
    ("wall", "drag5"),
];

const REFERENCE: &str = "reference implementation, 2 cores";

#[allow(clippy::too_many_arguments)]
const fn reference(
    fluid: f64,
    solid: f64,
    step_ms: f64,
    pressure_ms: f64,
    pressure_iterations: f64,
    nonpressure_ms: f64,
    cg_iterations: f64,
    neighbor_ms: f64,
) -> Anchor {
    Anchor {
        source: REFERENCE,
        fluid,
        solid,
        dt_ms: 1.0,
        step_ms,
        nonpressure_ms: Some(nonpressure_ms),
        cg_iterations: Some(cg_iterations),
        pressure_ms: Some(pressure_ms),
        pressure_iterations: Some(pressure_iterations),
        neighbor_ms: Some(neighbor_ms),
        same_machine: true,
    }
}

/// A reference run of the water-only dam break (16,128 fluid particles,
/// Δt 1 ms) of which only the ms per step (the mean of the runs taken) and,
/// over the first 0.2 s, the neighbour search were taken.
const fn reference_dam_break(
    source: &'static str,
    step_ms: f64,
    neighbor_ms: Option<f64>,
) -> Anchor {
    Anchor {
        source,
        fluid: 16_128.0,
        solid: 0.0,
        dt_ms: 1.0,
        step_ms,
        nonpressure_ms: None,
        cg_iterations: None,
        pressure_ms: None,
        pressure_iterations: None,
        neighbor_ms,
        same_machine: true,
    }
}

/// The reference implementation on the shipped files, by file stem.
const REFERENCE_ROWS: &[(&str, Anchor)] = &[
    (
        "Porous_Climb",
        reference(84_882.0, 103_684.0, 947.0, 354.0, 4.7, 336.0, 3.9, 126.0),
    ),
    (
        "Porous_Seep",
        reference(
            112_896.0, 112_896.0, 2029.0, 1232.0, 13.8, 471.0, 5.5, 157.0,
        ),
    ),
    (
        "Porous_Float",
        reference(6_156.0, 1_089.0, 23.0, 8.5, 2.1, 5.0, 3.5, 4.1),
    ),
    // Two runs each over the first 0.2 s: IISPH 46.0 and 52.9 ms, DFSPH
    // 25.3 and 32.0 ms, the neighbour search 10.3 ms; DFSPH over the whole
    // 2 s: 25.4 ms.
    (
        "dam_break",
        reference_dam_break(
            "reference implementation IISPH, 2 cores, first 0.2 s",
            49.45,
            Some(10.3),
        ),
    ),
    (
        "dam_break",
        reference_dam_break(
            "reference implementation DFSPH, 2 cores, first 0.2 s",
            28.65,
            Some(10.3),
        ),
    ),
    (
        "dam_break",
        reference_dam_break("reference implementation DFSPH, 2 cores, 0-2 s", 25.4, None),
    ),
];

/// The catalogue key of a scene name: `capillary`, `capillary/default` and
/// `capillary/paper` are `capillary/c500-eta0.5`; other names are kept.
pub fn catalogue_key(name: &str) -> String {
    let mut parts = name.splitn(2, '/');
    let family = parts.next().unwrap_or_default();
    let variant = parts.next();
    let default = DEFAULT_VARIANTS
        .iter()
        .find(|(f, _)| *f == family)
        .map(|(_, v)| *v);
    match (variant, default) {
        (None | Some("default") | Some("paper"), Some(v)) => format!("{family}/{v}"),
        (None | Some("default") | Some("paper"), None) => family.to_string(),
        (Some(v), _) => format!("{family}/{v}"),
    }
}

/// Table 2's pairs of a run of Ren et al. 2021 and this paper's method on
/// the same scene: (Ren's variant, ours).
pub const REN_PAIRS: &[(&str, &str)] = &[
    ("comparison/ren-slow", "comparison/slow"),
    ("comparison/ren-fast", "comparison/fast"),
    ("dam/ren", "dam"),
    ("dam/ren-gravity", "dam"),
];

/// The catalogue files of Table 2's rows of `family` in a mode's porous
/// model: this paper's (`ren2021 = false`) or Ren et al. 2021's; None for
/// a family without rows of both.
pub fn table2_rows(family: &str, ren2021: bool) -> Option<Vec<&'static str>> {
    let rows: Vec<&'static str> = REN_PAIRS
        .iter()
        .filter(|(ren, _)| ren.split('/').next() == Some(family))
        .map(|&(ren, ours)| if ren2021 { ren } else { ours })
        .fold(Vec::new(), |mut rows, name| {
            if !rows.contains(&name) {
                rows.push(name);
            }
            rows
        });
    (!rows.is_empty()).then_some(rows)
}

/// The published rows for a scene name (a catalogue name or a reference
/// file's stem): none, one, or one per method the reference ran it with.
pub fn anchors_for(name: &str) -> Vec<Anchor> {
    let key = catalogue_key(name);
    PAPER_ROWS
        .iter()
        .chain(REFERENCE_ROWS)
        .filter(|(k, _)| *k == key)
        .map(|(_, a)| *a)
        .collect()
}

/// The first published row for a scene name, if there is one.
pub fn anchor_for(name: &str) -> Option<Anchor> {
    anchors_for(name).into_iter().next()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_and_paper_files_are_their_variant() {
        for name in ["capillary", "capillary/default", "capillary/paper"] {
            assert_eq!(catalogue_key(name), "capillary/c500-eta0.5");
        }
        assert_eq!(catalogue_key("dam/paper"), "dam");
        assert_eq!(catalogue_key("buoyancy/heavy"), "buoyancy/heavy");
        let a = anchor_for("capillary").unwrap();
        assert_eq!((a.step_ms, a.pressure_iterations), (187.3, Some(3.0)));
        assert!(anchor_for("wall").is_none());
        assert!(anchor_for("Porous_Seep").unwrap().same_machine);
        let ren = anchor_for("dam/ren-gravity").unwrap();
        assert_eq!((ren.step_ms, ren.pressure_iterations), (41.0, Some(7.0)));
        let dam: Vec<f64> = anchors_for("dam_break").iter().map(|a| a.step_ms).collect();
        assert_eq!(dam, [49.45, 28.65, 25.4]);
        assert_eq!(anchors_for("Porous_Seep").len(), 1);
    }

    #[test]
    fn table2_rows_of_both_models() {
        assert_eq!(
            table2_rows("comparison", true).unwrap(),
            ["comparison/ren-slow", "comparison/ren-fast"]
        );
        assert_eq!(
            table2_rows("comparison", false).unwrap(),
            ["comparison/slow", "comparison/fast"]
        );
        assert_eq!(table2_rows("dam", false).unwrap(), ["dam"]);
        assert_eq!(
            table2_rows("dam", true).unwrap(),
            ["dam/ren", "dam/ren-gravity"]
        );
        assert!(table2_rows("capillary", true).is_none());
        for (ren, ours) in REN_PAIRS {
            assert!(
                anchor_for(ren).is_some() && anchor_for(ours).is_some(),
                "{ren}"
            );
        }
    }

    #[test]
    fn every_row_is_consistent() {
        for (key, a) in PAPER_ROWS.iter().chain(REFERENCE_ROWS) {
            // The phases are part of the step.
            let phases = a.nonpressure_ms.unwrap_or(0.0) + a.pressure_ms.unwrap_or(0.0);
            assert!(phases <= a.step_ms, "{key}: phases exceed the step");
            assert!(a.fluid > 0.0 && a.dt_ms > 0.0, "{key}");
        }
    }
}
