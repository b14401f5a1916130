//! Scene → particles, materials, domain, packages and the [`Simulation`].

use crate::RunError;
use crate::formulation::{DynFormulation, build_formulation};
use crate::output::DomainBox;
use crate::setup::{ResolvedSetup, resolve_setup};
use fsisph_hydro::{DensityUpdate, Material, Materials};
use sph_core::{Dim, Dimension, ParticleInit, Particles, Vector};
use sph_eos::{EosRegistry, EquationOfState};
use sph_integrators::{
    ConstantGravity, Inflow, IntegratorConfig, IntegratorKind, Outflow, ReflectingWall, Simulation,
    WallSide,
};
use sph_io::scene::{
    BoundarySpec, DensityName, IntegratorName, LatticeKind, Scene, ShapeSpec, SideName, SourceSpec,
    Weighting,
};
use sph_kernels::{Kernel, KernelKind};
use sph_neighbors::{AutoSearch, Domain};
use sph_problems::{
    AaBox, Ball, Region, cubic_lattice, cubic_lattice_spacing, hexagonal_lattice,
    mass_matched_spacing, select,
};
use std::sync::Arc;

/// The simulation type the runner drives in dimension `D`.
pub type Sim<const D: usize> = Simulation<D, DynFormulation<D>, AutoSearch>;

fn vec_d<const D: usize>(v: &[f64]) -> Vector<D> {
    Vector::<D>::from_column_slice(v)
}

/// The scene's materials, built with [`EosRegistry::with_builtins`].
pub fn build_materials(scene: &Scene, file: &str) -> Result<Materials, RunError> {
    let registry = EosRegistry::with_builtins();
    let mut materials = Materials::new();
    for (k, m) in scene.materials.iter().enumerate() {
        let setup = |message: String| RunError::Setup {
            file: file.to_string(),
            key: format!("materials.{k}.eos"),
            message,
        };
        let eos: Arc<dyn EquationOfState> = Arc::from(
            registry
                .build_spec(&m.eos)
                .map_err(|e| setup(e.to_string()))?,
        );
        let density = match m.density {
            DensityName::Summation => DensityUpdate::Summation,
            DensityName::Continuity => DensityUpdate::Continuity,
        };
        // Validated with the scene (`materials.k.strength`); built again here.
        let strength = m
            .strength
            .as_ref()
            .map(|spec| spec.build())
            .transpose()
            .map_err(|e| RunError::Setup {
                file: file.to_string(),
                key: format!("materials.{k}.strength"),
                message: e.to_string(),
            })?;
        let material = Material {
            eos,
            strength,
            density,
        };
        materials
            .add(m.name.clone(), material)
            .map_err(|e| RunError::Setup {
                file: file.to_string(),
                key: format!("materials.{k}.name"),
                message: e.to_string(),
            })?;
    }
    Ok(materials)
}

fn region_shape<const D: usize>(shape: &ShapeSpec) -> Box<dyn Region<D>> {
    match shape {
        ShapeSpec::Box { lo, hi } => Box::new(AaBox::<D> {
            lo: vec_d(lo),
            hi: vec_d(hi),
        }),
        ShapeSpec::Ball { center, radius } => Box::new(Ball::<D> {
            center: vec_d(center),
            radius: *radius,
        }),
    }
}

