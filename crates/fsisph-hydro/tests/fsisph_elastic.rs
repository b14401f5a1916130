//! 1-D elastic–plastic bar impact (validation.md §8.1): two aluminium-like bars collide at
//! ±100 m/s. The elastic precursor runs at c_L = √((K + 4G/3)/ρ); once the von Mises yield
//! stress is exceeded a slower plastic wave follows at the bulk speed √(K/ρ) (elastic–perfectly
//! plastic, uniaxial strain). Needs the integrator's deviatoric-stress update (out.dsdt).

mod fsisph_support;
use fsisph_hydro::DensityUpdate;
use fsisph_support::*;
use sph_core::{MaterialId, ParticleInit, Particles, Vector};
use sph_integrators::{IntegratorConfig, Simulation};
use sph_neighbors::{CellList, Domain};
use std::sync::Arc;

const RHO: f64 = 2700.0;
const K: f64 = 75.2e9;
const G: f64 = 26.5e9;
const Y: f64 = 0.3e9;
const V0: f64 = 100.0;

/// Positions (right of the impact plane) of the elastic front (where the speed change first
/// reaches half the precursor amplitude, coming from the undisturbed end) and of the plastic
/// front (half-way between the precursor plateau and rest in the impact frame) at time t.
/// Each is interpolated linearly between the two particles that straddle its level, so the
/// fronts are located to a fraction of a particle spacing (one spacing over the 30 µs between
/// the two measurements is 41.7 m/s, 0.65 % of c_L).
fn fronts(sim: &Sim<1>, u_hel: f64) -> (f64, f64) {
    let p = sim.real_particles();
    // Right bar moves at −V0 initially; the waves bring it to 0.
    let mut right: Vec<(f64, f64)> = (0..p.len())
        .map(|i| (p.pos()[i].x, p.vel()[i].x + V0))
        .filter(|&(x, _)| x > 0.5)
        .collect();
    right.sort_by(|a, b| a.0.total_cmp(&b.0));
    let front = |level: f64| -> f64 {
        // The rightmost particle at or above the level, and its undisturbed neighbour.
        match right.iter().rposition(|&(_, dv)| dv >= level) {
            Some(k) if k + 1 < right.len() => {
                let ((x0, d0), (x1, d1)) = (right[k], right[k + 1]);
                x0 + (level - d0) * (x1 - x0) / (d1 - d0)
            }
            Some(k) => right[k].0,
            None => 0.5,
        }
    };
    (front(0.5 * u_hel), front(u_hel + 0.5 * (V0 - u_hel)))
}

#[test]
fn elastic_precursor_at_the_longitudinal_speed_then_a_plastic_wave() {
    let eos = sph_eos::Murnaghan::new(RHO, K, 4.0, 0.5, 2.0).unwrap();
    let mut mat = Material::fluid(Arc::new(eos));
    mat.strength = Some(Arc::new(sph_strength::ElasticPlastic::new(G, Y).unwrap()));
    mat.density = DensityUpdate::Continuity;
    let mut materials = Materials::new();
    materials.add("aluminium", mat).unwrap();
    let n = 800;
    let dx = 1.0 / n as f64;
    let n_per_h = 4.0;
    let mut p = Particles::<1>::new();
    for k in 0..n {
        let x = (k as f64 + 0.5) * dx;
        p.push(ParticleInit {
            pos: Vector::<1>::new(x),
            vel: Vector::<1>::new(if x < 0.5 { V0 } else { -V0 }),
            mass: RHO * dx,
            rho: RHO,
            u: 0.0,
            h: n_per_h * dx,
            material: MaterialId(0),
        });
    }
    p.enable_strength();
    let f = AnyForm::new(Form::FsisphHllc, n_per_h, viscosity(n_per_h));
    let mut sim = Simulation::new(
        p,
        materials,
        Domain::open(),
        f,
        CellList::default(),
        IntegratorConfig::default(),
    )
    .unwrap();
    sim.initialize().unwrap();
    let c_l = ((K + 4.0 * G / 3.0) / RHO).sqrt();
    let c_b = (K / RHO).sqrt();
    // Hugoniot elastic limit in uniaxial strain: |S_xx| = 2Y/3 at yield, σ_xx = S_xx − P and
    // P = K ε, S_xx = (4/3) G ε ⇒ σ_HEL = (K + 4G/3) (2Y/3)/(4G/3); particle velocity
    // u_HEL = σ_HEL/(ρ c_L).
    let sigma_hel = (K + 4.0 * G / 3.0) * (2.0 * Y / 3.0) / (4.0 * G / 3.0);
    let u_hel = sigma_hel / (RHO * c_l);
    assert!(u_hel < V0, "the impact must exceed the elastic limit");
    let (t1, t2) = (20e-6, 50e-6);
    while sim.time() < t1 {
        sim.step(t1).unwrap();
    }
    let (e1, p1) = fronts(&sim, u_hel);
    while sim.time() < t2 {
        sim.step(t2).unwrap();
    }
    let (e2, p2) = fronts(&sim, u_hel);
    let ce = (e2 - e1) / (t2 - t1);
    let cp = (p2 - p1) / (t2 - t1);
    let plastic = sim
        .particles()
        .plastic_strain()
        .map_or(0.0, |e| e.iter().fold(0.0, |a: f64, b| a.max(*b)));
    eprintln!(
        "elastic front {ce:.1} m/s (c_L {c_l:.1}, {:+.2} %), plastic front {cp:.1} m/s (c_bulk {c_b:.1}), max plastic strain {plastic:.3e}, u_HEL {u_hel:.2}",
        100.0 * (ce / c_l - 1.0)
    );
    // validation.md §8.1 gate: precursor within 2 % of c_L (the fronts are measured at two
    // times, so the start-up offset cancels; ±2h of smearing over 0.19 m is 1 %).
    assert!((ce / c_l - 1.0).abs() < 0.02, "elastic front speed {ce}");
    // The plastic wave exists, is slower than the precursor and near the bulk speed
    // (±5 %: it is smeared by the viscosity over more particles than the precursor).
    assert!(plastic > 0.0, "no plastic strain");
    assert!(
        cp < 0.97 * c_l && (cp / c_b - 1.0).abs() < 0.05,
        "plastic front speed {cp}"
    );
}
