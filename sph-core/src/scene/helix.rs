//! A twisted helical body, a fusilli: `blades` flat strips ("blades") that
//! start at the axis and reach out to `radius`, `thickness` thick, evenly
//! spaced around the axis, the whole cross-section rotated by the angle
//! `2π · turns · s` along the axis, where `s = a / length` and `a` is the
//! axial coordinate measured from `center` (`s` from -½ to ½).
//!
//! At the centre (`s = 0`) blade 0 points along `e1`: the world axis least
//! parallel to `axis` (the first of x, y, z on ties: y for an x axis, x for
//! a y or z axis), made orthogonal to it; positive `turns` twist it towards
//! `e2 = axis × e1` (a right-handed screw).
//!
//! The arithmetic is written out component by component in a fixed order so
//! that `scenes/generate_catalogue.py`, which counts the particles of its
//! scene files with the same formulas, gets the same lattice points.

use nalgebra::Vector3;
use std::f64::consts::{PI, TAU};

/// Fewest and most blades a helix may have.
pub(crate) const MIN_BLADES: i64 = 2;
pub(crate) const MAX_BLADES: i64 = 6;

#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Helix {
    center: Vector3<f64>,
    /// Unit axis and the two unit directions across it (`e2 = axis × e1`).
    axis: Vector3<f64>,
    e1: Vector3<f64>,
    e2: Vector3<f64>,
    length: f64,
    radius: f64,
    thickness: f64,
    turns: f64,
    blades: u32,
    /// Twist in radians per metre along the axis.
    twist: f64,
    /// Angle of each blade at `s = 0`: `2π k / blades`.
    offsets: Vec<f64>,
}

fn dot(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.x * b.x + a.y * b.y + a.z * b.z
}

/// The widest blade for `blades` blades of this radius: beyond
/// `2 · radius · sin(π / blades)` neighbouring blades would merge into a
/// solid core (and the cross-section is no longer `blades` strips).
pub(crate) fn max_thickness(radius: f64, blades: u32) -> f64 {
    2.0 * radius * (PI / blades as f64).sin()
}

impl Helix {
    /// A helix from parameters the caller has checked: `axis` not zero,
    /// `length`, `radius` positive, `thickness` in `(0, max_thickness)`,
    /// `blades` in [`MIN_BLADES`, `MAX_BLADES`], all finite.
    pub(crate) fn new(
        center: Vector3<f64>,
        axis: Vector3<f64>,
        length: f64,
        radius: f64,
        thickness: f64,
        turns: f64,
        blades: u32,
    ) -> Self {
        let norm = (axis.x * axis.x + axis.y * axis.y + axis.z * axis.z).sqrt();
        let u = Vector3::new(axis.x / norm, axis.y / norm, axis.z / norm);
        let mut k = 0;
        for a in 1..3 {
            if u[a].abs() < u[k].abs() {
                k = a;
            }
        }
        let mut w = Vector3::zeros();
        w[k] = 1.0;
        let along = dot(&w, &u);
        let e = Vector3::new(w.x - along * u.x, w.y - along * u.y, w.z - along * u.z);
        let m = (e.x * e.x + e.y * e.y + e.z * e.z).sqrt();
        let e1 = Vector3::new(e.x / m, e.y / m, e.z / m);
        let e2 = Vector3::new(
            u.y * e1.z - u.z * e1.y,
            u.z * e1.x - u.x * e1.z,
            u.x * e1.y - u.y * e1.x,
        );
        let offsets = (0..blades)
            .map(|b| TAU * b as f64 / blades as f64)
            .collect();
        Self {
            center,
            axis: u,
            e1,
            e2,
            length,
            radius,
            thickness,
            turns,
            blades,
            twist: TAU * turns / length,
            offsets,
        }
    }

    #[cfg(test)]
    pub(crate) fn center(&self) -> Vector3<f64> {
        self.center
    }

    #[cfg(test)]
    pub(crate) fn axis(&self) -> Vector3<f64> {
        self.axis
    }

