//! Verlet (skin) mode: keep a neighbour table built with enlarged radii until particles have
//! moved (or radii grown) enough that it might miss a pair.

use crate::domain::norm2;
use crate::{Domain, NeighborError, NeighborList, NeighborSearch};
use rayon::prelude::*;
use sph_core::{Dim, Dimension, Vector};

/// Relative safety margin on the skin in the validity test, so that round-off in the
/// displacement and radius differences can never let a borderline pair slip out.
const SKIN_MARGIN: f64 = 1e-9;

/// A neighbour table with a skin (Verlet list), rebuilt only when needed.
///
/// A build at positions x⁰ with radii R⁰ stores every pair with |r⁰_ij| < max(R⁰_i, R⁰_j) + s
/// (s = skin): the search runs with radii R⁰ + s. Later, with positions x and radii R, let
/// Δx = max_k |x_k − x⁰_k| (minimum image on periodic axes) and ΔR = max_k max(R_k − R⁰_k, 0).
/// For a current pair, |r_ij| < max(R_i, R_j), the triangle inequality gives
/// |r⁰_ij| ≤ |r_ij| + 2Δx < max(R⁰_i, R⁰_j) + ΔR + 2Δx, so the stored table still contains
/// every current pair while
///
/// **2 Δx + ΔR ≤ s (1 − 10⁻⁹)**,
///
/// which is the criterion [`VerletList::update`] implements (the 10⁻⁹ is a round-off margin;
/// with ΔR = 0 it is "rebuild when some particle has moved more than half the skin"). A change
/// of particle count or domain also forces a rebuild, and so does [`VerletList::invalidate`],
/// which a caller must use after reordering the particles.
///
/// **The table is a superset** of the exact pairs: pair loops must still test
/// |r_ij| < max(R_i, R_j) with the current positions.
///
/// ```
/// use sph_core::Vector;
/// use sph_neighbors::{CellList, Domain, VerletList};
///
/// let mut pos: Vec<Vector<1>> = (0..5).map(|i| Vector::<1>::new(i as f64)).collect();
/// let radii = vec![1.2; 5];
/// let mut v = VerletList::new(CellList::default(), 0.4).unwrap();
/// assert!(v.update(&pos, &radii, &Domain::open()).unwrap()); // first call builds
/// pos[2].x += 0.15; // 2·0.15 ≤ 0.4: the table is still valid
/// assert!(!v.update(&pos, &radii, &Domain::open()).unwrap());
/// pos[2].x += 0.1; // 2·0.25 > 0.4: rebuild
/// assert!(v.update(&pos, &radii, &Domain::open()).unwrap());
/// assert_eq!(v.builds(), 2);
/// ```
#[derive(Debug, Clone)]
pub struct VerletList<const D: usize, S> {
    search: S,
    skin: f64,
    list: NeighborList,
    ref_pos: Vec<Vector<D>>,
    /// The radii of the last build, as the base values they were computed from
    /// (R⁰_i = `ref_scale` · `ref_base[i]`).
    ref_base: Vec<f64>,
    ref_scale: f64,
    ref_domain: Option<Domain<D>>,
    builds: usize,
}

