//! Diagnostics of the paper's 2-D problems (validation.md §4–§7): the Kelvin–Helmholtz mode
//! amplitude and vertical kinetic energy, Rayleigh–Taylor spike and bubble positions, the
//! blob's cloud mass fraction, the water column's centroid, extent and front pressure, and a
//! least-squares exponential growth rate for fitting linear phases.
//!
//! All functions take plain slices, sum in index order (deterministic) and report empty or
//! degenerate input as an [`AnalysisError`].

use crate::AnalysisError;
use sph_core::Vector;
use std::f64::consts::PI;

fn bad(name: &'static str, value: f64, allowed: &'static str) -> AnalysisError {
    AnalysisError::InvalidParameter {
        name,
        value,
        allowed,
    }
}

/// McNally, Lyra & Passy (2012) y-velocity mode amplitude on the unit box (validation.md
/// §4.3): with E_i = exp(−4π|y_i − 1/4|) for y_i < 1/2 and exp(−4π|(1 − y_i) − 1/4|)
/// otherwise, s = Σ w v_y sin(4πx) E, c = Σ w v_y cos(4πx) E, d = Σ w E,
/// M = 2 √((s/d)² + (c/d)²). Weights are particle volumes m/ρ. A pure seed
/// v_y = A sin(4πx) on a uniform lattice gives M = A.
pub fn kh_mode_amplitude(
    pos: &[Vector<2>],
    vel: &[Vector<2>],
    volume: &[f64],
) -> Result<f64, AnalysisError> {
    mode_projection(pos, vel, volume, 4.0 * PI, |y| {
        if y < 0.5 {
            (-4.0 * PI * (y - 0.25).abs()).exp()
        } else {
            (-4.0 * PI * ((1.0 - y) - 0.25).abs()).exp()
        }
    })
}

/// M = 2 |Σ w v_y e^{ikx} E(y)| / Σ w E(y), w the particle volumes, summed in index order.
fn mode_projection(
    pos: &[Vector<2>],
    vel: &[Vector<2>],
    volume: &[f64],
    k: f64,
    envelope: impl Fn(f64) -> f64,
) -> Result<f64, AnalysisError> {
    let n = pos.len();
    if n == 0 || vel.len() != n || volume.len() != n {
        return Err(bad(
            "particles",
            n as f64,
            "non-empty, equal-length positions, velocities and volumes",
        ));
    }
    let (mut s, mut c, mut d) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let w = volume[i] * envelope(pos[i].y);
        s += w * vel[i].y * (k * pos[i].x).sin();
        c += w * vel[i].y * (k * pos[i].x).cos();
        d += w;
    }
    if d <= 0.0 || !d.is_finite() {
        return Err(bad("volume", d, "positive total weight"));
    }
    Ok(2.0 * ((s / d).powi(2) + (c / d).powi(2)).sqrt())
}

/// Amplitude of the v_y mode of wavelength `wavelength` localised at a horizontal interface
/// `y = y_interface`: with E_i = exp(−k|y_i − y_I|) (the decay of the linear
/// incompressible eigenfunction, k = 2π/λ), M = 2 |Σ w v_y e^{ikx} E| / Σ w E. A seed
/// v_y = A sin(kx) on a lattice gives M = A; in the linear phase M grows at the mode's rate.
pub fn interface_mode_amplitude(
    pos: &[Vector<2>],
    vel: &[Vector<2>],
    volume: &[f64],
    wavelength: f64,
    y_interface: f64,
) -> Result<f64, AnalysisError> {
    if !(wavelength > 0.0 && wavelength.is_finite()) {
        return Err(bad("wavelength", wavelength, "(0, inf)"));
    }
    let k = 2.0 * PI / wavelength;
    mode_projection(pos, vel, volume, k, |y| {
        (-k * (y - y_interface).abs()).exp()
    })
}

/// Vertical kinetic energy Σ ½ m v_y² (validation.md §4.4, the sharp-KH growth measure).
pub fn vertical_kinetic_energy(mass: &[f64], vel: &[Vector<2>]) -> f64 {
    mass.iter().zip(vel).map(|(m, v)| 0.5 * m * v.y * v.y).sum()
}

