//! Physics packages a scene composes: body forces and boundaries. A scene pays only for the
//! packages it lists.

use serde::{Deserialize, Serialize};
use sph_core::{Particles, Vector};

/// A body force (adds to dv/dt of real particles).
///
/// ```
/// use sph_core::{Particles, Vector};
/// use sph_integrators::{BodyForce, ConstantGravity};
///
/// let g = ConstantGravity::<2> { g: Vector::<2>::new(0.0, -9.81) };
/// let mut a = vec![Vector::<2>::zeros(); 3];
/// g.add_acceleration(&Particles::<2>::new(), 0.0, &mut a);
/// assert_eq!(a[2].y, -9.81);
/// // Potential energy per unit mass rises with height: φ = −g·x.
/// assert!((g.potential(&Vector::<2>::new(0.0, 2.0)) - 19.62).abs() < 1e-12);
/// ```
pub trait BodyForce<const D: usize>: Send + Sync + std::fmt::Debug {
    /// Add the acceleration at time `t` to `dvdt` (length `n_real`).
    fn add_acceleration(&self, particles: &Particles<D>, t: f64, dvdt: &mut [Vector<D>]);
    /// Potential energy per unit mass at a position (for the energy diagnostic).
    fn potential(&self, x: &Vector<D>) -> f64;
}

/// Constant gravitational acceleration g.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ConstantGravity<const D: usize> {
    /// The acceleration vector.
    #[serde(with = "vec_serde")]
    pub g: Vector<D>,
}

mod vec_serde {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};
    use sph_core::Vector;
    pub fn serialize<S: Serializer, const D: usize>(
        v: &Vector<D>,
        s: S,
    ) -> Result<S::Ok, S::Error> {
        v.as_slice().serialize(s)
    }
    pub fn deserialize<'de, De: Deserializer<'de>, const D: usize>(
        d: De,
    ) -> Result<Vector<D>, De::Error> {
        let v = Vec::<f64>::deserialize(d)?;
        if v.len() != D {
            return Err(serde::de::Error::custom(format!(
                "expected {D} components, found {}",
                v.len()
            )));
        }
        Ok(Vector::<D>::from_column_slice(&v))
    }
}

impl<const D: usize> BodyForce<D> for ConstantGravity<D> {
    fn add_acceleration(&self, _p: &Particles<D>, _t: f64, dvdt: &mut [Vector<D>]) {
        for a in dvdt {
            *a += self.g;
        }
    }
    fn potential(&self, x: &Vector<D>) -> f64 {
        -self.g.dot(x)
    }
}

/// Which side of a wall the fluid is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WallSide {
    /// The fluid lies at coordinates above the wall (a lower wall).
    Lower,
    /// The fluid lies below the wall (an upper wall).
    Upper,
}

/// A reflecting (free-slip) plane wall at `position` along `axis`, realised by mirror ghosts:
/// every real particle within reach of the wall gets an image with the normal velocity
/// reversed, so the pressure gradient at the wall is symmetric and no particle crosses it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReflectingWall {
    /// Axis normal to the wall (0 = x).
    pub axis: usize,
    /// Wall coordinate.
    pub position: f64,
    /// Side of the fluid.
    pub side: WallSide,
}

impl ReflectingWall {
    /// Distance of x from the wall on the fluid side (negative if x has crossed it).
    pub fn distance<const D: usize>(&self, x: &Vector<D>) -> f64 {
        match self.side {
            WallSide::Lower => x[self.axis] - self.position,
            WallSide::Upper => self.position - x[self.axis],
        }
    }

    /// Mirror a point across the wall.
    pub fn mirror<const D: usize>(&self, x: &Vector<D>) -> Vector<D> {
        let mut y = *x;
        y[self.axis] = 2.0 * self.position - x[self.axis];
        y
    }

    /// Reflect a particle that has crossed the wall back inside, reversing its normal velocity.
    pub fn enforce<const D: usize>(&self, x: &mut Vector<D>, v: &mut Vector<D>) {
        if self.distance(x) < 0.0 {
            *x = self.mirror(x);
            let a = self.axis;
            v[a] = -v[a];
        }
    }
}

