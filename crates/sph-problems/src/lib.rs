//! # sph-problems
//!
//! Initial-condition builders: particle positions on regular lattices, 2-D hexagonal
//! packings, circularly conformal disks (the paper's water column and blob), regions that
//! select part of a lattice, and *mass matching* between regions of different density so that
//! every particle carries the same mass (what the paper's multi-material setups do).
//!
//! All generators are deterministic: the same arguments give the same positions in the same
//! order.
//!
//! ```
//! use sph_core::Vector;
//! use sph_problems::{cubic_lattice, mass_matched_spacing, Ball, Region};
//!
//! // 10 x 5 cell-centred lattice on [0, 1] x [0, 0.5].
//! let pts = cubic_lattice::<2>(Vector::<2>::new(0.0, 0.0), Vector::<2>::new(1.0, 0.5), [10, 5]).unwrap();
//! assert_eq!(pts.len(), 50);
//! assert_eq!(pts[0], Vector::<2>::new(0.05, 0.05));
//!
//! // Equal particle masses in 2-D across a 1000:1 density jump: spacing scales as rho^(-1/2).
//! let dx_water = mass_matched_spacing::<2>(0.01, 1.2, 1000.0).unwrap();
//! assert!((dx_water - 0.01 * (1.2f64 / 1000.0).sqrt()).abs() < 1e-15);
//!
//! let disk = Ball::<2> { center: Vector::<2>::new(0.5, 0.25), radius: 0.2 };
//! let inside: Vec<_> = pts.iter().filter(|p| disk.contains(p)).collect();
//! assert!(!inside.is_empty());
//! ```

use sph_core::Vector;
use std::f64::consts::PI;
use thiserror::Error;

pub mod setups;

pub use setups::{
    Blob, InflowPlane, KhMcnally, KhSharp, RayleighTaylor, Setup, SetupParticle, ShockWaterColumn,
    WallPlane,
};

/// Errors from the generators: every message names the argument and its allowed range.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ProblemError {
    /// A length, spacing or count is not positive and finite.
    #[error("`{name}` = {value} is outside the allowed range {allowed}")]
    OutOfRange {
        /// The argument.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range.
        allowed: &'static str,
    },
    /// The box is empty or inverted along an axis.
    #[error("box is empty along axis {axis}: lo = {lo}, hi = {hi} (need lo < hi)")]
    EmptyBox {
        /// Axis index.
        axis: usize,
        /// Lower corner.
        lo: f64,
        /// Upper corner.
        hi: f64,
    },
    /// A region selected no particles.
    #[error("region `{0}` contains no particles at this resolution")]
    EmptyRegion(String),
}

fn positive(name: &'static str, value: f64) -> Result<f64, ProblemError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ProblemError::OutOfRange {
            name,
            value,
            allowed: "(0, inf)",
        })
    }
}

fn check_box<const D: usize>(lo: &Vector<D>, hi: &Vector<D>) -> Result<(), ProblemError> {
    for a in 0..D {
        if !(lo[a].is_finite() && hi[a].is_finite() && lo[a] < hi[a]) {
            return Err(ProblemError::EmptyBox {
                axis: a,
                lo: lo[a],
                hi: hi[a],
            });
        }
    }
    Ok(())
}

/// Cell-centred cubic lattice with `n[a]` points along axis `a` in the box `[lo, hi]`:
/// point k along axis a sits at `lo + (k + ½) (hi − lo)/n`. Tiles periodically. Ordered with
/// the first axis fastest.
pub fn cubic_lattice<const D: usize>(
    lo: Vector<D>,
    hi: Vector<D>,
    n: [usize; D],
) -> Result<Vec<Vector<D>>, ProblemError> {
    check_box(&lo, &hi)?;
    if let Some(&bad) = n.iter().find(|&&k| k == 0) {
        return Err(ProblemError::OutOfRange {
            name: "n",
            value: bad as f64,
            allowed: "[1, inf)",
        });
    }
    let total: usize = n.iter().product();
    let dx = Vector::<D>::from_fn(|a, _| (hi[a] - lo[a]) / n[a] as f64);
    let mut out = Vec::with_capacity(total);
    let mut idx = [0usize; D];
    for _ in 0..total {
        out.push(Vector::<D>::from_fn(|a, _| {
            lo[a] + (idx[a] as f64 + 0.5) * dx[a]
        }));
        for a in 0..D {
            idx[a] += 1;
            if idx[a] < n[a] {
                break;
            }
            idx[a] = 0;
        }
    }
    Ok(out)
}

