//! PNG renders of particle fields: SPH interpolation onto a pixel grid, a perceptual colour
//! map, a colour bar with tick labels, a title, and multi-panel comparisons sharing one
//! colour scale.

use crate::font::{FAMILY, ensure_font};
use crate::{IoError, RgbImage};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sph_core::{Dim, Dimension, Vector};
use sph_kernels::Kernel;
use std::fmt;
use std::path::Path;
use std::str::FromStr;

/// A perceptual colour map (from `colorous`), selectable by name in scene files and CLIs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ColorMap {
    /// Viridis (default): perceptually uniform, colour-blind safe, dark blue → yellow.
    #[default]
    Viridis,
    /// Magma: black → purple → light yellow.
    Magma,
    /// Inferno: black → red → yellow.
    Inferno,
    /// Turbo: an improved rainbow (blue → green → red); not uniform in lightness.
    Turbo,
    /// RdBu: diverging red → white → blue, for signed fields about a centre value.
    RdBu,
}

impl ColorMap {
    /// Every map, in the order of [`ColorMap::name`]s listed in errors.
    pub const ALL: [ColorMap; 5] = [
        ColorMap::Viridis,
        ColorMap::Magma,
        ColorMap::Inferno,
        ColorMap::Turbo,
        ColorMap::RdBu,
    ];

    /// Lower-case name (`"viridis"`, `"magma"`, `"inferno"`, `"turbo"`, `"rdbu"`).
    pub fn name(self) -> &'static str {
        match self {
            ColorMap::Viridis => "viridis",
            ColorMap::Magma => "magma",
            ColorMap::Inferno => "inferno",
            ColorMap::Turbo => "turbo",
            ColorMap::RdBu => "rdbu",
        }
    }

    fn gradient(self) -> colorous::Gradient {
        match self {
            ColorMap::Viridis => colorous::VIRIDIS,
            ColorMap::Magma => colorous::MAGMA,
            ColorMap::Inferno => colorous::INFERNO,
            ColorMap::Turbo => colorous::TURBO,
            ColorMap::RdBu => colorous::RED_BLUE,
        }
    }

    /// The colour at `t ∈ [0, 1]` (clamped; NaN maps to 0).
    pub fn eval(self, t: f64) -> [u8; 3] {
        let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
        let c = self.gradient().eval_continuous(t);
        [c.r, c.g, c.b]
    }
}

impl fmt::Display for ColorMap {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ColorMap {
    type Err = IoError;
    /// Case-insensitive; `"rd-bu"` and `"red-blue"` are accepted for RdBu.
    fn from_str(s: &str) -> Result<Self, IoError> {
        let l = s.to_ascii_lowercase();
        let alias = match l.as_str() {
            "rd-bu" | "red-blue" | "redblue" => "rdbu",
            other => other,
        };
        ColorMap::ALL
            .into_iter()
            .find(|m| m.name() == alias)
            .ok_or_else(|| {
                IoError::invalid(
                    "colormap",
                    format!("`{s}`; allowed: viridis, magma, inferno, turbo, rdbu"),
                )
            })
    }
}

/// How values map to colours.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Scale {
    /// `t = (v − min)/(max − min)`.
    #[default]
    Linear,
    /// `t = (ln v − ln min)/(ln max − ln min)`; needs `min > 0`; values ≤ 0 get the low end.
    Log,
}

impl fmt::Display for Scale {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Scale::Linear => "linear",
            Scale::Log => "log",
        })
    }
}

impl FromStr for Scale {
    type Err = IoError;
    fn from_str(s: &str) -> Result<Self, IoError> {
        match s.to_ascii_lowercase().as_str() {
            "linear" | "lin" => Ok(Scale::Linear),
            "log" => Ok(Scale::Log),
            _ => Err(IoError::invalid(
                "scale",
                format!("`{s}`; allowed: linear, log"),
            )),
        }
    }
}

impl Scale {
    /// Position of `v` in `range` on this scale, in [0, 1].
    pub fn normalise(self, v: f64, (lo, hi): (f64, f64)) -> f64 {
        let t = match self {
            Scale::Linear => (v - lo) / (hi - lo),
            Scale::Log => {
                if v <= 0.0 {
                    0.0
                } else {
                    (v.ln() - lo.ln()) / (hi.ln() - lo.ln())
                }
            }
        };
        t.clamp(0.0, 1.0)
    }
}

/// The particle data one rendered field needs, as plain slices of equal length.
#[derive(Debug, Clone, Copy)]
pub struct SphField<'a, const D: usize> {
    /// Positions.
    pub pos: &'a [Vector<D>],
    /// Masses (> 0).
    pub mass: &'a [f64],
    /// Densities (> 0).
    pub rho: &'a [f64],
    /// Smoothing lengths (> 0, project convention).
    pub h: &'a [f64],
    /// The field A_j to interpolate (finite).
    pub values: &'a [f64],
}

impl<const D: usize> SphField<'_, D> {
    /// Check lengths and ranges, naming the first bad entry.
    pub fn validate(&self) -> Result<(), IoError> {
        let n = self.pos.len();
        for (name, len) in [
            ("mass", self.mass.len()),
            ("rho", self.rho.len()),
            ("h", self.h.len()),
            ("values", self.values.len()),
        ] {
            if len != n {
                return Err(IoError::invalid(
                    format!("SphField.{name}"),
                    format!("length {len}, expected {n} (the length of `pos`)"),
                ));
            }
        }
        for (name, s, positive) in [
            ("mass", self.mass, true),
            ("rho", self.rho, true),
            ("h", self.h, true),
            ("values", self.values, false),
        ] {
            if let Some(i) = s
                .iter()
                .position(|&v| !v.is_finite() || (positive && v <= 0.0))
            {
                let need = if positive { "finite and > 0" } else { "finite" };
                return Err(IoError::invalid(
                    format!("SphField.{name}[{i}]"),
                    format!("{}; must be {need}", s[i]),
                ));
            }
        }
        if let Some(i) = self
            .pos
            .iter()
            .position(|p| !p.iter().all(|c| c.is_finite()))
        {
            return Err(IoError::invalid(
                format!("SphField.pos[{i}]"),
                "must be finite",
            ));
        }
        Ok(())
    }
}

/// A box with periodic axes, for [`with_periodic_images`]: `lo[a] < hi[a]` on the periodic
/// axes (the others are ignored).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodicBox<const D: usize> {
    /// Lower corner.
    pub lo: [f64; D],
    /// Upper corner.
    pub hi: [f64; D],
    /// Which axes wrap.
    pub periodic: [bool; D],
}

impl<const D: usize> PeriodicBox<D> {
    /// True if some axis wraps.
    pub fn any(&self) -> bool {
        self.periodic.iter().any(|&p| p)
    }

    /// The image bounds `[x_min, x_max, y_min, y_max]` of the box (for
    /// [`RenderOptions::bounds`]), when both x and y are bounded by it.
    pub fn bounds(&self) -> Option<[f64; 4]> {
        (D >= 2 && self.lo[0] < self.hi[0] && self.lo[1] < self.hi[1])
            .then(|| [self.lo[0], self.hi[0], self.lo[1], self.hi[1]])
    }
}

/// Particle data that owns its arrays (see [`with_periodic_images`]).
#[derive(Debug, Clone, Default)]
pub struct OwnedField<const D: usize> {
    /// Positions.
    pub pos: Vec<Vector<D>>,
    /// Masses.
    pub mass: Vec<f64>,
    /// Densities.
    pub rho: Vec<f64>,
    /// Smoothing lengths.
    pub h: Vec<f64>,
    /// The field.
    pub values: Vec<f64>,
}

impl<const D: usize> OwnedField<D> {
    /// Borrow as a [`SphField`].
    pub fn view(&self) -> SphField<'_, D> {
        SphField {
            pos: &self.pos,
            mass: &self.mass,
            rho: &self.rho,
            h: &self.h,
            values: &self.values,
        }
    }
}

