//! PNG pictures of particles: an orthographic splat renderer.
//!
//! Both `sph render` (CSV frames, [`command`]) and `sph run --png-every`
//! (the live simulation, [`live`]) build a slice of [`RenderParticle`] and
//! hand it to [`render`], which returns an RGB image:
//!
//! - Orthographic projection along one axis ([`Axis`]; default `-z`: looking
//!   from +z toward -z, x right, y up), framed to fit the bounding box of the
//!   particles (or given [`Bounds`]) with a 5 % margin, aspect ratio kept.
//! - Each particle is a round splat whose radius in pixels follows from the
//!   particle spacing (or is given), shaded as a sphere lit from the upper
//!   left and darkened with distance (factor 1.0 nearest to 0.55 farthest),
//!   z-buffered so the nearest surface wins.
//! - Fluid is blue, solid goes linearly from tan (dry) to dark green-blue
//!   (saturated), boundary particles are light grey, drawn faintly (40 %
//!   over the background) and only behind fluid and solid, so walls never
//!   hide what is inside them.
//! - A fluid surface mesh ([`render_with_surface`]), where given, stands in
//!   for the fluid's splats: each triangle filled in fluid blue with flat
//!   Lambert shading (its normal turned toward the viewer) and the same
//!   depth darkening, through the same depth buffer as the solids.

pub mod command;
pub mod frames;
pub mod live;
pub mod mesh;

pub use command::RenderArgs;

use crate::error::CliError;
use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::{ExtendedColorType, ImageEncoder, RgbImage};
use nalgebra::Vector3;
use sph_core::particles::Phase;
use std::fmt;
use std::str::FromStr;

/// What the renderer needs of one particle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderParticle {
    pub position: Vector3<f64>,
    pub phase: Phase,
    /// Saturation `S_s ∈ [0, 1]` of a solid particle (ignored otherwise).
    pub saturation: f64,
}

/// Fluid colour, `#2a6fdb`.
pub const FLUID: [u8; 3] = [0x2a, 0x6f, 0xdb];
/// Dry solid colour, `#c8a165`.
pub const SOLID_DRY: [u8; 3] = [0xc8, 0xa1, 0x65];
/// Saturated solid colour, `#1f5f5b`.
pub const SOLID_WET: [u8; 3] = [0x1f, 0x5f, 0x5b];
/// Boundary colour before it is blended over the background, `#b4b4b4`.
pub const BOUNDARY: [u8; 3] = [0xb4, 0xb4, 0xb4];
/// Background, white.
pub const BACKGROUND: [u8; 3] = [0xff, 0xff, 0xff];
/// Opacity of boundary particles over the background.
pub const BOUNDARY_ALPHA: f32 = 0.4;
/// Margin around the framed box, as a fraction of its size on each side.
pub const MARGIN: f64 = 0.05;
/// Depth shading: the farthest particle is this bright, the nearest 1.0.
pub const DEPTH_FAR: f32 = 0.55;
/// The smallest splat radius in pixels (always covers one pixel centre).
pub const MIN_RADIUS_PX: f64 = 0.75;

/// The colour of solid with saturation `s` (clamped to [0, 1]): linear from
/// [`SOLID_DRY`] to [`SOLID_WET`].
pub fn solid_colour(s: f64) -> [u8; 3] {
    let t = if s.is_finite() {
        s.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut c = [0u8; 3];
    for i in 0..3 {
        let (a, b) = (f64::from(SOLID_DRY[i]), f64::from(SOLID_WET[i]));
        c[i] = (a + (b - a) * t).round() as u8;
    }
    c
}

/// The unshaded colour of a particle.
pub fn base_colour(p: &RenderParticle) -> [u8; 3] {
    match p.phase {
        Phase::Fluid => FLUID,
        Phase::Solid => solid_colour(p.saturation),
        Phase::Boundary => BOUNDARY,
    }
}

/// The direction the camera looks along.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    PosX,
    NegX,
    PosY,
    NegY,
    PosZ,
    NegZ,
}