/// Cubic lattice of spacing close to `dx`: the number of points per axis is
/// `max(1, round((hi − lo)/dx))`, so the lattice tiles the box exactly (the actual spacing per
/// axis is returned alongside).
pub fn cubic_lattice_spacing<const D: usize>(
    lo: Vector<D>,
    hi: Vector<D>,
    dx: f64,
) -> Result<(Vec<Vector<D>>, Vector<D>), ProblemError> {
    positive("dx", dx)?;
    check_box(&lo, &hi)?;
    let n: [usize; D] = std::array::from_fn(|a| (((hi[a] - lo[a]) / dx).round() as usize).max(1));
    let actual = Vector::<D>::from_fn(|a, _| (hi[a] - lo[a]) / n[a] as f64);
    Ok((cubic_lattice(lo, hi, n)?, actual))
}

/// 2-D hexagonal (triangular) packing of nearest-neighbour distance close to `dx` in the box
/// `[lo, hi]`: rows `dx·√3/2` apart, odd rows shifted by half a spacing. The row count is
/// rounded to an even number so the packing tiles periodically in y, and the spacings are
/// stretched slightly so it tiles the box exactly in x and y. Returns the points and the
/// actual (x spacing, row spacing).
pub fn hexagonal_lattice(
    lo: Vector<2>,
    hi: Vector<2>,
    dx: f64,
) -> Result<(Vec<Vector<2>>, (f64, f64)), ProblemError> {
    positive("dx", dx)?;
    check_box(&lo, &hi)?;
    let lx = hi.x - lo.x;
    let ly = hi.y - lo.y;
    let nx = ((lx / dx).round() as usize).max(1);
    let dy_ideal = dx * 3f64.sqrt() / 2.0;
    let mut ny = ((ly / dy_ideal).round() as usize).max(2);
    if ny % 2 == 1 {
        ny += 1;
    }
    let sx = lx / nx as f64;
    let sy = ly / ny as f64;
    let mut out = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        let shift = if j % 2 == 1 { 0.5 } else { 0.0 };
        for i in 0..nx {
            out.push(Vector::<2>::new(
                lo.x + (i as f64 + 0.25 + shift) * sx,
                lo.y + (j as f64 + 0.5) * sy,
            ));
        }
    }
    Ok((out, (sx, sy)))
}

/// A circularly conformal disk (2-D): concentric rings at radii `(k + ½)·dr`, k = 0..n_rings,
/// each ring holding `max(1, round(2π r_k / dr))` equally spaced particles, every ring starting
/// on the +x axis (the innermost ring holds 3). Each particle's area is
/// returned with it: ring area / particles in the ring, so the areas sum exactly to π R²
/// with `R = n_rings·dr`. This is the paper's construction for the water column and the blob
/// (paper §IV-C, §IV-D).
pub fn conformal_disk(
    center: Vector<2>,
    radius: f64,
    n_rings: usize,
) -> Result<Vec<(Vector<2>, f64)>, ProblemError> {
    positive("radius", radius)?;
    if n_rings == 0 {
        return Err(ProblemError::OutOfRange {
            name: "n_rings",
            value: 0.0,
            allowed: "[1, inf)",
        });
    }
    let dr = radius / n_rings as f64;
    let mut out = Vec::new();
    for k in 0..n_rings {
        let r_in = k as f64 * dr;
        let r_out = r_in + dr;
        let r = r_in + 0.5 * dr;
        let n = ((2.0 * PI * r / dr).round() as usize).max(1);
        let area = PI * (r_out * r_out - r_in * r_in) / n as f64;
        for m in 0..n {
            let theta = 2.0 * PI * m as f64 / n as f64;
            out.push((
                center + Vector::<2>::new(r * theta.cos(), r * theta.sin()),
                area,
            ));
        }
    }
    Ok(out)
}

/// Spacing that gives the same particle mass in a region of density `rho` as a lattice of
/// spacing `dx_ref` gives at density `rho_ref`: m = ρ dx^D, so dx = dx_ref (ρ_ref/ρ)^{1/D}.
pub fn mass_matched_spacing<const D: usize>(
    dx_ref: f64,
    rho_ref: f64,
    rho: f64,
) -> Result<f64, ProblemError> {
    positive("dx_ref", dx_ref)?;
    positive("rho_ref", rho_ref)?;
    positive("rho", rho)?;
    Ok(dx_ref * (rho_ref / rho).powf(1.0 / D as f64))
}