/// `field` plus the periodic images of the particles whose support crosses a periodic face
/// of `bx` (shifted by ±L along each periodic axis and their combinations, i.e. corners
/// too), so that an interpolation near a periodic face sees the particles across it as the
/// simulation does. The originals come first in their order, then the images in particle
/// order (a deterministic layout).
///
/// ```
/// use sph_core::Vector;
/// use sph_io::{PeriodicBox, SphField, with_periodic_images};
/// use sph_kernels::WendlandC4;
/// let pos = [Vector::<2>::new(0.01, 0.5), Vector::<2>::new(0.5, 0.5)];
/// let one = [1.0, 1.0];
/// let h = [0.05, 0.05];
/// let f = SphField { pos: &pos, mass: &one, rho: &one, h: &h, values: &one };
/// let bx = PeriodicBox { lo: [0.0, 0.0], hi: [1.0, 1.0], periodic: [true, false] };
/// let g = with_periodic_images(&f, &WendlandC4, &bx);
/// // The particle at x = 0.01 reappears at x = 1.01; the central one has no image.
/// assert_eq!(g.pos.len(), 3);
/// assert!((g.pos[2][0] - 1.01).abs() < 1e-12);
/// ```
pub fn with_periodic_images<const D: usize, K: Kernel<D>>(
    field: &SphField<'_, D>,
    kernel: &K,
    bx: &PeriodicBox<D>,
) -> OwnedField<D>
where
    Dim<D>: Dimension<D>,
{
    let mut out = OwnedField {
        pos: field.pos.to_vec(),
        mass: field.mass.to_vec(),
        rho: field.rho.to_vec(),
        h: field.h.to_vec(),
        values: field.values.to_vec(),
    };
    let axes: Vec<usize> = (0..D)
        .filter(|&a| bx.periodic[a] && bx.lo[a] < bx.hi[a])
        .collect();
    if axes.is_empty() {
        return out;
    }
    let n = field.pos.len().min(field.h.len());
    for j in 0..n {
        let r = kernel.support_radius(field.h[j]);
        let p = field.pos[j];
        // Per periodic axis the shifts that bring the support back over the box: −L when it
        // pokes past hi, +L when past lo (both when the support is wider than the box).
        let options: Vec<Vec<f64>> = axes
            .iter()
            .map(|&a| {
                let l = bx.hi[a] - bx.lo[a];
                let mut v = vec![0.0];
                if p[a] + r > bx.hi[a] {
                    v.push(-l);
                }
                if p[a] - r < bx.lo[a] {
                    v.push(l);
                }
                v
            })
            .collect();
        // Every combination except "no shift", in a fixed order.
        let total: usize = options.iter().map(Vec::len).product();
        for combo in 1..total {
            let mut q = p;
            let mut rest = combo;
            for (k, &a) in axes.iter().enumerate() {
                let m = options[k].len();
                q[a] += options[k][rest % m];
                rest /= m;
            }
            out.pos.push(q);
            out.mass.push(field.mass[j]);
            out.rho.push(field.rho[j]);
            out.h.push(field.h[j]);
            out.values.push(field.values[j]);
        }
    }
    out
}

/// A pixel grid over `[x_min, x_max] × [y_min, y_max]` (in 3-D, on the plane `z = z`).
/// Pixel `(ix, iy)` has its centre at `x_min + (ix + ½)Δx`, `y_max − (iy + ½)Δy`: row 0 is
/// the top, as in images.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridSpec {
    /// Left edge.
    pub x_min: f64,
    /// Right edge.
    pub x_max: f64,
    /// Bottom edge.
    pub y_min: f64,
    /// Top edge.
    pub y_max: f64,
    /// Pixels across.
    pub nx: usize,
    /// Pixels down.
    pub ny: usize,
    /// Height of the slice plane (3-D only; ignored in 2-D).
    pub z: f64,
}

/// Largest number of pixels a grid may have (64 Mi).
pub const MAX_PIXELS: usize = 1 << 26;

impl GridSpec {
    /// Centre of pixel `(ix, iy)`.
    pub fn pixel_centre(&self, ix: usize, iy: usize) -> (f64, f64) {
        let dx = (self.x_max - self.x_min) / self.nx as f64;
        let dy = (self.y_max - self.y_min) / self.ny as f64;
        (
            self.x_min + (ix as f64 + 0.5) * dx,
            self.y_max - (iy as f64 + 0.5) * dy,
        )
    }

    fn validate(&self) -> Result<(), IoError> {
        for (name, v) in [
            ("x_min", self.x_min),
            ("x_max", self.x_max),
            ("y_min", self.y_min),
            ("y_max", self.y_max),
            ("z", self.z),
        ] {
            if !v.is_finite() {
                return Err(IoError::invalid(
                    format!("GridSpec.{name}"),
                    format!("{v}; must be finite"),
                ));
            }
        }
        if self.x_min >= self.x_max || self.y_min >= self.y_max {
            return Err(IoError::invalid(
                "GridSpec bounds",
                format!(
                    "[{}, {}] × [{}, {}]; need x_min < x_max and y_min < y_max",
                    self.x_min, self.x_max, self.y_min, self.y_max
                ),
            ));
        }
        if self.nx == 0 || self.ny == 0 || self.nx.saturating_mul(self.ny) > MAX_PIXELS {
            return Err(IoError::invalid(
                "GridSpec.nx/ny",
                format!(
                    "{} × {}; need ≥ 1 each and at most {MAX_PIXELS} pixels",
                    self.nx, self.ny
                ),
            ));
        }
        Ok(())
    }
}

/// An interpolated field on a [`GridSpec`]: `None` where no particle's kernel reaches the
/// pixel (outside the particle region).
#[derive(Debug, Clone, PartialEq)]
pub struct FieldGrid {
    spec: GridSpec,
    values: Vec<Option<f64>>,
}

impl FieldGrid {
    /// The grid.
    pub fn spec(&self) -> &GridSpec {
        &self.spec
    }

    /// Value at pixel `(ix, iy)` (row 0 at the top).
    pub fn get(&self, ix: usize, iy: usize) -> Option<f64> {
        self.values[iy * self.spec.nx + ix]
    }

    /// All values, row-major from the top-left.
    pub fn values(&self) -> &[Option<f64>] {
        &self.values
    }

    /// `(min, max)` of the covered values usable on `scale` (for log: the positive ones).
    pub fn range(&self, scale: Scale) -> Option<(f64, f64)> {
        let mut r: Option<(f64, f64)> = None;
        for v in self.values.iter().flatten().copied() {
            if scale == Scale::Log && v <= 0.0 {
                continue;
            }
            r = Some(match r {
                None => (v, v),
                Some((a, b)) => (a.min(v), b.max(v)),
            });
        }
        r
    }
}

