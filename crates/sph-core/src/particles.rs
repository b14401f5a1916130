use crate::error::CoreError;
use crate::material::MaterialId;
use crate::tensor::{SymTensor, Vector};
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// The values needed to create one particle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParticleInit<const D: usize> {
    /// Position.
    pub pos: Vector<D>,
    /// Velocity.
    pub vel: Vector<D>,
    /// Mass (> 0).
    pub mass: f64,
    /// Mass density (> 0).
    pub rho: f64,
    /// Specific internal energy (J/kg in SI).
    pub u: f64,
    /// Smoothing length (> 0), in the project's convention (see `sph-kernels`).
    pub h: f64,
    /// Material.
    pub material: MaterialId,
}

/// Structure-of-arrays particle storage.
///
/// Every always-present field is a `Vec` of length [`Particles::len`]; the optional
/// strength fields (deviatoric stress, plastic strain) are `None` until
/// [`Particles::enable_strength`] allocates them, so a fluid-only scene pays nothing for
/// them. Fields are private so that their lengths always agree; slices are handed out
/// through accessors, and [`Particles::fields_mut`] gives simultaneous mutable access to
/// all of them (what an integrator needs).
///
/// Each particle has a stable `id` (its index at creation) that survives reordering.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Particles<const D: usize> {
    pos: Vec<Vector<D>>,
    vel: Vec<Vector<D>>,
    mass: Vec<f64>,
    rho: Vec<f64>,
    u: Vec<f64>,
    h: Vec<f64>,
    material: Vec<MaterialId>,
    id: Vec<u64>,
    stress: Option<Vec<SymTensor<D>>>,
    plastic_strain: Option<Vec<f64>>,
    next_id: u64,
}

/// Simultaneous mutable access to every field of a [`Particles`] set.
#[derive(Debug)]
pub struct ParticleFieldsMut<'a, const D: usize> {
    /// Positions.
    pub pos: &'a mut [Vector<D>],
    /// Velocities.
    pub vel: &'a mut [Vector<D>],
    /// Masses.
    pub mass: &'a mut [f64],
    /// Densities.
    pub rho: &'a mut [f64],
    /// Specific internal energies.
    pub u: &'a mut [f64],
    /// Smoothing lengths.
    pub h: &'a mut [f64],
    /// Material ids.
    pub material: &'a mut [MaterialId],
    /// Deviatoric stress, if allocated.
    pub stress: Option<&'a mut [SymTensor<D>]>,
    /// Plastic strain, if allocated.
    pub plastic_strain: Option<&'a mut [f64]>,
}

impl<const D: usize> Default for Particles<D> {
    fn default() -> Self {
        Self::new()
    }
}

macro_rules! accessors {
    ($($name:ident, $name_mut:ident : $t:ty, $doc:literal;)*) => {
        $(
            #[doc = concat!("Slice of ", $doc, ".")]
            pub fn $name(&self) -> &[$t] {
                &self.$name
            }
            #[doc = concat!("Mutable slice of ", $doc, ".")]
            pub fn $name_mut(&mut self) -> &mut [$t] {
                &mut self.$name
            }
        )*
    };
}

impl<const D: usize> Particles<D> {
    /// An empty set.
    pub fn new() -> Self {
        Self::with_capacity(0)
    }

