//! The formulation chosen by name at run time, behind one boxed trait object.

use crate::RunError;
use fsisph_hydro::{
    AnyViscosity, ClassicSph, DensitySum, Formulation, Fsisph, FsisphConfig,
    LimitedMonaghanGingold, MonaghanGingold, Psph, PsphConfig, SmoothingConfig, SphConfig,
};
use sph_core::{Dim, Dimension};
use sph_io::scene::{DensitySumSpec, FormulationName, Scene, ViscosityKind};
use sph_kernels::{Kernel, KernelKind};

/// A formulation chosen at run time. `Box<dyn Formulation<D>>` implements the trait by
/// forwarding every method (fsisph-hydro); the dynamic call happens once per pass over the
/// particles, not per pair, and each dimension compiles the driver once instead of once per
/// formulation × kernel × viscosity.
pub type DynFormulation<const D: usize> = Box<dyn Formulation<D>>;

/// The scene's artificial viscosity (`[viscosity]`).
pub fn viscosity(scene: &Scene) -> AnyViscosity {
    let v = &scene.viscosity;
    let base = MonaghanGingold {
        c_l: v.c_l,
        c_q: v.c_q,
        balsara: v.balsara,
        epsilon2: v.epsilon2,
    };
    match v.kind {
        ViscosityKind::MonaghanGingold => AnyViscosity::MonaghanGingold(base),
        ViscosityKind::Limited => {
            AnyViscosity::Limited(LimitedMonaghanGingold::new(base, scene.kernel.n_per_h))
        }
    }
}

/// Build the formulation the scene names (`scene.formulation`): classic SPH, PSPH or FSISPH,
/// all over the scene's kernel and viscosity. This is the one place a formulation is added.
pub fn build_formulation<const D: usize>(
    scene: &Scene,
    file: &str,
) -> Result<DynFormulation<D>, RunError>
where
    Dim<D>: Dimension<D>,
    KernelKind: Kernel<D>,
{
    let smoothing = SmoothingConfig {
        n_per_h: scene.kernel.n_per_h,
        h_min: scene.kernel.h_min,
        h_max: scene.kernel.h_max.min(periodic_h_cap(
            scene,
            Kernel::<D>::extent(&scene.kernel.kind),
        )),
    };
    let density_sum = match scene.sph.density_sum {
        DensitySumSpec::Scatter => DensitySum::Scatter,
        DensitySumSpec::Gather => DensitySum::Gather,
    };
    match scene.scene.formulation {
        FormulationName::Sph => {
            let cfg = SphConfig {
                grad_h: scene.sph.grad_h,
                xsph: scene.sph.xsph,
                density_sum,
                smoothing,
                pair_cache: scene
                    .sph
                    .pair_cache
                    .unwrap_or(SphConfig::default().pair_cache),
                own_mass_across_materials: scene.sph.own_mass_across_materials,
            };
            let sph = ClassicSph::<D, KernelKind, AnyViscosity>::new(
                scene.kernel.kind,
                viscosity(scene),
                cfg,
            );
            Ok(Box::new(sph))
        }
        FormulationName::Psph => {
            let psph = Psph::<D, KernelKind, AnyViscosity>::new(
                scene.kernel.kind,
                viscosity(scene),
                PsphConfig {
                    smoothing,
                    density_sum,
                    pair_cache: scene
                        .sph
                        .pair_cache
                        .unwrap_or(PsphConfig::default().pair_cache),
                },
            );
            Ok(Box::new(psph))
        }
        FormulationName::Fsisph => {
            let mut cfg = fsisph_config(scene, file)?;
            cfg.smoothing = smoothing;
            let f = Fsisph::<D, KernelKind, AnyViscosity>::new(
                scene.kernel.kind,
                viscosity(scene),
                cfg,
            )
            .map_err(|e| RunError::Setup {
                file: file.to_string(),
                key: "fsisph".to_string(),
                message: e.to_string(),
            })?;
            Ok(Box::new(f))
        }
    }
}

