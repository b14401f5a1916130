//! Error norms against an exact solution, radial binning and shock-position helpers.
//!
//! Three flavours of the L1/L2/L∞ norms over a window [a, b] (docs/analysis.md §Norms):
//!
//! * [`mean_norms`]: means over the samples with x ∈ [a, b] — `Σ|e|/n`, `(Σe²/n)^½`,
//!   `max|e|` (Spheral's `Pnorm.pnorm`).
//! * [`integral_norms`]: integrals `Σ Δxᵢ|eᵢ|`, `(Σ Δxᵢ eᵢ²)^½`, `max|e|`, where Δxᵢ is the
//!   length of sample i's cell clipped to [a, b] (the form validation.md §3.2 describes).
//! * [`spheral_gridpnorm`]: what Spheral's `Pnorm.gridpnorm` actually computes with the same
//!   cells: `Σ Δxᵢ|eᵢ| / ΣΔxᵢ`, `(Σ (Δxᵢ eᵢ)²)^½ / (ΣΔxᵢ)^½`, `max|e|`.
//!
//! **Cells** (shared by the last two, identical to Spheral's `computeGridWeighting`): sort
//! all samples by x; sample j (in sorted order, n samples) owns
//! `[m_{j−1}, m_j]` with `m_j = ½(x_j + x_{j+1})`, except that the first cell starts at
//! x₀ and the last ends at x_{n−1} (no extrapolation past the outermost samples). Each cell
//! is clipped to [a, b], so a sample just outside the window still contributes the part
//! of its cell that lies inside. L∞ uses only the samples with x ∈ [a, b].

use crate::error::{AnalysisError, check};
use serde::{Deserialize, Serialize};
use sph_core::{Dim, Dimension, Vector};

/// L1, L2 and L∞ norms of an error over a window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Norms {
    /// L1 norm.
    pub l1: f64,
    /// L2 norm.
    pub l2: f64,
    /// L∞ norm (max |error| over the samples inside the window).
    pub linf: f64,
    /// Number of samples with x inside the window.
    pub count: usize,
}

/// Validate the inputs shared by all norms and return the errors `computed − exact`.
fn errors(
    x: &[f64],
    computed: &[f64],
    exact: &[f64],
    a: f64,
    b: f64,
) -> Result<Vec<f64>, AnalysisError> {
    for (name, v) in [("computed", computed), ("exact", exact)] {
        if v.len() != x.len() {
            return Err(AnalysisError::LengthMismatch {
                name,
                expected: x.len(),
                found: v.len(),
            });
        }
    }
    check("a", a, "finite", |_| true)?;
    check("b", b, "[a, inf)", |b| b >= a)?;
    for (name, v) in [("x", x), ("computed", computed), ("exact", exact)] {
        if let Some(&bad) = v.iter().find(|z| !z.is_finite()) {
            return Err(AnalysisError::InvalidParameter {
                name,
                value: bad,
                allowed: "finite entries",
            });
        }
    }
    if !x.iter().any(|&xi| xi >= a && xi <= b) {
        return Err(AnalysisError::EmptyWindow { a, b });
    }
    Ok(computed.iter().zip(exact).map(|(c, e)| c - e).collect())
}

fn linf_in_window(x: &[f64], err: &[f64], a: f64, b: f64) -> (f64, usize) {
    let mut m = 0.0f64;
    let mut n = 0;
    for (&xi, &e) in x.iter().zip(err) {
        if xi >= a && xi <= b {
            m = m.max(e.abs());
            n += 1;
        }
    }
    (m, n)
}

/// Cell lengths Δxᵢ (in the original sample order) clipped to [a, b]; see the module doc.
pub fn cell_widths(x: &[f64], a: f64, b: f64) -> Vec<f64> {
    let n = x.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| x[i].total_cmp(&x[j]).then(i.cmp(&j)));
    let clip = |v: f64| v.clamp(a, b);
    let mut w = vec![0.0; n];
    for (j, &i) in order.iter().enumerate() {
        let lo = if j == 0 {
            x[i]
        } else {
            0.5 * (x[order[j - 1]] + x[i])
        };
        let hi = if j + 1 == n {
            x[i]
        } else {
            0.5 * (x[i] + x[order[j + 1]])
        };
        w[i] = clip(hi) - clip(lo);
    }
    w
}

