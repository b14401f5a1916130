//! Exact solution of the one-dimensional Riemann problem for two (possibly different)
//! stiffened gases, after Toro (2009) ch. 4 (validation.md §1.1).
//!
//! Each side has its own equation of state `P = (γ−1)ρe − γP∞`; a gamma-law gas is
//! `P∞ = 0`. The stiffened-gas Riemann problem is the ideal-gas one written in the shifted
//! pressure `π = p + P∞` of each side: the Hugoniot `e₂ − e₁ = ½(p₁+p₂)(τ₁−τ₂)` loses its
//! `P∞` terms when expressed in π, the isentrope is `π/ρ^γ = const`, `c² = γπ/ρ`, and
//! pressure differences are equal to π differences. So every formula below is Toro's with
//! `p → p + P∞`, per side.

use crate::error::{AnalysisError, check};
use serde::{Deserialize, Serialize};

/// Tolerance on the relative change of the star pressure in the Newton iteration
/// (validation.md §1.1 asks for 1e-12 instead of Toro's 1e-6).
pub const PRESSURE_TOLERANCE: f64 = 1e-12;

/// Iteration limit of the star-pressure solve (Newton with bisection fallback; the
/// bisection alone needs < 60 halvings per factor 2^60 of bracket reduction).
const MAX_ITERATIONS: usize = 500;

/// A stiffened-gas equation of state `P = (γ−1)ρe − γP∞` (gamma-law for `P∞ = 0`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StiffenedGas {
    /// Ratio of specific heats γ (> 1).
    pub gamma: f64,
    /// Stiffening pressure P∞ (≥ 0), in pressure units.
    pub p_inf: f64,
}

impl StiffenedGas {
    /// A stiffened gas; `gamma` must be finite and > 1, `p_inf` finite and ≥ 0.
    pub fn new(gamma: f64, p_inf: f64) -> Result<Self, AnalysisError> {
        check("gamma", gamma, "(1, inf)", |g| g > 1.0)?;
        check("p_inf", p_inf, "[0, inf)", |p| p >= 0.0)?;
        Ok(Self { gamma, p_inf })
    }

    /// A gamma-law (ideal) gas, `P∞ = 0`.
    pub fn ideal(gamma: f64) -> Result<Self, AnalysisError> {
        Self::new(gamma, 0.0)
    }

    /// Sound speed `c = sqrt(γ(p + P∞)/ρ)` (validation.md §1.1, §7.2 with the minus sign
    /// in the energy form).
    pub fn sound_speed(&self, rho: f64, p: f64) -> f64 {
        (self.gamma * (p + self.p_inf) / rho).sqrt()
    }

    /// Specific internal energy `e = (p + γP∞)/((γ−1)ρ)`, the inverse of the EOS.
    pub fn specific_energy(&self, rho: f64, p: f64) -> f64 {
        (p + self.gamma * self.p_inf) / ((self.gamma - 1.0) * rho)
    }
}

/// One constant initial state of a Riemann problem, with its material.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GasState {
    /// Density (> 0).
    pub rho: f64,
    /// Velocity (finite).
    pub u: f64,
    /// Pressure (finite, with p + P∞ > 0).
    pub p: f64,
    /// Equation of state of this side.
    pub eos: StiffenedGas,
}

impl GasState {
    /// A validated state: ρ > 0, u finite, p + P∞ > 0, and a valid EOS.
    pub fn new(rho: f64, u: f64, p: f64, eos: StiffenedGas) -> Result<Self, AnalysisError> {
        check("rho", rho, "(0, inf)", |r| r > 0.0)?;
        check("u", u, "(-inf, inf)", |_| true)?;
        check("p", p, "p + p_inf > 0", |p| p + eos.p_inf > 0.0)?;
        let eos = StiffenedGas::new(eos.gamma, eos.p_inf)?;
        Ok(Self { rho, u, p, eos })
    }

    /// A validated gamma-law state.
    pub fn ideal(rho: f64, u: f64, p: f64, gamma: f64) -> Result<Self, AnalysisError> {
        Self::new(rho, u, p, StiffenedGas::ideal(gamma)?)
    }

    /// Sound speed of this state.
    pub fn sound_speed(&self) -> f64 {
        self.eos.sound_speed(self.rho, self.p)
    }

    /// Specific internal energy of this state.
    pub fn specific_energy(&self) -> f64 {
        self.eos.specific_energy(self.rho, self.p)
    }

