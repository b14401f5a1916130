//! Ideal-h smoothing-length update (spec §5.3).
//!
//! Each evaluation measures the zeroth moment Z_i = (Σ_j f_ij |w'(q_ij)|)^{1/D} of a particle's
//! neighbours and converts it to an effective n_perh by inverting the same sum on an ideal
//! lattice. The inversion is a lookup in a table built once (a bisection per particle and
//! step would cost more than the pair loop).

use sph_core::{Dim, Dimension};
use sph_kernels::{Kernel, lattice_w_sum, n_per_h_search_range};

/// Settings of the ideal-h update.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SmoothingConfig {
    /// Target particles per smoothing length, h/Δx (Spheral's nPerh; ≈ 4 for Wendland C4).
    pub n_per_h: f64,
    /// Smallest allowed h.
    pub h_min: f64,
    /// Largest allowed h.
    pub h_max: f64,
}

impl Default for SmoothingConfig {
    fn default() -> Self {
        Self {
            n_per_h: 4.01,
            h_min: 1e-30,
            h_max: 1e30,
        }
    }
}

/// The lookup from the measured moment to the effective n_perh, and the relaxation step.
#[derive(Debug, Clone)]
pub struct IdealH {
    config: SmoothingConfig,
    /// Ascending Wsum values.
    w: Vec<f64>,
    /// The n_perh of each entry.
    n: Vec<f64>,
}

impl IdealH {
    /// Tabulate Wsum(n) for the kernel on 2048 points, geometrically spaced over the search
    /// range of spec §5.3. Wsum is increasing in n, so the table inverts by bisection + linear
    /// interpolation; the spacing ratio 1.003 keeps the interpolation error in n below 1e-5.
    pub fn new<K: Kernel<D>, const D: usize>(kernel: &K, config: SmoothingConfig) -> Self
    where
        Dim<D>: Dimension<D>,
    {
        let (lo, hi) = n_per_h_search_range(kernel.extent());
        let m = 2048;
        let ratio = (hi / lo).powf(1.0 / (m - 1) as f64);
        let mut n = Vec::with_capacity(m);
        let mut w = Vec::with_capacity(m);
        let mut x = lo;
        for _ in 0..m {
            let x_clamped = x.min(hi);
            n.push(x_clamped);
            w.push(lattice_w_sum::<K, D>(kernel, x_clamped).unwrap_or(0.0));
            x *= ratio;
        }
        // Enforce monotonicity against round-off plateaus (shell entries with w' = 0).
        for k in 1..m {
            if w[k] < w[k - 1] {
                w[k] = w[k - 1];
            }
        }
        Self { config, w, n }
    }

    /// The settings.
    pub fn config(&self) -> &SmoothingConfig {
        &self.config
    }

    /// Effective n_perh for a measured moment `z = (Σ f |w'|)^{1/D}`.
    pub fn effective_n_per_h(&self, z: f64) -> f64 {
        let w = &self.w;
        if z.is_nan() || z <= w[0] {
            return self.n[0];
        }
        let last = w.len() - 1;
        if z >= w[last] {
            return self.n[last];
        }
        let k = w.partition_point(|&x| x <= z).clamp(1, last);
        let (w0, w1) = (w[k - 1], w[k]);
        let t = if w1 > w0 { (z - w0) / (w1 - w0) } else { 0.0 };
        self.n[k - 1] + t * (self.n[k] - self.n[k - 1])
    }

    /// New h from the old one and the measured moment (spec §5.3): s = clamp(n_perh/n_i,
    /// 0.25, 4), a = 0.4(1 + s²) for s < 1 else 0.4(1 + 1/s³), h ← clamp(h(1 − a + a s)).
    pub fn relax(&self, h_old: f64, z: f64) -> f64 {
        let n_i = self.effective_n_per_h(z);
        let s = (self.config.n_per_h / n_i).clamp(0.25, 4.0);
        let a = if s < 1.0 {
            0.4 * (1.0 + s * s)
        } else {
            0.4 * (1.0 + 1.0 / (s * s * s))
        };
        (h_old * (1.0 - a + a * s)).clamp(self.config.h_min, self.config.h_max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sph_kernels::WendlandC4;

    #[test]
    fn lookup_inverts_the_lattice_sum() {
        let ideal = IdealH::new::<_, 2>(&WendlandC4, SmoothingConfig::default());
        for n in [1.5, 2.0, 3.0, 4.01, 6.0, 10.0] {
            let z = lattice_w_sum::<_, 2>(&WendlandC4, n).unwrap();
            let back = ideal.effective_n_per_h(z);
            assert!((back / n - 1.0).abs() < 1e-4, "n = {n}, back = {back}");
        }
    }

    #[test]
    fn relaxation_fixes_the_ideal_h() {
        let cfg = SmoothingConfig {
            n_per_h: 4.0,
            ..Default::default()
        };
        let ideal = IdealH::new::<_, 3>(&WendlandC4, cfg);
        // A particle whose neighbours look like an ideal lattice at exactly n_perh keeps its h;
        // one that sees too few neighbours grows, too many shrinks.
        let z = lattice_w_sum::<_, 3>(&WendlandC4, 4.0).unwrap();
        assert!((ideal.relax(0.1, z) / 0.1 - 1.0).abs() < 1e-4);
        let z_few = lattice_w_sum::<_, 3>(&WendlandC4, 3.0).unwrap();
        assert!(ideal.relax(0.1, z_few) > 0.1);
        let z_many = lattice_w_sum::<_, 3>(&WendlandC4, 5.0).unwrap();
        assert!(ideal.relax(0.1, z_many) < 0.1);
    }
}
