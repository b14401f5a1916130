//! Static interface (a water disk at rest in air, 1000:1, pressure equilibrium) and an
//! advected contact discontinuity (density ratio 10 and 1000) in periodic boxes.

mod fsisph_support;
use fsisph_hydro::{DensityUpdate, FsisphConfig};
use fsisph_support::*;
use sph_core::{MaterialId, ParticleInit, Particles, Vector};
use sph_eos::{EquationOfState, StiffenedGas};
use sph_integrators::{IntegratorConfig, Simulation};
use sph_neighbors::{CellList, Domain};
use std::sync::Arc;

const P0: f64 = 1e5;

struct Static {
    max_v: f64,
    c_water: f64,
    blip: f64,
}

/// Water disk (radius 0.25, conformal rings of spacing dx) in an air lattice of spacing dx
/// with the disk excluded, periodic box [−0.5, 0.5]², both at P0 = 1e5, run `steps` steps.
fn static_disk(f: AnyForm<2>, n: usize, steps: usize) -> Result<Static, String> {
    let water_eos = StiffenedGas::new(4.4, 6.6e8).unwrap();
    let mut materials = Materials::new();
    let mut water = Material::fluid(Arc::new(water_eos));
    water.density = DensityUpdate::Continuity;
    materials.add("water", water).unwrap();
    materials.add("air", gas(1.4)).unwrap();
    let n_per_h = 4.0;
    let dx = 1.0 / n as f64;
    let radius = 0.25;
    let rings = (radius / dx).round() as usize;
    let (rho_w, rho_a) = (1000.0, 1.0);
    let u_w = water_eos.specific_energy(rho_w, P0).unwrap();
    let u_a = P0 / (0.4 * rho_a);
    let mut p = Particles::<2>::new();
    for (x, area) in sph_problems::conformal_disk(Vector::<2>::zeros(), radius, rings).unwrap() {
        p.push(ParticleInit {
            pos: x,
            vel: Vector::<2>::zeros(),
            mass: rho_w * area,
            rho: rho_w,
            u: u_w,
            h: n_per_h * dx,
            material: MaterialId(0),
        });
    }
    let lo = Vector::<2>::new(-0.5, -0.5);
    let hi = Vector::<2>::new(0.5, 0.5);
    for x in sph_problems::cubic_lattice(lo, hi, [n, n]).unwrap() {
        if x.norm() > radius {
            p.push(ParticleInit {
                pos: x,
                vel: Vector::<2>::zeros(),
                mass: rho_a * dx * dx,
                rho: rho_a,
                u: u_a,
                h: n_per_h * dx,
                material: MaterialId(1),
            });
        }
    }
    let mut sim = Simulation::new(
        p,
        materials,
        Domain::periodic(lo, hi),
        f,
        CellList::default(),
        IntegratorConfig::default(),
    )
    .unwrap();
    sim.initialize().map_err(|e| e.to_string())?;
    for _ in 0..steps {
        sim.step(f64::INFINITY).map_err(|e| e.to_string())?;
    }
    let parts = sim.real_particles();
    let pr = formulation_pressure(&sim);
    let max_v = parts.vel().iter().map(|v| v.norm()).fold(0.0, f64::max);
    // The first two particle rows on each side of the interface.
    let blip = (0..parts.len())
        .filter(|&i| (parts.pos()[i].norm() - radius).abs() < 2.0 * dx)
        .map(|i| ((pr[i] - P0) / P0).abs())
        .fold(0.0, f64::max);
    Ok(Static {
        max_v,
        c_water: water_eos.sound_speed(rho_w, u_w),
        blip,
    })
}

/// The formulation of the static-disk runs (n_per_h 4).
fn disk_form(form: Form) -> AnyForm<2> {
    AnyForm::new(form, 4.0, viscosity(4.0))
}

fn check_static(form: Form) {
    check_static_with(form, disk_form(form), form.label());
}

fn check_static_with(form: Form, f: AnyForm<2>, label: &str) {
    match static_disk(f, 20, 1000) {
        Ok(r) => {
            eprintln!(
                "{}: max|v| = {:.3e} = {:.2e} c_w, blip max|P−P0|/P0 = {:.3e}",
                label,
                r.max_v,
                r.max_v / r.c_water,
                r.blip
            );
            if form != Form::Sph {
                assert!(
                    r.max_v < 1e-3 * r.c_water,
                    "{}: max |v| = {}",
                    label,
                    r.max_v
                );
                assert!(r.blip < 0.05, "{}: blip = {}", label, r.blip);
            }
        }
        Err(e) => {
            eprintln!("{}: stopped: {e}", label);
            assert_eq!(form, Form::Sph, "{} must run", label);
        }
    }
}