    /// An empty set with room for `n` particles.
    pub fn with_capacity(n: usize) -> Self {
        Self {
            pos: Vec::with_capacity(n),
            vel: Vec::with_capacity(n),
            mass: Vec::with_capacity(n),
            rho: Vec::with_capacity(n),
            u: Vec::with_capacity(n),
            h: Vec::with_capacity(n),
            material: Vec::with_capacity(n),
            id: Vec::with_capacity(n),
            stress: None,
            plastic_strain: None,
            next_id: 0,
        }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// True if there are no particles.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Append a particle; its id is the number of particles ever pushed before it. Optional
    /// fields, if allocated, get zero entries.
    pub fn push(&mut self, p: ParticleInit<D>) {
        let id = self.next_id;
        self.next_id += 1;
        self.pos.push(p.pos);
        self.vel.push(p.vel);
        self.mass.push(p.mass);
        self.rho.push(p.rho);
        self.u.push(p.u);
        self.h.push(p.h);
        self.material.push(p.material);
        self.id.push(id);
        if let Some(s) = &mut self.stress {
            s.push(SymTensor::zeros());
        }
        if let Some(e) = &mut self.plastic_strain {
            e.push(0.0);
        }
    }

    /// Append an image of particle `owner` (a boundary ghost) at `pos` with velocity `vel`:
    /// every other field, the id included, is copied from the owner, so ghosts never take a
    /// fresh id.
    pub fn push_image(&mut self, owner: usize, pos: Vector<D>, vel: Vector<D>) {
        self.pos.push(pos);
        self.vel.push(vel);
        self.mass.push(self.mass[owner]);
        self.rho.push(self.rho[owner]);
        self.u.push(self.u[owner]);
        self.h.push(self.h[owner]);
        self.material.push(self.material[owner]);
        self.id.push(self.id[owner]);
        if let Some(s) = &mut self.stress {
            s.push(s[owner]);
        }
        if let Some(e) = &mut self.plastic_strain {
            e.push(e[owner]);
        }
    }

    /// Keep the first `n` particles (drops boundary ghosts appended after the real ones).
    pub fn truncate(&mut self, n: usize) {
        self.pos.truncate(n);
        self.vel.truncate(n);
        self.mass.truncate(n);
        self.rho.truncate(n);
        self.u.truncate(n);
        self.h.truncate(n);
        self.material.truncate(n);
        self.id.truncate(n);
        if let Some(s) = &mut self.stress {
            s.truncate(n);
        }
        if let Some(e) = &mut self.plastic_strain {
            e.truncate(n);
        }
    }

    /// Remove the particles whose `keep` flag is false (outflow), preserving the order of
    /// the others. `keep.len()` must equal `len()`.
    pub fn retain(&mut self, keep: &[bool]) -> Result<(), CoreError> {
        if keep.len() != self.len() {
            return Err(CoreError::LengthMismatch {
                field: "keep",
                expected: self.len(),
                found: keep.len(),
            });
        }
        let perm: Vec<usize> = (0..self.len()).filter(|&i| keep[i]).collect();
        fn gather<T: Copy>(v: &mut Vec<T>, perm: &[usize]) {
            let out: Vec<T> = perm.iter().map(|&p| v[p]).collect();
            *v = out;
        }
        gather(&mut self.pos, &perm);
        gather(&mut self.vel, &perm);
        gather(&mut self.mass, &perm);
        gather(&mut self.rho, &perm);
        gather(&mut self.u, &perm);
        gather(&mut self.h, &perm);
        gather(&mut self.material, &perm);
        gather(&mut self.id, &perm);
        if let Some(s) = &mut self.stress {
            gather(s, &perm);
        }
        if let Some(e) = &mut self.plastic_strain {
            gather(e, &perm);
        }
        Ok(())
    }

    accessors! {
        pos, pos_mut: Vector<D>, "positions";
        vel, vel_mut: Vector<D>, "velocities";
        mass, mass_mut: f64, "masses";
        rho, rho_mut: f64, "mass densities";
        u, u_mut: f64, "specific internal energies";
        h, h_mut: f64, "smoothing lengths";
        material, material_mut: MaterialId, "material ids";
    }

    /// Stable particle ids (index at creation).
    pub fn id(&self) -> &[u64] {
        &self.id
    }

    /// Allocate the deviatoric-stress and plastic-strain fields (zero-initialised) if they
    /// are not allocated yet. Only scenes with a solid material call this.
    pub fn enable_strength(&mut self) {
        let n = self.len();
        if self.stress.is_none() {
            self.stress = Some(vec![SymTensor::zeros(); n]);
        }
        if self.plastic_strain.is_none() {
            self.plastic_strain = Some(vec![0.0; n]);
        }
    }

    /// True if the strength fields are allocated.
    pub fn has_strength(&self) -> bool {
        self.stress.is_some()
    }

    /// Deviatoric stress, if allocated.
    pub fn stress(&self) -> Option<&[SymTensor<D>]> {
        self.stress.as_deref()
    }

    /// Mutable deviatoric stress, if allocated.
    pub fn stress_mut(&mut self) -> Option<&mut [SymTensor<D>]> {
        self.stress.as_deref_mut()
    }

    /// Plastic strain, if allocated.
    pub fn plastic_strain(&self) -> Option<&[f64]> {
        self.plastic_strain.as_deref()
    }

    /// Mutable plastic strain, if allocated.
    pub fn plastic_strain_mut(&mut self) -> Option<&mut [f64]> {
        self.plastic_strain.as_deref_mut()
    }

    /// All fields at once, mutably.
    pub fn fields_mut(&mut self) -> ParticleFieldsMut<'_, D> {
        ParticleFieldsMut {
            pos: &mut self.pos,
            vel: &mut self.vel,
            mass: &mut self.mass,
            rho: &mut self.rho,
            u: &mut self.u,
            h: &mut self.h,
            material: &mut self.material,
            stress: self.stress.as_deref_mut(),
            plastic_strain: self.plastic_strain.as_deref_mut(),
        }
    }