impl Axis {
    /// Screen right, screen up and toward-the-viewer unit vectors, a
    /// right-handed frame (`right × up = toward`).
    pub fn basis(self) -> [Vector3<f64>; 3] {
        let (x, y, z) = (Vector3::x(), Vector3::y(), Vector3::z());
        match self {
            // Camera at +z looking toward -z: x right, y up.
            Axis::NegZ => [x, y, z],
            // Camera at -z looking toward +z: -x right, y up.
            Axis::PosZ => [-x, y, -z],
            // Camera at +x looking toward -x: -z right, y up.
            Axis::NegX => [-z, y, x],
            // Camera at -x looking toward +x: z right, y up.
            Axis::PosX => [z, y, -x],
            // Camera above looking down: x right, -z up.
            Axis::NegY => [x, -z, y],
            // Camera below looking up: x right, z up.
            Axis::PosY => [x, z, -y],
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Axis::PosX => "x",
            Axis::NegX => "-x",
            Axis::PosY => "y",
            Axis::NegY => "-y",
            Axis::PosZ => "z",
            Axis::NegZ => "-z",
        }
    }
}

impl FromStr for Axis {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(match s.trim() {
            "x" | "+x" => Axis::PosX,
            "-x" => Axis::NegX,
            "y" | "+y" => Axis::PosY,
            "-y" => Axis::NegY,
            "z" | "+z" => Axis::PosZ,
            "-z" => Axis::NegZ,
            _ => return Err(format!("`{s}` is not one of x, y, z, -x, -y, -z")),
        })
    }
}

impl fmt::Display for Axis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An axis-aligned box in m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    pub min: Vector3<f64>,
    pub max: Vector3<f64>,
}

impl Bounds {
    /// The smallest box holding `points`; None when there are none.
    pub fn of<'a>(points: impl IntoIterator<Item = &'a Vector3<f64>>) -> Option<Self> {
        let mut it = points.into_iter();
        let first = *it.next()?;
        let mut b = Bounds {
            min: first,
            max: first,
        };
        for p in it {
            b.min = b.min.inf(p);
            b.max = b.max.sup(p);
        }
        Some(b)
    }

    pub fn contains(&self, p: &Vector3<f64>) -> bool {
        (0..3).all(|k| p[k] >= self.min[k] && p[k] <= self.max[k])
    }

    fn corners(&self) -> impl Iterator<Item = Vector3<f64>> + '_ {
        (0..8).map(move |i| {
            Vector3::new(
                if i & 1 == 0 { self.min.x } else { self.max.x },
                if i & 2 == 0 { self.min.y } else { self.max.y },
                if i & 4 == 0 { self.min.z } else { self.max.z },
            )
        })
    }
}

impl FromStr for Bounds {
    type Err = String;

    /// `minx,miny,minz,maxx,maxy,maxz`, finite, min ≤ max.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let v: Vec<f64> = s
            .split(',')
            .map(|t| {
                t.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| format!("`{}` is not a finite number", t.trim()))
            })
            .collect::<Result<_, _>>()?;
        if v.len() != 6 {
            return Err(format!(
                "`{s}` has {} numbers, expected 6: minx,miny,minz,maxx,maxy,maxz",
                v.len()
            ));
        }
        let b = Bounds {
            min: Vector3::new(v[0], v[1], v[2]),
            max: Vector3::new(v[3], v[4], v[5]),
        };
        if (0..3).any(|i| b.min[i] > b.max[i]) {
            return Err(format!("`{s}`: each min must be at most its max"));
        }
        Ok(b)
    }
}

/// How to draw a picture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    pub width: u32,
    pub height: u32,
    pub axis: Axis,
    /// Splat radius in pixels; None derives it from the particle spacing.
    pub radius_px: Option<f64>,
    /// The box to frame; None fits the particles drawn.
    pub bounds: Option<Bounds>,
    /// Draw boundary particles (faintly, behind the others).
    pub boundary: bool,
    /// Draw only the particles inside `bounds`: a cut-away view.
    pub cut: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            width: 800,
            height: 600,
            axis: Axis::NegZ,
            radius_px: None,
            bounds: None,
            boundary: true,
            cut: false,
        }
    }
}