/// An inflow plane: particles with a prescribed state (density, energy, velocity normal to the
/// plane) are created upstream in a buffer of width `buffer` outside the domain and advected
/// through it at the inflow speed; their derivatives are overridden while in the buffer, so the
/// interior sees a full kernel support of inflow state. Once a particle crosses the plane it
/// evolves freely. A new layer is created whenever the most upstream layer has moved one
/// `spacing` into the buffer.
#[derive(Debug, Clone, PartialEq)]
pub struct Inflow<const D: usize> {
    /// Axis normal to the plane.
    pub axis: usize,
    /// Plane coordinate.
    pub position: f64,
    /// Side of the domain interior: `Lower` means the interior is above the plane (flow along
    /// +axis), `Upper` the opposite.
    pub side: WallSide,
    /// Buffer width (at least the kernel support radius).
    pub buffer: f64,
    /// Layer spacing along the axis.
    pub spacing: f64,
    /// Transverse positions of one layer (the axis component is ignored).
    pub layer: Vec<Vector<D>>,
    /// Prescribed density.
    pub rho: f64,
    /// Prescribed specific internal energy.
    pub u: f64,
    /// Inflow speed (> 0, into the domain).
    pub speed: f64,
    /// Mass of each created particle.
    pub mass: f64,
    /// Smoothing length of each created particle.
    pub h: f64,
    /// Material of the created particles.
    pub material: sph_core::MaterialId,
    /// Axis coordinate of the most upstream layer (moves with the flow).
    pub upstream: f64,
}

impl<const D: usize> Inflow<D> {
    /// Direction into the domain (+1 for a lower plane).
    pub fn sign(&self) -> f64 {
        match self.side {
            WallSide::Lower => 1.0,
            WallSide::Upper => -1.0,
        }
    }

    /// The prescribed velocity.
    pub fn velocity(&self) -> Vector<D> {
        let mut v = Vector::<D>::zeros();
        v[self.axis] = self.sign() * self.speed;
        v
    }

    /// True if `x` lies in the buffer (outside the domain, within `buffer` of the plane).
    pub fn in_buffer(&self, x: &Vector<D>) -> bool {
        let d = self.sign() * (self.position - x[self.axis]);
        d > 0.0 && d <= self.buffer + self.spacing
    }

    fn particle(&self, t: &Vector<D>, coord: f64) -> sph_core::ParticleInit<D> {
        let mut pos = *t;
        pos[self.axis] = coord;
        sph_core::ParticleInit {
            pos,
            vel: self.velocity(),
            mass: self.mass,
            rho: self.rho,
            u: self.u,
            h: self.h,
            material: self.material,
        }
    }

    /// The layers that fill the buffer initially (call once before the run), and set
    /// `upstream` to the last of them.
    pub fn initial_particles(&mut self) -> Vec<sph_core::ParticleInit<D>> {
        let n = (self.buffer / self.spacing).ceil() as usize;
        let mut out = Vec::with_capacity(n * self.layer.len());
        for k in 0..n {
            let coord = self.position - self.sign() * (k as f64 + 0.5) * self.spacing;
            out.extend(self.layer.iter().map(|t| self.particle(t, coord)));
            self.upstream = coord;
        }
        out
    }

    /// Advance the upstream layer by `dt` and return the new layers needed to keep the buffer
    /// full.
    pub fn advance(&mut self, dt: f64) -> Vec<sph_core::ParticleInit<D>> {
        self.upstream += self.sign() * self.speed * dt;
        let mut out = Vec::new();
        // The layer spacing is kept exactly: a new layer appears one spacing upstream of the
        // last one as soon as that position is inside the buffer.
        while self.sign() * (self.position - (self.upstream - self.sign() * self.spacing))
            <= self.buffer
        {
            self.upstream -= self.sign() * self.spacing;
            let coord = self.upstream;
            out.extend(self.layer.iter().map(|t| self.particle(t, coord)));
        }
        out
    }
}

/// An outflow plane: particles farther than `buffer` beyond it are removed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Outflow {
    /// Axis normal to the plane.
    pub axis: usize,
    /// Plane coordinate.
    pub position: f64,
    /// Side of the domain interior (`Upper`: the interior is below the plane).
    pub side: WallSide,
    /// Distance beyond the plane after which particles are removed (≥ the support radius,
    /// so that interior particles keep full support).
    pub buffer: f64,
}

impl Outflow {
    fn distance_beyond<const D: usize>(&self, x: &Vector<D>) -> f64 {
        match self.side {
            WallSide::Upper => x[self.axis] - self.position,
            WallSide::Lower => self.position - x[self.axis],
        }
    }

    /// True if the particle at `x` is past the plane (in the outflow buffer or gone).
    pub fn beyond<const D: usize>(&self, x: &Vector<D>) -> bool {
        self.distance_beyond(x) > 0.0
    }

    /// True if the particle at `x` has left for good.
    pub fn gone<const D: usize>(&self, x: &Vector<D>) -> bool {
        self.distance_beyond(x) > self.buffer
    }
}