    /// Bytes of heap memory per particle for the fields currently allocated.
    pub fn bytes_per_particle(&self) -> usize {
        let mut b = 2 * std::mem::size_of::<Vector<D>>()
            + 4 * std::mem::size_of::<f64>()
            + std::mem::size_of::<MaterialId>()
            + std::mem::size_of::<u64>();
        if self.stress.is_some() {
            b += std::mem::size_of::<SymTensor<D>>();
        }
        if self.plastic_strain.is_some() {
            b += std::mem::size_of::<f64>();
        }
        b
    }

    /// Reorder by a gather permutation: after the call, particle `k` holds what particle
    /// `perm[k]` held before. `perm` must be a bijection of `0..len`.
    pub fn reorder(&mut self, perm: &[usize]) -> Result<(), CoreError> {
        let n = self.len();
        if perm.len() != n {
            return Err(CoreError::InvalidPermutation(format!(
                "length {} for {} particles",
                perm.len(),
                n
            )));
        }
        let mut seen = vec![false; n];
        for &p in perm {
            if p >= n {
                return Err(CoreError::InvalidPermutation(format!(
                    "index {p} out of range 0..{n}"
                )));
            }
            if std::mem::replace(&mut seen[p], true) {
                return Err(CoreError::InvalidPermutation(format!(
                    "index {p} appears twice"
                )));
            }
        }
        fn gather<T: Copy>(v: &mut Vec<T>, perm: &[usize]) {
            let out: Vec<T> = perm.iter().map(|&p| v[p]).collect();
            *v = out;
        }
        gather(&mut self.pos, perm);
        gather(&mut self.vel, perm);
        gather(&mut self.mass, perm);
        gather(&mut self.rho, perm);
        gather(&mut self.u, perm);
        gather(&mut self.h, perm);
        gather(&mut self.material, perm);
        gather(&mut self.id, perm);
        if let Some(s) = &mut self.stress {
            gather(s, perm);
        }
        if let Some(e) = &mut self.plastic_strain {
            gather(e, perm);
        }
        Ok(())
    }

    /// Maximal runs of consecutive particles with the same material, in index order.
    /// Equation-of-state evaluation dispatches once per run, not once per particle.
    pub fn material_runs(&self) -> Vec<(MaterialId, Range<usize>)> {
        let mut runs = Vec::new();
        let mut start = 0;
        for i in 1..=self.len() {
            if i == self.len() || self.material[i] != self.material[start] {
                runs.push((self.material[start], start..i));
                start = i;
            }
        }
        runs
    }