    /// Whether `p` lies in the body (its surface included).
    pub(crate) fn contains(&self, p: &Vector3<f64>) -> bool {
        let d = Vector3::new(
            p.x - self.center.x,
            p.y - self.center.y,
            p.z - self.center.z,
        );
        let a = dot(&d, &self.axis);
        // `!(<=)` also refuses NaN.
        if !(a.abs() <= 0.5 * self.length) {
            return false;
        }
        let x = dot(&d, &self.e1);
        let y = dot(&d, &self.e2);
        let theta = self.twist * a;
        let half = 0.5 * self.thickness;
        self.offsets.iter().any(|offset| {
            let phi = theta + offset;
            let (s, c) = (phi.sin(), phi.cos());
            let along = x * c + y * s;
            let across = y * c - x * s;
            along >= 0.0 && along <= self.radius && across.abs() <= half
        })
    }

    /// Farthest any point of the body lies from the axis: a blade's outer
    /// corners.
    fn reach(&self) -> f64 {
        let half = 0.5 * self.thickness;
        (self.radius * self.radius + half * half).sqrt()
    }

    /// An axis-aligned box around the body (that of its enclosing cylinder).
    pub(crate) fn bounds(&self) -> (Vector3<f64>, Vector3<f64>) {
        let reach = self.reach();
        let extent = Vector3::from_fn(|a, _| {
            let u = self.axis[a];
            (0.5 * self.length * u).abs() + reach * (1.0 - u * u).max(0.0).sqrt()
        });
        (self.center - extent, self.center + extent)
    }

    /// (The analytic area and volume check the sampling in the tests.)
    ///
    /// Area of the cross-section: `blades` strips `radius × thickness`, less
    /// what neighbouring strips share next to the axis. Within the sector of
    /// half-angle `π/n` around blade k only blade k has points (the other
    /// blades lie farther from it; `thickness < max_thickness` keeps their
    /// outer corners out), and blade k fills that sector but for two
    /// triangles at the axis of area `(t/2)² / (2 tan(π/n))` each:
    /// `A = n t R - n (t/2)² cot(π/n)` (2 blades: one strip, `2 t R`).
    #[cfg(test)]
    pub(crate) fn cross_section_area(&self) -> f64 {
        let n = self.blades as f64;
        let half = 0.5 * self.thickness;
        let angle = PI / n;
        n * self.thickness * self.radius - n * half * half * angle.cos() / angle.sin()
    }

    /// Volume: the cross-section only turns along the axis, so (Cavalieri)
    /// it is the area times the length.
    #[cfg(test)]
    pub(crate) fn volume(&self) -> f64 {
        self.cross_section_area() * self.length
    }