/// Rayleigh–Taylor front positions: the spike (lowest heavy particle) and the bubble
/// (highest light particle), as `(spike_y, bubble_y)`.
pub fn rt_fronts(pos: &[Vector<2>], heavy: &[bool]) -> Result<(f64, f64), AnalysisError> {
    if pos.len() != heavy.len() {
        return Err(bad("heavy", heavy.len() as f64, "one flag per particle"));
    }
    let mut spike = f64::INFINITY;
    let mut bubble = f64::NEG_INFINITY;
    for (p, h) in pos.iter().zip(heavy) {
        if *h {
            spike = spike.min(p.y);
        } else {
            bubble = bubble.max(p.y);
        }
    }
    if !spike.is_finite() || !bubble.is_finite() {
        return Err(bad(
            "heavy",
            0.0,
            "at least one heavy and one light particle",
        ));
    }
    Ok((spike, bubble))
}

/// Cloud mass fraction of the blob test (validation.md §6.2): the mass of blob particles with
/// ρ > `rho_frac` ρ_blob and u < `u_frac` u_ext (summed by [`order_free_sum`]), over
/// `initial_mass`.
#[allow(clippy::too_many_arguments)]
pub fn cloud_mass_fraction(
    mass: &[f64],
    rho: &[f64],
    u: &[f64],
    is_blob: &[bool],
    rho_blob: f64,
    u_ext: f64,
    initial_mass: f64,
    (rho_frac, u_frac): (f64, f64),
) -> Result<f64, AnalysisError> {
    if !(initial_mass > 0.0 && initial_mass.is_finite()) {
        return Err(bad("initial_mass", initial_mass, "(0, inf)"));
    }
    let n = mass.len();
    if rho.len() != n || u.len() != n || is_blob.len() != n {
        return Err(bad("particles", n as f64, "equal-length fields"));
    }
    let kept = order_free_sum(
        (0..n)
            .filter(|&i| is_blob[i] && rho[i] > rho_frac * rho_blob && u[i] < u_frac * u_ext)
            .map(|i| mass[i]),
    );
    Ok(kept / initial_mass)
}

/// The sum of `values` in ascending order, so that it depends on the multiset of values only,
/// not on the order they come in (the particles' memory order changes when a simulation
/// reorders them). With `initial_mass` summed the same way, a blob that keeps every particle
/// has a cloud fraction of exactly 1.
pub fn order_free_sum(values: impl Iterator<Item = f64>) -> f64 {
    let mut v: Vec<f64> = values.collect();
    v.sort_unstable_by(f64::total_cmp);
    v.iter().sum()
}

/// Mass-weighted centroid and bounding box of the selected particles (the water column):
/// `(centroid, lo, hi)`.
pub fn centroid_and_extent(
    pos: &[Vector<2>],
    mass: &[f64],
    selected: &[bool],
) -> Result<(Vector<2>, Vector<2>, Vector<2>), AnalysisError> {
    let mut m = 0.0;
    let mut c = Vector::<2>::zeros();
    let mut lo = Vector::<2>::repeat(f64::INFINITY);
    let mut hi = Vector::<2>::repeat(f64::NEG_INFINITY);
    for i in 0..pos.len().min(mass.len()).min(selected.len()) {
        if selected[i] {
            m += mass[i];
            c += mass[i] * pos[i];
            lo = lo.inf(&pos[i]);
            hi = hi.sup(&pos[i]);
        }
    }
    if m <= 0.0 {
        return Err(bad(
            "selected",
            0.0,
            "at least one selected particle with mass",
        ));
    }
    Ok((c / m, lo, hi))
}

/// Mean pressure of the selected particles within `depth` of their most upstream (lowest x)
/// point and within `half_width` of `y_center`: the frontal (stagnation) pressure of the
/// water column, compared with the 1-D first-contact interface pressure (validation.md §7.4).
pub fn front_pressure(
    pos: &[Vector<2>],
    pressure: &[f64],
    selected: &[bool],
    depth: f64,
    (y_center, half_width): (f64, f64),
) -> Result<f64, AnalysisError> {
    let n = pos.len();
    if pressure.len() != n || selected.len() != n {
        return Err(bad("particles", n as f64, "equal-length fields"));
    }
    let x_min = (0..n)
        .filter(|&i| selected[i] && (pos[i].y - y_center).abs() <= half_width)
        .map(|i| pos[i].x)
        .fold(f64::INFINITY, f64::min);
    if !x_min.is_finite() {
        return Err(bad("selected", 0.0, "particles near the centre line"));
    }
    let (mut sum, mut k) = (0.0, 0usize);
    for i in 0..n {
        if selected[i] && (pos[i].y - y_center).abs() <= half_width && pos[i].x <= x_min + depth {
            sum += pressure[i];
            k += 1;
        }
    }
    Ok(sum / k as f64)
}

