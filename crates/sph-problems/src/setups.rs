//! The paper's four 2-D problems as complete initial conditions (paper §IV; validation.md
//! §4–§7): Kelvin–Helmholtz (McNally smooth and the paper's sharp band), Rayleigh–Taylor,
//! the blob test and the shock–water column.
//!
//! A generator returns a [`Setup`]: particles with positions, velocities, masses, densities
//! and *pressures* (the caller turns pressure into specific energy with the material's
//! equation of state, so these builders do not depend on any EOS), a material *slot* per
//! particle (an index into [`Setup::slots`], which the scene maps to its materials), and the
//! domain, walls, inflow, outflow and gravity the problem needs. Every generator is
//! deterministic and checks its arguments.

use crate::{ProblemError, conformal_disk, cubic_lattice, positive};
use sph_core::Vector;
use std::f64::consts::PI;

/// One particle of a set-up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SetupParticle {
    /// Position.
    pub pos: Vector<2>,
    /// Velocity.
    pub vel: Vector<2>,
    /// Mass.
    pub mass: f64,
    /// Density.
    pub rho: f64,
    /// Pressure (the caller derives u from its EOS).
    pub pressure: f64,
    /// Local lattice spacing (the caller sets h = n_per_h × spacing).
    pub spacing: f64,
    /// Index into [`Setup::slots`].
    pub slot: usize,
}

/// A free-slip wall plane `x[axis] = position`; `fluid_above` when the fluid has larger
/// coordinates than the wall.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallPlane {
    /// Normal axis.
    pub axis: usize,
    /// Plane coordinate.
    pub position: f64,
    /// The fluid lies at larger coordinates.
    pub fluid_above: bool,
}

/// An inflow plane at `x = position` feeding a uniform state in +x.
#[derive(Debug, Clone, PartialEq)]
pub struct InflowPlane {
    /// Plane coordinate (x).
    pub position: f64,
    /// Layer spacing along x.
    pub spacing: f64,
    /// Transverse (y) positions of one layer.
    pub layer: Vec<f64>,
    /// Density.
    pub rho: f64,
    /// Pressure.
    pub pressure: f64,
    /// Speed (+x).
    pub speed: f64,
    /// Particle mass.
    pub mass: f64,
    /// Material slot.
    pub slot: usize,
}

/// A complete 2-D initial condition.
#[derive(Debug, Clone, PartialEq)]
pub struct Setup {
    /// Role of each material slot (e.g. `["outer", "inner"]`); particles refer to them by index.
    pub slots: Vec<&'static str>,
    /// Particles.
    pub particles: Vec<SetupParticle>,
    /// Domain lower corner.
    pub lo: Vector<2>,
    /// Domain upper corner.
    pub hi: Vector<2>,
    /// Periodic axes.
    pub periodic: [bool; 2],
    /// Walls.
    pub walls: Vec<WallPlane>,
    /// Inflow plane (lower x side).
    pub inflow: Option<InflowPlane>,
    /// Outflow plane at `x = outflow` (upper x side).
    pub outflow: Option<f64>,
    /// Constant gravity.
    pub gravity: Option<Vector<2>>,
}

impl Setup {
    /// A set-up in a box periodic along both axes, with no walls, open planes or gravity.
    fn periodic_box(
        slots: Vec<&'static str>,
        particles: Vec<SetupParticle>,
        hi: Vector<2>,
    ) -> Self {
        Self {
            slots,
            particles,
            lo: Vector::<2>::zeros(),
            hi,
            periodic: [true, true],
            walls: vec![],
            inflow: None,
            outflow: None,
            gravity: None,
        }
    }
}

fn count(name: &'static str, n: usize, min: usize) -> Result<usize, ProblemError> {
    if n >= min {
        Ok(n)
    } else {
        Err(ProblemError::OutOfRange {
            name,
            value: n as f64,
            allowed: "[4, inf) (at least 4 lattice points per axis)",
        })
    }
}

