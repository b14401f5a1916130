use crate::NeighborError;
use sph_core::Vector;

/// The simulation domain as the neighbour search sees it: a box `[lo, hi)` that is periodic
/// along any subset of the axes.
///
/// Along a periodic axis the box must be finite with `lo < hi`, every particle must satisfy
/// `lo <= x < hi`, and every support radius must be smaller than half the box length, so that
/// the minimum image is the only image that can be a neighbour. Along an open axis `lo` and
/// `hi` are ignored (the searches use the particles' bounding box).
///
/// ```
/// use sph_core::Vector;
/// use sph_neighbors::Domain;
///
/// // Periodic in x with period 1, open in y.
/// let d = Domain::<2>::new(Vector::<2>::new(0.0, 0.0), Vector::<2>::new(1.0, 1.0), [true, false]);
/// let r = d.displacement(&Vector::<2>::new(0.05, 0.0), &Vector::<2>::new(0.95, 2.0));
/// assert!((r.x - 0.1).abs() < 1e-15); // wrapped through the periodic face
/// assert_eq!(r.y, -2.0); // open axis: plain difference
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Domain<const D: usize> {
    /// Lower corner of the box (used along periodic axes only).
    pub lo: Vector<D>,
    /// Upper corner of the box (used along periodic axes only).
    pub hi: Vector<D>,
    /// Which axes are periodic.
    pub periodic: [bool; D],
}

impl<const D: usize> Domain<D> {
    /// A box that is periodic along the axes flagged in `periodic` and open along the others.
    pub fn new(lo: Vector<D>, hi: Vector<D>, periodic: [bool; D]) -> Self {
        Self { lo, hi, periodic }
    }

    /// An unbounded domain: open along every axis.
    pub fn open() -> Self {
        Self {
            lo: Vector::<D>::zeros(),
            hi: Vector::<D>::zeros(),
            periodic: [false; D],
        }
    }

    /// A box periodic along every axis.
    pub fn periodic(lo: Vector<D>, hi: Vector<D>) -> Self {
        Self {
            lo,
            hi,
            periodic: [true; D],
        }
    }

    /// Box length `hi − lo` along `axis` (meaningful along periodic axes).
    pub fn length(&self, axis: usize) -> f64 {
        self.hi[axis] - self.lo[axis]
    }

    /// True if at least one axis is periodic.
    pub fn any_periodic(&self) -> bool {
        self.periodic.iter().any(|&p| p)
    }

    /// The displacement r_i − r_j, taking the minimum image along periodic axes.
    ///
    /// Along a periodic axis of length L the plain difference d = x_i − x_j (which lies in
    /// (−L, L) for particles inside the box) is moved by one period when |d| > L/2. The exact
    /// floating-point operations, `(x_i − x_j) − L` or `(x_i − x_j) + L`, are the ones the cell
    /// list uses for a wrapped stencil cell, so both give bitwise the same r_ij for every pair.
    /// In loops over many pairs, take [`Self::min_image`] once instead.
    #[inline]
    pub fn displacement(&self, ri: &Vector<D>, rj: &Vector<D>) -> Vector<D> {
        self.min_image().displacement(ri, rj)
    }

    /// The minimum-image rule of this domain with L and L/2 computed once, for pair loops:
    /// [`MinImage::displacement`] is the rule itself ([`Self::displacement`] builds one per
    /// call).
    pub fn min_image(&self) -> MinImage<D> {
        let mut len = [0.0; D];
        let mut half = [f64::INFINITY; D];
        for a in 0..D {
            if self.periodic[a] {
                len[a] = self.hi[a] - self.lo[a];
                half[a] = 0.5 * len[a];
            }
        }
        MinImage { len, half }
    }

    /// Wrap a position into `[lo, hi)` along the periodic axes (open axes are unchanged).
    ///
    /// Useful for integrators that let particles drift through a periodic face before the next
    /// neighbour build, which requires every particle to lie inside the box.
    pub fn wrap(&self, r: &Vector<D>) -> Vector<D> {
        let mut w = *r;
        for a in 0..D {
            if self.periodic[a] {
                let l = self.hi[a] - self.lo[a];
                let mut x = w[a] - self.lo[a];
                x -= l * (x / l).floor();
                // Round-off can leave x == l for x slightly below 0; that point is lo.
                if x >= l {
                    x = 0.0;
                }
                w[a] = self.lo[a] + x;
            }
        }
        w
    }