/// The FSISPH options of a scene: the named preset with the `[fsisph].options` keys laid over
/// it (nested tables merge key by key), checked by the same serde rules as the preset itself.
pub fn fsisph_config(scene: &Scene, file: &str) -> Result<FsisphConfig, RunError> {
    let invalid = |key: &str, message: String| RunError::Setup {
        file: file.to_string(),
        key: key.to_string(),
        message,
    };
    let preset = FsisphConfig::preset(&scene.fsisph.preset).map_err(|_| {
        invalid(
            "fsisph.preset",
            format!(
                "\"{}\" is not a preset (allowed: fsisph-paper, fsisph-hllc)",
                scene.fsisph.preset
            ),
        )
    })?;
    if scene.fsisph.options.is_empty() {
        return Ok(preset);
    }
    let mut base = toml::Table::try_from(&preset)
        .map_err(|e| invalid("fsisph.preset", format!("cannot represent the preset: {e}")))?;
    merge(&mut base, &scene.fsisph.options);
    toml::Value::Table(base)
        .try_into::<FsisphConfig>()
        .map_err(|e| invalid("fsisph.options", e.to_string().trim().replace('\n', " ")))
}

fn merge(base: &mut toml::Table, over: &toml::Table) {
    for (k, v) in over {
        match (base.get_mut(k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

/// The largest h a periodic box allows: the neighbour search needs every search radius
/// (support radius plus the Verlet skin, which is `skin_fraction` × the initial largest
/// support, so at most `skin_fraction` × extent × this cap) below half the shortest periodic
/// length (minimum image), so h stays below 0.999 · L_min / (2 · extent · (1 + skin_fraction)). Without it one isolated particle whose ideal h grows (a
/// stripped blob particle in a thin wind) would stop the run; capped, its density is a
/// slight underestimate. `f64::INFINITY` without periodic axes.
pub fn periodic_h_cap(scene: &Scene, extent: f64) -> f64 {
    use sph_io::scene::SetupSpec;
    let lengths: Vec<f64> = match &scene.setup {
        Some(SetupSpec::KhMcnally(_) | SetupSpec::KhSharp(_)) => vec![1.0, 1.0],
        Some(SetupSpec::RayleighTaylor(_)) => vec![sph_problems::RayleighTaylor::default().width],
        Some(SetupSpec::Blob(b)) => {
            let g = sph_problems::Blob::paper(b.nx, b.ny, 0.0);
            vec![g.length, g.height]
        }
        Some(SetupSpec::ShockWaterColumn(_)) => vec![],
        None => match (&scene.domain.lo, &scene.domain.hi, &scene.domain.periodic) {
            (Some(lo), Some(hi), Some(p)) => (0..p.len())
                .filter(|&a| p[a])
                .map(|a| hi[a] - lo[a])
                .collect(),
            _ => vec![],
        },
    };
    let shortest = lengths.into_iter().fold(f64::INFINITY, f64::min);
    0.999 * shortest / (2.0 * extent * (1.0 + scene.integrator.skin_fraction))
}

#[cfg(test)]
mod tests {
    use super::periodic_h_cap;
    use sph_io::scene::SceneSource;

    #[test]
    fn periodic_cap_keeps_the_search_radius_inside_half_the_box() {
        // The blob box is 40 × 10: support + skin must stay below 5 (the failure this cap
        // fixes: an SPH blob particle reached a search radius of 5.0005 at t = 8).
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/blob-half.toml");
        let scene = SceneSource::read(path, vec![]).unwrap().parse().unwrap();
        let cap = periodic_h_cap(&scene, 1.0);
        let search = cap * (1.0 + scene.integrator.skin_fraction);
        assert!(search < 5.0 && search > 4.99, "{cap} {search}");
        // No periodic axis, no cap.
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/sod.toml");
        let scene = SceneSource::read(path, vec![]).unwrap().parse().unwrap();
        assert_eq!(periodic_h_cap(&scene, 1.0), f64::INFINITY);
    }
}