    /// Check the state: all lengths agree, every value is finite, mass, density and
    /// smoothing length are positive. Returns the first problem found.
    pub fn validate(&self) -> Result<(), CoreError> {
        let n = self.len();
        let lens: [(&'static str, usize); 7] = [
            ("vel", self.vel.len()),
            ("mass", self.mass.len()),
            ("rho", self.rho.len()),
            ("u", self.u.len()),
            ("h", self.h.len()),
            ("material", self.material.len()),
            ("id", self.id.len()),
        ];
        for (field, found) in lens {
            if found != n {
                return Err(CoreError::LengthMismatch {
                    field,
                    expected: n,
                    found,
                });
            }
        }
        for i in 0..n {
            check_vec("pos", i, &self.pos[i])?;
            check_vec("vel", i, &self.vel[i])?;
            check_positive("mass", i, self.mass[i])?;
            check_positive("rho", i, self.rho[i])?;
            if !self.u[i].is_finite() {
                return Err(CoreError::NonFinite {
                    field: "u",
                    index: i,
                    value: self.u[i],
                });
            }
            check_positive("h", i, self.h[i])?;
            if let Some(s) = &self.stress
                && !s[i].is_finite()
            {
                return Err(CoreError::NonFinite {
                    field: "stress",
                    index: i,
                    value: s[i]
                        .as_tensor()
                        .iter()
                        .copied()
                        .find(|x| !x.is_finite())
                        .unwrap_or(f64::NAN),
                });
            }
        }
        Ok(())
    }
}

fn check_vec<const D: usize>(
    field: &'static str,
    index: usize,
    v: &Vector<D>,
) -> Result<(), CoreError> {
    match v.iter().find(|x| !x.is_finite()) {
        Some(&value) => Err(CoreError::NonFinite {
            field,
            index,
            value,
        }),
        None => Ok(()),
    }
}

fn check_positive(field: &'static str, index: usize, value: f64) -> Result<(), CoreError> {
    if !value.is_finite() {
        Err(CoreError::NonFinite {
            field,
            index,
            value,
        })
    } else if value <= 0.0 {
        Err(CoreError::OutOfRange {
            field,
            index,
            value,
            allowed: "(0, inf)",
        })
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn cloud(n: usize) -> Particles<3> {
        let mut p = Particles::with_capacity(n);
        for i in 0..n {
            let x = i as f64;
            p.push(ParticleInit {
                pos: Vector::<3>::new(x, 2.0 * x, -x),
                vel: Vector::<3>::new(-x, 0.5, 0.0),
                mass: 1.0 + x,
                rho: 2.0 + x,
                u: 3.0 + x,
                h: 0.1 + x,
                material: MaterialId((i % 3) as u16),
            });
        }
        p
    }

    proptest! {
        #[test]
        fn reorder_moves_every_field_together(perm in Just((0..40usize).collect::<Vec<_>>()).prop_shuffle()) {
            let mut p = cloud(40);
            p.enable_strength();
            for (i, s) in p.stress_mut().unwrap().iter_mut().enumerate() {
                s.set(0, 1, i as f64);
            }
            let orig = p.clone();
            p.reorder(&perm).unwrap();
            for (k, &old) in perm.iter().enumerate() {
                prop_assert_eq!(p.id()[k], old as u64);
                prop_assert_eq!(p.pos()[k], orig.pos()[old]);
                prop_assert_eq!(p.vel()[k], orig.vel()[old]);
                prop_assert_eq!(p.mass()[k], orig.mass()[old]);
                prop_assert_eq!(p.rho()[k], orig.rho()[old]);
                prop_assert_eq!(p.u()[k], orig.u()[old]);
                prop_assert_eq!(p.h()[k], orig.h()[old]);
                prop_assert_eq!(p.material()[k], orig.material()[old]);
                prop_assert_eq!(p.stress().unwrap()[k], orig.stress().unwrap()[old]);
            }
            // Undo with the inverse permutation: back to the original bitwise.
            let mut inv = vec![0; perm.len()];
            for (k, &old) in perm.iter().enumerate() { inv[old] = k; }
            p.reorder(&inv).unwrap();
            prop_assert_eq!(p, orig);
        }
    }

    #[test]
    fn reorder_rejects_bad_permutations() {
        let mut p = cloud(3);
        assert!(matches!(
            p.reorder(&[0, 1]),
            Err(CoreError::InvalidPermutation(_))
        ));
        assert!(matches!(
            p.reorder(&[0, 1, 1]),
            Err(CoreError::InvalidPermutation(_))
        ));
        assert!(matches!(
            p.reorder(&[0, 1, 3]),
            Err(CoreError::InvalidPermutation(_))
        ));
    }

    #[test]
    fn strength_fields_are_optional() {
        let mut p = cloud(5);
        let fluid_bytes = p.bytes_per_particle();
        assert!(p.stress().is_none() && p.plastic_strain().is_none());
        p.enable_strength();
        assert!(p.bytes_per_particle() > fluid_bytes);
        p.push(ParticleInit { ..cloudless() });
        assert_eq!(p.stress().unwrap().len(), 6);
        assert_eq!(p.plastic_strain().unwrap().len(), 6);
        assert_eq!(p.id()[5], 5);
    }

    #[test]
    fn images_copy_the_owner_and_truncate_removes_them() {
        let mut p = cloud(3);
        p.push_image(1, Vector::<3>::new(9.0, 9.0, 9.0), Vector::<3>::zeros());
        assert_eq!(p.len(), 4);
        assert_eq!(p.id()[3], p.id()[1]);
        assert_eq!(p.rho()[3], p.rho()[1]);
        p.truncate(3);
        assert_eq!(p, cloud(3));
        // A new particle after images still gets a fresh id.
        p.push(cloudless());
        assert_eq!(p.id()[3], 3);
        p.retain(&[true, false, true, true]).unwrap();
        assert_eq!(p.id(), &[0, 2, 3]);
        assert!(p.retain(&[true]).is_err());
    }

    fn cloudless() -> ParticleInit<3> {
        ParticleInit {
            pos: Vector::<3>::zeros(),
            vel: Vector::<3>::zeros(),
            mass: 1.0,
            rho: 1.0,
            u: 0.0,
            h: 1.0,
            material: MaterialId(0),
        }
    }

    #[test]
    fn validate_names_the_field_and_particle() {
        let mut p = cloud(4);
        assert!(p.validate().is_ok());
        p.rho_mut()[2] = -1.0;
        assert_eq!(
            p.validate(),
            Err(CoreError::OutOfRange {
                field: "rho",
                index: 2,
                value: -1.0,
                allowed: "(0, inf)"
            })
        );
        p.rho_mut()[2] = 1.0;
        p.pos_mut()[1].y = f64::NAN;
        assert!(matches!(
            p.validate(),
            Err(CoreError::NonFinite {
                field: "pos",
                index: 1,
                ..
            })
        ));
    }

    #[test]
    fn material_runs_cover_all_particles() {
        let p = cloud(7);
        let runs = p.material_runs();
        assert_eq!(runs.len(), 7);
        let mut q = cloud(6);
        let perm = [0, 3, 1, 4, 2, 5];
        q.reorder(&perm).unwrap();
        let runs = q.material_runs();
        assert_eq!(
            runs,
            vec![
                (MaterialId(0), 0..2),
                (MaterialId(1), 2..4),
                (MaterialId(2), 4..6)
            ]
        );
        assert!(Particles::<2>::new().material_runs().is_empty());
    }
}
