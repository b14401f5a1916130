//! The diagnostics of a `[setup]` problem, sampled during a run into `DIR/diagnostics.csv`
//! (header `t,<name>...`, one row per sample; docs/output.md).

use crate::setup::ResolvedSetup;
use sph_analysis as an;
use sph_core::{MaterialId, Particles, Vector};
use sph_io::scene::{Scene, SetupSpec};

/// What a problem measures (validation.md §4–§7).
#[derive(Debug, Clone, PartialEq)]
pub enum ProblemDiagnostics {
    /// Kelvin–Helmholtz: McNally mode amplitude, vertical kinetic energy.
    KelvinHelmholtz,
    /// Rayleigh–Taylor: spike and bubble heights, the λ = width mode of v_y at the interface,
    /// max |v_y|.
    RayleighTaylor {
        /// The heavy material.
        heavy: MaterialId,
        /// Interface height.
        interface: f64,
        /// Box width (the seeded wavelength).
        width: f64,
    },
    /// Blob: cloud mass fraction, x-extent and RMS radius of the blob material.
    Blob {
        /// The blob material.
        blob: MaterialId,
        /// Initial blob density.
        rho_blob: f64,
        /// Wind specific energy.
        u_ext: f64,
        /// Initial blob mass.
        initial_mass: f64,
    },
    /// Water column: centroid, extent, front pressure, water mass, air particles enclosed by
    /// water.
    WaterColumn {
        /// The water material.
        water: MaterialId,
        /// Water lattice spacing.
        spacing: f64,
        /// Column radius.
        radius: f64,
    },
}

impl ProblemDiagnostics {
    /// The diagnostics of the scene's `[setup]`, if any.
    pub fn for_scene(scene: &Scene, setup: &ResolvedSetup) -> Option<Self> {
        let spec = scene.setup.as_ref()?;
        let s = &setup.setup;
        Some(match spec {
            SetupSpec::KhMcnally(_) | SetupSpec::KhSharp(_) => Self::KelvinHelmholtz,
            SetupSpec::RayleighTaylor(_) => Self::RayleighTaylor {
                heavy: setup.materials[0],
                interface: 0.5 * (s.lo.y + s.hi.y),
                width: s.hi.x - s.lo.x,
            },
            SetupSpec::Blob(_) => {
                let blob: Vec<_> = s.particles.iter().filter(|p| p.slot == 1).collect();
                let (k, _) = s.particles.iter().enumerate().find(|(_, p)| p.slot == 0)?;
                Self::Blob {
                    blob: setup.materials[1],
                    rho_blob: blob.first()?.rho,
                    u_ext: setup.u[k],
                    // Summed as the fraction's numerator is, independent of the order.
                    initial_mass: an::order_free_sum(blob.iter().map(|p| p.mass)),
                }
            }
            SetupSpec::ShockWaterColumn(w) => Self::WaterColumn {
                water: setup.materials[1],
                spacing: w.radius / w.n_radius as f64,
                radius: w.radius,
            },
        })
    }