/// The initial particles: every region's lattice inside its shape, minus the space of the
/// regions before it (an earlier region wins where they overlap). Particle mass is
/// ρ × (lattice cell volume), so a region that tiles its box carries exactly ρV; h is
/// `n_per_h` × (cell volume)^(1/D); u is given or follows from the EOS and the pressure.
/// Energy sources are applied last.
pub fn build_particles<const D: usize>(
    scene: &Scene,
    materials: &Materials,
    file: &str,
) -> Result<Particles<D>, RunError>
where
    Dim<D>: Dimension<D>,
    KernelKind: Kernel<D>,
{
    if let Some(setup) = resolve_setup(scene, materials, file)? {
        return setup_particles::<D>(scene, &setup, file);
    }
    let mut particles = Particles::<D>::new();
    let shapes: Vec<Box<dyn Region<D>>> = scene
        .regions
        .iter()
        .map(|r| region_shape::<D>(&r.shape))
        .collect();
    // Spacing (as the D-th root of the cell volume) and density of region 0, the reference
    // of `mass_match`.
    let mut reference: Option<(f64, f64)> = None;
    for (k, r) in scene.regions.iter().enumerate() {
        let setup = |key: &str, message: String| RunError::Setup {
            file: file.to_string(),
            key: format!("regions.{k}{key}"),
            message,
        };
        let (lo, hi) = r.shape.bounds();
        let (lo, hi) = (vec_d::<D>(&lo), vec_d::<D>(&hi));
        let spacing = match (r.spacing, r.mass_match, reference) {
            (Some(dx), _, _) => Some(dx),
            (None, true, Some((dx_ref, rho_ref))) => Some(
                mass_matched_spacing::<D>(dx_ref, rho_ref, r.rho)
                    .map_err(|e| setup(".mass_match", e.to_string()))?,
            ),
            _ => None,
        };
        let (points, cell_volume) = match (r.lattice, spacing, &r.n) {
            (LatticeKind::Hexagonal, Some(dx), _) => {
                let (pts, (sx, sy)) = hexagonal_lattice(
                    Vector::<2>::new(lo[0], lo[1]),
                    Vector::<2>::new(hi[0], hi[1]),
                    dx,
                )
                .map_err(|e| setup(".spacing", e.to_string()))?;
                (
                    pts.iter()
                        .map(|p| vec_d::<D>(p.as_slice()))
                        .collect::<Vec<_>>(),
                    sx * sy,
                )
            }
            (LatticeKind::Cubic, Some(dx), _) => {
                let (pts, s) = cubic_lattice_spacing::<D>(lo, hi, dx)
                    .map_err(|e| setup(".spacing", e.to_string()))?;
                (pts, s.iter().product::<f64>())
            }
            (LatticeKind::Cubic, None, Some(n)) => {
                let mut counts = [1usize; D];
                counts.copy_from_slice(n);
                let pts =
                    cubic_lattice::<D>(lo, hi, counts).map_err(|e| setup(".n", e.to_string()))?;
                let v: f64 = (0..D).map(|a| (hi[a] - lo[a]) / counts[a] as f64).product();
                (pts, v)
            }
            _ => {
                return Err(setup(
                    ".spacing",
                    "give `spacing`, `n` (cubic only) or `mass_match = true` after a region with one"
                        .into(),
                ));
            }
        };
        let dx_eff = cell_volume.powf(1.0 / D as f64);
        if k == 0 {
            reference = Some((dx_eff, r.rho));
        }
        let earlier: Vec<&dyn Region<D>> = shapes[..k].iter().map(|b| b.as_ref()).collect();
        let name = format!("regions.{k}");
        let inside = select(&points, shapes[k].as_ref(), &earlier, &name).map_err(|e| {
            setup(
                "",
                format!(
                    "{e} (spacing {dx_eff}; earlier regions take precedence where they overlap)"
                ),
            )
        })?;
        let mat = materials.by_name(&r.material).ok_or_else(|| {
            setup(
                ".material",
                format!("`{}` is not a material of this scene", r.material),
            )
        })?;
        let eos = &materials
            .get(mat)
            .map_err(|e| setup(".material", e.to_string()))?
            .eos;
        let u = match (r.u, r.pressure) {
            (Some(u), _) => u,
            (None, Some(p)) => eos
                .specific_energy(r.rho, p)
                .map_err(|e| setup(".pressure", e.to_string()))?,
            (None, None) => return Err(setup(".pressure", "give `pressure` or `u`".into())),
        };
        let vel = r
            .velocity
            .as_deref()
            .map_or(Vector::<D>::zeros(), vec_d::<D>);
        let mass = r.rho * cell_volume;
        let h = scene.kernel.n_per_h * dx_eff;
        for pos in inside {
            particles.push(ParticleInit {
                pos,
                vel,
                mass,
                rho: r.rho,
                u,
                h,
                material: mat,
            });
        }
    }
    for (k, src) in scene.sources.iter().enumerate() {
        apply_source(&mut particles, src, scene.kernel.kind).map_err(|message| {
            RunError::Setup {
                file: file.to_string(),
                key: format!("sources.{k}"),
                message,
            }
        })?;
    }
    Ok(particles)
}