fn non_negative(name: &'static str, value: f64) -> Result<f64, ProblemError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ProblemError::OutOfRange {
            name,
            value,
            allowed: "[0, inf)",
        })
    }
}

/// Parameters of the McNally, Lyra & Passy (2012) smooth-interface Kelvin–Helmholtz test
/// (validation.md §4.3) on the unit periodic box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KhMcnally {
    /// Lattice points per axis (equal spacing; masses follow ρ(y), as the reference script).
    pub n: usize,
    /// v_y amplitude of the sin(4πx) seed (0.01).
    pub amplitude: f64,
    /// Smoothing width L of the density and velocity ramps (0.025).
    pub width: f64,
    /// Outer density ρ1 (1).
    pub rho_outer: f64,
    /// Inner density ρ2 (2).
    pub rho_inner: f64,
    /// Outer velocity U1 (+0.5); the inner band moves at −U1.
    pub speed: f64,
    /// Uniform pressure (2.5).
    pub pressure: f64,
}

impl Default for KhMcnally {
    fn default() -> Self {
        Self {
            n: 128,
            amplitude: 0.01,
            width: 0.025,
            rho_outer: 1.0,
            rho_inner: 2.0,
            speed: 0.5,
            pressure: 2.5,
        }
    }
}

impl KhMcnally {
    /// Density and x-velocity at height `y` (McNally et al. 2012 eq. 1–2 as validation.md
    /// §4.3 writes them: four exponential ramps meeting at y = 1/4 and 3/4).
    pub fn profile(&self, y: f64) -> (f64, f64) {
        let (r1, r2, l) = (self.rho_outer, self.rho_inner, self.width);
        let (u1, u2) = (self.speed, -self.speed);
        let (rm, um) = (0.5 * (r1 - r2), 0.5 * (u1 - u2));
        if y < 0.25 {
            let e = ((y - 0.25) / l).exp();
            (r1 - rm * e, u1 - um * e)
        } else if y < 0.5 {
            let e = ((0.25 - y) / l).exp();
            (r2 + rm * e, u2 + um * e)
        } else if y < 0.75 {
            let e = ((y - 0.75) / l).exp();
            (r2 + rm * e, u2 + um * e)
        } else {
            let e = ((0.75 - y) / l).exp();
            (r1 - rm * e, u1 - um * e)
        }
    }

    /// The initial condition: slots `["outer", "inner"]` (inner = 1/4 ≤ y < 3/4).
    pub fn build(&self) -> Result<Setup, ProblemError> {
        positive("width", self.width)?;
        kh_unit_box(
            (self.n, self.amplitude, self.pressure),
            (self.rho_outer, self.rho_inner, self.speed),
            |y| {
                let (rho, vx) = self.profile(y);
                (rho, vx, usize::from((0.25..0.75).contains(&y)))
            },
        )
    }
}

/// Both KH set-ups: an n × n cell-centred lattice on the unit periodic box, masses ρ(y) dx²,
/// v = (v_x(y), A sin(4πx)), uniform pressure; `state(y)` gives (ρ, v_x, slot).
fn kh_unit_box(
    (n, amplitude, pressure): (usize, f64, f64),
    (rho_outer, rho_inner, speed): (f64, f64, f64),
    state: impl Fn(f64) -> (f64, f64, usize),
) -> Result<Setup, ProblemError> {
    let n = count("n", n, 4)?;
    non_negative("amplitude", amplitude)?;
    positive("rho_outer", rho_outer)?;
    positive("rho_inner", rho_inner)?;
    non_negative("speed", speed)?;
    positive("pressure", pressure)?;
    let dx = 1.0 / n as f64;
    let pts = cubic_lattice::<2>(Vector::<2>::zeros(), Vector::<2>::new(1.0, 1.0), [n, n])?;
    let particles = pts
        .into_iter()
        .map(|p| {
            let (rho, vx, slot) = state(p.y);
            SetupParticle {
                pos: p,
                vel: Vector::<2>::new(vx, amplitude * (4.0 * PI * p.x).sin()),
                mass: rho * dx * dx,
                rho,
                pressure,
                spacing: dx,
                slot,
            }
        })
        .collect();
    Ok(Setup::periodic_box(
        vec!["outer", "inner"],
        particles,
        Vector::<2>::new(1.0, 1.0),
    ))
}

