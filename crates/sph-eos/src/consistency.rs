//! The thermodynamic-consistency check used by this crate's property tests, public so that
//! third-party EOS crates run exactly the same test (see `eos-noble-abel`).
//!
//! [`check_state`] verifies at one state: finite outputs; c² ≥ 0 and c = √c²; K = ρc²; the
//! analytic ∂P/∂ρ|_u and ∂P/∂u|_ρ against central differences; c² against
//! ∂P/∂ρ|_u + (P/ρ²)∂P/∂u|_ρ from those differences (through the EOS's [`C2Rule`]); batched
//! evaluation against the scalar methods; and the inverse u(ρ, P(ρ, u)).
//!
//! Tolerance: central differences with relative step [`DELTA`] = 1e-6 have truncation error
//! ~ δ²κ³ (κ = log-derivative scale of P, ≲ 10 for the Tillotson states the tests sample, so
//! ≲ 1e-9) and round-off ~ ε_mach/δ ≈ 2e-10, both relative to the pressure scale
//! S = |P| + ρ|∂P/∂ρ| + u_s|∂P/∂u|. [`FD_TOL`] = 1e-6 (of S/ρ for ∂/∂ρ, S/u_s for ∂/∂u) leaves
//! a margin of > 10³ over that error, while a wrong analytic term (an O(1) error in one
//! term) fails by orders of magnitude.
//!
//! ```
//! use sph_eos::consistency::{C2Rule, check_state};
//! let water = sph_eos::library::water_stiffened();
//! check_state(&water, 1000.0, 5e5, 343.0, C2Rule::MaxZero, true).unwrap();
//! ```

use crate::traits::EquationOfState;

macro_rules! ensure {
    ($cond:expr, $($fmt:tt)+) => {
        let holds: bool = $cond;
        if !holds {
            return Err(format!($($fmt)+));
        }
    };
    ($cond:expr) => {
        let holds: bool = $cond;
        if !holds {
            return Err(format!("check failed: {}", stringify!($cond)));
        }
    };
}

/// Tolerance of the finite-difference checks, relative to the pressure scale (see module docs).
pub const FD_TOL: f64 = 1e-6;
/// Relative step of the central differences.
pub const DELTA: f64 = 1e-6;

/// How an EOS turns the thermodynamic c² = ∂P/∂ρ + (P/ρ²)∂P/∂u into its reported c².
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum C2Rule {
    /// max(c², 0): the trait default, gamma-law, stiffened gas, Murnaghan, ...
    MaxZero,
    /// |c²|: Mie–Grüneisen (as the reference code).
    Abs,
    /// max(c², floor): Tillotson.
    Floor(f64),
}

impl C2Rule {
    /// Apply the rule.
    pub fn apply(self, c2: f64) -> f64 {
        match self {
            C2Rule::MaxZero => c2.max(0.0),
            C2Rule::Abs => c2.abs(),
            C2Rule::Floor(f) => c2.max(f),
        }
    }
}

