//! The periodic orthorhombic box: minimum image, wrapping, affine deformation.

use crate::math::DVec3;
use serde::{Deserialize, Serialize};

/// A fully periodic orthorhombic box [lo, lo + L).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Domain {
    /// lower corner (µm)
    pub lo: DVec3,
    /// edge lengths Lx, Ly, Lz (µm)
    pub len: DVec3,
}

impl Domain {
    /// A box from its lower and upper corners.
    pub fn new(lo: DVec3, hi: DVec3) -> Self {
        Domain { lo, len: hi - lo }
    }

    /// Upper corner.
    pub fn hi(&self) -> DVec3 {
        self.lo + self.len
    }

    /// Volume Lx Ly Lz (µm³).
    pub fn volume(&self) -> f64 {
        self.len.x * self.len.y * self.len.z
    }

    /// Minimum-image version of a separation vector, valid when |d| < 1.5 L per axis
    /// (always true for positions wrapped at the last neighbour rebuild).
    #[inline(always)]
    pub fn minimum_image(&self, mut d: DVec3) -> DVec3 {
        let l = self.len;
        let h = 0.5 * l;
        if d.x > h.x {
            d.x -= l.x
        } else if d.x < -h.x {
            d.x += l.x
        }
        if d.y > h.y {
            d.y -= l.y
        } else if d.y < -h.y {
            d.y += l.y
        }
        if d.z > h.z {
            d.z -= l.z
        } else if d.z < -h.z {
            d.z += l.z
        }
        d
    }

    /// Map a position into the box, updating its image counter.
    pub fn wrap(&self, x: &mut DVec3, image: &mut [i32; 3]) {
        for k in 0..3 {
            let lo = self.lo[k];
            let l = self.len[k];
            while x[k] < lo {
                x[k] += l;
                image[k] -= 1;
            }
            while x[k] >= lo + l {
                x[k] -= l;
                image[k] += 1;
            }
        }
    }

    /// Change the box lengths to `new_len` about the box centre, mapping positions affinely
    /// (LAMMPS `remap x`): x' = c' + (x − c) ⊙ L'/L with the centre c fixed.
    pub fn deform(&mut self, new_len: DVec3, positions: &mut [DVec3]) {
        let centre = self.lo + 0.5 * self.len;
        let scale = new_len / self.len;
        for x in positions.iter_mut() {
            *x = centre + (*x - centre) * scale;
        }
        self.len = new_len;
        self.lo = centre - 0.5 * new_len;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimum_image_is_shortest_vector() {
        let d = Domain::new(DVec3::ZERO, DVec3::new(10.0, 8.0, 6.0));
        let r = d.minimum_image(DVec3::new(9.0, -7.0, 2.9));
        assert_eq!(r, DVec3::new(-1.0, 1.0, 2.9));
    }

    #[test]
    fn wrap_tracks_images_and_deform_is_affine() {
        let mut d = Domain::new(DVec3::ZERO, DVec3::splat(10.0));
        let mut x = DVec3::new(-0.5, 10.5, 3.0);
        let mut im = [0; 3];
        d.wrap(&mut x, &mut im);
        assert_eq!(im, [-1, 1, 0]);
        assert!((x - DVec3::new(9.5, 0.5, 3.0)).length() < 1e-12);
        let mut xs = vec![DVec3::new(5.0, 5.0, 0.0), DVec3::new(5.0, 5.0, 10.0)];
        d.deform(DVec3::new(10.0, 10.0, 8.0), &mut xs);
        assert!((xs[1].z - xs[0].z - 8.0).abs() < 1e-12);
        assert!((d.lo.z - 1.0).abs() < 1e-12);
    }
}
