//! Small-vector algebra: glam f64 vectors, symmetric 3×3 matrices, LAMMPS-convention
//! quaternions (w, x, y, z; body → lab) and a symmetric eigen-solver.

pub use glam::{DMat3, DVec3};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// Unit quaternion q = (w, x, y, z) with the LAMMPS convention: R(q) maps body → lab.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quat {
    /// scalar part
    pub w: f64,
    /// i component
    pub x: f64,
    /// j component
    pub y: f64,
    /// k component
    pub z: f64,
}

impl Default for Quat {
    fn default() -> Self {
        Quat::IDENTITY
    }
}

impl Quat {
    /// The identity rotation.
    pub const IDENTITY: Quat = Quat { w: 1.0, x: 0.0, y: 0.0, z: 0.0 };

    /// Construct from components (w, x, y, z).
    pub const fn new(w: f64, x: f64, y: f64, z: f64) -> Self {
        Quat { w, x, y, z }
    }

    /// Rotation by `angle` (rad) about the unit vector `axis`.
    pub fn from_axis_angle(axis: DVec3, angle: f64) -> Self {
        let (s, c) = (0.5 * angle).sin_cos();
        let a = axis.normalize();
        Quat::new(c, s * a.x, s * a.y, s * a.z)
    }

    /// Components as an array (w, x, y, z).
    pub fn to_array(self) -> [f64; 4] {
        [self.w, self.x, self.y, self.z]
    }

    /// From an array (w, x, y, z).
    pub fn from_array(a: [f64; 4]) -> Self {
        Quat::new(a[0], a[1], a[2], a[3])
    }

    /// Squared norm.
    pub fn norm_sq(self) -> f64 {
        self.w * self.w + self.x * self.x + self.y * self.y + self.z * self.z
    }

    /// Normalised copy (LAMMPS `qnormalize`: multiply by 1/sqrt(|q|²)).
    pub fn normalize(self) -> Self {
        let n = 1.0 / self.norm_sq().sqrt();
        Quat::new(self.w * n, self.x * n, self.y * n, self.z * n)
    }

    /// (0, v) ⊗ q, written as LAMMPS `MathExtra::vecquat`.
    pub fn vec_mul(v: DVec3, q: Quat) -> Quat {
        Quat::new(
            -v.x * q.x - v.y * q.y - v.z * q.z,
            q.w * v.x + v.y * q.z - v.z * q.y,
            q.w * v.y + v.z * q.x - v.x * q.z,
            q.w * v.z + v.x * q.y - v.y * q.x,
        )
    }

    /// Rotation matrix R(q) (body → lab), element for element as LAMMPS `quat_to_mat`.
    pub fn to_mat(self) -> DMat3 {
        let (w, i, j, k) = (self.w, self.x, self.y, self.z);
        let w2 = w * w;
        let i2 = i * i;
        let j2 = j * j;
        let k2 = k * k;
        let twoij = 2.0 * i * j;
        let twoik = 2.0 * i * k;
        let twojk = 2.0 * j * k;
        let twoiw = 2.0 * i * w;
        let twojw = 2.0 * j * w;
        let twokw = 2.0 * k * w;
        // rows of R
        let r0 = DVec3::new(w2 + i2 - j2 - k2, twoij - twokw, twojw + twoik);
        let r1 = DVec3::new(twoij + twokw, w2 - i2 + j2 - k2, twojk - twoiw);
        let r2 = DVec3::new(twoik - twojw, twojk + twoiw, w2 - i2 - j2 + k2);
        DMat3::from_cols(r0, r1, r2).transpose()
    }
}

impl std::ops::Mul for Quat {
    type Output = Quat;
    /// Hamilton product self ⊗ b.
    fn mul(self, b: Quat) -> Quat {
        let a = self;
        Quat::new(
            a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
            a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
            a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
            a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
        )
    }
}

/// Symmetric 3×3 matrix stored as its six independent elements.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Sym3 {
    /// xx element
    pub xx: f64,
    /// yy element
    pub yy: f64,
    /// zz element
    pub zz: f64,
    /// xy = yx element
    pub xy: f64,
    /// xz = zx element
    pub xz: f64,
    /// yz = zy element
    pub yz: f64,
}

impl Sym3 {
    /// R diag(d) Rᵀ: a body-frame diagonal tensor rotated to the lab frame.
    pub fn rotate_diag(r: &DMat3, d: DVec3) -> Sym3 {
        let (c0, c1, c2) = (r.x_axis, r.y_axis, r.z_axis);
        let f = |a: usize, b: usize| d.x * c0[a] * c0[b] + d.y * c1[a] * c1[b] + d.z * c2[a] * c2[b];
        Sym3 { xx: f(0, 0), yy: f(1, 1), zz: f(2, 2), xy: f(0, 1), xz: f(0, 2), yz: f(1, 2) }
    }