/// A region of space that selects particles.
///
/// ```
/// use sph_core::Vector;
/// use sph_problems::{Region, cubic_lattice, select};
///
/// /// A half-plane y > 0 of a 2-D box, written by a user.
/// struct Upper;
/// impl Region<2> for Upper {
///     fn contains(&self, x: &Vector<2>) -> bool { x.y > 0.0 }
///     fn volume(&self) -> f64 { 0.5 }
/// }
/// let pts = cubic_lattice::<2>(Vector::<2>::new(-0.5, -0.5), Vector::<2>::new(0.5, 0.5), [4, 4]).unwrap();
/// assert_eq!(select(&pts, &Upper, &[], "upper").unwrap().len(), 8);
/// ```
pub trait Region<const D: usize>: Send + Sync {
    /// True if the point lies in the region.
    fn contains(&self, x: &Vector<D>) -> bool;
    /// The region's volume (length in 1-D, area in 2-D), used to give particles the mass that
    /// reproduces the intended total mass.
    fn volume(&self) -> f64;
}

/// An axis-aligned box `[lo, hi)` (half-open so that adjacent boxes never share a particle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AaBox<const D: usize> {
    /// Lower corner (inclusive).
    pub lo: Vector<D>,
    /// Upper corner (exclusive).
    pub hi: Vector<D>,
}

impl<const D: usize> Region<D> for AaBox<D> {
    fn contains(&self, x: &Vector<D>) -> bool {
        (0..D).all(|a| x[a] >= self.lo[a] && x[a] < self.hi[a])
    }
    fn volume(&self) -> f64 {
        (0..D).map(|a| (self.hi[a] - self.lo[a]).max(0.0)).product()
    }
}

/// A ball (interval, disk, sphere) `|x − center| < radius`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ball<const D: usize> {
    /// Centre.
    pub center: Vector<D>,
    /// Radius.
    pub radius: f64,
}

impl<const D: usize> Region<D> for Ball<D> {
    fn contains(&self, x: &Vector<D>) -> bool {
        (x - self.center).norm_squared() < self.radius * self.radius
    }
    fn volume(&self) -> f64 {
        let unit = match D {
            1 => 2.0,
            2 => PI,
            _ => 4.0 * PI / 3.0,
        };
        unit * self.radius.powi(D as i32)
    }
}

/// Points of `points` inside `region` but outside every region in `exclude`, in their
/// original order. Errors if none remain (an empty region is a setup mistake).
pub fn select<const D: usize>(
    points: &[Vector<D>],
    region: &dyn Region<D>,
    exclude: &[&dyn Region<D>],
    name: &str,
) -> Result<Vec<Vector<D>>, ProblemError> {
    let out: Vec<_> = points
        .iter()
        .filter(|p| region.contains(p) && !exclude.iter().any(|e| e.contains(p)))
        .copied()
        .collect();
    if out.is_empty() {
        Err(ProblemError::EmptyRegion(name.to_string()))
    } else {
        Ok(out)
    }
}