    /// Shifted pressure π = p + P∞.
    fn pi(&self) -> f64 {
        self.p + self.eos.p_inf
    }
}

/// The wave on one side of the contact.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Wave {
    /// A shock moving at `speed`.
    Shock {
        /// Shock speed S_L or S_R.
        speed: f64,
    },
    /// A centred rarefaction fan between `head` (the characteristic bounding the undisturbed
    /// state) and `tail` (the one bounding the star region).
    Rarefaction {
        /// Head speed (u_L − c_L on the left, u_R + c_R on the right).
        head: f64,
        /// Tail speed (u* − c*_L on the left, u* + c*_R on the right).
        tail: f64,
    },
}

impl Wave {
    /// True for a shock.
    pub fn is_shock(&self) -> bool {
        matches!(self, Wave::Shock { .. })
    }
}

/// The primitive state at one point of the self-similar solution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Density.
    pub rho: f64,
    /// Velocity.
    pub u: f64,
    /// Pressure.
    pub p: f64,
    /// Specific internal energy from the EOS of the material at that point.
    pub e: f64,
}

/// The exact solution of a Riemann problem: star state and wave pattern.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RiemannSolution {
    /// Left initial state.
    pub left: GasState,
    /// Right initial state.
    pub right: GasState,
    /// Star pressure p* (may be negative, i.e. tension, for stiffened gases).
    pub p_star: f64,
    /// p* + P∞_L, computed without rounding through p* (near cavitation it can be far
    /// below the resolution of p*).
    pub pi_star_left: f64,
    /// p* + P∞_R, likewise.
    pub pi_star_right: f64,
    /// Star (contact) velocity u*.
    pub u_star: f64,
    /// Density between the left wave and the contact.
    pub rho_star_left: f64,
    /// Density between the contact and the right wave.
    pub rho_star_right: f64,
    /// Left wave.
    pub left_wave: Wave,
    /// Right wave.
    pub right_wave: Wave,
    /// Star-pressure iterations used.
    pub iterations: usize,
}

/// Toro's pressure function f_K(p) of one side and its derivative (Toro eqs. 4.6–4.7,
/// 4.37; validation.md §1.1), in shifted pressures π = p + P∞.
///
/// The star pressure solves `f_L(p) + f_R(p) + (u_R − u_L) = 0`. Requires p + P∞ ≥ 0.
pub fn pressure_function(side: &GasState, p: f64) -> (f64, f64) {
    shifted_pressure_function(side, p + side.eos.p_inf)
}

/// [`pressure_function`] of the shifted pressure π = p + P∞ of this side. Near cavitation
/// p* + P∞ can be far below the resolution of p* itself, so the solver works with π.
pub fn shifted_pressure_function(side: &GasState, pi: f64) -> (f64, f64) {
    let g = side.eos.gamma;
    let pik = side.pi();
    if pi > pik {
        // Shock branch.
        let a = 2.0 / ((g + 1.0) * side.rho);
        let b = (g - 1.0) / (g + 1.0) * pik;
        let q = (a / (pi + b)).sqrt();
        let f = (pi - pik) * q;
        let df = q * (1.0 - 0.5 * (pi - pik) / (b + pi));
        (f, df)
    } else {
        // Rarefaction branch.
        let c = side.sound_speed();
        let z = (g - 1.0) / (2.0 * g);
        let ratio = pi / pik;
        let f = 2.0 * c / (g - 1.0) * (ratio.powf(z) - 1.0);
        let df = if pi > 0.0 {
            ratio.powf(-(g + 1.0) / (2.0 * g)) / (side.rho * c)
        } else {
            f64::INFINITY
        };
        (f, df)
    }
}