    /// Element-wise sum.
    #[inline(always)]
    pub fn add(&self, o: &Sym3) -> Sym3 {
        Sym3 { xx: self.xx + o.xx, yy: self.yy + o.yy, zz: self.zz + o.zz, xy: self.xy + o.xy, xz: self.xz + o.xz, yz: self.yz + o.yz }
    }

    /// Matrix–vector product.
    #[inline(always)]
    pub fn mul_vec(&self, v: DVec3) -> DVec3 {
        DVec3::new(
            self.xx * v.x + self.xy * v.y + self.xz * v.z,
            self.xy * v.x + self.yy * v.y + self.yz * v.z,
            self.xz * v.x + self.yz * v.y + self.zz * v.z,
        )
    }

    /// Determinant.
    #[inline(always)]
    pub fn det(&self) -> f64 {
        self.xx * (self.yy * self.zz - self.yz * self.yz) - self.xy * (self.xy * self.zz - self.yz * self.xz)
            + self.xz * (self.xy * self.yz - self.yy * self.xz)
    }

    /// Quadratic form vᵀ adj(M) v and det M, without divisions (adj = cofactor matrix, so
    /// vᵀ M⁻¹ v = vᵀ adj(M) v / det M).
    #[inline(always)]
    pub fn adj_form_det(&self, v: DVec3) -> (f64, f64) {
        let cxx = self.yy * self.zz - self.yz * self.yz;
        let cyy = self.xx * self.zz - self.xz * self.xz;
        let czz = self.xx * self.yy - self.xy * self.xy;
        let cxy = self.xz * self.yz - self.xy * self.zz;
        let cxz = self.xy * self.yz - self.xz * self.yy;
        let cyz = self.xy * self.xz - self.xx * self.yz;
        let det = self.xx * cxx + self.xy * cxy + self.xz * cxz;
        let q = cxx * v.x * v.x + cyy * v.y * v.y + czz * v.z * v.z + 2.0 * (cxy * v.x * v.y + cxz * v.x * v.z + cyz * v.y * v.z);
        (q, det)
    }

    /// Inverse and determinant (cofactor formula; symmetric input gives symmetric output).
    #[inline(always)]
    pub fn inverse_det(&self) -> (Sym3, f64) {
        let cxx = self.yy * self.zz - self.yz * self.yz;
        let cxy = self.xz * self.yz - self.xy * self.zz;
        let cxz = self.xy * self.yz - self.xz * self.yy;
        let det = self.xx * cxx + self.xy * cxy + self.xz * cxz;
        let id = 1.0 / det;
        (
            Sym3 {
                xx: cxx * id,
                yy: (self.xx * self.zz - self.xz * self.xz) * id,
                zz: (self.xx * self.yy - self.xy * self.xy) * id,
                xy: cxy * id,
                xz: cxz * id,
                yz: (self.xy * self.xz - self.xx * self.yz) * id,
            },
            det,
        )
    }

    /// As a full glam matrix.
    pub fn to_mat(&self) -> DMat3 {
        DMat3::from_cols(
            DVec3::new(self.xx, self.xy, self.xz),
            DVec3::new(self.xy, self.yy, self.yz),
            DVec3::new(self.xz, self.yz, self.zz),
        )
    }

    /// Axial vector of the antisymmetric matrix self·o − o·self (both symmetric):
    /// ax(M) = (M₃₂, M₁₃, M₂₁).
    #[inline(always)]
    pub fn commutator_axial(&self, o: &Sym3) -> DVec3 {
        // P = self * o; M = P - Pᵀ; ax(M) = (P32 - P23, P13 - P31, P21 - P12)
        let a = self;
        let p12 = a.xx * o.xy + a.xy * o.yy + a.xz * o.yz;
        let p21 = a.xy * o.xx + a.yy * o.xy + a.yz * o.xz;
        let p13 = a.xx * o.xz + a.xy * o.yz + a.xz * o.zz;
        let p31 = a.xz * o.xx + a.yz * o.xy + a.zz * o.xz;
        let p23 = a.xy * o.xz + a.yy * o.yz + a.yz * o.zz;
        let p32 = a.xz * o.xy + a.yz * o.yy + a.zz * o.yz;
        DVec3::new(p32 - p23, p13 - p31, p21 - p12)
    }
}