/// The FSISPH paper's sharp Kelvin–Helmholtz band (paper §IV-A, validation.md §4.1): ρ_inner
/// for 1/4 < y < 3/4 moving at +v, ρ_outer around it at −v (the reference script's choice;
/// the paper does not state the outer velocity), uniform pressure, v_y = A sin(4πx) everywhere
/// (the paper prints sin(πx), which is not periodic on the unit box; λ = 1/2 as in the
/// reference script).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KhSharp {
    /// Lattice points per axis (256 in the paper); equal spacing, mass ∝ ρ.
    pub n: usize,
    /// v_y amplitude (0.01).
    pub amplitude: f64,
    /// Outer density (1).
    pub rho_outer: f64,
    /// Inner density (2).
    pub rho_inner: f64,
    /// Inner speed +v, outer −v (0.5).
    pub speed: f64,
    /// Uniform pressure (2.5).
    pub pressure: f64,
}

impl Default for KhSharp {
    fn default() -> Self {
        Self {
            n: 256,
            amplitude: 0.01,
            rho_outer: 1.0,
            rho_inner: 2.0,
            speed: 0.5,
            pressure: 2.5,
        }
    }
}

impl KhSharp {
    /// The initial condition: slots `["outer", "inner"]`.
    pub fn build(&self) -> Result<Setup, ProblemError> {
        kh_unit_box(
            (self.n, self.amplitude, self.pressure),
            (self.rho_outer, self.rho_inner, self.speed),
            |y| {
                if y > 0.25 && y < 0.75 {
                    (self.rho_inner, self.speed, 1)
                } else {
                    (self.rho_outer, -self.speed, 0)
                }
            },
        )
    }
}

/// The paper's Rayleigh–Taylor problem (paper §IV-B, validation.md §5.1): heavy gas above
/// light gas under gravity −g ŷ, each layer isothermal (constant u) in hydrostatic
/// equilibrium, ρ_k(y) = ρ_k,I exp(−(y − y_I)/H_k) with H_k = P_I/(ρ_k,I g). Box
/// [0, width] × [0, height], periodic in x, free-slip walls at y = 0 and y = height (the
/// paper gives no domain; the reference script's [0,1]×[0,2] with the interface at 1).
///
/// The seed is the paper's displacement y → y − A sin(2πx/width), tapered to zero at the
/// walls by sin(π/2 · distance-to-wall / distance-of-interface-to-wall) so the walls stay
/// flat (exactly A at the interface, as in the paper). Masses are ρ(y) × the displaced
/// cell area, so the displaced lattice carries the hydrostatic density of its material at
/// its new height (its pressure follows the material's own profile).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayleighTaylor {
    /// Lattice points along x.
    pub nx: usize,
    /// Lattice points along y.
    pub ny: usize,
    /// Box width (1).
    pub width: f64,
    /// Box height (2).
    pub height: f64,
    /// Interface height (1).
    pub interface: f64,
    /// Heavy density at the interface (1).
    pub rho_heavy: f64,
    /// Light density at the interface (0.5).
    pub rho_light: f64,
    /// Interface pressure (2.5).
    pub pressure: f64,
    /// Gravity magnitude (0.5), pointing −y.
    pub g: f64,
    /// Displacement amplitude (0.01); 0 gives the hydrostatic variant.
    pub amplitude: f64,
}

impl Default for RayleighTaylor {
    fn default() -> Self {
        Self {
            nx: 64,
            ny: 128,
            width: 1.0,
            height: 2.0,
            interface: 1.0,
            rho_heavy: 1.0,
            rho_light: 0.5,
            pressure: 2.5,
            g: 0.5,
            amplitude: 0.01,
        }
    }
}

