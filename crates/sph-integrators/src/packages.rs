//! Physics packages a scene composes: body forces and boundaries. A scene pays only for the
//! packages it lists.

use serde::{Deserialize, Serialize};
use sph_core::{Particles, Vector};

/// A body force (adds to dv/dt of real particles).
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