/// Eigenvalues (ascending) and unit eigenvectors (columns) of a symmetric matrix, by cyclic
/// Jacobi rotations; accurate to round-off for the well-conditioned tensors of this code.
pub fn sym_eigen(m: &Sym3) -> ([f64; 3], DMat3) {
    let mut a = [[m.xx, m.xy, m.xz], [m.xy, m.yy, m.yz], [m.xz, m.yz, m.zz]];
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _sweep in 0..50 {
        let off = a[0][1].abs() + a[0][2].abs() + a[1][2].abs();
        if off < 1e-300 {
            break;
        }
        for (p, q) in [(0usize, 1usize), (0, 2), (1, 2)] {
            if a[p][q].abs() < 1e-300 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            for k in 0..3 {
                let akp = a[k][p];
                let akq = a[k][q];
                a[k][p] = c * akp - s * akq;
                a[k][q] = s * akp + c * akq;
            }
            for k in 0..3 {
                let apk = a[p][k];
                let aqk = a[q][k];
                a[p][k] = c * apk - s * aqk;
                a[q][k] = s * apk + c * aqk;
            }
            for k in 0..3 {
                let vkp = v[k][p];
                let vkq = v[k][q];
                v[k][p] = c * vkp - s * vkq;
                v[k][q] = s * vkp + c * vkq;
            }
        }
    }
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&i, &j| a[i][i].total_cmp(&a[j][j]));
    let vals = [a[idx[0]][idx[0]], a[idx[1]][idx[1]], a[idx[2]][idx[2]]];
    let col = |c: usize| DVec3::new(v[0][c], v[1][c], v[2][c]);
    (vals, DMat3::from_cols(col(idx[0]), col(idx[1]), col(idx[2])))
}

/// Uniformly random rotation (Shoemake): q = (√(1−u₁) sin 2πu₂, √(1−u₁) cos 2πu₂,
/// √u₁ sin 2πu₃, √u₁ cos 2πu₃).
pub fn random_orientation<R: Rng>(rng: &mut R) -> Quat {
    let (u1, u2, u3): (f64, f64, f64) = (rng.gen(), rng.gen(), rng.gen());
    let tau = std::f64::consts::TAU;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    Quat::new(a * (tau * u2).sin(), a * (tau * u2).cos(), b * (tau * u3).sin(), b * (tau * u3).cos())
}

/// f64 arithmetic over one value or several lanes at once, so that one kernel source serves a
/// single pair and a batch of pairs. Every operation is the IEEE operation of each lane (no
/// fused multiply–add, no approximation), so a lane of a batch is bitwise the scalar result.
pub trait Real:
    Copy + std::ops::Add<Output = Self> + std::ops::Sub<Output = Self> + std::ops::Mul<Output = Self> + std::ops::Div<Output = Self>
{
    /// every lane x
    fn splat(x: f64) -> Self;
    /// square root, lane by lane
    fn sqrt(self) -> Self;
    /// −x (the sign flipped, as the unary minus of f64)
    fn neg(self) -> Self;
    /// x^e with the library's `powf`, lane by lane
    fn powf(self, e: f64) -> Self;
    /// x / d, or 0 where d = 0, lane by lane
    fn div_or_zero(self, d: Self) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn splat(x: f64) -> f64 {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn neg(self) -> f64 {
        -self
    }
    #[inline(always)]
    fn powf(self, e: f64) -> f64 {
        f64::powf(self, e)
    }
    #[inline(always)]
    fn div_or_zero(self, d: f64) -> f64 {
        if d == 0.0 {
            0.0
        } else {
            self / d
        }
    }
}

/// Four f64 lanes (the `wide` crate: SSE2 pairs on baseline x86-64, AVX where enabled).
pub type F64x4 = wide::f64x4;

impl Real for F64x4 {
    #[inline(always)]
    fn splat(x: f64) -> F64x4 {
        wide::f64x4::splat(x)
    }
    #[inline(always)]
    fn sqrt(self) -> F64x4 {
        wide::f64x4::sqrt(self)
    }
    #[inline(always)]
    fn neg(self) -> F64x4 {
        self ^ wide::f64x4::splat(-0.0)
    }
    #[inline(always)]
    fn powf(self, e: f64) -> F64x4 {
        wide::f64x4::new(self.to_array().map(|x| x.powf(e)))
    }
    #[inline(always)]
    fn div_or_zero(self, d: F64x4) -> F64x4 {
        use wide::CmpEq;
        d.cmp_eq(wide::f64x4::ZERO).blend(wide::f64x4::ZERO, self / d)
    }
}

/// A 3-vector over [`Real`] lanes, with glam's `DVec3` operations in glam's order of
/// operations (so that `V3<f64>` gives `DVec3`'s bits).
#[derive(Clone, Copy, Debug)]
pub struct V3<T> {
    /// x component
    pub x: T,
    /// y component
    pub y: T,
    /// z component
    pub z: T,
}

impl<T: Real> V3<T> {
    /// (x, y, z)
    #[inline(always)]
    pub fn new(x: T, y: T, z: T) -> Self {
        V3 { x, y, z }
    }
    /// (x·x') + (y·y') + (z·z')
    #[inline(always)]
    pub fn dot(self, o: Self) -> T {
        (self.x * o.x) + (self.y * o.y) + (self.z * o.z)
    }
    /// self × o
    #[inline(always)]
    pub fn cross(self, o: Self) -> Self {
        V3 { x: self.y * o.z - o.y * self.z, y: self.z * o.x - o.z * self.x, z: self.x * o.y - o.x * self.y }
    }
    /// s·self, component by component
    #[inline(always)]
    pub fn scale(self, s: T) -> Self {
        V3 { x: self.x * s, y: self.y * s, z: self.z * s }
    }
    /// every lane v
    #[inline(always)]
    pub fn splat(v: DVec3) -> Self {
        V3 { x: T::splat(v.x), y: T::splat(v.y), z: T::splat(v.z) }
    }
}

impl<T: Real> std::ops::Add for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        V3 { x: self.x + o.x, y: self.y + o.y, z: self.z + o.z }
    }
}