/// Mean norms of `computed − exact` over the samples with `x ∈ [a, b]`.
pub fn mean_norms(
    x: &[f64],
    computed: &[f64],
    exact: &[f64],
    a: f64,
    b: f64,
) -> Result<Norms, AnalysisError> {
    let err = errors(x, computed, exact, a, b)?;
    let (linf, count) = linf_in_window(x, &err, a, b);
    let inside = x.iter().zip(&err).filter(|(xi, _)| **xi >= a && **xi <= b);
    let (s1, s2) = inside.fold((0.0, 0.0), |(s1, s2), (_, e)| (s1 + e.abs(), s2 + e * e));
    let n = count as f64;
    Ok(Norms {
        l1: s1 / n,
        l2: (s2 / n).sqrt(),
        linf,
        count,
    })
}

/// Integral norms `Σ Δxᵢ|eᵢ|`, `(Σ Δxᵢ eᵢ²)^½` and `max|e|` over [a, b], with the cells of
/// the module doc. For a constant error c on samples that span [a, b] this gives
/// `L1 = |c|(b − a)`.
pub fn integral_norms(
    x: &[f64],
    computed: &[f64],
    exact: &[f64],
    a: f64,
    b: f64,
) -> Result<Norms, AnalysisError> {
    let err = errors(x, computed, exact, a, b)?;
    let (linf, count) = linf_in_window(x, &err, a, b);
    let w = cell_widths(x, a, b);
    let (s1, s2) = w.iter().zip(&err).fold((0.0, 0.0), |(s1, s2), (w, e)| {
        (s1 + w * e.abs(), s2 + w * e * e)
    });
    Ok(Norms {
        l1: s1,
        l2: s2.sqrt(),
        linf,
        count,
    })
}

/// Spheral's `Pnorm.gridpnorm` (src/SimulationControl/Pnorm.py): with the cells of the
/// module doc, `L1 = Σ wᵢ|eᵢ| / Σwᵢ` and `L2 = (Σ (wᵢ eᵢ)²)^½ / (Σwᵢ)^½` (the weight sits
/// inside the power, as in Spheral), and `L∞ = max|e|` over the window. Spheral floors Σw at
/// 1e-30; so does this. Use this one to compare with Spheral's `LnormRef` tables.
pub fn spheral_gridpnorm(
    x: &[f64],
    computed: &[f64],
    exact: &[f64],
    a: f64,
    b: f64,
) -> Result<Norms, AnalysisError> {
    let err = errors(x, computed, exact, a, b)?;
    let (linf, count) = linf_in_window(x, &err, a, b);
    let w = cell_widths(x, a, b);
    let sw = w.iter().sum::<f64>().max(1e-30);
    let (s1, s2) = w.iter().zip(&err).fold((0.0, 0.0), |(s1, s2), (w, e)| {
        (s1 + w * e.abs(), s2 + (w * e) * (w * e))
    });
    Ok(Norms {
        l1: s1 / sw,
        l2: s2.sqrt() / sw.sqrt(),
        linf,
        count,
    })
}

/// One radial bin of [`radial_bins`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RadialBin {
    /// Inner radius.
    pub r_min: f64,
    /// Outer radius.
    pub r_max: f64,
    /// Mean radius of the particles in the bin (`None` if empty).
    pub r_mean: Option<f64>,
    /// Mean value of the particles in the bin (`None` if empty).
    pub mean: Option<f64>,
    /// Number of particles in the bin.
    pub count: usize,
}

/// Distance of each position from `center`.
pub fn radii<const D: usize>(positions: &[Vector<D>], center: &Vector<D>) -> Vec<f64>
where
    Dim<D>: Dimension<D>,
{
    positions.iter().map(|p| (p - center).norm()).collect()
}

/// Radial component `v · r̂` of each velocity about `center` (0 at the centre itself).
pub fn radial_component<const D: usize>(
    positions: &[Vector<D>],
    velocities: &[Vector<D>],
    center: &Vector<D>,
) -> Result<Vec<f64>, AnalysisError>
where
    Dim<D>: Dimension<D>,
{
    if velocities.len() != positions.len() {
        return Err(AnalysisError::LengthMismatch {
            name: "velocities",
            expected: positions.len(),
            found: velocities.len(),
        });
    }
    Ok(positions
        .iter()
        .zip(velocities)
        .map(|(p, v)| {
            let d = p - center;
            let r = d.norm();
            if r > 0.0 { v.dot(&d) / r } else { 0.0 }
        })
        .collect())
}

