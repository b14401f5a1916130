//! `[setup]` scenes: the built-in 2-D problems of `sph_problems::setups` turned into
//! particles, domain, boundaries and gravity, with the EOS supplying what the geometry
//! builders cannot (specific energy from pressure, the wind's sound speed for a Mach number,
//! the post-shock air state from the normal-shock relations).

use crate::RunError;
use fsisph_hydro::Materials;
use sph_analysis::{GasState, normal_shock};
use sph_core::MaterialId;
use sph_eos::EquationOfState;
use sph_io::scene::{Scene, SetupSpec};
use sph_problems::{Blob, KhMcnally, KhSharp, RayleighTaylor, Setup, ShockWaterColumn};

/// A built set-up with its material slots resolved to scene materials.
#[derive(Debug, Clone)]
pub struct ResolvedSetup {
    /// The geometry and state.
    pub setup: Setup,
    /// Scene material of each slot.
    pub materials: Vec<MaterialId>,
    /// Specific internal energy of each particle (from its material's EOS).
    pub u: Vec<f64>,
    /// Specific internal energy of the inflow state, if any.
    pub inflow_u: Option<f64>,
}

fn err(file: &str, key: &str, message: impl Into<String>) -> RunError {
    RunError::Setup {
        file: file.to_string(),
        key: key.to_string(),
        message: message.into(),
    }
}

fn eos_of<'a>(
    materials: &'a Materials,
    names: &[String],
    slot: usize,
    file: &str,
) -> Result<(MaterialId, &'a dyn EquationOfState), RunError> {
    let key = format!("setup.materials.{slot}");
    let name = names
        .get(slot)
        .ok_or_else(|| err(file, "setup.materials", "needs 2 material names"))?;
    let id = materials.by_name(name).ok_or_else(|| {
        err(
            file,
            &key,
            format!("`{name}` is not a material of this scene"),
        )
    })?;
    let m = materials
        .get(id)
        .map_err(|e| err(file, &key, e.to_string()))?;
    Ok((id, m.eos.as_ref()))
}

/// Build the scene's `[setup]`, or `None` when it has none.
pub fn resolve_setup(
    scene: &Scene,
    materials: &Materials,
    file: &str,
) -> Result<Option<ResolvedSetup>, RunError> {
    let Some(spec) = &scene.setup else {
        return Ok(None);
    };
    let names = spec.materials();
    let (id0, eos0) = eos_of(materials, names, 0, file)?;
    let (id1, eos1) = eos_of(materials, names, 1, file)?;
    let geometry = |e: sph_problems::ProblemError| err(file, "setup", e.to_string());
    let mut inflow_u = None;
    let setup = match spec {
        SetupSpec::KhMcnally(k) => KhMcnally {
            n: k.n,
            amplitude: k.amplitude,
            rho_outer: k.rho_outer,
            rho_inner: k.rho_inner,
            speed: k.speed,
            pressure: k.pressure,
            ..KhMcnally::default()
        }
        .build()
        .map_err(geometry)?,
        SetupSpec::KhSharp(k) => KhSharp {
            n: k.n,
            amplitude: k.amplitude,
            rho_outer: k.rho_outer,
            rho_inner: k.rho_inner,
            speed: k.speed,
            pressure: k.pressure,
        }
        .build()
        .map_err(geometry)?,
        SetupSpec::RayleighTaylor(r) => RayleighTaylor {
            nx: r.nx,
            ny: r.ny,
            amplitude: r.amplitude,
            rho_heavy: r.rho_heavy,
            rho_light: r.rho_light,
            pressure: r.pressure,
            g: r.g,
            ..RayleighTaylor::default()
        }
        .build()
        .map_err(geometry)?,
        SetupSpec::Blob(b) => {
            // Wind speed = Mach × the wind's sound speed at ρ = 1, P = 1.
            let probe = Blob::paper(b.nx, b.ny, 0.0);
            let u = eos0
                .specific_energy(probe.rho_wind, probe.pressure)
                .map_err(|e| err(file, "setup.materials.0", e.to_string()))?;
            let c = eos0.sound_speed_squared(probe.rho_wind, u).sqrt();
            Blob {
                chi: b.chi,
                wind_speed: b.mach * c,
                ..probe
            }
            .build()
            .map_err(geometry)?
        }
        SetupSpec::ShockWaterColumn(w) => {
            // Post-shock air from the normal-shock relations with the air EOS's γ at the
            // pre-shock state (exact for a gamma-law gas, validation.md §7.2).
            let u1 = eos0
                .specific_energy(w.rho_air, w.pressure)
                .map_err(|e| err(file, "setup.materials.0", e.to_string()))?;
            let gamma = eos0.gamma_effective(w.rho_air, u1);
            let pre = GasState::ideal(w.rho_air, 0.0, w.pressure, gamma)
                .map_err(|e| err(file, "setup.rho_air", e.to_string()))?;
            let shock =
                normal_shock(&pre, w.mach).map_err(|e| err(file, "setup.mach", e.to_string()))?;
            let s = ShockWaterColumn {
                n_radius: w.n_radius,
                radius: w.radius,
                rho_water: w.rho_water,
                rho_air: w.rho_air,
                pressure: w.pressure,
                shocked_rho: shock.rho,
                shocked_pressure: shock.p,
                shocked_speed: shock.u,
                shock_x: -1.5 * w.radius,
            }
            .build()
            .map_err(geometry)?;
            inflow_u = Some(
                eos0.specific_energy(shock.rho, shock.p)
                    .map_err(|e| err(file, "setup.mach", e.to_string()))?,
            );
            s
        }
    };
    let eos = [eos0, eos1];
    let u = setup
        .particles
        .iter()
        .map(|p| {
            eos[p.slot].specific_energy(p.rho, p.pressure).map_err(|e| {
                err(
                    file,
                    &format!("setup.materials.{}", p.slot),
                    format!(
                        "the EOS cannot reach P = {} at ρ = {}: {e}",
                        p.pressure, p.rho
                    ),
                )
            })
        })
        .collect::<Result<Vec<f64>, RunError>>()?;
    Ok(Some(ResolvedSetup {
        setup,
        materials: vec![id0, id1],
        u,
        inflow_u,
    }))
}