/// SPH interpolation of `field` onto the pixels of `spec` (spec §1 summation interpolant):
///
/// A(x) = Σ_j (m_j/ρ_j) A_j W(|x − x_j|, h_j),
///
/// divided by the Shepard sum Σ_j (m_j/ρ_j) W(|x − x_j|, h_j) when `shepard` is true. The
/// Shepard form reproduces constant fields exactly and removes the deficit near free
/// surfaces, where the plain sum falls towards zero; the plain sum is what the SPH
/// equations "see" (e.g. it gives the summation density for `A = ρ`). In 3-D, x lies on the
/// slice plane `z = spec.z` and the full 3-D kernel is used (a slice, not a projection).
///
/// Particles are binned into square cells no smaller than the largest support radius, so
/// each pixel visits the 3 × 3 cells around it; rows are computed in parallel with rayon,
/// and each pixel sums its particles in a fixed order (cell by cell, particle index within a
/// cell), so the result does not depend on the number of threads.
///
/// Errors for `D = 1` (use [`crate::plot_profile`]), invalid fields or an invalid grid.
pub fn interpolate<const D: usize, K: Kernel<D>>(
    field: &SphField<'_, D>,
    kernel: &K,
    spec: &GridSpec,
    shepard: bool,
) -> Result<FieldGrid, IoError>
where
    Dim<D>: Dimension<D>,
{
    if D < 2 {
        return Err(IoError::invalid(
            "dimension",
            format!("{D}; field renders need D = 2 or 3 (use plot_profile for 1-D)"),
        ));
    }
    field.validate()?;
    spec.validate()?;
    let radius: Vec<f64> = field.h.iter().map(|&h| kernel.support_radius(h)).collect();
    // Particles whose support reaches the image rectangle (and, in 3-D, the slice plane).
    let reaches = |j: usize| {
        let p = &field.pos[j];
        let r = radius[j];
        p[0] + r > spec.x_min
            && p[0] - r < spec.x_max
            && p[1] + r > spec.y_min
            && p[1] - r < spec.y_max
            && (D < 3 || (p[D - 1] - spec.z).abs() < r)
    };
    let active: Vec<usize> = (0..field.pos.len()).filter(|&j| reaches(j)).collect();
    let r_max = active.iter().map(|&j| radius[j]).fold(0.0, f64::max);
    let dx = (spec.x_max - spec.x_min) / spec.nx as f64;
    let dy = (spec.y_max - spec.y_min) / spec.ny as f64;
    // Cells at least one support radius wide (so a pixel needs only its 3 × 3 block) and at
    // least one pixel wide (so there are never more cells than pixels).
    let c = r_max.max(dx).max(dy);
    let ox = spec.x_min - c;
    let oy = spec.y_min - c;
    let ncx = ((spec.x_max - spec.x_min) / c).floor() as usize + 3;
    let ncy = ((spec.y_max - spec.y_min) / c).floor() as usize + 3;
    let cell_of = |x: f64, y: f64| -> (usize, usize) {
        let cx = (((x - ox) / c).floor().max(0.0) as usize).min(ncx - 1);
        let cy = (((y - oy) / c).floor().max(0.0) as usize).min(ncy - 1);
        (cx, cy)
    };
    // Counting sort by cell; particles keep index order within a cell (determinism).
    let mut start = vec![0usize; ncx * ncy + 1];
    let cells: Vec<usize> = active
        .iter()
        .map(|&j| {
            let (cx, cy) = cell_of(field.pos[j][0], field.pos[j][1]);
            cy * ncx + cx
        })
        .collect();
    for &k in &cells {
        start[k + 1] += 1;
    }
    for k in 0..ncx * ncy {
        start[k + 1] += start[k];
    }
    let mut fill = start.clone();
    let mut sorted = vec![0usize; active.len()];
    for (&j, &k) in active.iter().zip(&cells) {
        sorted[fill[k]] = j;
        fill[k] += 1;
    }
    // Sorted copies of what the pixel loop reads, for locality.
    let s_pos: Vec<Vector<D>> = sorted.iter().map(|&j| field.pos[j]).collect();
    let s_h: Vec<f64> = sorted.iter().map(|&j| field.h[j]).collect();
    let s_vol: Vec<f64> = sorted
        .iter()
        .map(|&j| field.mass[j] / field.rho[j])
        .collect();
    let s_val: Vec<f64> = sorted.iter().map(|&j| field.values[j]).collect();
    let s_r2: Vec<f64> = sorted.iter().map(|&j| radius[j] * radius[j]).collect();

    let mut values = vec![None; spec.nx * spec.ny];
    values
        .par_chunks_mut(spec.nx)
        .enumerate()
        .for_each(|(iy, row)| {
            for (ix, out) in row.iter_mut().enumerate() {
                let (x, y) = spec.pixel_centre(ix, iy);
                let mut pt = Vector::<D>::zeros();
                pt[0] = x;
                pt[1] = y;
                if D > 2 {
                    pt[2] = spec.z;
                }
                let (cx, cy) = cell_of(x, y);
                let mut s0 = 0.0;
                let mut s1 = 0.0;
                for ky in cy.saturating_sub(1)..=(cy + 1).min(ncy - 1) {
                    for kx in cx.saturating_sub(1)..=(cx + 1).min(ncx - 1) {
                        let k = ky * ncx + kx;
                        for q in start[k]..start[k + 1] {
                            // Most of the 3 × 3 block is outside the support: skip those
                            // before the square root and the kernel call.
                            let d2 = (pt - s_pos[q]).norm_squared();
                            if d2 >= s_r2[q] {
                                continue;
                            }
                            let w = kernel.value(d2.sqrt(), s_h[q]);
                            if w > 0.0 {
                                s0 += s_vol[q] * w;
                                s1 += s_vol[q] * s_val[q] * w;
                            }
                        }
                    }
                }
                *out = if s0 > 0.0 {
                    Some(if shepard { s1 / s0 } else { s1 })
                } else {
                    None
                };
            }
        });
    Ok(FieldGrid {
        spec: *spec,
        values,
    })
}

/// Options of [`render_field`] and [`render_panels`].
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    /// Image width in pixels (the whole PNG, including title and colour bar).
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Colour map (default viridis).
    pub colormap: ColorMap,
    /// Linear (default) or logarithmic colour scale.
    pub scale: Scale,
    /// Colour-scale range; `None` (default) = min and max of the interpolated values over
    /// all panels (for log: of the positive values).
    pub range: Option<(f64, f64)>,
    /// Title drawn across the top; empty for none.
    pub title: String,
    /// Label drawn above the colour bar (e.g. the field's name and unit).
    pub colorbar_label: String,
    /// Divide by the Shepard sum Σ V_j W (default true; see [`interpolate`]).
    pub shepard: bool,
    /// Region `[x_min, x_max, y_min, y_max]` to show; `None` (default) = the bounding box
    /// of all particles.
    pub bounds: Option<[f64; 4]>,
    /// Slice height for 3-D data (default 0).
    pub z_slice: f64,
    /// Colour of pixels no particle reaches, and of the canvas (default white).
    pub background: [u8; 3],
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            width: 800,
            height: 600,
            colormap: ColorMap::Viridis,
            scale: Scale::Linear,
            range: None,
            title: String::new(),
            colorbar_label: String::new(),
            shepard: true,
            bounds: None,
            z_slice: 0.0,
            background: [255, 255, 255],
        }
    }
}

/// A rectangle of pixels in the output image.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PixelRect {
    /// Left column.
    pub x: u32,
    /// Top row.
    pub y: u32,
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
}

/// What a render drew where, and with which range (for tests, captions and callers that
/// overlay markers).
#[derive(Debug, Clone, PartialEq)]
pub struct RenderInfo {
    /// The colour-scale range used.
    pub range: (f64, f64),
    /// Where each panel's map is.
    pub panels: Vec<PixelRect>,
    /// Where the colour strip is; its top row is the map's `t = 1` colour, its bottom row
    /// `t = 0`.
    pub colorbar: PixelRect,
    /// The interpolation grid shared by all panels.
    pub grid: GridSpec,
}

/// One panel of a multi-panel render.
#[derive(Debug, Clone, Copy)]
pub struct Panel<'a, const D: usize> {
    /// Label drawn above the panel (e.g. `"FSISPH"`).
    pub label: &'a str,
    /// The data.
    pub field: SphField<'a, D>,
}

const MARGIN: u32 = 12;
const TITLE_H: u32 = 34;
const LABEL_H: u32 = 24;
const BAR_GAP: u32 = 16;
const BAR_W: u32 = 20;
const BAR_TEXT_W: u32 = 80;
const MIN_MAP: u32 = 16;

/// Render one field to `path` as a PNG: interpolated map, colour bar and title.
///
/// ```
/// use sph_core::Vector;
/// use sph_io::{RenderOptions, SphField, render_field};
/// use sph_kernels::WendlandC4;
/// // A 10 × 10 lattice with A = x.
/// let pos: Vec<Vector<2>> =
///     (0..100).map(|k| Vector::<2>::new((k % 10) as f64 + 0.5, (k / 10) as f64 + 0.5)).collect();
/// let ones = vec![1.0; 100];
/// let h = vec![4.0; 100];
/// let x: Vec<f64> = pos.iter().map(|p| p.x).collect();
/// let field = SphField { pos: &pos, mass: &ones, rho: &ones, h: &h, values: &x };
/// let opts = RenderOptions { width: 320, height: 240, title: "A = x".into(), ..Default::default() };
/// let dir = std::env::temp_dir().join(format!("sph-io-doc-render-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// let info = render_field(dir.join("x.png"), &field, &WendlandC4, &opts).unwrap();
/// assert!(info.range.0 < 1.0 && info.range.1 > 9.0);
/// std::fs::remove_dir_all(&dir).unwrap();
/// ```
pub fn render_field<const D: usize, K: Kernel<D>>(
    path: impl AsRef<Path>,
    field: &SphField<'_, D>,
    kernel: &K,
    opts: &RenderOptions,
) -> Result<RenderInfo, IoError>
where
    Dim<D>: Dimension<D>,
{
    let panels = [Panel {
        label: "",
        field: *field,
    }];
    let (img, info) = render_panels_image(&panels, kernel, opts)?;
    img.write_png(path)?;
    Ok(info)
}