/// Bin `values` by the distance of `positions` from `center` into `n_bins` equal-width bins
/// over [0, r_max); particles at r ≥ r_max are ignored. Each bin reports the arithmetic mean
/// of its values and radii (equal weights, as for equal-mass particles).
pub fn radial_bins<const D: usize>(
    positions: &[Vector<D>],
    values: &[f64],
    center: &Vector<D>,
    r_max: f64,
    n_bins: usize,
) -> Result<Vec<RadialBin>, AnalysisError>
where
    Dim<D>: Dimension<D>,
{
    if values.len() != positions.len() {
        return Err(AnalysisError::LengthMismatch {
            name: "values",
            expected: positions.len(),
            found: values.len(),
        });
    }
    check("r_max", r_max, "(0, inf)", |r| r > 0.0)?;
    if n_bins == 0 {
        return Err(AnalysisError::InvalidParameter {
            name: "n_bins",
            value: 0.0,
            allowed: "[1, inf)",
        });
    }
    let dr = r_max / n_bins as f64;
    let mut acc = vec![(0.0f64, 0.0f64, 0usize); n_bins];
    for (r, &v) in radii(positions, center).into_iter().zip(values) {
        if !r.is_finite() || !v.is_finite() {
            return Err(AnalysisError::InvalidParameter {
                name: if r.is_finite() { "values" } else { "positions" },
                value: if r.is_finite() { v } else { r },
                allowed: "finite entries",
            });
        }
        if r < r_max {
            let k = ((r / dr) as usize).min(n_bins - 1);
            acc[k].0 += r;
            acc[k].1 += v;
            acc[k].2 += 1;
        }
    }
    Ok(acc
        .into_iter()
        .enumerate()
        .map(|(k, (sr, sv, n))| RadialBin {
            r_min: k as f64 * dr,
            r_max: (k + 1) as f64 * dr,
            r_mean: (n > 0).then(|| sr / n as f64),
            mean: (n > 0).then(|| sv / n as f64),
            count: n,
        })
        .collect())
}

/// Which end of a profile is upstream of a shock (the undisturbed side the search starts
/// from).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Upstream {
    /// The largest x (a shock moving in +x, e.g. Sod's, or an outgoing radial shock).
    HighX,
    /// The smallest x.
    LowX,
}

/// Position of the first crossing of `level` by the profile `y(x)`, searched from the
/// upstream end, with linear interpolation between the two bracketing samples. Samples
/// need not be sorted (they are sorted by x here). Searching from upstream finds the
/// leading shock and ignores post-shock oscillations that recross the level.
pub fn first_crossing(
    x: &[f64],
    y: &[f64],
    level: f64,
    upstream: Upstream,
) -> Result<f64, AnalysisError> {
    if y.len() != x.len() {
        return Err(AnalysisError::LengthMismatch {
            name: "y",
            expected: x.len(),
            found: y.len(),
        });
    }
    check("level", level, "finite", |_| true)?;
    for (name, v) in [("x", x), ("y", y)] {
        if let Some(&bad) = v.iter().find(|z| !z.is_finite()) {
            return Err(AnalysisError::InvalidParameter {
                name,
                value: bad,
                allowed: "finite entries",
            });
        }
    }
    let mut order: Vec<usize> = (0..x.len()).collect();
    order.sort_by(|&i, &j| x[i].total_cmp(&x[j]).then(i.cmp(&j)));
    if upstream == Upstream::HighX {
        order.reverse();
    }
    for pair in order.windows(2) {
        let (i, j) = (pair[0], pair[1]);
        let (di, dj) = (y[i] - level, y[j] - level);
        if di == 0.0 {
            return Ok(x[i]);
        }
        if di * dj <= 0.0 {
            // Linear interpolation to the level between samples i and j.
            return Ok(x[i] + (x[j] - x[i]) * di / (di - dj));
        }
    }
    Err(AnalysisError::NoCrossing { level })
}

/// Position and value of the maximum of `y(x)` (first one on ties), e.g. the Sedov density
/// peak of a radially binned profile.
pub fn peak(x: &[f64], y: &[f64]) -> Result<(f64, f64), AnalysisError> {
    if y.len() != x.len() {
        return Err(AnalysisError::LengthMismatch {
            name: "y",
            expected: x.len(),
            found: y.len(),
        });
    }
    let mut best: Option<(f64, f64)> = None;
    for (&xi, &yi) in x.iter().zip(y) {
        if !xi.is_finite() || !yi.is_finite() {
            return Err(AnalysisError::InvalidParameter {
                name: "x, y",
                value: if xi.is_finite() { yi } else { xi },
                allowed: "finite entries",
            });
        }
        if best.is_none_or(|(_, b)| yi > b) {
            best = Some((xi, yi));
        }
    }
    best.ok_or(AnalysisError::EmptyWindow {
        a: f64::NEG_INFINITY,
        b: f64::INFINITY,
    })
}