/// The typical distance between neighbouring particles: the median
/// nearest-neighbour distance over up to 256 sampled fluid or solid
/// particles (boundary particles when there are no others). None with
/// fewer than two distinct positions.
pub fn estimate_spacing(particles: &[RenderParticle]) -> Option<f64> {
    let dynamic: Vec<Vector3<f64>> = particles
        .iter()
        .filter(|p| p.phase != Phase::Boundary)
        .map(|p| p.position)
        .collect();
    let points = if dynamic.len() >= 2 {
        dynamic
    } else {
        particles.iter().map(|p| p.position).collect()
    };
    if points.len() < 2 {
        return None;
    }
    const SAMPLES: usize = 256;
    let stride = points.len().div_ceil(SAMPLES).max(1);
    let mut nearest: Vec<f64> = points
        .iter()
        .step_by(stride)
        .filter_map(|a| {
            points
                .iter()
                .map(|b| (a - b).norm_squared())
                .filter(|&d2| d2 > 1e-24)
                .min_by(f64::total_cmp)
        })
        .map(f64::sqrt)
        .collect();
    if nearest.is_empty() {
        return None;
    }
    nearest.sort_by(f64::total_cmp);
    Some(nearest[nearest.len() / 2])
}

/// The projection of one picture: world to pixel coordinates and depth.
struct Camera {
    basis: [Vector3<f64>; 3],
    /// Pixels per m.
    scale: f64,
    /// Screen coordinates (m) of the image centre.
    centre: (f64, f64),
    half: (f64, f64),
    /// Depth range (m toward the viewer) of the framed box.
    depth: (f64, f64),
}

impl Camera {
    fn new(frame: &Bounds, axis: Axis, width: u32, height: u32, fallback_extent: f64) -> Self {
        let basis = axis.basis();
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for c in frame.corners() {
            for i in 0..3 {
                let v = c.dot(&basis[i]);
                lo[i] = lo[i].min(v);
                hi[i] = hi[i].max(v);
            }
        }
        let fallback = if fallback_extent.is_finite() && fallback_extent > 0.0 {
            fallback_extent
        } else {
            1.0
        };
        // Extents on screen; zero (or NaN) along both falls back to a square.
        let positive = |e: f64| if e > 0.0 && e.is_finite() { e } else { 0.0 };
        let (mut eu, mut ev) = (positive(hi[0] - lo[0]), positive(hi[1] - lo[1]));
        if eu == 0.0 && ev == 0.0 {
            eu = fallback;
            ev = fallback;
        }
        let (w, h) = (f64::from(width), f64::from(height));
        let fit = 1.0 + 2.0 * MARGIN;
        let su = if eu > 0.0 {
            w / (eu * fit)
        } else {
            f64::INFINITY
        };
        let sv = if ev > 0.0 {
            h / (ev * fit)
        } else {
            f64::INFINITY
        };
        Camera {
            basis,
            scale: su.min(sv),
            centre: (0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])),
            half: (0.5 * w, 0.5 * h),
            depth: (lo[2], hi[2]),
        }
    }

    /// Pixel position (x right, y down) and depth toward the viewer.
    fn project(&self, p: &Vector3<f64>) -> (f64, f64, f64) {
        let u = p.dot(&self.basis[0]);
        let v = p.dot(&self.basis[1]);
        let w = p.dot(&self.basis[2]);
        (
            self.half.0 + (u - self.centre.0) * self.scale,
            self.half.1 - (v - self.centre.1) * self.scale,
            w,
        )
    }

    /// Brightness factor of depth `w`: 1 at the nearest, [`DEPTH_FAR`] at the farthest.
    fn depth_factor(&self, w: f64) -> f32 {
        let (lo, hi) = self.depth;
        if hi > lo {
            let t = ((w - lo) / (hi - lo)).clamp(0.0, 1.0) as f32;
            DEPTH_FAR + (1.0 - DEPTH_FAR) * t
        } else {
            1.0
        }
    }
}

/// A colour and depth buffer of one layer.
struct Layer {
    width: usize,
    depth: Vec<f32>,
    colour: Vec<[f32; 3]>,
}

impl Layer {
    fn new(width: u32, height: u32) -> Self {
        let n = width as usize * height as usize;
        Self {
            width: width as usize,
            depth: vec![f32::NEG_INFINITY; n],
            colour: vec![[0.0; 3]; n],
        }
    }