/// FSISPH keeps the disk at rest (max |v| < 1e-3 c_water after 1000 steps) with an interface
/// pressure blip below 5 % (the requirement).
#[test]
fn static_water_disk_stays_at_rest_fsisph_paper() {
    check_static(Form::FsisphPaper);
}

/// As above for the reference-code preset.
#[test]
fn static_water_disk_stays_at_rest_fsisph_hllc() {
    check_static(Form::FsisphHllc);
}

/// The hllc preset without its linear gradient correction (the preset before 2026-12-18)
/// meets the same gates.
#[test]
fn static_water_disk_stays_at_rest_fsisph_hllc_without_linear_correction() {
    let mut c = FsisphConfig::hllc();
    c.smoothing.n_per_h = 4.0;
    c.linear_correction = false;
    check_static_with(
        Form::FsisphHllc,
        AnyForm::with_config(c, viscosity(4.0)),
        "fsisph-hllc without the linear correction",
    );
}

/// Classic SPH is recorded (docs/validation.md), not gated; PSPH rejects the stiffened gas.
#[test]
#[ignore = "recording only (~15 s at the dev profile): run with cargo test --release -p fsisph-hydro --test fsisph_interfaces -- --ignored"]
fn static_water_disk_sph_recorded() {
    check_static(Form::Sph);
}

#[test]
fn static_water_disk_psph_rejects_the_stiffened_gas() {
    assert!(static_disk(disk_form(Form::Psph), 20, 1).is_err());
}

/// 1-D periodic contact: ρ_dense in [0.25, 0.75), ρ = 1 elsewhere, both γ = 1.4 gases under
/// different material names, P = 1, v = 1, advected over one box length (t = 1).
/// Returns max |P − 1| over the run.
fn contact(form: Form, ratio: f64, n: usize) -> f64 {
    let mut materials = Materials::new();
    materials.add("light", gas(1.4)).unwrap();
    materials.add("dense", gas(1.4)).unwrap();
    let n_per_h = 4.0;
    let dx = 1.0 / n as f64;
    let mut p = Particles::<1>::new();
    for k in 0..n {
        let x = (k as f64 + 0.5) * dx;
        let dense = (0.25..0.75).contains(&x);
        let rho = if dense { ratio } else { 1.0 };
        p.push(ParticleInit {
            pos: Vector::<1>::new(x),
            vel: Vector::<1>::new(1.0),
            mass: rho * dx,
            rho,
            u: 1.0 / (0.4 * rho),
            h: n_per_h * dx,
            material: MaterialId(dense as u16),
        });
    }
    let f = AnyForm::new(form, n_per_h, viscosity(n_per_h));
    let mut sim = Simulation::new(
        p,
        materials,
        Domain::periodic(Vector::<1>::new(0.0), Vector::<1>::new(1.0)),
        f,
        CellList::default(),
        IntegratorConfig::default(),
    )
    .unwrap();
    sim.initialize().unwrap();
    let mut worst = 0.0f64;
    while sim.time() < 1.0 {
        sim.step(1.0).unwrap();
        let pr = formulation_pressure(&sim);
        worst = worst.max(pr.iter().map(|x| (x - 1.0).abs()).fold(0.0, f64::max));
    }
    worst
}

/// No spurious pressure oscillation above 1 % for FSISPH and PSPH (the requirement; a contact
/// in pressure equilibrium is an exact steady state); classic SPH recorded.
#[test]
fn advected_contact_keeps_pressure_equilibrium() {
    for ratio in [10.0, 1000.0] {
        for form in [Form::FsisphPaper, Form::FsisphHllc, Form::Psph, Form::Sph] {
            let w = contact(form, ratio, 200);
            eprintln!("ratio {ratio}: {} max|P−1| = {w:.3e}", form.label());
            if form != Form::Sph {
                assert!(w < 0.01, "{} ratio {ratio}: {w}", form.label());
            }
        }
    }
}