/// Number of `outer` particles enclosed by `inner` ones: an outer particle counts when the
/// inner particles within `radius` of it occupy all four quadrants around it (so a particle
/// on the boundary, with inner neighbours on one side only, does not count). The water
/// column's "no air particle inside the water" check (validation.md §7.4). Brute force over
/// the inner particles' bounding box, O(N_outer × N_inner).
pub fn enclosed_count(pos: &[Vector<2>], inner: &[bool], outer: &[bool], radius: f64) -> usize {
    let n = pos.len().min(inner.len()).min(outer.len());
    let inner_pts: Vec<Vector<2>> = (0..n).filter(|&i| inner[i]).map(|i| pos[i]).collect();
    if inner_pts.is_empty() {
        return 0;
    }
    let lo = inner_pts
        .iter()
        .fold(Vector::<2>::repeat(f64::INFINITY), |a, p| a.inf(p));
    let hi = inner_pts
        .iter()
        .fold(Vector::<2>::repeat(f64::NEG_INFINITY), |a, p| a.sup(p));
    let r2 = radius * radius;
    (0..n)
        .filter(|&i| outer[i] && !inner[i])
        .filter(|&i| {
            let x = pos[i];
            if x.x < lo.x || x.x > hi.x || x.y < lo.y || x.y > hi.y {
                return false;
            }
            let mut quadrants = 0u8;
            for p in &inner_pts {
                let d = p - x;
                if d.norm_squared() < r2 {
                    quadrants |= 1 << (usize::from(d.x >= 0.0) + 2 * usize::from(d.y >= 0.0));
                }
            }
            quadrants == 0b1111
        })
        .count()
}