/// Vector<2> of a set-up as Vector<D> (set-ups are 2-D; validation enforces `scene.dim` = 2).
fn from_2d<const D: usize>(v: &Vector<2>) -> Vector<D> {
    let mut out = Vector::<D>::zeros();
    for a in 0..D.min(2) {
        out[a] = v[a];
    }
    out
}

fn require_2d<const D: usize>(file: &str) -> Result<(), RunError> {
    if D == 2 {
        Ok(())
    } else {
        Err(RunError::Setup {
            file: file.to_string(),
            key: "scene.dim".into(),
            message: format!("= {D}; `[setup]` problems are 2-D (needs 2)"),
        })
    }
}

/// The particles of a `[setup]`: h = n_per_h × the local lattice spacing.
fn setup_particles<const D: usize>(
    scene: &Scene,
    setup: &ResolvedSetup,
    file: &str,
) -> Result<Particles<D>, RunError> {
    require_2d::<D>(file)?;
    let mut particles = Particles::<D>::new();
    for (p, u) in setup.setup.particles.iter().zip(&setup.u) {
        particles.push(ParticleInit {
            pos: from_2d::<D>(&p.pos),
            vel: from_2d::<D>(&p.vel),
            mass: p.mass,
            rho: p.rho,
            u: *u,
            h: scene.kernel.n_per_h * p.spacing,
            material: setup.materials[p.slot],
        });
    }
    Ok(particles)
}

/// Deposit an energy-point source: the k particles nearest to the centre (ties broken by
/// index, so the choice is deterministic) share E with weights w_i = W(r_i, h_s),
/// h_s = 2 r_k / extent (so the k-th particle sits at half the support and every chosen
/// particle has a positive weight), or equally; u_i += E w_i / (m_i Σ w).
fn apply_source<const D: usize>(
    p: &mut Particles<D>,
    src: &SourceSpec,
    kernel: KernelKind,
) -> Result<(), String>
where
    Dim<D>: Dimension<D>,
    KernelKind: Kernel<D>,
{
    let SourceSpec::EnergyPoint {
        energy,
        center,
        particles: k,
        weighting,
    } = src;
    let c = vec_d::<D>(center);
    if *k > p.len() {
        return Err(format!(
            "`particles` = {k} exceeds the {} particles of the scene",
            p.len()
        ));
    }
    let mut order: Vec<(f64, usize)> = p
        .pos()
        .iter()
        .enumerate()
        .map(|(i, x)| ((x - c).norm(), i))
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let chosen = &order[..*k];
    let r_k = chosen.last().map_or(0.0, |c| c.0);
    let weights: Vec<f64> = match weighting {
        Weighting::Kernel if r_k > 0.0 => {
            let h_s = 2.0 * r_k / Kernel::<D>::extent(&kernel);
            chosen.iter().map(|(r, _)| kernel.value(*r, h_s)).collect()
        }
        _ => vec![1.0; *k],
    };
    let total: f64 = weights.iter().sum();
    let mass: Vec<f64> = chosen.iter().map(|(_, i)| p.mass()[*i]).collect();
    let u = p.u_mut();
    for ((w, (_, i)), m) in weights.iter().zip(chosen).zip(mass) {
        u[*i] += energy * w / (total * m);
    }
    Ok(())
}