    /// Check the periodic axes of the box itself.
    pub(crate) fn validate_box(&self) -> Result<(), NeighborError> {
        for a in 0..D {
            if self.periodic[a] {
                let (lo, hi) = (self.lo[a], self.hi[a]);
                if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                    return Err(NeighborError::InvalidDomain { axis: a, lo, hi });
                }
            }
        }
        Ok(())
    }

    /// Validate positions (and optionally radii, each increased by `extra`) against the box.
    /// The first offending particle in index order is reported, so the error does not depend on
    /// the thread count.
    pub(crate) fn validate(
        &self,
        pos: &[Vector<D>],
        radii: Option<(&[f64], f64)>,
    ) -> Result<(), NeighborError> {
        self.validate_with(
            pos,
            radii.map(|(r, extra)| (r.len(), |i: usize| r[i], extra)),
        )
    }

    /// As [`Domain::validate`] with the radii given as `(count, radius of i, extra)`, for
    /// callers that compute them on the fly.
    pub(crate) fn validate_with(
        &self,
        pos: &[Vector<D>],
        radii: Option<(usize, impl Fn(usize) -> f64, f64)>,
    ) -> Result<(), NeighborError> {
        self.validate_box()?;
        if let Some((len, _, _)) = &radii
            && *len != pos.len()
        {
            return Err(NeighborError::LengthMismatch {
                positions: pos.len(),
                radii: *len,
            });
        }
        if pos.len() > u32::MAX as usize {
            return Err(NeighborError::TooManyParticles {
                n: pos.len(),
                max: u32::MAX as usize,
            });
        }
        for (i, p) in pos.iter().enumerate() {
            for a in 0..D {
                let x = p[a];
                if !x.is_finite() {
                    return Err(NeighborError::NonFinitePosition {
                        index: i,
                        axis: a,
                        value: x,
                    });
                }
                if self.periodic[a] && !(x >= self.lo[a] && x < self.hi[a]) {
                    return Err(NeighborError::OutsidePeriodicBox {
                        index: i,
                        axis: a,
                        value: x,
                        lo: self.lo[a],
                        hi: self.hi[a],
                    });
                }
            }
            if let Some((_, r, extra)) = &radii {
                let (ri, extra) = (r(i), *extra);
                if !(ri.is_finite() && ri > 0.0) {
                    return Err(NeighborError::InvalidRadius {
                        index: i,
                        value: ri,
                    });
                }
                let search = ri + extra;
                for a in 0..D {
                    if self.periodic[a] {
                        let half = 0.5 * self.length(a);
                        // Both terms are finite here (validated above), so `>=` is the exact negation.
                        if search >= half {
                            return Err(NeighborError::RadiusTooLarge {
                                index: i,
                                axis: a,
                                radius: search,
                                half,
                            });
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

/// Squared length of a displacement, summed in axis order. Every search decides "neighbour or
/// not" with this one function so that the cell list, the tree and the skin wrapper agree
/// bitwise on borderline pairs.
#[inline(always)]
pub(crate) fn norm2<const D: usize>(d: &Vector<D>) -> f64 {
    let mut s = 0.0;
    for a in 0..D {
        s += d[a] * d[a];
    }
    s
}

/// The minimum image of a [`Domain`], precomputed for pair loops ([`Domain::min_image`]).
///
/// Along a periodic axis of length L it holds L and L/2; along an open axis L/2 is +∞, so
/// the wrap never triggers and the displacement is the plain difference. The `± L` are the
/// operations the cell list uses for a wrapped stencil cell, so both give bitwise the same
/// r_ij for every pair.
///
/// ```
/// use sph_core::Vector;
/// use sph_neighbors::Domain;
///
/// let d = Domain::<2>::new(Vector::<2>::new(0.0, 0.0), Vector::<2>::new(1.0, 1.0), [true, false]);
/// let (a, b) = (Vector::<2>::new(0.05, 0.0), Vector::<2>::new(0.95, 2.0));
/// assert_eq!(d.min_image().displacement(&a, &b), d.displacement(&a, &b));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinImage<const D: usize> {
    len: [f64; D],
    half: [f64; D],
}

impl<const D: usize> MinImage<D> {
    /// r_i − r_j with the minimum image along periodic axes (as [`Domain::displacement`]).
    #[inline(always)]
    pub fn displacement(&self, ri: &Vector<D>, rj: &Vector<D>) -> Vector<D> {
        let mut d = ri - rj;
        for a in 0..D {
            if d[a] > self.half[a] {
                d[a] -= self.len[a];
            } else if d[a] < -self.half[a] {
                d[a] += self.len[a];
            }
        }
        d
    }
}
