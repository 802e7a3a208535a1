//! Mirror planes of the three-dimensional liquid: symmetry planes through the bubble (the
//! bubble is modelled as a half, quarter or eighth, its images standing for the rest) and the
//! rigid plane wall z = 0. Both are the same image method: the potential is even about every
//! mirror, so each source point of the surface carries its mirror images with the same sign
//! (Neumann condition dphi/dn = 0 on the plane).

/// A coordinate axis, the normal of a mirror plane.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    /// x.
    X,
    /// y.
    Y,
    /// z (vertical, against gravity).
    Z,
}

impl Axis {
    /// Index of the coordinate (0, 1, 2).
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

/// The plane `x[axis] = offset`, a mirror for the potential.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mirror {
    /// The plane's normal.
    pub axis: Axis,
    /// Where it crosses the axis, R_max.
    pub offset: f64,
}

impl Mirror {
    /// The mirror image of point `p`.
    #[inline]
    pub fn point(&self, mut p: [f64; 3]) -> [f64; 3] {
        let c = self.axis.index();
        p[c] = 2.0 * self.offset - p[c];
        p
    }

    /// The mirror image of a vector (a normal, a velocity).
    #[inline]
    pub fn vector(&self, mut v: [f64; 3]) -> [f64; 3] {
        v[self.axis.index()] = -v[self.axis.index()];
        v
    }
}

/// A composition of mirrors: the identity, one reflection, or the product of two or three
/// reflections about perpendicular planes. Stored as a sign and a reflection centre per
/// coordinate: `x'[c] = 2 o[c] - x[c]` where `flip[c]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Image {
    /// Which coordinates are reflected.
    pub flip: [bool; 3],
    /// The reflection planes' offsets (only read where `flip`).
    pub offset: [f64; 3],
}

impl Image {
    /// The identity.
    pub const IDENTITY: Image = Image {
        flip: [false; 3],
        offset: [0.0; 3],
    };

    /// Whether this is the identity.
    pub fn is_identity(&self) -> bool {
        self.flip == [false; 3]
    }

    /// The image of point `p`.
    #[inline]
    pub fn point(&self, p: [f64; 3]) -> [f64; 3] {
        let mut q = p;
        for c in 0..3 {
            if self.flip[c] {
                q[c] = 2.0 * self.offset[c] - p[c];
            }
        }
        q
    }

    /// The image of vector `v`.
    #[inline]
    pub fn vector(&self, v: [f64; 3]) -> [f64; 3] {
        let mut w = v;
        for c in 0..3 {
            if self.flip[c] {
                w[c] = -v[c];
            }
        }
        w
    }
}

/// Every image the mirrors generate (their compositions), the identity first. The mirrors must
/// be about distinct axes (perpendicular planes), so the group has `2^k` elements.
pub fn images(mirrors: &[Mirror]) -> Vec<Image> {
    let mut out = vec![Image::IDENTITY];
    for m in mirrors {
        let c = m.axis.index();
        let reflected: Vec<Image> = out
            .iter()
            .map(|im| {
                let mut r = *im;
                r.flip[c] = true;
                r.offset[c] = m.offset;
                r
            })
            .collect();
        out.extend(reflected);
    }
    out
}

/// Whether the mirrors are about distinct axes.
pub fn distinct_axes(mirrors: &[Mirror]) -> bool {
    (0..mirrors.len()).all(|i| (0..i).all(|j| mirrors[i].axis != mirrors[j].axis))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_perpendicular_mirrors_generate_eight_distinct_images_that_are_involutions() {
        let mirrors = [
            Mirror {
                axis: Axis::X,
                offset: 0.0,
            },
            Mirror {
                axis: Axis::Y,
                offset: 0.0,
            },
            Mirror {
                axis: Axis::Z,
                offset: 0.75,
            },
        ];
        let ims = images(&mirrors);
        assert_eq!(ims.len(), 8);
        assert!(ims[0].is_identity());
        let p = [0.3, -0.2, 1.1];
        let mut seen: Vec<[f64; 3]> = Vec::new();
        for im in &ims {
            let q = im.point(p);
            assert_eq!(im.point(q), p, "an image applied twice is the identity");
            assert!(!seen.contains(&q), "images are distinct");
            seen.push(q);
        }
        assert!(seen
            .iter()
            .any(|q| (q[0] + 0.3).abs() + (q[1] - 0.2).abs() + (q[2] - 0.4).abs() < 1e-15));
        assert_eq!(mirrors[2].point(p), [0.3, -0.2, 1.5 - 1.1]);
        assert_eq!(mirrors[2].vector(p), [0.3, -0.2, -1.1]);
        assert!(distinct_axes(&mirrors));
        assert!(!distinct_axes(&[mirrors[0], mirrors[0]]));
    }
}