/// Render several panels side by side to `path` as a PNG, with ONE shared colour scale
/// (and colour bar) and a label above each panel. All panels show the same region (the
/// union of the particles' bounding boxes unless `opts.bounds` is given).
pub fn render_panels<const D: usize, K: Kernel<D>>(
    path: impl AsRef<Path>,
    panels: &[Panel<'_, D>],
    kernel: &K,
    opts: &RenderOptions,
) -> Result<RenderInfo, IoError>
where
    Dim<D>: Dimension<D>,
{
    let (img, info) = render_panels_image(panels, kernel, opts)?;
    img.write_png(path)?;
    Ok(info)
}

/// [`render_panels`] into memory instead of a file.
pub fn render_panels_image<const D: usize, K: Kernel<D>>(
    panels: &[Panel<'_, D>],
    kernel: &K,
    opts: &RenderOptions,
) -> Result<(RgbImage, RenderInfo), IoError>
where
    Dim<D>: Dimension<D>,
{
    if panels.is_empty() {
        return Err(IoError::invalid("panels", "empty; need at least one panel"));
    }
    for (k, p) in panels.iter().enumerate() {
        p.field
            .validate()
            .map_err(|e| IoError::invalid(format!("panels[{k}]"), e.to_string()))?;
    }
    let bounds = match opts.bounds {
        Some(b) => b,
        None => auto_bounds(panels, kernel)?,
    };
    let [x_min, x_max, y_min, y_max] = bounds;
    if !bounds.iter().all(|v| v.is_finite()) || x_min >= x_max || y_min >= y_max {
        return Err(IoError::invalid(
            "bounds",
            format!("{bounds:?}; need finite x_min < x_max, y_min < y_max"),
        ));
    }
    let has_labels = panels.iter().any(|p| !p.label.is_empty()) || !opts.colorbar_label.is_empty();
    let layout = Layout::new(
        opts.width,
        opts.height,
        panels.len() as u32,
        !opts.title.is_empty(),
        has_labels,
        (y_max - y_min) / (x_max - x_min),
    )?;
    let spec = GridSpec {
        x_min,
        x_max,
        y_min,
        y_max,
        nx: layout.map_w as usize,
        ny: layout.map_h as usize,
        z: opts.z_slice,
    };
    let grids = panels
        .iter()
        .map(|p| interpolate(&p.field, kernel, &spec, opts.shepard))
        .collect::<Result<Vec<_>, _>>()?;
    let range = resolve_range(&grids, opts)?;
    let mut img = RgbImage::new(opts.width, opts.height, [255, 255, 255]);
    let rects = layout.panel_rects();
    for (g, r) in grids.iter().zip(&rects) {
        for iy in 0..spec.ny {
            for ix in 0..spec.nx {
                let c = match g.get(ix, iy) {
                    Some(v) => opts.colormap.eval(opts.scale.normalise(v, range)),
                    None => opts.background,
                };
                img.set((r.x as usize + ix) as i64, (r.y as usize + iy) as i64, c);
            }
        }
        frame(&mut img, r);
    }
    let bar = layout.bar_rect();
    for k in 0..bar.height {
        // Top row t = 1, bottom row t = 0 exactly.
        let t = if bar.height > 1 {
            1.0 - k as f64 / (bar.height - 1) as f64
        } else {
            1.0
        };
        let c = opts.colormap.eval(t);
        for i in 0..bar.width {
            img.set((bar.x + i) as i64, (bar.y + k) as i64, c);
        }
    }
    frame(&mut img, &bar);
    let ticks = colorbar_ticks(range, opts.scale);
    for &(v, _) in &ticks {
        let row = bar_row(&bar, opts.scale.normalise(v, range));
        for i in 1..=5 {
            img.set((bar.x + bar.width + i) as i64, row as i64, [0, 0, 0]);
        }
    }
    // Text last, over everything, through plotters with the embedded font.
    ensure_font()?;
    let (w, h) = (img.width(), img.height());
    {
        let root = BitMapBackend::with_buffer(img.data_mut(), (w, h)).into_drawing_area();
        let centre_top = Pos::new(HPos::Center, VPos::Top);
        if !opts.title.is_empty() {
            let style = TextStyle::from((FAMILY, 22).into_font())
                .color(&BLACK)
                .pos(centre_top);
            root.draw_text(&opts.title, &style, ((w / 2) as i32, (MARGIN / 2) as i32))
                .map_err(draw_err)?;
        }
        let label_style = TextStyle::from((FAMILY, 16).into_font())
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Bottom));
        for (p, r) in panels.iter().zip(&rects) {
            if !p.label.is_empty() {
                root.draw_text(
                    p.label,
                    &label_style,
                    ((r.x + r.width / 2) as i32, r.y as i32 - 4),
                )
                .map_err(draw_err)?;
            }
        }
        if !opts.colorbar_label.is_empty() {
            root.draw_text(
                &opts.colorbar_label,
                &label_style,
                ((bar.x + bar.width / 2) as i32, bar.y as i32 - 4),
            )
            .map_err(draw_err)?;
        }
        let tick_style = TextStyle::from((FAMILY, 13).into_font())
            .color(&BLACK)
            .pos(Pos::new(HPos::Left, VPos::Center));
        for (v, text) in &ticks {
            let row = bar_row(&bar, opts.scale.normalise(*v, range));
            root.draw_text(
                text,
                &tick_style,
                ((bar.x + bar.width + 8) as i32, row as i32),
            )
            .map_err(draw_err)?;
        }
        root.present().map_err(draw_err)?;
    }
    Ok((
        img,
        RenderInfo {
            range,
            panels: rects,
            colorbar: bar,
            grid: spec,
        },
    ))
}

/// The pixels of `grid` on the `level` contour: covered pixels with value ≥ `level` that
/// have a covered 4-neighbour below `level`, as `(ix, iy)` (row 0 at the top), in row order.
///
/// Marking only the high side gives a line one pixel wide that lies inside the region
/// `A ≥ level`, so two adjacent regions never get a doubled line. Uncovered pixels (`None`)
/// never count as a crossing: a free surface is not a contour.
pub fn contour_pixels(grid: &FieldGrid, level: f64) -> Vec<(usize, usize)> {
    let (nx, ny) = (grid.spec.nx, grid.spec.ny);
    let below = |ix: usize, iy: usize| grid.get(ix, iy).is_some_and(|v| v < level);
    let mut out = Vec::new();
    for iy in 0..ny {
        for ix in 0..nx {
            if !grid.get(ix, iy).is_some_and(|v| v >= level) {
                continue;
            }
            let crosses = (ix > 0 && below(ix - 1, iy))
                || (ix + 1 < nx && below(ix + 1, iy))
                || (iy > 0 && below(ix, iy - 1))
                || (iy + 1 < ny && below(ix, iy + 1));
            if crosses {
                out.push((ix, iy));
            }
        }
    }
    out
}

/// Draw the `level` contour of `grid` ([`contour_pixels`]) in `colour` into the panel `rect`
/// of `img` (e.g. a material boundary: the 0.5 contour of an interpolated material
/// indicator, over a [`render_panels_image`] map, with `grid` interpolated on
/// [`RenderInfo::grid`]). Returns the number of pixels drawn. Errors if the grid's size is
/// not the panel's.
pub fn draw_contour(
    img: &mut RgbImage,
    rect: &PixelRect,
    grid: &FieldGrid,
    level: f64,
    colour: [u8; 3],
) -> Result<usize, IoError> {
    if grid.spec.nx != rect.width as usize || grid.spec.ny != rect.height as usize {
        return Err(IoError::invalid(
            "grid",
            format!(
                "{} × {} pixels, but the panel is {} × {}; interpolate on RenderInfo::grid",
                grid.spec.nx, grid.spec.ny, rect.width, rect.height
            ),
        ));
    }
    let pixels = contour_pixels(grid, level);
    for &(ix, iy) in &pixels {
        img.set(
            i64::from(rect.x) + ix as i64,
            i64::from(rect.y) + iy as i64,
            colour,
        );
    }
    Ok(pixels.len())
}