/// Initial guess for p* (validation.md §1.1, Toro's adaptive "ANRS" choice of §9.5.1),
/// written in shifted pressures. It needs one γ and one P∞; for two different materials the
/// acoustic (impedance-weighted PVRS) guess is used and the bracketing makes the solve
/// robust regardless.
fn initial_guess(l: &GasState, r: &GasState) -> f64 {
    let (cl, cr) = (l.sound_speed(), r.sound_speed());
    let du = r.u - l.u;
    if l.eos != r.eos {
        let (zl, zr) = (l.rho * cl, r.rho * cr);
        return (zr * l.p + zl * r.p - zl * zr * du) / (zl + zr);
    }
    let g = l.eos.gamma;
    let pinf = l.eos.p_inf;
    let (pl, pr) = (l.pi(), r.pi());
    let p_pv = 0.5 * (pl + pr) - 0.125 * du * (l.rho + r.rho) * (cl + cr);
    let (pmin, pmax) = (pl.min(pr), pl.max(pr));
    let pi = if pmax / pmin <= 2.0 && (pmin..=pmax).contains(&p_pv) {
        p_pv
    } else if p_pv < pmin {
        // Two-rarefaction approximation.
        let z = (g - 1.0) / (2.0 * g);
        ((cl + cr - 0.5 * (g - 1.0) * du) / (cl / pl.powf(z) + cr / pr.powf(z))).powf(1.0 / z)
    } else {
        // Two-shock approximation.
        let p_hat = p_pv.max(0.0);
        let gk = |s: &GasState, pk: f64| {
            let a = 2.0 / ((g + 1.0) * s.rho);
            let b = (g - 1.0) / (g + 1.0) * pk;
            (a / (p_hat + b)).sqrt()
        };
        let (gl, gr) = (gk(l, pl), gk(r, pr));
        (gl * pl + gr * pr - du) / (gl + gr)
    };
    pi - pinf
}

/// Solve the Riemann problem with `left` on x < x0 and `right` on x > x0.
///
/// The unknown is `q = p* − p_min > 0`. Newton's method runs in `ln q`, starting from the
/// adaptive initial guess. It is safeguarded by a bracket `[q_lo, q_hi]` with
/// `f(q_lo) < 0 < f(q_hi)` (f increases monotonically), and a Newton step that leaves the
/// bracket is replaced by bisection. It has converged when the relative change of q is
/// below [`PRESSURE_TOLERANCE`]. Working in ln q keeps the convergence fast near
/// cavitation, where f ∝ q^((γ−1)/(2γ)) is extremely steep for γ → 1 and Newton in p
/// crawls. It also keeps p* + P∞ of each side at full precision
/// ([`RiemannSolution::pi_star_left`]).
///
/// Vacuum: the lowest admissible pressure is `p_min = −min(P∞_L, P∞_R)` (0 for gamma-law
/// gases), where the material with the smaller P∞ has expanded to zero density. If
/// `f(p_min) ≥ 0` no star state exists above it and the fans separate with a vacuum between
/// them; this is reported as [`AnalysisError::Vacuum`]. For gamma-law gases the condition
/// reduces to the pressure-positivity condition `2c_L/(γ_L−1) + 2c_R/(γ_R−1) ≤ u_R − u_L`
/// (Toro eq. 4.40).
pub fn solve(left: &GasState, right: &GasState) -> Result<RiemannSolution, AnalysisError> {
    let l = GasState::new(left.rho, left.u, left.p, left.eos)?;
    let r = GasState::new(right.rho, right.u, right.p, right.eos)?;
    let du = r.u - l.u;
    // Unknown q = p − p_min > 0, so that each side's π = q + (P∞_K − P∞_min) keeps full
    // relative precision even when the star state is at the edge of cavitation.
    let pinf_min = l.eos.p_inf.min(r.eos.p_inf);
    let p_min = -pinf_min;
    let (dl, dr) = (l.eos.p_inf - pinf_min, r.eos.p_inf - pinf_min);
    let f = |q: f64| {
        let (fl, dfl) = shifted_pressure_function(&l, q + dl);
        let (fr, dfr) = shifted_pressure_function(&r, q + dr);
        (fl + fr + du, dfl + dfr)
    };

    let f_min = f(0.0).0;
    if f_min >= 0.0 {
        return Err(AnalysisError::Vacuum {
            delta_u: du,
            critical_delta_u: du - f_min,
            p_min,
        });
    }

    // Upper bracket: start at the larger initial pressure (max(p_L, p_R) > p_min always)
    // and double q until f changes sign.
    let mut lo = 0.0;
    let mut hi = (l.pi() - dl).max(r.pi() - dr);
    let mut it = 0;
    while f(hi).0 < 0.0 {
        lo = hi;
        hi *= 2.0;
        it += 1;
        if it > 2100 || !hi.is_finite() {
            return Err(AnalysisError::NoConvergence {
                what: "Riemann star-pressure bracketing",
                iterations: it,
            });
        }
    }
    if lo == 0.0 {
        lo = f64::MIN_POSITIVE;
    }

    // Newton in s = ln q. f is increasing and concave in q, and ~q^z (z = (γ−1)/(2γ) small
    // for γ → 1) near cavitation, where Newton in q itself crawls; in ln q the function is
    // convex for both branches, so the iteration converges from either side.
    let mut iterations = 0;
    let q = if f(lo).0 >= 0.0 {
        // Root below the smallest normal number: the star state is cavitating to within
        // the floating-point range; report the limit.
        lo
    } else {
        let (mut slo, mut shi) = (lo.ln(), hi.ln());
        let guess = initial_guess(&l, &r) - p_min;
        let mut s = if guess.is_finite() && guess > lo && guess < hi {
            guess.ln()
        } else {
            0.5 * (slo + shi)
        };
        loop {
            iterations += 1;
            let q = s.exp();
            let (fq, dfq) = f(q);
            if fq == 0.0 {
                break q;
            }
            if fq < 0.0 {
                slo = s;
            } else {
                shi = s;
            }
            let newton = s - fq / (dfq * q);
            // validation.md §1.1 stopping rule 2|Δp|/(p_new + p_old) < TOL, on q, tested on
            // the Newton step before the bracket safeguard: a converged step may round onto
            // the bracket end it came from and must not be mistaken for a wild one.
            if newton.is_finite() {
                let q_newton = newton.clamp(slo, shi).exp();
                if 2.0 * (q_newton - q).abs() <= PRESSURE_TOLERANCE * (q_newton + q) {
                    break q_newton;
                }
            }
            let s_new = if newton.is_finite() && newton > slo && newton < shi {
                newton
            } else {
                0.5 * (slo + shi)
            };
            if shi - slo <= 1e-15 * (1.0 + s.abs()) {
                break s_new.exp();
            }
            if iterations >= MAX_ITERATIONS {
                return Err(AnalysisError::NoConvergence {
                    what: "Riemann star pressure",
                    iterations,
                });
            }
            s = s_new;
        }
    };

    let (pil, pir) = (q + dl, q + dr);
    let (fl, _) = shifted_pressure_function(&l, pil);
    let (fr, _) = shifted_pressure_function(&r, pir);
    let u_star = 0.5 * (l.u + r.u) + 0.5 * (fr - fl);
    let (rho_star_left, left_wave) = star_side(&l, pil, u_star, -1.0);
    let (rho_star_right, right_wave) = star_side(&r, pir, u_star, 1.0);
    Ok(RiemannSolution {
        left: l,
        right: r,
        p_star: q + p_min,
        pi_star_left: pil,
        pi_star_right: pir,
        u_star,
        rho_star_left,
        rho_star_right,
        left_wave,
        right_wave,
        iterations,
    })
}