/// Mass per particle so that `count` particles carry exactly `rho · volume`.
pub fn particle_mass(rho: f64, volume: f64, count: usize) -> Result<f64, ProblemError> {
    positive("rho", rho)?;
    positive("volume", volume)?;
    if count == 0 {
        return Err(ProblemError::OutOfRange {
            name: "count",
            value: 0.0,
            allowed: "[1, inf)",
        });
    }
    Ok(rho * volume / count as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    #[test]
    fn lattice_tiles_periodically() {
        let lo = Vector::<3>::new(-1.0, 0.0, 2.0);
        let hi = Vector::<3>::new(1.0, 1.0, 3.0);
        let pts = cubic_lattice::<3>(lo, hi, [4, 2, 3]).unwrap();
        assert_eq!(pts.len(), 24);
        // Gap to the wall is half a spacing on both sides, so images tile without overlap.
        let min_x = pts.iter().map(|p| p.x).fold(f64::INFINITY, f64::min);
        let max_x = pts.iter().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max);
        assert_relative_eq!(min_x - lo.x, 0.25);
        assert_relative_eq!(hi.x - max_x, 0.25);
    }

    #[test]
    fn hexagonal_nearest_neighbour_distance() {
        let (pts, (sx, sy)) =
            hexagonal_lattice(Vector::<2>::new(0.0, 0.0), Vector::<2>::new(1.0, 1.0), 0.05)
                .unwrap();
        assert_eq!(pts.len() % 2, 0);
        // Brute force: every interior particle has 6 neighbours at distance ≈ dx.
        let p = pts[pts.len() / 2 + 10];
        let mut d: Vec<f64> = pts
            .iter()
            .map(|q| (q - p).norm())
            .filter(|&r| r > 0.0)
            .collect();
        d.sort_by(f64::total_cmp);
        let expected_diag = (0.25 * sx * sx + sy * sy).sqrt();
        assert_relative_eq!(d[0], sx.min(expected_diag), max_relative = 1e-12);
        assert!(d[5] <= sx.max(expected_diag) * (1.0 + 1e-12));
        assert!(d[6] > 1.5 * sx);
        // Spacings stay within 5 % of the request at this size.
        assert!((sx / 0.05 - 1.0).abs() < 0.05);
        assert!((sy / (0.05 * 3f64.sqrt() / 2.0) - 1.0).abs() < 0.05);
    }

    proptest! {
        #[test]
        fn conformal_disk_area_is_exact(n_rings in 1usize..60, radius in 1e-3f64..1e3) {
            let disk = conformal_disk(Vector::<2>::new(0.3, -0.2), radius, n_rings).unwrap();
            let area: f64 = disk.iter().map(|(_, a)| a).sum();
            // Exact up to summation round-off over a few thousand terms.
            prop_assert!((area / (PI * radius * radius) - 1.0).abs() < 1e-12);
            for (p, _) in &disk {
                prop_assert!((p - Vector::<2>::new(0.3, -0.2)).norm() < radius);
            }
        }

        #[test]
        fn mass_matching_equalises_particle_mass(dx in 1e-3f64..1.0, r1 in 1e-3f64..1e3, r2 in 1e-3f64..1e3) {
            let d2 = mass_matched_spacing::<2>(dx, r1, r2).unwrap();
            prop_assert!((r2 * d2 * d2 / (r1 * dx * dx) - 1.0).abs() < 1e-12);
            let d3 = mass_matched_spacing::<3>(dx, r1, r2).unwrap();
            prop_assert!((r2 * d3.powi(3) / (r1 * dx.powi(3)) - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn regions_partition_the_lattice() {
        let (pts, _) = cubic_lattice_spacing::<2>(
            Vector::<2>::new(0.0, 0.0),
            Vector::<2>::new(1.0, 1.0),
            0.01,
        )
        .unwrap();
        let ball = Ball::<2> {
            center: Vector::<2>::new(0.5, 0.5),
            radius: 0.25,
        };
        let all = AaBox::<2> {
            lo: Vector::<2>::new(0.0, 0.0),
            hi: Vector::<2>::new(1.0, 1.0),
        };
        let inside = select(&pts, &ball, &[], "ball").unwrap();
        let outside = select(&pts, &all, &[&ball], "ambient").unwrap();
        assert_eq!(inside.len() + outside.len(), pts.len());
        // Lattice counts approximate areas: π/16 of 10⁴ points, within the boundary-layer error.
        assert!((inside.len() as f64 / 1e4 - PI / 16.0).abs() < 0.01);
        let m = particle_mass(1000.0, ball.volume(), inside.len()).unwrap();
        assert_relative_eq!(
            m * inside.len() as f64,
            1000.0 * PI / 16.0,
            max_relative = 1e-14
        );
    }

    #[test]
    fn bad_arguments_are_named() {
        let e = cubic_lattice_spacing::<1>(Vector::<1>::new(0.0), Vector::<1>::new(1.0), -1.0)
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "`dx` = -1 is outside the allowed range (0, inf)"
        );
        let e = cubic_lattice::<2>(
            Vector::<2>::new(0.0, 1.0),
            Vector::<2>::new(1.0, 1.0),
            [2, 2],
        )
        .unwrap_err();
        assert!(e.to_string().contains("axis 1"));
        let ball = Ball::<1> {
            center: Vector::<1>::new(5.0),
            radius: 0.1,
        };
        let pts = vec![Vector::<1>::new(0.0)];
        assert!(matches!(
            select(&pts, &ball, &[], "blob"),
            Err(ProblemError::EmptyRegion(_))
        ));
    }
}