    /// Column names (after `t`).
    pub fn names(&self) -> &'static [&'static str] {
        match self {
            Self::KelvinHelmholtz => &["mode_amplitude", "vertical_kinetic_energy"],
            Self::RayleighTaylor { .. } => &["spike_y", "bubble_y", "vy_mode", "max_abs_vy"],
            Self::Blob { .. } => &["cloud_fraction", "blob_extent_x", "blob_rms_radius"],
            Self::WaterColumn { .. } => &[
                "centroid_x",
                "centroid_y",
                "extent_x",
                "extent_y",
                "front_pressure",
                "water_mass",
                "air_inside_water",
            ],
        }
    }

    /// One sample of the real particles (2-D) with their pressures.
    pub fn sample<const D: usize>(
        &self,
        p: &Particles<D>,
        pressure: &[f64],
    ) -> Result<Vec<f64>, String> {
        let pos: Vec<Vector<2>> = p.pos().iter().map(|x| to_2d(x.as_slice())).collect();
        let vel: Vec<Vector<2>> = p.vel().iter().map(|v| to_2d(v.as_slice())).collect();
        let volume: Vec<f64> = p.mass().iter().zip(p.rho()).map(|(m, r)| m / r).collect();
        let mat = p.material();
        let e = |e: an::AnalysisError| e.to_string();
        Ok(match self {
            Self::KelvinHelmholtz => vec![
                an::kh_mode_amplitude(&pos, &vel, &volume).map_err(e)?,
                an::vertical_kinetic_energy(p.mass(), &vel),
            ],
            Self::RayleighTaylor {
                heavy,
                interface,
                width,
            } => {
                let is_heavy: Vec<bool> = mat.iter().map(|m| m == heavy).collect();
                let (spike, bubble) = an::rt_fronts(&pos, &is_heavy).map_err(e)?;
                let mode = an::interface_mode_amplitude(&pos, &vel, &volume, *width, *interface)
                    .map_err(e)?;
                let vmax = vel.iter().map(|v| v.y.abs()).fold(0.0, f64::max);
                vec![spike, bubble, mode, vmax]
            }
            Self::Blob {
                blob,
                rho_blob,
                u_ext,
                initial_mass,
            } => {
                let is_blob: Vec<bool> = mat.iter().map(|m| m == blob).collect();
                // Disruption measured without reference to mixing: the blob material's
                // x-extent and mass-weighted RMS distance from its centroid (an immiscible
                // formulation keeps fragments dense and cold, which the cloud fraction
                // counts as intact). Periodic wrap is ignored: runs end before the blob
                // material crosses the box edge at x = 40.
                let (c, lo, hi) = an::centroid_and_extent(&pos, p.mass(), &is_blob).map_err(e)?;
                let (mut m2, mut mt) = (0.0, 0.0);
                for i in 0..pos.len() {
                    if is_blob[i] {
                        m2 += p.mass()[i] * (pos[i] - c).norm_squared();
                        mt += p.mass()[i];
                    }
                }
                vec![
                    an::cloud_mass_fraction(
                        p.mass(),
                        p.rho(),
                        p.u(),
                        &is_blob,
                        *rho_blob,
                        *u_ext,
                        *initial_mass,
                        (0.64, 0.9),
                    )
                    .map_err(e)?,
                    hi.x - lo.x,
                    (m2 / mt).sqrt(),
                ]
            }
            Self::WaterColumn {
                water,
                spacing,
                radius,
            } => {
                let is_water: Vec<bool> = mat.iter().map(|m| m == water).collect();
                let (c, lo, hi) = an::centroid_and_extent(&pos, p.mass(), &is_water).map_err(e)?;
                // Two water spacings deep, a quarter radius either side of the axis.
                let front = an::front_pressure(
                    &pos,
                    pressure,
                    &is_water,
                    2.0 * spacing,
                    (0.0, 0.25 * radius),
                )
                .map_err(e)?;
                let mass: f64 = (0..is_water.len())
                    .filter(|&i| is_water[i])
                    .map(|i| p.mass()[i])
                    .sum();
                // Air enclosed by water within two water spacings (should stay 0).
                let is_air: Vec<bool> = is_water.iter().map(|w| !w).collect();
                let inside = an::enclosed_count(&pos, &is_water, &is_air, 2.0 * spacing);
                vec![
                    c.x,
                    c.y,
                    hi.x - lo.x,
                    hi.y - lo.y,
                    front,
                    mass,
                    inside as f64,
                ]
            }
        })
    }
}

fn to_2d(x: &[f64]) -> Vector<2> {
    Vector::<2>::new(x[0], x.get(1).copied().unwrap_or(0.0))
}

/// Write `rows` (each `[t, values...]`) under the header `t,<names>` to `path`, atomically.
pub fn write_diagnostics_csv(
    path: &std::path::Path,
    names: &[&str],
    rows: &[Vec<f64>],
) -> Result<(), sph_io::IoError> {
    sph_io::atomic_write(path, |w| {
        use std::io::Write;
        write!(w, "t")?;
        for n in names {
            write!(w, ",{n}")?;
        }
        writeln!(w)?;
        for r in rows {
            let line: Vec<String> = r.iter().map(|v| format!("{v:e}")).collect();
            writeln!(w, "{}", line.join(","))?;
        }
        Ok(())
    })
}