/// The box a scene's simulation runs in (its `[setup]`'s box, else `[domain]`), for drawing
/// maps; `None` for an open domain.
pub fn scene_domain(scene: &Scene, file: &str) -> Result<Option<DomainBox>, RunError> {
    if scene.setup.is_some() {
        let materials = build_materials(scene, file)?;
        if let Some(s) = resolve_setup(scene, &materials, file)? {
            let d = scene.scene.dim;
            let mut periodic = vec![false; d];
            for (a, p) in periodic.iter_mut().enumerate() {
                *p = s.setup.periodic.get(a).copied().unwrap_or(false);
            }
            let pick = |v: &Vector<2>| (0..d).map(|a| if a < 2 { v[a] } else { 0.0 }).collect();
            return Ok(Some(DomainBox {
                lo: pick(&s.setup.lo),
                hi: pick(&s.setup.hi),
                periodic,
            }));
        }
    }
    Ok(match scene.scene.dim {
        1 => DomainBox::of(&build_domain::<1>(scene)),
        2 => DomainBox::of(&build_domain::<2>(scene)),
        _ => DomainBox::of(&build_domain::<3>(scene)),
    })
}

/// The scene's domain: a box with periodic axes, or open.
pub fn build_domain<const D: usize>(scene: &Scene) -> Domain<D> {
    match (&scene.domain.lo, &scene.domain.hi) {
        (Some(lo), Some(hi)) => {
            let mut periodic = [false; D];
            if let Some(p) = &scene.domain.periodic {
                periodic.copy_from_slice(p);
            }
            Domain::new(vec_d(lo), vec_d(hi), periodic)
        }
        _ => Domain::open(),
    }
}

/// The integrator settings of `[integrator]`.
pub fn integrator_config(scene: &Scene) -> IntegratorConfig {
    let i = &scene.integrator;
    IntegratorConfig {
        kind: match i.kind {
            IntegratorName::Rk2 => IntegratorKind::Rk2,
            IntegratorName::LeapfrogKdk => IntegratorKind::LeapfrogKdk,
        },
        cfl: i.cfl,
        dt_growth: i.dt_growth,
        dt_min: i.dt_min,
        dt_max: i.dt_max.unwrap_or(f64::INFINITY),
        dt_initial: i.dt_initial.unwrap_or(f64::INFINITY),
        compatible_energy: i.compatible_energy,
        skin_fraction: i.skin_fraction,
        negative_energy_tolerance: i.negative_energy_tolerance,
        step_retries: i.step_retries,
        dt_check_fraction: i.dt_check_fraction,
    }
}

/// Build the whole simulation (not yet initialised).
pub fn build_simulation<const D: usize>(scene: &Scene, file: &str) -> Result<Sim<D>, RunError>
where
    Dim<D>: Dimension<D>,
    KernelKind: Kernel<D>,
{
    build_simulation_with(scene, file, |_| {})
}