impl RayleighTaylor {
    /// Hydrostatic density and pressure of the heavy (`heavy = true`) or light layer at `y`.
    pub fn hydrostatic(&self, heavy: bool, y: f64) -> (f64, f64) {
        let rho_i = if heavy {
            self.rho_heavy
        } else {
            self.rho_light
        };
        let scale = self.pressure / (rho_i * self.g);
        let f = (-(y - self.interface) / scale).exp();
        (rho_i * f, self.pressure * f)
    }

    /// Linear (incompressible, sharp-interface) growth rate √(A k g) of the seeded mode.
    pub fn growth_rate(&self) -> f64 {
        let atwood = (self.rho_heavy - self.rho_light) / (self.rho_heavy + self.rho_light);
        (atwood * 2.0 * PI / self.width * self.g).sqrt()
    }

    /// The initial condition: slots `["heavy", "light"]`.
    pub fn build(&self) -> Result<Setup, ProblemError> {
        let nx = count("nx", self.nx, 4)?;
        let ny = count("ny", self.ny, 4)?;
        positive("width", self.width)?;
        positive("height", self.height)?;
        positive("rho_heavy", self.rho_heavy)?;
        positive("rho_light", self.rho_light)?;
        positive("pressure", self.pressure)?;
        positive("g", self.g)?;
        non_negative("amplitude", self.amplitude)?;
        if !(self.interface > 0.0 && self.interface < self.height) {
            return Err(ProblemError::OutOfRange {
                name: "interface",
                value: self.interface,
                allowed: "(0, height)",
            });
        }
        let (dx, dy) = (self.width / nx as f64, self.height / ny as f64);
        if self.amplitude >= 0.5 * self.interface.min(self.height - self.interface) {
            return Err(ProblemError::OutOfRange {
                name: "amplitude",
                value: self.amplitude,
                allowed: "[0, half the distance from the interface to the nearer wall)",
            });
        }
        let yi = self.interface;
        // Taper τ(y0) and its derivative: 1 at the interface, 0 at both walls.
        let taper = |y0: f64| -> (f64, f64) {
            if y0 < yi {
                let a = 0.5 * PI / yi;
                ((a * y0).sin(), a * (a * y0).cos())
            } else {
                let a = 0.5 * PI / (self.height - yi);
                let s = self.height - y0;
                ((a * s).sin(), -a * (a * s).cos())
            }
        };
        let pts = cubic_lattice::<2>(
            Vector::<2>::zeros(),
            Vector::<2>::new(self.width, self.height),
            [nx, ny],
        )?;
        let k = 2.0 * PI / self.width;
        let particles = pts
            .into_iter()
            .map(|p| {
                let heavy = p.y > yi;
                let (t, dt) = taper(p.y);
                let s = (k * p.x).sin();
                let y = p.y - self.amplitude * s * t;
                // Area of the displaced cell: dx dy (1 + ∂δ/∂y0), δ = −A sin(kx) τ(y0).
                let jac = 1.0 - self.amplitude * s * dt;
                let (rho, pressure) = self.hydrostatic(heavy, y);
                SetupParticle {
                    pos: Vector::<2>::new(p.x, y),
                    vel: Vector::<2>::zeros(),
                    mass: rho * dx * dy * jac,
                    rho,
                    pressure,
                    spacing: (dx * dy).sqrt(),
                    slot: usize::from(!heavy),
                }
            })
            .collect();
        Ok(Setup {
            slots: vec!["heavy", "light"],
            particles,
            lo: Vector::<2>::zeros(),
            hi: Vector::<2>::new(self.width, self.height),
            periodic: [true, false],
            walls: vec![
                WallPlane {
                    axis: 1,
                    position: 0.0,
                    fluid_above: true,
                },
                WallPlane {
                    axis: 1,
                    position: self.height,
                    fluid_above: false,
                },
            ],
            inflow: None,
            outflow: None,
            gravity: Some(Vector::<2>::new(0.0, -self.g)),
        })
    }
}