    /// Draw a sphere splat centred at pixel `(cx, cy)` with depth `w` (m),
    /// radius `r_px` pixels = `r_world` m; `shade(lambert)` gives the
    /// brightness of a surface point.
    #[allow(clippy::too_many_arguments)]
    fn splat(
        &mut self,
        height: usize,
        (cx, cy, w): (f64, f64, f64),
        r_px: f64,
        r_world: f64,
        colour: [f32; 3],
        shade: impl Fn(f32) -> f32,
    ) {
        if !(cx.is_finite() && cy.is_finite() && w.is_finite()) {
            return;
        }
        let x0 = (cx - r_px).floor().max(0.0);
        let x1 = (cx + r_px).ceil().min(self.width as f64 - 1.0);
        let y0 = (cy - r_px).floor().max(0.0);
        let y1 = (cy + r_px).ceil().min(height as f64 - 1.0);
        if x0 > x1 || y0 > y1 {
            return;
        }
        let inv_r = 1.0 / r_px;
        for py in y0 as usize..=y1 as usize {
            let dy = (py as f64 + 0.5 - cy) * inv_r;
            for px in x0 as usize..=x1 as usize {
                let dx = (px as f64 + 0.5 - cx) * inv_r;
                let d2 = dx * dx + dy * dy;
                if d2 > 1.0 {
                    continue;
                }
                let nz = (1.0 - d2).sqrt();
                let z = (w + nz * r_world) as f32;
                let i = py * self.width + px;
                if z > self.depth[i] {
                    self.depth[i] = z;
                    // Screen y points down, the normal's up component is -dy.
                    let lambert = (LIGHT[0] * dx as f32 - LIGHT[1] * dy as f32
                        + LIGHT[2] * nz as f32)
                        .max(0.0);
                    let s = shade(lambert);
                    self.colour[i] = [colour[0] * s, colour[1] * s, colour[2] * s];
                }
            }
        }
    }

    fn covered(&self, i: usize) -> bool {
        self.depth[i] > f32::NEG_INFINITY
    }
}

/// Light direction in view space (right, up, toward the viewer), unit length.
const LIGHT: [f32; 3] = [-0.35, 0.45, 0.821];

fn to_f32(c: [u8; 3]) -> [f32; 3] {
    c.map(f32::from)
}

/// Draw `particles` as seen with `opts`. `spacing` (m) is the distance
/// between neighbouring particles, `2r`; it sets the splat size unless
/// `opts.radius_px` does.
pub fn render(particles: &[RenderParticle], spacing: f64, opts: &RenderOptions) -> RgbImage {
    render_with_surface(particles, spacing, opts, None)
}

