//! Errors against the scene's exact solution (`[exact]`) and the exact curve of the 1-D plot.

use sph_analysis::{
    GasState, Geometry, NohSolution, RiemannSolution, SedovSolution, StiffenedGas, integral_norms,
    mean_norms, solve,
};
use sph_io::scene::{ExactSpec, NormKind};
use std::collections::BTreeMap;

/// Primitive state of an exact solution at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExactState {
    /// Density.
    pub rho: f64,
    /// Velocity (1-D: along x; otherwise radial).
    pub v: f64,
    /// Pressure.
    pub p: f64,
    /// Specific internal energy.
    pub u: f64,
}

/// An exact solution ready to sample.
#[derive(Debug, Clone)]
pub enum Exact {
    /// Riemann problem with diaphragm `x0`.
    Riemann {
        /// The solution.
        solution: Box<RiemannSolution>,
        /// Diaphragm.
        x0: f64,
    },
    /// Noh implosion about `center`.
    Noh {
        /// The solution.
        solution: NohSolution,
        /// Centre.
        center: Vec<f64>,
    },
    /// Sedov blast about `center`.
    Sedov {
        /// The solution.
        solution: SedovSolution,
        /// Centre.
        center: Vec<f64>,
    },
}

impl Exact {
    /// Set up the exact solution of `spec` in dimension `dim`.
    pub fn new(spec: &ExactSpec, dim: usize) -> Result<Self, String> {
        let e = |e: sph_analysis::AnalysisError| e.to_string();
        Ok(match spec {
            ExactSpec::Riemann {
                gamma,
                x0,
                left,
                right,
                ..
            } => {
                let side = |st: &sph_io::scene::GasStateSpec| {
                    let eos =
                        StiffenedGas::new(st.gamma.unwrap_or(*gamma), st.p_inf.unwrap_or(0.0))
                            .map_err(e)?;
                    GasState::new(st.rho, st.v, st.p, eos).map_err(e)
                };
                Exact::Riemann {
                    solution: Box::new(solve(&side(left)?, &side(right)?).map_err(e)?),
                    x0: *x0,
                }
            }
            ExactSpec::Noh {
                gamma,
                rho0,
                v0,
                center,
                ..
            } => Exact::Noh {
                solution: NohSolution::new(
                    Geometry::from_dimension(dim).map_err(e)?,
                    *gamma,
                    *rho0,
                    *v0,
                )
                .map_err(e)?,
                center: center.clone().unwrap_or_else(|| vec![0.0; dim]),
            },
            ExactSpec::Sedov {
                energy,
                rho0,
                gamma,
                center,
                ..
            } => Exact::Sedov {
                solution: SedovSolution::new(
                    Geometry::from_dimension(dim).map_err(e)?,
                    *gamma,
                    *rho0,
                    *energy,
                )
                .map_err(e)?,
                center: center.clone(),
            },
        })
    }

    /// The coordinate the solution depends on: x for a Riemann problem, |x − centre| else.
    pub fn coordinate(&self, x: &[f64]) -> f64 {
        match self {
            Exact::Riemann { .. } => x[0],
            Exact::Noh { center, .. } | Exact::Sedov { center, .. } => x
                .iter()
                .zip(center)
                .map(|(a, c)| (a - c) * (a - c))
                .sum::<f64>()
                .sqrt(),
        }
    }

    /// Unit vector along which the computed velocity is compared (x in 1-D Riemann, radial
    /// otherwise; zero at the centre).
    pub fn direction(&self, x: &[f64]) -> Vec<f64> {
        match self {
            Exact::Riemann { .. } => {
                let mut d = vec![0.0; x.len()];
                d[0] = 1.0;
                d
            }
            Exact::Noh { center, .. } | Exact::Sedov { center, .. } => {
                let r = self.coordinate(x);
                x.iter()
                    .zip(center)
                    .map(|(a, c)| if r > 0.0 { (a - c) / r } else { 0.0 })
                    .collect()
            }
        }
    }