/// The blob test (Agertz et al. 2007; paper §IV-C; validation.md §6): a uniform wind lattice
/// on [0, length] × [0, height] (periodic in both axes) at ρ_wind moving at `wind_speed` in
/// +x, and a circularly conformal blob of radius `radius` at rest, density χ ρ_wind, with
/// particle *areas* matched to the wind's (the paper's "volume matched"), all at one pressure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blob {
    /// Wind lattice points along x (1024 in the paper).
    pub nx: usize,
    /// Wind lattice points along y (256).
    pub ny: usize,
    /// Box length (40).
    pub length: f64,
    /// Box height (10).
    pub height: f64,
    /// Blob radius (1).
    pub radius: f64,
    /// Blob centre.
    pub center: Vector<2>,
    /// Wind density (1).
    pub rho_wind: f64,
    /// Density contrast χ (10).
    pub chi: f64,
    /// Pressure (1).
    pub pressure: f64,
    /// Wind speed (Mach × wind sound speed; the caller computes it from the EOS).
    pub wind_speed: f64,
}

impl Blob {
    /// The paper's set-up at `nx` × `ny` with the given wind speed.
    pub fn paper(nx: usize, ny: usize, wind_speed: f64) -> Self {
        Self {
            nx,
            ny,
            length: 40.0,
            height: 10.0,
            radius: 1.0,
            center: Vector::<2>::new(5.0, 5.0),
            rho_wind: 1.0,
            chi: 10.0,
            pressure: 1.0,
            wind_speed,
        }
    }

    /// The initial condition: slots `["wind", "blob"]`.
    pub fn build(&self) -> Result<Setup, ProblemError> {
        let nx = count("nx", self.nx, 4)?;
        let ny = count("ny", self.ny, 4)?;
        positive("length", self.length)?;
        positive("height", self.height)?;
        positive("radius", self.radius)?;
        positive("rho_wind", self.rho_wind)?;
        positive("chi", self.chi)?;
        positive("pressure", self.pressure)?;
        non_negative("wind_speed", self.wind_speed)?;
        let (dx, dy) = (self.length / nx as f64, self.height / ny as f64);
        let spacing = (dx * dy).sqrt();
        let n_rings = ((self.radius / spacing).round() as usize).max(1);
        let c = self.center;
        if c.x - self.radius < 0.0
            || c.x + self.radius > self.length
            || c.y - self.radius < 0.0
            || c.y + self.radius > self.height
        {
            return Err(ProblemError::OutOfRange {
                name: "center",
                value: c.x,
                allowed: "blob inside the box",
            });
        }
        let mut particles: Vec<SetupParticle> = cubic_lattice::<2>(
            Vector::<2>::zeros(),
            Vector::<2>::new(self.length, self.height),
            [nx, ny],
        )?
        .into_iter()
        .filter(|p| (p - c).norm() >= self.radius)
        .map(|p| SetupParticle {
            pos: p,
            vel: Vector::<2>::new(self.wind_speed, 0.0),
            mass: self.rho_wind * dx * dy,
            rho: self.rho_wind,
            pressure: self.pressure,
            spacing,
            slot: 0,
        })
        .collect();
        let rho_blob = self.chi * self.rho_wind;
        for (p, area) in conformal_disk(c, self.radius, n_rings)? {
            particles.push(SetupParticle {
                pos: p,
                vel: Vector::<2>::zeros(),
                mass: rho_blob * area,
                rho: rho_blob,
                pressure: self.pressure,
                spacing: self.radius / n_rings as f64,
                slot: 1,
            });
        }
        Ok(Setup::periodic_box(
            vec!["wind", "blob"],
            particles,
            Vector::<2>::new(self.length, self.height),
        ))
    }
}