/// [`render`], with the fluid drawn as the triangles of `surface` (world
/// coordinates, m) instead of its particles when it is given.
pub fn render_with_surface(
    particles: &[RenderParticle],
    spacing: f64,
    opts: &RenderOptions,
    surface: Option<&[[Vector3<f64>; 3]]>,
) -> RgbImage {
    let (width, height) = (opts.width.max(1), opts.height.max(1));
    let cut = opts.bounds.filter(|_| opts.cut);
    let drawn = |p: &&RenderParticle| {
        (opts.boundary || p.phase != Phase::Boundary) && cut.is_none_or(|b| b.contains(&p.position))
    };
    let spacing = if spacing.is_finite() && spacing > 0.0 {
        Some(spacing)
    } else {
        None
    };
    let frame = match opts.bounds {
        Some(b) => Some(b),
        None => Bounds::of(particles.iter().filter(drawn).map(|p| &p.position)).map(|b| {
            // Whole splats at the edges.
            let pad = Vector3::repeat(0.5 * spacing.unwrap_or(0.0));
            Bounds {
                min: b.min - pad,
                max: b.max + pad,
            }
        }),
    };
    let background = image::Rgb(BACKGROUND);
    let Some(frame) = frame else {
        return RgbImage::from_pixel(width, height, background);
    };
    let camera = Camera::new(&frame, opts.axis, width, height, spacing.unwrap_or(1.0));
    let r_px = match (opts.radius_px, spacing) {
        (Some(r), _) => r,
        (None, Some(s)) => 0.5 * s * camera.scale,
        (None, None) => 2.0,
    }
    .max(MIN_RADIUS_PX);
    let r_world = r_px / camera.scale;

    let (h, n) = (height as usize, width as usize * height as usize);
    let mut walls = Layer::new(width, height);
    let mut matter = Layer::new(width, height);
    if let Some(triangles) = surface {
        let fluid = to_f32(FLUID);
        for t in triangles {
            if cut.is_some_and(|b| !t.iter().all(|v| b.contains(v))) {
                continue;
            }
            let n = (t[1] - t[0]).cross(&(t[2] - t[0]));
            let view = Vector3::new(
                n.dot(&camera.basis[0]),
                n.dot(&camera.basis[1]),
                n.dot(&camera.basis[2]),
            );
            let Some(view) = view.try_normalize(1e-30) else {
                continue;
            };
            // Two-sided: the side facing the viewer is lit.
            let view = if view.z < 0.0 { -view } else { view };
            let lambert =
                (LIGHT[0] * view.x as f32 + LIGHT[1] * view.y as f32 + LIGHT[2] * view.z as f32)
                    .max(0.0);
            let centre = (t[0] + t[1] + t[2]) / 3.0;
            let depth = camera.depth_factor(camera.project(&centre).2);
            let s = (0.45 + 0.55 * lambert) * depth;
            let corners = t.map(|v| camera.project(&v));
            mesh::fill_triangle(&mut matter, h, corners, fluid.map(|c| c * s));
        }
    }
    for p in particles.iter().filter(drawn) {
        if surface.is_some() && p.phase == Phase::Fluid {
            continue;
        }
        let at = camera.project(&p.position);
        let colour = to_f32(base_colour(p));
        if p.phase == Phase::Boundary {
            walls.splat(h, at, r_px, r_world, colour, |l| 0.8 + 0.2 * l);
        } else {
            let depth = camera.depth_factor(at.2);
            matter.splat(h, at, r_px, r_world, colour, |l| (0.45 + 0.55 * l) * depth);
        }
    }

    let bg = to_f32(BACKGROUND);
    let mut pixels = Vec::with_capacity(3 * n);
    for i in 0..n {
        let c = if matter.covered(i) {
            matter.colour[i]
        } else if walls.covered(i) {
            let w = walls.colour[i];
            std::array::from_fn(|k| bg[k] + BOUNDARY_ALPHA * (w[k] - bg[k]))
        } else {
            bg
        };
        pixels.extend(c.map(|v| v.round().clamp(0.0, 255.0) as u8));
    }
    RgbImage::from_raw(width, height, pixels).expect("buffer matches the image size")
}