/// [`build_simulation`] with `edit` applied to the initial particles before the simulation
/// is assembled (e.g. a velocity field a scene file cannot express, as the step-cost
/// example's perturbation).
pub fn build_simulation_with<const D: usize>(
    scene: &Scene,
    file: &str,
    edit: impl FnOnce(&mut Particles<D>),
) -> Result<Sim<D>, RunError>
where
    Dim<D>: Dimension<D>,
    KernelKind: Kernel<D>,
{
    let formulation = build_formulation::<D>(scene, file)?;
    let materials = build_materials(scene, file)?;
    let setup = resolve_setup(scene, &materials, file)?;
    let (particles, domain) = match &setup {
        Some(s) => {
            let p = setup_particles::<D>(scene, s, file)?;
            let mut periodic = [false; D];
            periodic.copy_from_slice(&s.setup.periodic[..D]);
            let domain = Domain::new(from_2d(&s.setup.lo), from_2d(&s.setup.hi), periodic);
            (p, domain)
        }
        None => (
            build_particles::<D>(scene, &materials, file)?,
            build_domain::<D>(scene),
        ),
    };
    let mut particles = particles;
    edit(&mut particles);
    // Space-filling-curve order (issue 3), tiled: tiles of ~1024 cells of the mean spacing
    // (32² in 2-D, 8³ in 3-D) in Z order, row order inside a tile. A chunk of consecutive
    // particles is then compact, so the symmetric pair passes (fsisph-hydro's engine) find
    // most of its pairs inside it and compute each once, while each neighbour row keeps long
    // runs of consecutive indices (plain Z order made a gather pass 15 % slower; measured in
    // docs/performance.md). Particles keep their ids; positions a key cannot place (outside a
    // periodic box, non-finite) are left in their order for `Simulation::new` to reject with
    // its own diagnostic.
    let tile_bits = match D {
        1 => 10,
        2 => 5,
        _ => 3,
    };
    let order = sph_neighbors::tiled_morton_order(particles.pos(), &domain, tile_bits);
    if let Ok(perm) = order {
        particles.reorder(&perm).map_err(|e| RunError::Setup {
            file: file.to_string(),
            key: "particles".into(),
            message: e.to_string(),
        })?;
    }
    // Stress fields exist only when a material is solid (spec §6): a fluid scene allocates
    // none and runs no strength code.
    if materials.iter().any(|(_, _, m)| m.is_solid()) {
        particles.enable_strength();
    }
    let mut sim = Simulation::new(
        particles,
        materials,
        domain,
        formulation,
        AutoSearch::default(),
        integrator_config(scene),
    )
    .map_err(|e| RunError::Setup {
        file: file.to_string(),
        key: "integrator".into(),
        message: e.to_string(),
    })?;
    add_boundaries(&mut sim, scene, file)?;
    if let Some(g) = &scene.gravity {
        sim.add_body_force(Box::new(ConstantGravity::<D> { g: vec_d(&g.g) }))
            .map_err(|e| not_compiled(file, "gravity", e))?;
    }
    if let Some(s) = &setup {
        add_setup_packages(&mut sim, scene, s, file)?;
    }
    Ok(sim)
}

fn wall_side(side: SideName) -> WallSide {
    match side {
        SideName::Lower => WallSide::Lower,
        SideName::Upper => WallSide::Upper,
    }
}

/// The `[[boundaries]]` of a scene: walls, inflow and outflow planes. An open plane's buffer
/// is two support radii of the largest initial h (inflow: of its own layers too): the
/// particles next to the plane keep a full kernel of neighbours, and so do the buffer
/// particles that act on them (sph-integrators/tests/open_boundaries.rs: with one support a
/// uniform subsonic stream drifts by 6 %, with two it stays within 1.3e-4).
fn add_boundaries<const D: usize>(
    sim: &mut Sim<D>,
    scene: &Scene,
    file: &str,
) -> Result<(), RunError>
where
    Dim<D>: Dimension<D>,
    KernelKind: Kernel<D>,
{
    let extent = Kernel::<D>::extent(&scene.kernel.kind);
    let h_max = sim.particles().h()[..sim.n_real()]
        .iter()
        .copied()
        .fold(0.0, f64::max);
    for (k, b) in scene.boundaries.iter().enumerate() {
        match b {
            BoundarySpec::ReflectingWall {
                axis,
                position,
                side,
            } => sim.add_wall(ReflectingWall {
                axis: *axis,
                position: *position,
                side: wall_side(*side),
            }),
            BoundarySpec::Inflow {
                axis,
                position,
                side,
                material,
                rho,
                pressure,
                u,
                speed,
                spacing,
            } => {
                let key = |f: &str| format!("boundaries.{k}.{f}");
                let setup_err = |f: &str, message: String| RunError::Setup {
                    file: file.to_string(),
                    key: key(f),
                    message,
                };
                let id = sim.materials().by_name(material).ok_or_else(|| {
                    setup_err("material", format!("`{material}` is not a material"))
                })?;
                let eos = sim
                    .materials()
                    .get(id)
                    .map_err(|e| setup_err("material", e.to_string()))?
                    .eos
                    .clone();
                let u = match (pressure, u) {
                    (Some(p), _) => eos.specific_energy(*rho, *p).map_err(|e| {
                        setup_err(
                            "pressure",
                            format!("the EOS cannot reach P = {p} at ρ = {rho}: {e}"),
                        )
                    })?,
                    (None, Some(u)) => *u,
                    (None, None) => {
                        return Err(setup_err("pressure", "give `pressure` or `u`".into()));
                    }
                };
                // One layer: a cell-centred lattice of `spacing` across the domain's
                // transverse extent (validated to be bounded); a single point in 1-D.
                let (lo, hi) = (
                    scene.domain.lo.clone().unwrap_or_default(),
                    scene.domain.hi.clone().unwrap_or_default(),
                );
                let mut layer = vec![Vector::<D>::zeros()];
                for a in (0..D).filter(|a| a != axis) {
                    let n = ((hi[a] - lo[a]) / spacing).round().max(1.0) as usize;
                    let step = (hi[a] - lo[a]) / n as f64;
                    let start = lo[a];
                    layer = layer
                        .iter()
                        .flat_map(|p| {
                            (0..n).map(move |i| {
                                let mut q = *p;
                                q[a] = start + (i as f64 + 0.5) * step;
                                q
                            })
                        })
                        .collect();
                }
                let cell: f64 = spacing.powi(D as i32);
                let h = scene.kernel.n_per_h * spacing;
                sim.add_inflow(Inflow {
                    axis: *axis,
                    position: *position,
                    side: wall_side(*side),
                    buffer: 2.0 * extent * h.max(h_max),
                    spacing: *spacing,
                    layer,
                    rho: *rho,
                    u,
                    speed: *speed,
                    mass: rho * cell,
                    h,
                    material: id,
                    upstream: *position,
                });
            }
            BoundarySpec::Outflow {
                axis,
                position,
                side,
            } => sim.add_outflow(Outflow {
                axis: *axis,
                position: *position,
                side: wall_side(*side),
                buffer: 2.0 * extent * h_max,
            }),
        }
    }
    Ok(())
}