/// The shock–water column (paper §IV-D; validation.md §7.1, the reference script's geometry):
/// a water disk of radius r at the origin in air at rest; a planar shock at x = `shock_x`
/// (−1.5 r) with the post-shock air upstream (x < shock_x) moving at `shocked_speed`; box
/// x ∈ [−0.6 L, 0.4 L], y ∈ [−H/2, H/2] with L = 27 r, H = 6.7 r; inflow of post-shock air at
/// the left edge, outflow at the right, free-slip walls at top and bottom.
///
/// Resolution: `n_radius` conformal rings across the radius (water spacing r/n). As the
/// paper: the post-shock air lattice has the water's spacing (node sizes roughly equal behind
/// the bow shock) and the pre-shock air is mass-matched to the post-shock air
/// (spacing × √(ρ₂/ρ₁)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShockWaterColumn {
    /// Conformal rings per column radius (50 in the paper).
    pub n_radius: usize,
    /// Column radius (0.011 m).
    pub radius: f64,
    /// Water density (1000 kg/m³).
    pub rho_water: f64,
    /// Pre-shock air density.
    pub rho_air: f64,
    /// Pre-shock pressure (also the water's).
    pub pressure: f64,
    /// Post-shock air density.
    pub shocked_rho: f64,
    /// Post-shock air pressure.
    pub shocked_pressure: f64,
    /// Post-shock air speed (+x).
    pub shocked_speed: f64,
    /// Initial shock position (−1.5 r).
    pub shock_x: f64,
}

impl ShockWaterColumn {
    /// Box length L = 27 r.
    pub fn length(&self) -> f64 {
        27.0 * self.radius
    }

    /// Box height H = 6.7 r.
    pub fn height(&self) -> f64 {
        6.7 * self.radius
    }

    /// Water lattice spacing r/n.
    pub fn spacing(&self) -> f64 {
        self.radius / self.n_radius as f64
    }