    /// The state at coordinate `s` (see [`Exact::coordinate`]) and time `t`.
    pub fn state(&self, s: f64, t: f64) -> Result<ExactState, String> {
        let e = |e: sph_analysis::AnalysisError| e.to_string();
        Ok(match self {
            Exact::Riemann { solution, x0 } => {
                let q = solution.sample_at(s, *x0, t).map_err(e)?;
                // u from the EOS of the side the point is on (Sample::e).
                ExactState {
                    rho: q.rho,
                    v: q.u,
                    p: q.p,
                    u: q.e,
                }
            }
            Exact::Noh { solution, .. } => {
                let q = solution.state(s, t).map_err(e)?;
                ExactState {
                    rho: q.rho,
                    v: q.v,
                    p: q.p,
                    u: q.u,
                }
            }
            Exact::Sedov { solution, .. } => {
                let q = solution.state(s, t).map_err(e)?;
                ExactState {
                    rho: q.rho,
                    v: q.v,
                    p: q.p,
                    u: if q.rho > 0.0 {
                        q.p / ((solution.gamma - 1.0) * q.rho)
                    } else {
                        0.0
                    },
                }
            }
        })
    }

    /// The value of `field` (`rho`, `p`, `u`, `v`) of a state; `None` for other fields.
    pub fn field(state: &ExactState, field: &str) -> Option<f64> {
        match field {
            "rho" => Some(state.rho),
            "p" => Some(state.p),
            "u" => Some(state.u),
            "v" => Some(state.v),
            _ => None,
        }
    }
}

/// The samples the runner compares: one coordinate and the computed ρ, v (projected on
/// [`Exact::direction`]), P and u per particle.
#[derive(Debug, Clone, Default)]
pub struct Computed {
    /// Coordinate of each particle.
    pub s: Vec<f64>,
    /// Density.
    pub rho: Vec<f64>,
    /// Projected velocity.
    pub v: Vec<f64>,
    /// Pressure.
    pub p: Vec<f64>,
    /// Specific internal energy.
    pub u: Vec<f64>,
}

/// L1 errors `l1_rho`, `l1_v`, `l1_p`, `l1_u` of the computed samples at time `t` over the
/// window (default: all samples), as the mean |error| or (1-D, `norm = "integral"`)
/// Σ Δx |error| (Spheral's gridpnorm).
pub fn l1_errors(
    exact: &Exact,
    spec: &ExactSpec,
    c: &Computed,
    t: f64,
) -> Result<BTreeMap<String, f64>, String> {
    let (window, norm) = match spec {
        ExactSpec::Riemann { window, norm, .. } | ExactSpec::Noh { window, norm, .. } => {
            (*window, *norm)
        }
        ExactSpec::Sedov { window, .. } => (*window, NormKind::Mean),
    };
    // Integral norms take cells between sorted samples.
    let mut order: Vec<usize> = (0..c.s.len()).collect();
    order.sort_by(|&a, &b| c.s[a].total_cmp(&c.s[b]).then(a.cmp(&b)));
    let s: Vec<f64> = order.iter().map(|&i| c.s[i]).collect();
    let (lo, hi) = match window {
        Some([a, b]) => (a, b),
        None => (
            s.first().copied().unwrap_or(0.0),
            s.last().copied().unwrap_or(0.0),
        ),
    };
    let states: Vec<ExactState> = s
        .iter()
        .map(|&x| exact.state(x, t))
        .collect::<Result<_, _>>()?;
    let mut out = BTreeMap::new();
    for (name, comp, pick) in [
        (
            "l1_rho",
            &c.rho,
            (|q: &ExactState| q.rho) as fn(&ExactState) -> f64,
        ),
        ("l1_v", &c.v, |q: &ExactState| q.v),
        ("l1_p", &c.p, |q: &ExactState| q.p),
        ("l1_u", &c.u, |q: &ExactState| q.u),
    ] {
        let computed: Vec<f64> = order.iter().map(|&i| comp[i]).collect();
        let ex: Vec<f64> = states.iter().map(pick).collect();
        let n = match norm {
            NormKind::Mean => mean_norms(&s, &computed, &ex, lo, hi),
            NormKind::Integral => integral_norms(&s, &computed, &ex, lo, hi),
        }
        .map_err(|e| e.to_string())?;
        out.insert(name.to_string(), n.l1);
    }
    Ok(out)
}

/// The exact `field` on `n` points evenly spaced over `[a, b]` (for the 1-D plot).
pub fn curve(
    exact: &Exact,
    field: &str,
    a: f64,
    b: f64,
    t: f64,
    n: usize,
) -> Option<Vec<(f64, f64)>> {
    (0..n)
        .map(|k| {
            let x = a + (b - a) * k as f64 / (n - 1).max(1) as f64;
            let s = exact.coordinate(&[x]);
            let q = exact.state(s, t).ok()?;
            Exact::field(&q, field).map(|y| (x, y))
        })
        .collect()
}