/// All contract checks at one state (ρ, u), returning the first violation as a message.
///
/// `u_s` is the EOS's energy scale (for steps and tolerances near u = 0); `energy_dependent`
/// selects the inverse contract: u(ρ, P(ρ, u)) = u, or for energy-independent EOS `Ok(0.0)`
/// and an error for a different pressure.
pub fn check_state(
    eos: &dyn EquationOfState,
    rho: f64,
    u: f64,
    u_s: f64,
    rule: C2Rule,
    energy_dependent: bool,
) -> Result<(), String> {
    let p = eos.pressure(rho, u);
    let dr = eos.dp_drho(rho, u);
    let du = eos.dp_du(rho, u);
    let c2 = eos.sound_speed_squared(rho, u);
    let c = eos.sound_speed(rho, u);
    let k = eos.bulk_modulus(rho, u);
    let g = eos.gamma_effective(rho, u);
    // Finite outputs, c² ≥ 0, K = ρc².
    for (name, v) in [
        ("P", p),
        ("dP/drho", dr),
        ("dP/du", du),
        ("c2", c2),
        ("c", c),
        ("K", k),
        ("gamma_eff", g),
    ] {
        ensure!(
            v.is_finite(),
            "{} not finite at rho={} u={}: {}",
            name,
            rho,
            u,
            v
        );
    }
    ensure!(c2 >= 0.0);
    ensure!((c * c - c2).abs() <= 1e-14 * c2.max(f64::MIN_POSITIVE));
    ensure!((k - rho * c2).abs() <= 1e-15 * k.abs());

    // Analytic derivatives against central differences.
    let us = u.abs().max(u_s);
    let hr = DELTA * rho;
    let hu = DELTA * us;
    let fd_r = (eos.pressure(rho + hr, u) - eos.pressure(rho - hr, u)) / (2.0 * hr);
    let fd_u = (eos.pressure(rho, u + hu) - eos.pressure(rho, u - hu)) / (2.0 * hu);
    let s = p.abs() + rho * dr.abs() + us * du.abs();
    ensure!(
        (fd_r - dr).abs() <= FD_TOL * s / rho,
        "dP/drho: analytic {} vs FD {} at rho={} u={}",
        dr,
        fd_r,
        rho,
        u
    );
    ensure!(
        (fd_u - du).abs() <= FD_TOL * s / us,
        "dP/du: analytic {} vs FD {} at rho={} u={}",
        du,
        fd_u,
        rho,
        u
    );
    // c² = ∂P/∂ρ|_u + (P/ρ²)∂P/∂u|_ρ from the finite differences, through the EOS's rule.
    let c2_fd = rule.apply(fd_r + p / (rho * rho) * fd_u);
    let tol = FD_TOL * (s / rho + p.abs() / (rho * rho) * s / us);
    ensure!(
        (c2 - c2_fd).abs() <= tol,
        "c2 {} vs FD {} at rho={} u={}",
        c2,
        c2_fd,
        rho,
        u
    );

    // Batched path agrees with the scalar one.
    let (mut pb, mut cb) = ([0.0; 2], [0.0; 2]);
    eos.evaluate(&[rho, rho], &[u, u], &mut pb, &mut cb);
    ensure!((pb[0] - p).abs() <= 1e-14 * p.abs() && pb[1] == pb[0]);
    ensure!((cb[0] - c).abs() <= 1e-14 * c);

    // Inverse u(ρ, P(ρ, u)).
    let inv = eos.specific_energy(rho, p);
    if energy_dependent {
        let u2 = inv.map_err(|e| e.to_string())?;
        ensure!(
            (eos.pressure(rho, u2) - p).abs() <= 1e-12 * s,
            "P(rho, u(rho, P)) != P at rho={} u={} (u2={})",
            rho,
            u,
            u2
        );
        // ε = max(u, 0) EOS (Tillotson) map every u < 0 to the same state as u = 0.
        let u_want = if eos.dp_du(rho, u) == 0.0 && u < 0.0 {
            0.0
        } else {
            u
        };
        if (u2 - u_want).abs() > 1e-8 * us {
            // Only allowed where P(ρ, ·) is not injective: then, by Rolle's theorem, ∂P/∂u
            // changes sign between u and u2 (Tillotson basalt's blended region, see
            // `tillotson_pressure_is_increasing_in_u_except_basalt_blend`).
            let (a, b) = (u.min(u2), u.max(u2));
            let turns = (0..=1000).any(|i| eos.dp_du(rho, a + (b - a) * i as f64 / 1000.0) <= 0.0);
            ensure!(
                turns,
                "u {} -> {} at rho={} although P is increasing in u",
                u,
                u2,
                rho
            );
        }
    } else {
        // Energy-independent contract: any u is valid, 0 is returned; a different P is an error.
        ensure!(inv == Ok(0.0), "energy-independent inverse gave {:?}", inv);
        ensure!(eos.specific_energy(rho, p + 1e-3 * (k + p.abs())).is_err());
    }
    Ok(())
}
