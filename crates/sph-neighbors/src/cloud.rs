//! Reproducible particle clouds for benchmarks, examples and tests of other crates: uniform
//! and clustered, each with support radii chosen for a target neighbour count.

use sph_core::{Dim, Dimension, Vector};

/// A tiny deterministic generator (SplitMix64) so that clouds are reproducible from a seed
/// without a dependency on `rand`.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator started from `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1) with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal (Box–Muller; one of the pair is discarded for simplicity).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform(); // (0, 1]: ln is finite
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// Support radius that puts `neighbours` particles, on average, within R of a point where the
/// number density is `density`: V_D R^D n = neighbours (V_D the unit-ball volume).
pub fn radius_for<const D: usize>(neighbours: f64, density: f64) -> f64
where
    Dim<D>: Dimension<D>,
{
    (neighbours / (Dim::<D>::UNIT_BALL * density)).powf(1.0 / D as f64)
}

/// `n` points uniform in the unit box [0, 1)^D, all with the radius for `neighbours`
/// neighbours (π R² n = 50 in 2-D means `neighbours = 50`).
pub fn uniform<const D: usize>(n: usize, neighbours: f64, seed: u64) -> (Vec<Vector<D>>, Vec<f64>)
where
    Dim<D>: Dimension<D>,
{
    let mut rng = SplitMix64::new(seed);
    let pos = (0..n)
        .map(|_| Vector::<D>::from_fn(|_, _| rng.uniform()))
        .collect();
    (pos, vec![radius_for::<D>(neighbours, n as f64); n])
}

/// Fraction of the particles in the uniform background of [`clustered`].
pub const CLUSTER_BACKGROUND: f64 = 0.3;
/// Number of Gaussian blobs in [`clustered`].
pub const CLUSTER_BLOBS: usize = 12;

/// `n` points in the unit box: a fraction [`CLUSTER_BACKGROUND`] uniform, the rest in
/// [`CLUSTER_BLOBS`] Gaussian blobs (centres in [0.2, 0.8]^D, σ uniform in [0.04, 0.1]; points
/// falling outside the box are redrawn). Each radius is set from the analytic mixture density
/// at the particle, so every particle expects about `neighbours` neighbours within its own R
/// while R varies by a factor of several between background and blob cores.
pub fn clustered<const D: usize>(n: usize, neighbours: f64, seed: u64) -> (Vec<Vector<D>>, Vec<f64>)
where
    Dim<D>: Dimension<D>,
{
    let mut rng = SplitMix64::new(seed);
    let blobs: Vec<(Vector<D>, f64)> = (0..CLUSTER_BLOBS)
        .map(|_| {
            let c = Vector::<D>::from_fn(|_, _| 0.2 + 0.6 * rng.uniform());
            (c, 0.04 + 0.06 * rng.uniform())
        })
        .collect();
    let n_bg = (CLUSTER_BACKGROUND * n as f64).round() as usize;
    let per_blob = (n - n_bg) as f64 / CLUSTER_BLOBS as f64;
    let mut pos = Vec::with_capacity(n);
    for k in 0..n {
        if k < n_bg {
            pos.push(Vector::<D>::from_fn(|_, _| rng.uniform()));
        } else {
            let (c, s) = blobs[(k - n_bg) % CLUSTER_BLOBS];
            loop {
                let p = Vector::<D>::from_fn(|a, _| c[a] + s * rng.normal());
                if p.iter().all(|&x| (0.0..1.0).contains(&x)) {
                    pos.push(p);
                    break;
                }
            }
        }
    }
    let two_pi_d = (std::f64::consts::TAU).powf(D as f64 / 2.0);
    let radii = pos
        .iter()
        .map(|p| {
            let mut dens = n_bg as f64;
            for (c, s) in &blobs {
                let r2 = (p - c).norm_squared();
                dens += per_blob * (-0.5 * r2 / (s * s)).exp() / (two_pi_d * s.powi(D as i32));
            }
            radius_for::<D>(neighbours, dens)
        })
        .collect();
    (pos, radii)
}