impl<const D: usize, S: NeighborSearch<D>> VerletList<D, S>
where
    Dim<D>: Dimension<D>,
{
    /// A Verlet wrapper around `search` with the given skin (finite, ≥ 0). Nothing is built
    /// until the first [`VerletList::update`].
    pub fn new(search: S, skin: f64) -> Result<Self, NeighborError> {
        if !(skin.is_finite() && skin >= 0.0) {
            return Err(NeighborError::InvalidSkin(skin));
        }
        Ok(Self {
            search,
            skin,
            list: NeighborList::new(),
            ref_pos: Vec::new(),
            ref_base: Vec::new(),
            ref_scale: 1.0,
            ref_domain: None,
            builds: 0,
        })
    }

    /// The skin s.
    pub fn skin(&self) -> f64 {
        self.skin
    }

    /// Number of builds so far.
    pub fn builds(&self) -> usize {
        self.builds
    }

    /// The current table: a superset of the pairs with |r_ij| < max(R_i, R_j) as long as the
    /// last [`VerletList::update`] succeeded with the current positions and radii.
    pub fn list(&self) -> &NeighborList {
        &self.list
    }

    /// The current table, mutably (e.g. to sort its rows after a rebuild). Changing which
    /// pairs it holds voids the skin guarantee; reordering rows within a row does not.
    pub fn list_mut(&mut self) -> &mut NeighborList {
        &mut self.list
    }

    /// Force a rebuild at the next update (e.g. after the particles were reordered).
    pub fn invalidate(&mut self) {
        self.ref_domain = None;
    }

    /// The left-hand side 2Δx + ΔR of the validity criterion for the given state, or `None`
    /// if there is no valid table for it (never built, invalidated, particle count or domain
    /// changed).
    pub fn drift(
        &self,
        pos: &[Vector<D>],
        radii: &[f64],
        domain: &Domain<D>,
    ) -> Result<Option<f64>, NeighborError> {
        self.drift_of(pos, radii, 1.0, domain)
    }

    /// Make the table valid for the given state, rebuilding only if the criterion
    /// 2Δx + ΔR ≤ s (1 − 10⁻⁹) fails. Returns whether it rebuilt.
    pub fn update(
        &mut self,
        pos: &[Vector<D>],
        radii: &[f64],
        domain: &Domain<D>,
    ) -> Result<bool, NeighborError> {
        self.update_of(pos, radii, 1.0, domain)
    }

    /// As [`VerletList::update`] with the radii R_i = `scale` · `h_i` (e.g. the kernel
    /// extent times the smoothing lengths), computed where they are used instead of being
    /// passed as an array: a simulation keeps no array of radii. The radii are the bits of
    /// `scale * h[i]`, and the table is the one `update` gives for an array of them. The
    /// reference the next check compares against is `h` itself, so switching between `update`
    /// and `update_scaled` (or changing `scale`) forces a rebuild. The build's radii R + s are
    /// written into the reference buffer, so a rebuild allocates no array of them either.
    ///
    /// ```
    /// use sph_core::Vector;
    /// use sph_neighbors::{CellList, Domain, VerletList};
    ///
    /// let pos: Vec<Vector<1>> = (0..5).map(|i| Vector::<1>::new(i as f64)).collect();
    /// let h = vec![0.6; 5];
    /// let mut v = VerletList::new(CellList::default(), 0.4).unwrap();
    /// assert!(v.update_scaled(&pos, &h, 2.0, &Domain::open()).unwrap());
    /// assert_eq!(v.list().row(2), &[1, 3]); // R = 1.2, grown to 1.6 for the build
    /// assert!(!v.update_scaled(&pos, &h, 2.0, &Domain::open()).unwrap()); // still valid
    /// ```
    pub fn update_scaled(
        &mut self,
        pos: &[Vector<D>],
        h: &[f64],
        scale: f64,
        domain: &Domain<D>,
    ) -> Result<bool, NeighborError> {
        self.update_of(pos, h, scale, domain)
    }

    /// `drift` for the radii `scale * base[i]`; `scale` 1 gives the radii themselves, bit for
    /// bit (multiplying by 1 is exact).
    fn drift_of(
        &self,
        pos: &[Vector<D>],
        base: &[f64],
        scale: f64,
        domain: &Domain<D>,
    ) -> Result<Option<f64>, NeighborError> {
        domain.validate_with(pos, Some((base.len(), |i: usize| scale * base[i], 0.0)))?;
        if self.ref_domain.as_ref() != Some(domain)
            || pos.len() != self.ref_pos.len()
            || self.ref_scale.to_bits() != scale.to_bits()
        {
            return Ok(None);
        }
        let min_image = domain.min_image();
        let dx2 = pos
            .par_iter()
            .zip(&self.ref_pos)
            .map(|(p, p0)| norm2(&min_image.displacement(p, p0)))
            .reduce(|| 0.0, f64::max);
        let dr = base
            .par_iter()
            .zip(&self.ref_base)
            .map(|(b, b0)| (scale * b - scale * b0).max(0.0))
            .reduce(|| 0.0, f64::max);
        Ok(Some(2.0 * dx2.sqrt() + dr))
    }

    fn update_of(
        &mut self,
        pos: &[Vector<D>],
        base: &[f64],
        scale: f64,
        domain: &Domain<D>,
    ) -> Result<bool, NeighborError> {
        if let Some(drift) = self.drift_of(pos, base, scale, domain)?
            && drift <= self.skin * (1.0 - SKIN_MARGIN)
        {
            return Ok(false);
        }
        // The search radii R + s go into the reference buffer, which the new reference
        // replaces right after the build: no second array. Until then there is no valid
        // reference (a failed build leaves the list to be rebuilt).
        self.ref_domain = None;
        self.ref_base.clear();
        self.ref_base
            .extend(base.iter().map(|b| scale * b + self.skin));
        self.search
            .build_into(pos, &self.ref_base, domain, &mut self.list)?;
        self.ref_pos.clear();
        self.ref_pos.extend_from_slice(pos);
        self.ref_base.clear();
        self.ref_base.extend_from_slice(base);
        self.ref_scale = scale;
        self.ref_domain = Some(*domain);
        self.builds += 1;
        Ok(true)
    }
}