/// Star density and wave of one side; `sign` is −1 for the left side, +1 for the right
/// (Toro §4.4, left and mirrored right, in shifted pressures).
fn star_side(s: &GasState, pi_star: f64, u_star: f64, sign: f64) -> (f64, Wave) {
    let g = s.eos.gamma;
    let c = s.sound_speed();
    let ratio = pi_star / s.pi();
    if ratio > 1.0 {
        let gg = (g - 1.0) / (g + 1.0);
        let rho = s.rho * (ratio + gg) / (gg * ratio + 1.0);
        let speed = s.u + sign * c * ((g + 1.0) / (2.0 * g) * ratio + (g - 1.0) / (2.0 * g)).sqrt();
        (rho, Wave::Shock { speed })
    } else {
        let rho = s.rho * ratio.powf(1.0 / g);
        let c_star = c * ratio.powf((g - 1.0) / (2.0 * g));
        (
            rho,
            Wave::Rarefaction {
                head: s.u + sign * c,
                tail: u_star + sign * c_star,
            },
        )
    }
}

impl RiemannSolution {
    /// The state at similarity coordinate ξ = (x − x0)/t (Toro §4.5 sampling).
    ///
    /// States exactly on a discontinuity are given the upstream (outer) value; the
    /// contact itself belongs to the left star state.
    pub fn sample(&self, xi: f64) -> Sample {
        let (s, sign, rho_star, pi_star, wave) = if xi <= self.u_star {
            (
                &self.left,
                -1.0,
                self.rho_star_left,
                self.pi_star_left,
                self.left_wave,
            )
        } else {
            (
                &self.right,
                1.0,
                self.rho_star_right,
                self.pi_star_right,
                self.right_wave,
            )
        };
        // `outside(v)`: ξ lies beyond speed v on this side's outer side.
        let outside = |v: f64| sign * (xi - v) >= 0.0;
        let star = Sample {
            rho: rho_star,
            u: self.u_star,
            p: self.p_star,
            // e = (π + (γ−1)P∞)/((γ−1)ρ), from π to keep precision near cavitation.
            e: (pi_star + (s.eos.gamma - 1.0) * s.eos.p_inf) / ((s.eos.gamma - 1.0) * rho_star),
        };
        let initial = Sample {
            rho: s.rho,
            u: s.u,
            p: s.p,
            e: s.specific_energy(),
        };
        match wave {
            Wave::Shock { speed } => {
                if outside(speed) {
                    initial
                } else {
                    star
                }
            }
            Wave::Rarefaction { head, tail } => {
                if outside(head) {
                    initial
                } else if !outside(tail) {
                    star
                } else {
                    // Inside the fan: the outer Riemann invariant u ∓ 2c/(γ−1) is constant
                    // and ξ = u ± c on the characteristic through the origin (Toro eq. 4.56).
                    let g = s.eos.gamma;
                    let c0 = s.sound_speed();
                    let c = 2.0 / (g + 1.0) * (c0 - sign * 0.5 * (g - 1.0) * (s.u - xi));
                    let u = xi - sign * c;
                    let k = c / c0;
                    let rho = s.rho * k.powf(2.0 / (g - 1.0));
                    let p = s.pi() * k.powf(2.0 * g / (g - 1.0)) - s.eos.p_inf;
                    Sample {
                        rho,
                        u,
                        p,
                        e: s.eos.specific_energy(rho, p),
                    }
                }
            }
        }
    }