    /// The initial condition: slots `["air", "water"]`.
    pub fn build(&self) -> Result<Setup, ProblemError> {
        let n = count("n_radius", self.n_radius, 2)?;
        positive("radius", self.radius)?;
        positive("rho_water", self.rho_water)?;
        positive("rho_air", self.rho_air)?;
        positive("pressure", self.pressure)?;
        positive("shocked_rho", self.shocked_rho)?;
        positive("shocked_pressure", self.shocked_pressure)?;
        non_negative("shocked_speed", self.shocked_speed)?;
        let (l, hgt) = (self.length(), self.height());
        let lo = Vector::<2>::new(-0.6 * l, -0.5 * hgt);
        let hi = Vector::<2>::new(0.4 * l, 0.5 * hgt);
        if !(self.shock_x > lo.x && self.shock_x < -self.radius) {
            return Err(ProblemError::OutOfRange {
                name: "shock_x",
                value: self.shock_x,
                allowed: "(-0.6 L, -radius)",
            });
        }
        let dw = self.spacing();
        // Post-shock lattice: rows fitting the height exactly, columns ending at the shock.
        let ny2 = ((hgt / dw).round() as usize).max(1);
        let dy2 = hgt / ny2 as f64;
        let nx2 = (((self.shock_x - lo.x) / dy2).round() as usize).max(1);
        let dx2 = (self.shock_x - lo.x) / nx2 as f64;
        let m2 = self.shocked_rho * dx2 * dy2;
        let mut particles: Vec<SetupParticle> =
            cubic_lattice::<2>(lo, Vector::<2>::new(self.shock_x, hi.y), [nx2, ny2])?
                .into_iter()
                .map(|p| SetupParticle {
                    pos: p,
                    vel: Vector::<2>::new(self.shocked_speed, 0.0),
                    mass: m2,
                    rho: self.shocked_rho,
                    pressure: self.shocked_pressure,
                    spacing: (dx2 * dy2).sqrt(),
                    slot: 0,
                })
                .collect();
        // Pre-shock lattice mass-matched to the post-shock one.
        let d1 = (dx2 * dy2 * self.shocked_rho / self.rho_air).sqrt();
        let ny1 = ((hgt / d1).round() as usize).max(1);
        let nx1 = (((hi.x - self.shock_x) / d1).round() as usize).max(1);
        let (dx1, dy1) = ((hi.x - self.shock_x) / nx1 as f64, hgt / ny1 as f64);
        // Air cells centred outside the column are kept: the outermost water ring sits at
        // r − d_w/2 and the nearest air at ≥ r, so the gap is one spacing on average.
        let clear = self.radius;
        particles.extend(
            cubic_lattice::<2>(Vector::<2>::new(self.shock_x, lo.y), hi, [nx1, ny1])?
                .into_iter()
                .filter(|p| p.norm() >= clear)
                .map(|p| SetupParticle {
                    pos: p,
                    vel: Vector::<2>::zeros(),
                    mass: self.rho_air * dx1 * dy1,
                    rho: self.rho_air,
                    pressure: self.pressure,
                    spacing: (dx1 * dy1).sqrt(),
                    slot: 0,
                }),
        );
        for (p, area) in conformal_disk(Vector::<2>::zeros(), self.radius, n)? {
            particles.push(SetupParticle {
                pos: p,
                vel: Vector::<2>::zeros(),
                mass: self.rho_water * area,
                rho: self.rho_water,
                pressure: self.pressure,
                spacing: dw,
                slot: 1,
            });
        }
        let layer = (0..ny2).map(|k| lo.y + (k as f64 + 0.5) * dy2).collect();
        Ok(Setup {
            slots: vec!["air", "water"],
            particles,
            lo,
            hi,
            periodic: [false, false],
            walls: vec![
                WallPlane {
                    axis: 1,
                    position: lo.y,
                    fluid_above: true,
                },
                WallPlane {
                    axis: 1,
                    position: hi.y,
                    fluid_above: false,
                },
            ],
            inflow: Some(InflowPlane {
                position: lo.x,
                spacing: dx2,
                layer,
                rho: self.shocked_rho,
                pressure: self.shocked_pressure,
                speed: self.shocked_speed,
                mass: m2,
                slot: 0,
            }),
            outflow: Some(hi.x),
            gravity: None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn total_mass(s: &Setup, slot: Option<usize>) -> f64 {
        s.particles
            .iter()
            .filter(|p| slot.is_none_or(|k| p.slot == k))
            .map(|p| p.mass)
            .sum()
    }

    #[test]
    fn mcnally_mass_matches_the_profile_integral() {
        // ∫ρ dy over the unit box: 1.5 − 4·ρm·L·(1 − e^{−1/(4L)})·… ; evaluate by fine
        // quadrature of the same profile and compare with the lattice sum (midpoint rule,
        // error O(dx²) ≈ 1e-4 at n = 128 for ramps of width L = 0.025 ≈ 3 dx).
        let kh = KhMcnally::default();
        let s = kh.build().unwrap();
        assert_eq!(s.particles.len(), 128 * 128);
        let m = 200_000;
        let exact: f64 = (0..m)
            .map(|k| kh.profile((k as f64 + 0.5) / m as f64).0)
            .sum::<f64>()
            / m as f64;
        assert!((total_mass(&s, None) - exact).abs() < 2e-4, "{}", exact);
        // Profile continuity at the ramp joints (the four pieces meet at 1.5 and 0).
        for y in [0.25, 0.75] {
            let (a, b) = (kh.profile(y - 1e-12), kh.profile(y + 1e-12));
            assert!((a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9);
        }
        let inner = s.particles.iter().filter(|p| p.slot == 1).count();
        assert_eq!(inner, 128 * 64);
    }

    #[test]
    fn sharp_band_has_the_stated_densities_and_zero_momentum() {
        let s = KhSharp {
            n: 64,
            ..Default::default()
        }
        .build()
        .unwrap();
        // Equal areas of ±v at densities 2 and 1: net x momentum 0.5·(2·½ − 1·½) = 0.25.
        let px: f64 = s.particles.iter().map(|p| p.mass * p.vel.x).sum();
        assert!((px - 0.25).abs() < 1e-12, "{px}");
        assert!((total_mass(&s, Some(1)) - 1.0).abs() < 1e-12);
        assert!((total_mass(&s, Some(0)) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn rayleigh_taylor_is_hydrostatic_and_mass_conserving() {
        let rt = RayleighTaylor::default();
        // dP/dy = −ρ g for each layer (finite difference of the closed form).
        for heavy in [true, false] {
            for y in [0.3, 1.0, 1.7] {
                let e = 1e-6;
                let dp =
                    (rt.hydrostatic(heavy, y + e).1 - rt.hydrostatic(heavy, y - e).1) / (2.0 * e);
                let rho = rt.hydrostatic(heavy, y).0;
                assert!((dp + rho * rt.g).abs() < 1e-8 * rho, "{dp} {rho}");
            }
        }
        assert!((rt.growth_rate() - 1.0233).abs() < 1e-4);
        // The displacement only moves mass: total mass matches the undisplaced column to
        // the lattice quadrature error (the Jacobian term integrates to zero per column).
        let s0 = RayleighTaylor {
            amplitude: 0.0,
            ..rt
        }
        .build()
        .unwrap();
        let s1 = rt.build().unwrap();
        let (m0, m1) = (total_mass(&s0, None), total_mass(&s1, None));
        assert!((m0 - m1).abs() < 1e-4 * m0, "{m0} {m1}");
        // Interface displaced by exactly −A sin(2πx): the lowest heavy particle at x ≈ 1/4.
        let lowest = s1
            .particles
            .iter()
            .filter(|p| p.slot == 0)
            .map(|p| p.pos.y)
            .fold(f64::INFINITY, f64::min);
        assert!(lowest < 1.0 + 0.5 * 2.0 / 128.0 - 0.009, "{lowest}");
        assert!(
            RayleighTaylor {
                interface: 2.5,
                ..rt
            }
            .build()
            .is_err()
        );
    }

    #[test]
    fn blob_is_volume_matched() {
        // Paper resolution: 25.6 wind spacings per radius, rounded to 26 rings, so the ring
        // spacing (and the area per particle) differs from the lattice by the rounding,
        // (26/25.6)^2 - 1 = 3 % (ring particle counts round too: 5 % bound).
        let b = Blob::paper(1024, 256, 2.0);
        let s = b.build().unwrap();
        let blob_mass = total_mass(&s, Some(1));
        // The conformal rings tile the disk exactly: mass = χ ρ π R².
        assert!((blob_mass - 10.0 * PI).abs() < 1e-9 * blob_mass);
        let area: f64 = s
            .particles
            .iter()
            .filter(|p| p.slot == 1)
            .map(|p| p.mass / p.rho)
            .sum::<f64>()
            / s.particles.iter().filter(|p| p.slot == 1).count() as f64;
        let cell = (40.0 / 1024.0) * (10.0 / 256.0);
        assert!((area / cell - 1.0).abs() < 0.05, "{area} {cell}");
    }

    #[test]
    fn water_column_masses_and_lattices() {
        let r = 0.011;
        let s = ShockWaterColumn {
            n_radius: 10,
            radius: r,
            rho_water: 1000.0,
            rho_air: 1.17,
            pressure: 1.01e5,
            shocked_rho: 3.758,
            shocked_pressure: 6.619e5,
            shocked_speed: 574.6,
            shock_x: -1.5 * r,
        };
        let setup = s.build().unwrap();
        let water = total_mass(&setup, Some(1));
        assert!((water - 1000.0 * PI * r * r).abs() < 1e-9 * water);
        // Mass matching between the two air lattices: within the rounding of the row counts.
        let masses: Vec<f64> = setup
            .particles
            .iter()
            .filter(|p| p.slot == 0)
            .map(|p| p.mass)
            .collect();
        let (lo, hi) = masses
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), m| (a.min(*m), b.max(*m)));
        assert!(hi / lo < 1.1, "{lo} {hi}");
        // No air particle inside the column.
        assert!(
            setup
                .particles
                .iter()
                .filter(|p| p.slot == 0)
                .all(|p| p.pos.norm() > r)
        );
        let inflow = setup.inflow.unwrap();
        assert_eq!(inflow.layer.len(), (6.7f64 * 10.0).round() as usize);
    }
}