    /// `p` rotated by `angle` about the body's axis (right-handed).
    #[cfg(test)]
    pub(crate) fn rotate_about_axis(&self, p: &Vector3<f64>, angle: f64) -> Vector3<f64> {
        let rotation =
            nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_unchecked(self.axis), angle);
        self.center + rotation * (p - self.center)
    }

    /// The body grown by `by` in the cross-section and at the ends (same
    /// twist per length): holds every point within `by` of this one.
    #[cfg(test)]
    pub(crate) fn grown(&self, by: f64) -> Helix {
        let length = self.length + 2.0 * by;
        Helix::new(
            self.center,
            self.axis,
            length,
            self.radius + by,
            self.thickness + 2.0 * by,
            self.turns * length / self.length,
            self.blades,
        )
    }

    #[cfg(test)]
    pub(crate) fn turns(&self) -> f64 {
        self.turns
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fusilli(blades: u32, axis: Vector3<f64>) -> Helix {
        Helix::new(
            Vector3::new(0.1, 0.5, -0.2),
            axis,
            1.2,
            0.2,
            0.06,
            1.5,
            blades,
        )
    }

    /// A deterministic cloud of points around the body (a small LCG).
    fn cloud(h: &Helix, n: usize) -> Vec<Vector3<f64>> {
        let (lo, hi) = h.bounds();
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| Vector3::from_fn(|a, _| lo[a] + (hi[a] - lo[a]) * next()))
            .collect()
    }

    #[test]
    fn points_on_the_axis_are_inside_for_every_s() {
        for blades in 2..=6 {
            let h = fusilli(blades, Vector3::new(1.0, 2.0, -0.5));
            for i in 0..=200 {
                let s = -0.5 + i as f64 / 200.0;
                let p = h.center() + h.axis() * (s * 1.2);
                assert!(h.contains(&p), "{blades} blades: axis at s = {s}");
            }
            // Beyond the ends, on the axis: outside.
            for s in [-0.51, 0.51, 2.0] {
                assert!(!h.contains(&(h.center() + h.axis() * (s * 1.2))), "s = {s}");
            }
        }
    }

    #[test]
    fn rotation_by_a_blade_period_maps_the_body_onto_itself() {
        for blades in [2, 3, 5] {
            let h = fusilli(blades, Vector3::new(0.3, -1.0, 0.2));
            let period = TAU / blades as f64;
            let points = cloud(&h, 20_000);
            let inside = points.iter().filter(|p| h.contains(p)).count();
            assert!(inside > 1_000, "{inside} of the cloud inside");
            for p in &points {
                for k in 1..blades {
                    let q = h.rotate_about_axis(p, k as f64 * period);
                    // (A random point lies on the surface, where
                    // round-off could decide, with probability zero.)
                    assert_eq!(h.contains(p), h.contains(&q), "{blades} blades at {p:?}");
                }
            }
            // Half a period is no symmetry (the test can fail): many points
            // change sides.
            let changed = points
                .iter()
                .filter(|p| h.contains(p) != h.contains(&h.rotate_about_axis(p, 0.5 * period)))
                .count();
            assert!(
                changed > inside / 2,
                "{blades} blades: only {changed} of {inside} change under half a period"
            );
        }
    }

    #[test]
    fn the_cross_section_turns_along_the_axis() {
        // Blade 0 points along e1 = y at the centre of an x-axis helix, and
        // has turned by 2π · turns · s at s: a point 0.1 out on the blade
        // stays inside when it turns with it and leaves when it does not.
        let h = fusilli(2, Vector3::new(1.0, 0.0, 0.0));
        assert_eq!(h.turns(), 1.5);
        let on_blade = |s: f64, angle: f64| {
            Vector3::new(
                0.1 + s * 1.2,
                0.5 + 0.1 * angle.cos(),
                -0.2 + 0.1 * angle.sin(),
            )
        };
        for i in 0..=20 {
            let s = -0.5 + i as f64 / 20.0;
            let angle = TAU * 1.5 * s;
            assert!(h.contains(&on_blade(s, angle)), "s = {s}");
            assert!(
                h.contains(&on_blade(s, angle + PI)),
                "s = {s}: the other blade"
            );
            assert!(
                !h.contains(&on_blade(s, angle + 0.5 * PI)),
                "s = {s}: between"
            );
        }
        // Beyond the radius and the thickness: outside.
        assert!(!h.contains(&Vector3::new(0.1, 0.5 + 0.21, -0.2)));
        assert!(!h.contains(&Vector3::new(0.1, 0.6, -0.2 + 0.031)));
        assert!(h.contains(&Vector3::new(0.1, 0.6, -0.2 + 0.029)));
    }

    #[test]
    fn bounds_hold_the_body_and_the_area_is_the_strips_less_their_overlap() {
        for blades in 2..=6 {
            let h = fusilli(blades, Vector3::new(-0.2, 0.4, 1.0));
            let (lo, hi) = h.bounds();
            let points = cloud(&h, 50_000);
            // The cloud fills the box; every point inside is in the box
            // (trivially), and the fraction inside is the volume's.
            let box_volume: f64 = (0..3).map(|a| hi[a] - lo[a]).product();
            let inside = points.iter().filter(|p| h.contains(p)).count() as f64;
            let estimate = box_volume * inside / points.len() as f64;
            let off = estimate / h.volume() - 1.0;
            assert!(off.abs() < 0.05, "{blades} blades: {off:+.3}");
            // Points just beyond the box are outside.
            for a in 0..3 {
                let mut p = h.center();
                p[a] = hi[a] + 1e-9;
                assert!(!h.contains(&p));
            }
        }
        // Two blades are one strip through the axis: exactly 2 t R.
        let h = fusilli(2, Vector3::new(0.0, 0.0, 1.0));
        assert!((h.cross_section_area() - 2.0 * 0.06 * 0.2).abs() < 1e-15);
        // Three: 3 t R - 3 (t/2)² / tan 60°.
        let h = fusilli(3, Vector3::new(0.0, 0.0, 1.0));
        let want = 3.0 * 0.06 * 0.2 - 3.0 * 0.03 * 0.03 / 3f64.sqrt();
        assert!((h.cross_section_area() - want).abs() < 1e-15);
        assert!(max_thickness(0.2, 3) > 0.34 && max_thickness(0.2, 6) < 0.2 + 1e-12);
    }
}