    /// The state at position `x` and time `t > 0` for an initial discontinuity at `x0`.
    pub fn sample_at(&self, x: f64, x0: f64, t: f64) -> Result<Sample, AnalysisError> {
        check("x", x, "(-inf, inf)", |_| true)?;
        check("x0", x0, "(-inf, inf)", |_| true)?;
        check("t", t, "(0, inf)", |t| t > 0.0)?;
        Ok(self.sample((x - x0) / t))
    }

    /// Mach number of a shock relative to the gas it runs into, `|S − u_K|/c_K`; `None`
    /// for a rarefaction. `right` selects the right wave.
    pub fn shock_mach(&self, right: bool) -> Option<f64> {
        let (s, w) = if right {
            (&self.right, self.right_wave)
        } else {
            (&self.left, self.left_wave)
        };
        match w {
            Wave::Shock { speed } => Some((speed - s.u).abs() / s.sound_speed()),
            Wave::Rarefaction { .. } => None,
        }
    }
}

/// Post-shock state of a normal shock running in +x into a stationary-or-moving gas.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NormalShock {
    /// Sound speed of the pre-shock gas.
    pub pre_sound_speed: f64,
    /// Lab-frame shock speed `S = u₁ + M c₁`.
    pub shock_speed: f64,
    /// Post-shock pressure.
    pub p: f64,
    /// Post-shock density.
    pub rho: f64,
    /// Post-shock lab-frame velocity.
    pub u: f64,
}

/// Normal-shock (Rankine–Hugoniot) relations: a shock of Mach number `mach ≥ 1` relative to
/// the pre-shock gas `pre`, travelling in +x (mirror the velocities for −x).
///
/// `π₂/π₁ = 1 + 2γ/(γ+1)(M²−1)`, `ρ₂/ρ₁ = (γ+1)M²/((γ−1)M²+2)`, and mass conservation
/// across the shock gives `u₂ = S − (S − u₁)ρ₁/ρ₂` (validation.md §7.2; shifted pressures
/// π = p + P∞ for a stiffened gas).
pub fn normal_shock(pre: &GasState, mach: f64) -> Result<NormalShock, AnalysisError> {
    let pre = GasState::new(pre.rho, pre.u, pre.p, pre.eos)?;
    check("mach", mach, "[1, inf)", |m| m >= 1.0)?;
    let g = pre.eos.gamma;
    let c1 = pre.sound_speed();
    let m2 = mach * mach;
    let shock_speed = pre.u + mach * c1;
    let pi2 = pre.pi() * (1.0 + 2.0 * g / (g + 1.0) * (m2 - 1.0));
    let rho = pre.rho * (g + 1.0) * m2 / ((g - 1.0) * m2 + 2.0);
    let u = shock_speed - (shock_speed - pre.u) * pre.rho / rho;
    Ok(NormalShock {
        pre_sound_speed: c1,
        shock_speed,
        p: pi2 - pre.eos.p_inf,
        rho,
        u,
    })
}