/// Walls, inflow, outflow and gravity of a `[setup]`. Buffers are one support radius (the
/// largest h of the set-up × the kernel extent), so particles next to an open plane keep a
/// full kernel of neighbours.
fn add_setup_packages<const D: usize>(
    sim: &mut Sim<D>,
    scene: &Scene,
    s: &ResolvedSetup,
    file: &str,
) -> Result<(), RunError>
where
    Dim<D>: Dimension<D>,
    KernelKind: Kernel<D>,
{
    let setup = &s.setup;
    for w in &setup.walls {
        sim.add_wall(ReflectingWall {
            axis: w.axis,
            position: w.position,
            side: if w.fluid_above {
                WallSide::Lower
            } else {
                WallSide::Upper
            },
        });
    }
    let h_max = setup
        .particles
        .iter()
        .map(|p| p.spacing)
        .fold(0.0, f64::max)
        * scene.kernel.n_per_h;
    let support = Kernel::<D>::extent(&scene.kernel.kind) * h_max;
    if let (Some(f), Some(u)) = (&setup.inflow, s.inflow_u) {
        sim.add_inflow(Inflow {
            axis: 0,
            position: f.position,
            side: WallSide::Lower,
            buffer: support,
            spacing: f.spacing,
            layer: f
                .layer
                .iter()
                .map(|y| from_2d::<D>(&Vector::<2>::new(0.0, *y)))
                .collect(),
            rho: f.rho,
            u,
            speed: f.speed,
            mass: f.mass,
            h: scene.kernel.n_per_h * f.spacing,
            material: s.materials[f.slot],
            upstream: f.position,
        });
    }
    if let Some(x) = setup.outflow {
        sim.add_outflow(Outflow {
            axis: 0,
            position: x,
            side: WallSide::Upper,
            buffer: support,
        });
    }
    if let Some(g) = &setup.gravity {
        sim.add_body_force(Box::new(ConstantGravity::<D> { g: from_2d(g) }))
            .map_err(|e| not_compiled(file, "setup", e))?;
    }
    Ok(())
}

/// A scene key whose physics this build left out (cargo features of fsisph-runner).
fn not_compiled(file: &str, key: &str, e: sph_integrators::IntegratorError) -> RunError {
    RunError::Setup {
        file: file.to_string(),
        key: key.to_string(),
        message: format!("{e}; rebuild with the default features"),
    }
}