impl<T: Real> std::ops::Neg for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        V3 { x: Real::neg(self.x), y: Real::neg(self.y), z: Real::neg(self.z) }
    }
}

impl<T: Real> std::ops::Sub for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        V3 { x: self.x - o.x, y: self.y - o.y, z: self.z - o.z }
    }
}

impl From<DVec3> for V3<f64> {
    #[inline(always)]
    fn from(v: DVec3) -> Self {
        V3 { x: v.x, y: v.y, z: v.z }
    }
}

impl From<V3<f64>> for DVec3 {
    #[inline(always)]
    fn from(v: V3<f64>) -> Self {
        DVec3::new(v.x, v.y, v.z)
    }
}

impl V3<F64x4> {
    /// Four vectors in lanes.
    #[inline(always)]
    pub fn gather(v: [DVec3; 4]) -> Self {
        V3 {
            x: F64x4::new([v[0].x, v[1].x, v[2].x, v[3].x]),
            y: F64x4::new([v[0].y, v[1].y, v[2].y, v[3].y]),
            z: F64x4::new([v[0].z, v[1].z, v[2].z, v[3].z]),
        }
    }
    /// The vector of lane l.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> DVec3 {
        DVec3::new(self.x.as_array_ref()[l], self.y.as_array_ref()[l], self.z.as_array_ref()[l])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_matrix_matches_quaternion_rotation() {
        let q = Quat::new(0.3, -0.5, 0.7, 0.1).normalize();
        let v = DVec3::new(0.2, -1.3, 0.4);
        // q v q* via Hamilton products
        let qv = q * Quat::new(0.0, v.x, v.y, v.z) * Quat::new(q.w, -q.x, -q.y, -q.z);
        let rv = q.to_mat() * v;
        assert!((rv - DVec3::new(qv.x, qv.y, qv.z)).length() < 1e-14);
        let r = q.to_mat();
        assert!((r * r.transpose() - DMat3::IDENTITY).to_cols_array().iter().all(|e| e.abs() < 1e-14));
    }

    #[test]
    fn vec_mul_is_pure_quaternion_product() {
        let q = Quat::new(0.3, -0.5, 0.7, 0.1);
        let v = DVec3::new(0.2, -1.3, 0.4);
        let a = Quat::vec_mul(v, q);
        let b = Quat::new(0.0, v.x, v.y, v.z) * q;
        assert!((a.w - b.w).abs() + (a.x - b.x).abs() + (a.y - b.y).abs() + (a.z - b.z).abs() < 1e-15);
    }

    #[test]
    fn symmetric_inverse_and_eigen() {
        let m = Sym3 { xx: 2.0, yy: 1.5, zz: 0.3, xy: 0.1, xz: -0.2, yz: 0.05 };
        let (inv, det) = m.inverse_det();
        assert!((det - m.to_mat().determinant()).abs() < 1e-14);
        let p = m.to_mat() * inv.to_mat();
        assert!((p - DMat3::IDENTITY).to_cols_array().iter().all(|e| e.abs() < 1e-14));
        let (vals, vecs) = sym_eigen(&m);
        for k in 0..3 {
            let v = vecs.col(k);
            assert!((m.mul_vec(v) - vals[k] * v).length() < 1e-13);
        }
        assert!(vals[0] <= vals[1] && vals[1] <= vals[2]);
        let ax = m.commutator_axial(&inv);
        assert!(ax.length() < 1e-14, "a matrix commutes with its inverse");
    }
}