pub(crate) fn draw_err<E: std::fmt::Display>(e: E) -> IoError {
    IoError::Draw(e.to_string())
}

/// The bar row showing `t` (same rule as the strip: top row t = 1).
fn bar_row(bar: &PixelRect, t: f64) -> u32 {
    bar.y + ((1.0 - t) * (bar.height.saturating_sub(1)) as f64).round() as u32
}

/// A 1-pixel black frame just outside `r` (so it never covers map pixels).
fn frame(img: &mut RgbImage, r: &PixelRect) {
    let (x0, y0) = (r.x as i64 - 1, r.y as i64 - 1);
    let (x1, y1) = ((r.x + r.width) as i64, (r.y + r.height) as i64);
    for x in x0..=x1 {
        img.set(x, y0, [0, 0, 0]);
        img.set(x, y1, [0, 0, 0]);
    }
    for y in y0..=y1 {
        img.set(x0, y, [0, 0, 0]);
        img.set(x1, y, [0, 0, 0]);
    }
}

/// Bounding box of all particles (x, y); a degenerate extent is widened by the largest
/// support radius.
fn auto_bounds<const D: usize, K: Kernel<D>>(
    panels: &[Panel<'_, D>],
    kernel: &K,
) -> Result<[f64; 4], IoError> {
    let mut b = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    let mut r_max: f64 = 0.0;
    for p in panels {
        for (q, &h) in p.field.pos.iter().zip(p.field.h) {
            b[0] = b[0].min(q[0]);
            b[1] = b[1].max(q[0]);
            b[2] = b[2].min(q[1]);
            b[3] = b[3].max(q[1]);
            r_max = r_max.max(kernel.support_radius(h));
        }
    }
    if !b[0].is_finite() {
        return Err(IoError::invalid(
            "panels",
            "no particles; cannot choose the region (give `bounds`)",
        ));
    }
    for k in [0, 2] {
        if b[k + 1] - b[k] <= 0.0 {
            b[k] -= r_max;
            b[k + 1] += r_max;
        }
    }
    Ok(b)
}

fn resolve_range(grids: &[FieldGrid], opts: &RenderOptions) -> Result<(f64, f64), IoError> {
    if let Some((lo, hi)) = opts.range {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(IoError::invalid(
                "range",
                format!("({lo}, {hi}); need finite min < max"),
            ));
        }
        if opts.scale == Scale::Log && lo <= 0.0 {
            return Err(IoError::invalid(
                "range",
                format!("({lo}, {hi}); a log scale needs min > 0"),
            ));
        }
        return Ok((lo, hi));
    }
    let mut r: Option<(f64, f64)> = None;
    for g in grids {
        if let Some((a, b)) = g.range(opts.scale) {
            r = Some(r.map_or((a, b), |(x, y)| (x.min(a), y.max(b))));
        }
    }
    let (lo, hi) = r.ok_or_else(|| {
        IoError::invalid(
            "range",
            match opts.scale {
                Scale::Log => "automatic: no positive value in the image for a log scale",
                Scale::Linear => "automatic: no particle reaches the image region",
            },
        )
    })?;
    // A range within round-off of a single value (a uniform field through the Shepard
    // quotient varies in the last bits) would stretch noise over the whole map: treat it as
    // uniform and centre it in the map.
    if hi - lo > 1e-9 * lo.abs().max(hi.abs()) {
        return Ok((lo, hi));
    }
    let c = 0.5 * (lo + hi);
    Ok(match opts.scale {
        Scale::Linear => {
            let d = if c == 0.0 { 1.0 } else { 0.5 * c.abs() };
            (c - d, c + d)
        }
        Scale::Log => (c / 10f64.sqrt(), c * 10f64.sqrt()),
    })
}

/// Tick values and labels for the colour bar: "nice" 1-2-5 steps (linear) or decades (log).
pub(crate) fn colorbar_ticks((lo, hi): (f64, f64), scale: Scale) -> Vec<(f64, String)> {
    match scale {
        Scale::Linear => {
            let step = nice_step((hi - lo) / 5.0);
            let first = (lo / step).ceil() as i64;
            let last = (hi / step + 1e-9).floor() as i64;
            (first..=last)
                .map(|k| {
                    let v = k as f64 * step;
                    (v, format_tick(v, step))
                })
                .collect()
        }
        Scale::Log => {
            let a = (lo.log10() - 1e-9).ceil() as i32;
            let b = (hi.log10() + 1e-9).floor() as i32;
            if b < a {
                // Less than a decade: label the ends.
                return [lo, hi]
                    .iter()
                    .map(|&v| (v, format_tick(v, v.abs() * 0.01)))
                    .collect();
            }
            let every = ((b - a) / 8 + 1) as usize;
            (a..=b)
                .step_by(every)
                .map(|k| {
                    let v = 10f64.powi(k);
                    (v, format_tick(v, v))
                })
                .collect()
        }
    }
}

/// 1, 2 or 5 times a power of ten, the smallest such ≥ `raw`.
fn nice_step(raw: f64) -> f64 {
    let mag = 10f64.powf(raw.log10().floor());
    let norm = raw / mag;
    let f = if norm <= 1.0 {
        1.0
    } else if norm <= 2.0 {
        2.0
    } else if norm <= 5.0 {
        5.0
    } else {
        10.0
    };
    f * mag
}

/// A compact label for tick `v` with tick spacing `step`.
pub(crate) fn format_tick(v: f64, step: f64) -> String {
    if v.abs() < step * 1e-9 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let decimals = (-step.log10().floor()).clamp(0.0, 6.0) as usize;
        format!("{v:.decimals$}")
    } else {
        let s = format!("{v:.2e}");
        // Trim "1.00e-5" to "1e-5", "2.50e7" to "2.5e7".
        match s.split_once('e') {
            Some((m, e)) => {
                let m = m.trim_end_matches('0').trim_end_matches('.');
                format!("{m}e{e}")
            }
            None => s,
        }
    }
}

/// Pixel layout of maps, labels, colour bar and title.
struct Layout {
    n: u32,
    map_w: u32,
    map_h: u32,
    x0: u32,
    y0: u32,
}

impl Layout {
    fn new(
        width: u32,
        height: u32,
        n: u32,
        title: bool,
        labels: bool,
        aspect: f64,
    ) -> Result<Self, IoError> {
        let top = MARGIN + if title { TITLE_H } else { 0 } + if labels { LABEL_H } else { 0 };
        let right = BAR_GAP + BAR_W + BAR_TEXT_W + MARGIN;
        let avail_w = width as i64 - (MARGIN * (n + 1)) as i64 - right as i64 + MARGIN as i64;
        let avail_h = height as i64 - top as i64 - MARGIN as i64;
        let per_w = avail_w / n as i64;
        if per_w < MIN_MAP as i64 || avail_h < MIN_MAP as i64 || height > 16384 || width > 16384 {
            return Err(IoError::invalid(
                "width/height",
                format!(
                    "{width} × {height} is too small or too large for {n} panel(s) with colour bar; \
                     allowed: up to 16384 each, with at least {} × {} pixels",
                    n * (MIN_MAP + MARGIN) + right + MARGIN,
                    top + MIN_MAP + MARGIN
                ),
            ));
        }
        // Square pixels: fit the region's aspect ratio into per_w × avail_h.
        let (per_w, avail_h) = (per_w as f64, avail_h as f64);
        let (mut map_w, mut map_h) = if per_w * aspect <= avail_h {
            (per_w, (per_w * aspect).round())
        } else {
            ((avail_h / aspect).round(), avail_h)
        };
        map_w = map_w.clamp(1.0, per_w);
        map_h = map_h.clamp(1.0, avail_h);
        let (map_w, map_h) = (map_w as u32, map_h as u32);
        let content = n * map_w + (n - 1) * MARGIN + right;
        let x0 = (width - content) / 2;
        let y0 = top + (avail_h as u32 - map_h) / 2;
        Ok(Self {
            n,
            map_w,
            map_h,
            x0,
            y0,
        })
    }