/// `img` as PNG bytes.
pub fn encode_png(img: &RgbImage) -> Result<Vec<u8>, CliError> {
    let mut bytes = Vec::new();
    PngEncoder::new_with_quality(&mut bytes, CompressionType::Best, FilterType::Adaptive)
        .write_image(
            img.as_raw(),
            img.width(),
            img.height(),
            ExtendedColorType::Rgb8,
        )
        .map_err(|e| CliError::input(format!("cannot encode PNG: {e}")))?;
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn particle(x: f64, y: f64, z: f64, phase: Phase, saturation: f64) -> RenderParticle {
        RenderParticle {
            position: Vector3::new(x, y, z),
            phase,
            saturation,
        }
    }

    /// Fixed framing: the unit cube around the origin.
    fn opts() -> RenderOptions {
        RenderOptions {
            width: 200,
            height: 100,
            bounds: Some("-1,-1,-1,1,1,1".parse().unwrap()),
            radius_px: Some(6.0),
            ..Default::default()
        }
    }

    #[test]
    fn solid_colour_is_linear_in_saturation() {
        assert_eq!(solid_colour(0.0), SOLID_DRY);
        assert_eq!(solid_colour(1.0), SOLID_WET);
        assert_eq!(solid_colour(-3.0), SOLID_DRY);
        assert_eq!(solid_colour(7.0), SOLID_WET);
        assert_eq!(solid_colour(f64::NAN), SOLID_DRY);
        let mid = solid_colour(0.5);
        for i in 0..3 {
            let expect = (f64::from(SOLID_DRY[i]) + f64::from(SOLID_WET[i])) / 2.0;
            assert!((f64::from(mid[i]) - expect).abs() <= 0.5, "{mid:?}");
        }
    }

    #[test]
    fn axes_parse_and_are_right_handed() {
        for name in ["x", "y", "z", "-x", "-y", "-z"] {
            let a: Axis = name.parse().unwrap();
            assert_eq!(a.to_string(), name);
            let [r, u, t] = a.basis();
            assert!((r.cross(&u) - t).norm() < 1e-12, "{name}");
        }
        assert_eq!("+y".parse::<Axis>(), Ok(Axis::PosY));
        assert!("w".parse::<Axis>().is_err());
        // Default: looking along -z, x right, y up, +z toward the viewer.
        assert_eq!(
            Axis::NegZ.basis(),
            [Vector3::x(), Vector3::y(), Vector3::z()]
        );
    }

    #[test]
    fn bounds_parse() {
        let b: Bounds = "-1.5, 0, -0.3, 1.5, 1, 0.3".parse().unwrap();
        assert_eq!(b.min, Vector3::new(-1.5, 0.0, -0.3));
        assert_eq!(b.max, Vector3::new(1.5, 1.0, 0.3));
        assert!("0,0,0,1,1".parse::<Bounds>().is_err());
        assert!("0,0,0,1,1,x".parse::<Bounds>().is_err());
        assert!("0,0,0,1,-1,1".parse::<Bounds>().is_err());
        assert!("0,0,0,1,inf,1".parse::<Bounds>().is_err());
    }

    #[test]
    fn empty_picture_is_white() {
        let img = render(&[], 0.1, &RenderOptions::default());
        assert_eq!((img.width(), img.height()), (800, 600));
        assert!(img.pixels().all(|p| p.0 == BACKGROUND));
    }

    #[test]
    fn splat_is_centred_and_blue() {
        let img = render(&[particle(0.0, 0.0, 0.0, Phase::Fluid, 0.0)], 0.1, &opts());
        let c = img.get_pixel(100, 50).0;
        assert!(c[2] > c[1] && c[1] > c[0], "{c:?}");
        // Radius 6 px: 5 px away inside, 8 px away background.
        assert_ne!(img.get_pixel(105, 50).0, BACKGROUND);
        assert_eq!(img.get_pixel(108, 50).0, BACKGROUND);
        assert_eq!(img.get_pixel(100, 58).0, BACKGROUND);
        // Lit from the upper left.
        let lum = |p: [u8; 3]| p.iter().map(|&v| u32::from(v)).sum::<u32>();
        assert!(lum(img.get_pixel(97, 47).0) > lum(img.get_pixel(103, 53).0));
    }

    #[test]
    fn framing_keeps_aspect_and_margin() {
        // A 2 x 1 box in a 200 x 100 picture: 5 % margin on every side.
        let ps = [
            particle(-1.0, -0.5, 0.0, Phase::Fluid, 0.0),
            particle(1.0, 0.5, 0.0, Phase::Fluid, 0.0),
        ];
        let o = RenderOptions {
            width: 200,
            height: 100,
            radius_px: Some(1.0),
            ..Default::default()
        };
        let img = render(&ps, 0.0, &o);
        // 90.9 px/m: the box spans x 9.1..190.9 and y 4.5..95.5.
        assert_ne!(img.get_pixel(9, 95).0, BACKGROUND);
        assert_ne!(img.get_pixel(190, 4).0, BACKGROUND);
        assert_eq!(img.get_pixel(100, 50).0, BACKGROUND);
        assert_eq!(img.get_pixel(0, 99).0, BACKGROUND);
        assert_eq!(img.get_pixel(199, 0).0, BACKGROUND);
    }

    #[test]
    fn near_hides_far_and_axis_flips_it() {
        let ps = [
            particle(0.0, 0.0, -0.5, Phase::Solid, 0.0),
            particle(0.0, 0.0, 0.5, Phase::Fluid, 0.0),
        ];
        let front = render(&ps, 0.1, &opts()).get_pixel(100, 50).0;
        assert!(front[2] > front[0], "fluid in front from +z: {front:?}");
        let back = render(
            &ps,
            0.1,
            &RenderOptions {
                axis: Axis::PosZ,
                ..opts()
            },
        )
        .get_pixel(100, 50)
        .0;
        assert!(back[0] > back[2], "dry solid in front from -z: {back:?}");
        // Order of the slice does not matter.
        let swapped = [ps[1], ps[0]];
        assert_eq!(render(&swapped, 0.1, &opts()).get_pixel(100, 50).0, front);
    }

    #[test]
    fn depth_darkens() {
        let lum = |p: [u8; 3]| p.iter().map(|&v| u32::from(v)).sum::<u32>();
        let near = [particle(0.0, 0.0, 1.0, Phase::Fluid, 0.0)];
        let far = [particle(0.0, 0.0, -1.0, Phase::Fluid, 0.0)];
        let a = render(&near, 0.1, &opts()).get_pixel(100, 50).0;
        let b = render(&far, 0.1, &opts()).get_pixel(100, 50).0;
        assert!(lum(a) > lum(b), "{a:?} vs {b:?}");
        let ratio = f64::from(lum(b)) / f64::from(lum(a));
        assert!((ratio - f64::from(DEPTH_FAR)).abs() < 0.03, "{ratio}");
    }

    #[test]
    fn boundary_is_faint_and_behind() {
        let wall = particle(0.0, 0.0, 0.9, Phase::Boundary, 0.0);
        let fluid = particle(0.0, 0.0, -0.9, Phase::Fluid, 0.0);
        let img = render(&[wall, fluid], 0.1, &opts());
        let c = img.get_pixel(100, 50).0;
        assert!(c[2] > c[0], "fluid drawn over a nearer wall: {c:?}");
        let img = render(&[wall], 0.1, &opts());
        let c = img.get_pixel(100, 50).0;
        assert!(c.iter().all(|&v| v > 200 && v < 255), "faint grey: {c:?}");
        let hidden = RenderOptions {
            boundary: false,
            ..opts()
        };
        let img = render(&[wall], 0.1, &hidden);
        assert!(img.pixels().all(|p| p.0 == BACKGROUND));
    }

    #[test]
    fn cut_shows_what_lies_behind_the_removed_half() {
        // A fluid particle in front (z 0.9) hides a solid one behind it
        // (z -0.9); cutting at z ≤ 0 removes the front one.
        let front = particle(0.0, 0.0, 0.9, Phase::Fluid, 0.0);
        let back = particle(0.0, 0.0, -0.9, Phase::Solid, 0.0);
        let img = render(&[front, back], 0.1, &opts());
        let c = img.get_pixel(100, 50).0;
        assert!(c[2] > c[0], "the fluid in front is drawn: {c:?}");
        let cut = RenderOptions {
            cut: true,
            bounds: Some("-1,-1,-1,1,1,0".parse().unwrap()),
            ..opts()
        };
        let img = render(&[front, back], 0.1, &cut);
        let c = img.get_pixel(100, 50).0;
        assert!(c[0] > c[2], "the solid behind shows: {c:?}");
    }

    #[test]
    fn radius_follows_spacing() {
        // Framed box 2.2 m over 100 px (height): 45.45 px/m; spacing 0.2 m
        // gives radius 4.5 px.
        let o = RenderOptions {
            radius_px: None,
            ..opts()
        };
        let img = render(&[particle(0.0, 0.0, 0.0, Phase::Fluid, 0.0)], 0.2, &o);
        assert_ne!(img.get_pixel(103, 50).0, BACKGROUND);
        assert_eq!(img.get_pixel(105, 50).0, BACKGROUND);
    }

    #[test]
    fn spacing_of_a_lattice() {
        let mut ps = Vec::new();
        for i in 0..10 {
            for j in 0..10 {
                ps.push(particle(
                    0.04 * f64::from(i),
                    0.04 * f64::from(j),
                    0.0,
                    Phase::Fluid,
                    0.0,
                ));
            }
        }
        ps.push(particle(5.0, 5.0, 5.0, Phase::Boundary, 0.0));
        let s = estimate_spacing(&ps).unwrap();
        assert!((s - 0.04).abs() < 1e-12, "{s}");
        assert_eq!(estimate_spacing(&ps[..1]), None);
    }

    #[test]
    fn png_round_trip() {
        let img = render(&[particle(0.0, 0.0, 0.0, Phase::Fluid, 0.0)], 0.1, &opts());
        let bytes = encode_png(&img).unwrap();
        let back = image::load_from_memory(&bytes).unwrap().to_rgb8();
        assert_eq!(back, img);
    }
}