/// Least-squares growth rate σ of `values ≈ a e^{σ t}` over samples with `t0 ≤ t ≤ t1`
/// (a straight-line fit of ln(value)); needs at least 3 positive samples in the window.
pub fn exponential_growth_rate(
    times: &[f64],
    values: &[f64],
    (t0, t1): (f64, f64),
) -> Result<f64, AnalysisError> {
    let pts: Vec<(f64, f64)> = times
        .iter()
        .zip(values)
        .filter(|(t, v)| **t >= t0 && **t <= t1 && **v > 0.0 && v.is_finite())
        .map(|(t, v)| (*t, v.ln()))
        .collect();
    if pts.len() < 3 {
        return Err(bad(
            "samples",
            pts.len() as f64,
            "at least 3 positive samples in the window",
        ));
    }
    let n = pts.len() as f64;
    let (st, sy) = pts.iter().fold((0.0, 0.0), |(a, b), (t, y)| (a + t, b + y));
    let (mt, my) = (st / n, sy / n);
    let (mut num, mut den) = (0.0, 0.0);
    for (t, y) in &pts {
        num += (t - mt) * (y - my);
        den += (t - mt) * (t - mt);
    }
    if den <= 0.0 {
        return Err(bad("times", den, "distinct sample times"));
    }
    Ok(num / den)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lattice(n: usize) -> Vec<Vector<2>> {
        (0..n * n)
            .map(|k| {
                Vector::<2>::new(
                    ((k % n) as f64 + 0.5) / n as f64,
                    ((k / n) as f64 + 0.5) / n as f64,
                )
            })
            .collect()
    }

    #[test]
    fn mode_amplitude_of_a_pure_seed_is_its_amplitude() {
        // Exact for a lattice: the sin² average over whole wavelengths is ½ and the cross
        // term vanishes, so M = 2·A/2 = A to round-off (1e-12).
        let pos = lattice(64);
        let vol = vec![1.0 / 4096.0; pos.len()];
        for (a, phase) in [(0.01, 0.0), (0.2, 0.7)] {
            let vel: Vec<Vector<2>> = pos
                .iter()
                .map(|p| Vector::<2>::new(0.3, a * (4.0 * PI * p.x + phase).sin()))
                .collect();
            let m = kh_mode_amplitude(&pos, &vel, &vol).unwrap();
            assert!((m - a).abs() < 1e-12 * a.max(1.0), "{m}");
        }
        // A mode of another wavelength does not register.
        let vel: Vec<Vector<2>> = pos
            .iter()
            .map(|p| Vector::<2>::new(0.0, 0.01 * (2.0 * PI * p.x).sin()))
            .collect();
        assert!(kh_mode_amplitude(&pos, &vel, &vol).unwrap() < 1e-14);
        assert!(kh_mode_amplitude(&[], &[], &[]).is_err());
        // The interface projection with λ = 1/2 sees the same seed at its amplitude.
        let vel: Vec<Vector<2>> = pos
            .iter()
            .map(|p| Vector::<2>::new(0.0, 0.03 * (4.0 * PI * p.x).sin()))
            .collect();
        let m = interface_mode_amplitude(&pos, &vel, &vol, 0.5, 0.5).unwrap();
        assert!((m - 0.03).abs() < 1e-12, "{m}");
        assert!(interface_mode_amplitude(&pos, &vel, &vol, 0.0, 0.5).is_err());
    }

    #[test]
    fn growth_rate_recovers_an_exponential() {
        let t: Vec<f64> = (0..50).map(|k| k as f64 * 0.1).collect();
        let v: Vec<f64> = t.iter().map(|t| 0.01 * (1.023 * t).exp()).collect();
        let s = exponential_growth_rate(&t, &v, (0.5, 2.0)).unwrap();
        assert!((s - 1.023).abs() < 1e-12);
        assert!(exponential_growth_rate(&t, &v, (10.0, 11.0)).is_err());
    }

    #[test]
    fn fronts_fraction_centroid_and_front_pressure() {
        let pos = vec![
            Vector::<2>::new(0.0, 1.0),
            Vector::<2>::new(0.1, 0.9),
            Vector::<2>::new(0.2, 1.2),
        ];
        let (spike, bubble) = rt_fronts(&pos, &[true, true, false]).unwrap();
        assert_eq!((spike, bubble), (0.9, 1.2));
        assert!(rt_fronts(&pos, &[true, true, true]).is_err());

        let f = cloud_mass_fraction(
            &[1.0, 2.0, 3.0],
            &[10.0, 5.0, 10.0],
            &[0.1, 0.1, 0.1],
            &[true, true, false],
            10.0,
            1.0,
            3.0,
            (0.64, 0.9),
        )
        .unwrap();
        assert!((f - 1.0 / 3.0).abs() < 1e-15);

        let (c, lo, hi) = centroid_and_extent(&pos, &[1.0, 1.0, 2.0], &[true, true, true]).unwrap();
        assert!((c.x - 0.125).abs() < 1e-15 && (c.y - 1.075).abs() < 1e-15);
        assert_eq!((lo.x, hi.y), (0.0, 1.2));
        let p = front_pressure(
            &pos,
            &[5.0, 7.0, 100.0],
            &[true, true, true],
            0.15,
            (1.0, 0.2),
        )
        .unwrap();
        assert!((p - 6.0).abs() < 1e-15);
    }

    #[test]
    fn enclosed_particles_are_counted_boundary_ones_are_not() {
        // A 10 × 10 inner lattice with one outer particle at its centre and one outside.
        let mut pos: Vec<Vector<2>> = (0..100)
            .map(|k| Vector::<2>::new((k % 10) as f64, (k / 10) as f64))
            .collect();
        let mut inner = vec![true; 100];
        pos.push(Vector::<2>::new(4.5, 4.5));
        pos.push(Vector::<2>::new(9.5, 4.5));
        inner.extend([false, false]);
        let outer: Vec<bool> = inner.iter().map(|b| !b).collect();
        assert_eq!(enclosed_count(&pos, &inner, &outer, 1.5), 1);
        assert_eq!(enclosed_count(&pos, &inner, &outer, 0.5), 0);
    }

    #[test]
    fn vertical_energy() {
        let e = vertical_kinetic_energy(&[2.0], &[Vector::<2>::new(5.0, 3.0)]);
        assert_eq!(e, 9.0);
    }

    #[test]
    fn order_free_sum_ignores_the_order() {
        // Values whose naive sums differ with the order (0.1 + 0.2 + 0.3 ≠ 0.3 + 0.2 + 0.1).
        let a = [0.1, 0.2, 0.3, 1e-17, 7.0, 1e16, -1e16];
        let mut b = a;
        b.reverse();
        assert_ne!(a.iter().sum::<f64>(), b.iter().sum::<f64>());
        assert_eq!(
            order_free_sum(a.iter().copied()).to_bits(),
            order_free_sum(b.iter().copied()).to_bits()
        );
    }
}