    fn panel_rects(&self) -> Vec<PixelRect> {
        (0..self.n)
            .map(|k| PixelRect {
                x: self.x0 + k * (self.map_w + MARGIN),
                y: self.y0,
                width: self.map_w,
                height: self.map_h,
            })
            .collect()
    }

    fn bar_rect(&self) -> PixelRect {
        PixelRect {
            x: self.x0 + self.n * self.map_w + (self.n - 1) * MARGIN + BAR_GAP,
            y: self.y0,
            width: BAR_W,
            height: self.map_h,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::tests::decode;
    use crate::test_util::TestDir;
    use proptest::prelude::*;
    use sph_kernels::WendlandC4;

    /// A square lattice of n × n particles filling [0, 1]², unit density, h = n_per_h Δx.
    struct Lattice2 {
        pos: Vec<Vector<2>>,
        mass: Vec<f64>,
        rho: Vec<f64>,
        h: Vec<f64>,
    }

    fn lattice2(n: usize, n_per_h: f64, x0: f64, width: f64) -> Lattice2 {
        let dx = width / n as f64;
        let mut pos = Vec::new();
        for j in 0..n {
            for i in 0..n {
                pos.push(Vector::<2>::new(
                    x0 + (i as f64 + 0.5) * dx,
                    x0 + (j as f64 + 0.5) * dx,
                ));
            }
        }
        let m = pos.len();
        Lattice2 {
            pos,
            mass: vec![dx * dx; m],
            rho: vec![1.0; m],
            h: vec![n_per_h * dx; m],
        }
    }

    impl Lattice2 {
        fn field<'a>(&'a self, values: &'a [f64]) -> SphField<'a, 2> {
            SphField {
                pos: &self.pos,
                mass: &self.mass,
                rho: &self.rho,
                h: &self.h,
                values,
            }
        }
    }

    fn unit_grid(n: usize) -> GridSpec {
        GridSpec {
            x_min: 0.0,
            x_max: 1.0,
            y_min: 0.0,
            y_max: 1.0,
            nx: n,
            ny: n,
            z: 0.0,
        }
    }

    /// Largest |A(x) − x| over pixels farther than `margin` from the lattice edges.
    fn interior_error(g: &FieldGrid, margin: f64) -> f64 {
        let s = g.spec();
        let mut err: f64 = 0.0;
        for iy in 0..s.ny {
            for ix in 0..s.nx {
                let (x, y) = s.pixel_centre(ix, iy);
                if x > margin && x < 1.0 - margin && y > margin && y < 1.0 - margin {
                    err = err.max((g.get(ix, iy).unwrap() - x).abs());
                }
            }
        }
        err
    }

    /// In a periodic box the plain (non-Shepard) kernel sum of A = 1 is ~1 everywhere once
    /// the periodic images are added, including the pixels at the faces, where without them
    /// it falls to about a half (one side of the kernel is missing). The tolerance 2e-2 is
    /// the lattice's zeroth-moment error of Wendland C4 at h = 4Δx (well under 1 %, measured
    /// in the interior by the same grid) with margin; the missing half-support is 50 %.
    #[test]
    fn periodic_images_fill_the_kernel_sum_at_the_faces() {
        let l = lattice2(32, 4.0, 0.0, 1.0);
        let one = vec![1.0; l.pos.len()];
        let bx = PeriodicBox {
            lo: [0.0, 0.0],
            hi: [1.0, 1.0],
            periodic: [true, true],
        };
        let imaged = with_periodic_images(&l.field(&one), &WendlandC4, &bx);
        // Every particle within one support (h = 4Δx, extent 1) of a face has an image.
        assert!(imaged.pos.len() > l.pos.len() + 4 * 32 * 3);
        let g = interpolate(&imaged.view(), &WendlandC4, &unit_grid(64), false).unwrap();
        let worst = g
            .values()
            .iter()
            .map(|v| (v.unwrap() - 1.0).abs())
            .fold(0.0, f64::max);
        assert!(worst < 2e-2, "periodic kernel sum off by {worst}");
        let bare = interpolate(&l.field(&one), &WendlandC4, &unit_grid(64), false).unwrap();
        let corner = bare.get(0, 0).unwrap();
        assert!(corner < 0.4, "without images the corner sum is {corner}");
        // Only the periodic axes wrap: x periodic, y open leaves the y faces bare.
        let x_only = PeriodicBox {
            periodic: [true, false],
            ..bx
        };
        let gx = interpolate(
            &with_periodic_images(&l.field(&one), &WendlandC4, &x_only).view(),
            &WendlandC4,
            &unit_grid(64),
            false,
        )
        .unwrap();
        let left_mid = gx.get(0, 32).unwrap();
        let top_mid = gx.get(32, 0).unwrap();
        assert!((left_mid - 1.0).abs() < 2e-2, "x face {left_mid}");
        assert!(top_mid < 0.7, "open y face {top_mid}");
    }

    /// A = x on a lattice, Wendland C4 with h = 4Δx (the paper's nPerh). With Shepard
    /// normalisation the interpolant is x + Σ V_j (x_j − x) W_j / Σ V_j W_j: the constant
    /// part is exact by construction and the remaining first-moment error vanishes by
    /// symmetry at lattice points and is a tiny lattice-sum residual elsewhere for a smooth
    /// kernel. Away from the edges (one support radius) this is far below 1e-3; the plain sum
    /// also carries the zeroth-moment error (Σ V W − 1)·x.
    #[test]
    fn linear_field_is_reproduced_in_the_interior_with_shepard() {
        let l = lattice2(40, 4.0, 0.0, 1.0);
        let a: Vec<f64> = l.pos.iter().map(|p| p.x).collect();
        let g = interpolate(&l.field(&a), &WendlandC4, &unit_grid(97), true).unwrap();
        let h = l.h[0];
        let err = interior_error(&g, h);
        assert!(err < 1e-3, "Shepard interior error {err}");
        let plain = interpolate(&l.field(&a), &WendlandC4, &unit_grid(97), false).unwrap();
        let err_plain = interior_error(&plain, h);
        assert!(
            err < err_plain,
            "Shepard {err} should beat the plain sum {err_plain}"
        );
        // Every pixel of [0,1]² is within one support radius of a particle.
        assert!(g.values().iter().all(Option::is_some));
    }

    /// Same in 3-D through a slice at z = 0.5 (between lattice planes).
    #[test]
    fn linear_field_3d_slice() {
        let n = 16;
        let dx = 1.0 / n as f64;
        let mut pos = Vec::new();
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    pos.push(Vector::<3>::new(
                        (i as f64 + 0.5) * dx,
                        (j as f64 + 0.5) * dx,
                        (k as f64 + 0.5) * dx,
                    ));
                }
            }
        }
        let m = pos.len();
        let mass = vec![dx * dx * dx; m];
        let rho = vec![1.0; m];
        let h = vec![3.0 * dx; m];
        let a: Vec<f64> = pos.iter().map(|p| p.x).collect();
        let field = SphField {
            pos: &pos,
            mass: &mass,
            rho: &rho,
            h: &h,
            values: &a,
        };
        let spec = GridSpec {
            z: 0.5,
            ..unit_grid(41)
        };
        let g = interpolate(&field, &WendlandC4, &spec, true).unwrap();
        let err = interior_error(&g, h[0]);
        assert!(err < 1e-3, "3-D slice interior error {err}");
        // A slice above the particles sees nothing.
        let far = GridSpec { z: 2.0, ..spec };
        let g = interpolate(&field, &WendlandC4, &far, true).unwrap();
        assert!(g.values().iter().all(Option::is_none));
    }

    /// The binned sum equals a brute-force O(N·pixels) sum of the same formula, and the
    /// result is bitwise independent of the number of threads.
    #[test]
    fn binned_interpolation_matches_brute_force_and_is_thread_independent() {
        let mut l = lattice2(12, 2.5, 0.1, 0.8);
        // Perturb positions and vary h, masses and densities.
        for (k, p) in l.pos.iter_mut().enumerate() {
            let s = (k as f64 * 0.7).sin();
            p.x += 0.01 * s;
            p.y -= 0.013 * (k as f64 * 1.3).cos();
            l.h[k] *= 1.0 + 0.3 * s;
            l.mass[k] *= 1.0 + 0.1 * s;
            l.rho[k] *= 1.0 - 0.2 * s;
        }
        let a: Vec<f64> = l
            .pos
            .iter()
            .map(|p| (3.0 * p.x).sin() + p.y * p.y)
            .collect();
        let spec = GridSpec {
            nx: 37,
            ny: 23,
            ..unit_grid(1)
        };
        for shepard in [true, false] {
            let g = interpolate(&l.field(&a), &WendlandC4, &spec, shepard).unwrap();
            for iy in 0..spec.ny {
                for ix in 0..spec.nx {
                    let (x, y) = spec.pixel_centre(ix, iy);
                    let pt = Vector::<2>::new(x, y);
                    let (mut s0, mut s1) = (0.0, 0.0);
                    for (j, (q, &aj)) in l.pos.iter().zip(&a).enumerate() {
                        let w =
                            <WendlandC4 as Kernel<2>>::value(&WendlandC4, (pt - q).norm(), l.h[j]);
                        s0 += l.mass[j] / l.rho[j] * w;
                        s1 += l.mass[j] / l.rho[j] * aj * w;
                    }
                    let expect = if s0 > 0.0 {
                        Some(if shepard { s1 / s0 } else { s1 })
                    } else {
                        None
                    };
                    match (g.get(ix, iy), expect) {
                        (Some(v), Some(e)) => {
                            // Different summation order only: round-off level.
                            assert!((v - e).abs() <= 1e-12 * (1.0 + e.abs()), "{v} vs {e}")
                        }
                        (None, None) => {}
                        other => panic!("coverage differs at ({ix},{iy}): {other:?}"),
                    }
                }
            }
            let one = rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .build()
                .unwrap();
            let g1 = one
                .install(|| interpolate(&l.field(&a), &WendlandC4, &spec, shepard))
                .unwrap();
            let bits = |g: &FieldGrid| -> Vec<Option<u64>> {
                g.values().iter().map(|v| v.map(f64::to_bits)).collect()
            };
            assert_eq!(bits(&g), bits(&g1));
        }
    }

    #[test]
    fn uniform_field_renders_one_colour_inside_the_particles() {
        // Particles fill [0.25, 0.75]²; the view is [0, 1]².
        let l = lattice2(20, 3.0, 0.25, 0.5);
        let a = vec![2.5; l.pos.len()];
        let opts = RenderOptions {
            width: 400,
            height: 320,
            bounds: Some([0.0, 1.0, 0.0, 1.0]),
            range: Some((0.0, 5.0)),
            title: "uniform".into(),
            ..Default::default()
        };
        let (img, info) = render_panels_image(
            &[Panel {
                label: "",
                field: l.field(&a),
            }],
            &WendlandC4,
            &opts,
        )
        .unwrap();
        let r = info.panels[0];
        let expect = ColorMap::Viridis.eval(0.5);
        let mut inside = 0;
        for iy in 0..r.height {
            for ix in 0..r.width {
                let (x, y) = info.grid.pixel_centre(ix as usize, iy as usize);
                let c = img.pixel(r.x + ix, r.y + iy);
                if (0.26..0.74).contains(&x) && (0.26..0.74).contains(&y) {
                    assert_eq!(c, expect, "pixel at ({x}, {y})");
                    inside += 1;
                }
                // Farther than one support radius from every particle: background.
                if x < 0.25 - l.h[0] || y > 0.75 + l.h[0] {
                    assert_eq!(c, [255, 255, 255], "pixel at ({x}, {y})");
                }
            }
        }
        assert!(inside > 1000, "only {inside} interior pixels");
        // Automatic range for a uniform field centres it in the map.
        let opts = RenderOptions {
            range: None,
            ..opts
        };
        let (img, info) = render_panels_image(
            &[Panel {
                label: "",
                field: l.field(&a),
            }],
            &WendlandC4,
            &opts,
        )
        .unwrap();
        assert!(info.range.0 < 2.5 && info.range.1 > 2.5);
        let r = info.panels[0];
        assert_eq!(img.pixel(r.x + r.width / 2, r.y + r.height / 2), expect);
    }

    #[test]
    fn png_has_requested_size_and_colour_bar_spans_the_map() {
        let d = TestDir::new("render");
        let l = lattice2(16, 3.0, 0.0, 2.0);
        let a: Vec<f64> = l.pos.iter().map(|p| p.x * p.y).collect();
        for (k, cmap) in ColorMap::ALL.into_iter().enumerate() {
            let opts = RenderOptions {
                width: 500 + k as u32,
                height: 300,
                colormap: cmap,
                title: format!("x·y, {cmap}"),
                colorbar_label: "A".into(),
                ..Default::default()
            };
            let p = d.path().join(format!("{cmap}.png"));
            let info = render_field(&p, &l.field(&a), &WendlandC4, &opts).unwrap();
            let img = decode(&std::fs::read(&p).unwrap());
            assert_eq!((img.width(), img.height()), (500 + k as u32, 300));
            let b = info.colorbar;
            assert!(b.height > 100, "colour bar only {} px", b.height);
            for x in b.x..b.x + b.width {
                assert_eq!(img.pixel(x, b.y), cmap.eval(1.0), "{cmap} top");
                assert_eq!(
                    img.pixel(x, b.y + b.height - 1),
                    cmap.eval(0.0),
                    "{cmap} bottom"
                );
            }
            // The bar's end colours are the map's end colours (independent of colorous' API
            // shape: viridis starts dark purple (68,1,84) and ends yellow (253,231,37)).
            if cmap == ColorMap::Viridis {
                assert_eq!(cmap.eval(0.0), [68, 1, 84]);
                assert_eq!(cmap.eval(1.0), [253, 231, 37]);
            }
            // Square region → square map, fitted into the space left of the bar.
            let r = info.panels[0];
            assert!(r.width.abs_diff(r.height) <= 1);
            // Title text put dark pixels in the top band.
            let dark = (0..img.width())
                .flat_map(|x| (0..30).map(move |y| (x, y)))
                .filter(|&(x, y)| img.pixel(x, y).iter().all(|&c| c < 100))
                .count();
            assert!(dark > 20, "no title drawn ({dark} dark pixels)");
        }
    }

    #[test]
    fn contour_of_a_step_indicator_is_one_vertical_line() {
        // Indicator 1 for x < 0.5, 0 else: the 0.5 contour is the column of pixels just
        // left of x = 0.5, one per row, and it is drawn only inside the panel.
        let l = lattice2(24, 3.0, 0.0, 1.0);
        let ind: Vec<f64> = l.pos.iter().map(|p| f64::from(p.x < 0.5)).collect();
        let opts = RenderOptions {
            width: 400,
            height: 300,
            ..Default::default()
        };
        let panels = [Panel {
            label: "A",
            field: l.field(&ind),
        }];
        let (mut img, info) = render_panels_image(&panels, &WendlandC4, &opts).unwrap();
        let g = interpolate(&panels[0].field, &WendlandC4, &info.grid, true).unwrap();
        let px = contour_pixels(&g, 0.5);
        assert_eq!(px.len(), info.grid.ny, "one pixel per row");
        for &(ix, _) in &px {
            let (x, _) = info.grid.pixel_centre(ix, 0);
            let dx = (info.grid.x_max - info.grid.x_min) / info.grid.nx as f64;
            assert!(x < 0.5 && x > 0.5 - 2.0 * dx, "x = {x}");
        }
        let red = [255, 0, 0];
        let n = draw_contour(&mut img, &info.panels[0], &g, 0.5, red).unwrap();
        assert_eq!(n, px.len());
        let r = info.panels[0];
        let (ix, iy) = px[px.len() / 2];
        assert_eq!(img.pixel(r.x + ix as u32, r.y + iy as u32), red);
        let reds = img.data().chunks_exact(3).filter(|p| *p == red).count();
        assert_eq!(reds, n);
        // A uniform field has no contour; a grid of the wrong size is refused.
        let ones = vec![1.0; l.pos.len()];
        let g1 = interpolate(&l.field(&ones), &WendlandC4, &info.grid, true).unwrap();
        assert!(contour_pixels(&g1, 0.5).is_empty());
        let small = interpolate(&l.field(&ind), &WendlandC4, &unit_grid(8), true).unwrap();
        let e = draw_contour(&mut img, &r, &small, 0.5, red).unwrap_err();
        assert!(e.to_string().contains("RenderInfo::grid"), "{e}");
    }

    #[test]
    fn panels_share_one_colour_scale() {
        let l = lattice2(20, 3.0, 0.0, 1.0);
        let a: Vec<f64> = l.pos.iter().map(|p| p.x).collect();
        let b: Vec<f64> = a.iter().map(|x| 2.0 * x).collect();
        let opts = RenderOptions {
            width: 700,
            height: 320,
            range: Some((0.0, 2.0)),
            title: "compare".into(),
            ..Default::default()
        };
        let panels = [
            Panel {
                label: "SPH",
                field: l.field(&a),
            },
            Panel {
                label: "FSISPH",
                field: l.field(&b),
            },
        ];
        let (img, info) = render_panels_image(&panels, &WendlandC4, &opts).unwrap();
        assert_eq!(info.panels.len(), 2);
        let (p0, p1) = (info.panels[0], info.panels[1]);
        assert_eq!((p0.width, p0.height), (p1.width, p1.height));
        assert!(p1.x >= p0.x + p0.width, "panels overlap");
        assert!(info.colorbar.x >= p1.x + p1.width);
        // The same pixel of the grid: value x in panel 0 and 2x in panel 1, one scale.
        let (ix, iy) = (p0.width / 2, p0.height / 2);
        let (x, _) = info.grid.pixel_centre(ix as usize, iy as usize);
        let g0 = interpolate(&panels[0].field, &WendlandC4, &info.grid, true).unwrap();
        let g1 = interpolate(&panels[1].field, &WendlandC4, &info.grid, true).unwrap();
        let v0 = g0.get(ix as usize, iy as usize).unwrap();
        let v1 = g1.get(ix as usize, iy as usize).unwrap();
        assert!((v0 - x).abs() < 1e-3 && (v1 - 2.0 * x).abs() < 2e-3);
        assert_eq!(
            img.pixel(p0.x + ix, p0.y + iy),
            ColorMap::Viridis.eval(v0 / 2.0)
        );
        assert_eq!(
            img.pixel(p1.x + ix, p1.y + iy),
            ColorMap::Viridis.eval(v1 / 2.0)
        );
        // Automatic range spans both panels.
        let auto = RenderOptions {
            range: None,
            ..opts
        };
        let (_, info) = render_panels_image(&panels, &WendlandC4, &auto).unwrap();
        let (a0, b0) = g0.range(Scale::Linear).unwrap();
        let (a1, b1) = g1.range(Scale::Linear).unwrap();
        assert_eq!(info.range, (a0.min(a1), b0.max(b1)));
        assert!(b1 > 1.5 * b0, "panel 1 holds the maximum");
    }

    #[test]
    fn log_scale_maps_decades_evenly() {
        let l = lattice2(30, 3.0, 0.0, 1.0);
        let a: Vec<f64> = l.pos.iter().map(|p| 10f64.powf(1.0 + 2.0 * p.x)).collect();
        let opts = RenderOptions {
            width: 400,
            height: 300,
            scale: Scale::Log,
            range: Some((10.0, 1000.0)),
            ..Default::default()
        };
        let (_, info) = render_panels_image(
            &[Panel {
                label: "",
                field: l.field(&a),
            }],
            &WendlandC4,
            &opts,
        )
        .unwrap();
        assert_eq!(info.range, (10.0, 1000.0));
        assert!((Scale::Log.normalise(100.0, (10.0, 1000.0)) - 0.5).abs() < 1e-15);
        assert_eq!(Scale::Log.normalise(-1.0, (10.0, 1000.0)), 0.0);
        let ticks = colorbar_ticks((10.0, 1000.0), Scale::Log);
        let labels: Vec<&str> = ticks.iter().map(|t| t.1.as_str()).collect();
        assert_eq!(labels, ["10", "100", "1000"]);
        let bad = RenderOptions {
            range: Some((0.0, 1.0)),
            ..opts.clone()
        };
        assert!(
            render_panels_image(
                &[Panel {
                    label: "",
                    field: l.field(&a)
                }],
                &WendlandC4,
                &bad
            )
            .is_err()
        );
    }

    #[test]
    fn invalid_inputs_are_named() {
        let l = lattice2(4, 2.0, 0.0, 1.0);
        let mut a = vec![1.0; 16];
        let spec = unit_grid(8);
        let mut rho = l.rho.clone();
        rho[3] = 0.0;
        let f = SphField {
            rho: &rho,
            ..l.field(&a)
        };
        let e = interpolate(&f, &WendlandC4, &spec, true).unwrap_err();
        assert!(e.to_string().contains("SphField.rho[3]"), "{e}");
        a[5] = f64::NAN;
        let e = interpolate(&l.field(&a), &WendlandC4, &spec, true).unwrap_err();
        assert!(e.to_string().contains("SphField.values[5]"), "{e}");
        let a = vec![1.0; 16];
        let e =
            interpolate(&l.field(&a), &WendlandC4, &GridSpec { nx: 0, ..spec }, true).unwrap_err();
        assert!(e.to_string().contains("GridSpec.nx/ny"), "{e}");
        let pos1 = vec![Vector::<1>::new(0.0)];
        let one = [1.0];
        let f1 = SphField {
            pos: &pos1,
            mass: &one,
            rho: &one,
            h: &one,
            values: &one,
        };
        let e = interpolate(&f1, &WendlandC4, &spec, true).unwrap_err();
        assert!(e.to_string().contains("dimension"), "{e}");
        let small = RenderOptions {
            width: 60,
            height: 40,
            ..Default::default()
        };
        let e = render_panels_image(
            &[Panel {
                label: "",
                field: l.field(&a),
            }],
            &WendlandC4,
            &small,
        )
        .unwrap_err();
        assert!(e.to_string().contains("width/height"), "{e}");
        assert!("plasma".parse::<ColorMap>().is_err());
        assert!("cubic".parse::<Scale>().is_err());
    }

    #[test]
    fn names_round_trip() {
        for m in ColorMap::ALL {
            assert_eq!(m.to_string().parse::<ColorMap>().unwrap(), m);
            assert_eq!(m.name().to_uppercase().parse::<ColorMap>().unwrap(), m);
        }
        assert_eq!("RdBu".parse::<ColorMap>().unwrap(), ColorMap::RdBu);
        for s in [Scale::Linear, Scale::Log] {
            assert_eq!(s.to_string().parse::<Scale>().unwrap(), s);
        }
        assert_eq!(format_tick(0.30000000000000004, 0.1), "0.3");
        assert_eq!(format_tick(1e-5, 1e-5), "1e-5");
        assert_eq!(format_tick(250000.0, 50000.0), "2.5e5");
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]
        /// Linear ticks lie inside the range, increase, and are at least 3 (1-2-5 steps of
        /// about a fifth of the range).
        #[test]
        fn linear_ticks_inside_and_sorted(lo in -1e6f64..1e6, w in 1e-6f64..1e6) {
            let hi = lo + w;
            prop_assume!(hi > lo);
            let t = colorbar_ticks((lo, hi), Scale::Linear);
            prop_assert!(t.len() >= 2 && t.len() <= 11, "{} ticks", t.len());
            for p in t.windows(2) {
                prop_assert!(p[1].0 > p[0].0);
            }
            let slack = 1e-9 * w;
            prop_assert!(t[0].0 >= lo - slack && t[t.len() - 1].0 <= hi + slack);
        }

        /// `normalise` is monotone and maps the range ends to 0 and 1 on both scales.
        #[test]
        fn normalise_is_monotone(lo in 1e-3f64..1e3, f in 1.001f64..1e3, a in 0.0f64..1.0, b in 0.0f64..1.0) {
            let hi = lo * f;
            for s in [Scale::Linear, Scale::Log] {
                prop_assert_eq!(s.normalise(lo, (lo, hi)), 0.0);
                prop_assert!((s.normalise(hi, (lo, hi)) - 1.0).abs() < 1e-12);
                let (va, vb) = (lo + a * (hi - lo), lo + b * (hi - lo));
                if va <= vb {
                    prop_assert!(s.normalise(va, (lo, hi)) <= s.normalise(vb, (lo, hi)));
                }
            }
        }
    }
}
