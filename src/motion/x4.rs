//! Quaternions and vectors of four lanes at once (structure of arrays: each `Vec4` holds one
//! coordinate of four values), the arithmetic [`crate::age::lanes`] deforms four agents with
//! and [`super::ik`] solves four legs with. `glam`'s `Vec4` is an SSE2 register on `x86_64`
//! (a NEON one on `AArch64`, plain `f32`s elsewhere); every operation is element-wise, so a
//! lane's result depends on its own inputs alone.

use glam::{BVec4A, Mat4, Quat, Vec3, Vec4};

/// Values per lane set.
pub const LANES: usize = 4;

/// A quaternion per lane.
#[derive(Clone, Copy, Debug)]
pub(crate) struct QuatX4 {
    pub(crate) x: Vec4,
    pub(crate) y: Vec4,
    pub(crate) z: Vec4,
    pub(crate) w: Vec4,
}

/// A vector per lane.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Vec3X4 {
    pub(crate) x: Vec4,
    pub(crate) y: Vec4,
    pub(crate) z: Vec4,
}

impl QuatX4 {
    pub(crate) const IDENTITY: QuatX4 = QuatX4 {
        x: Vec4::ZERO,
        y: Vec4::ZERO,
        z: Vec4::ZERO,
        w: Vec4::ONE,
    };

    /// Four quaternions into lanes (a 4×4 transpose).
    #[inline(always)]
    pub(crate) fn gather(q: [Quat; LANES]) -> QuatX4 {
        let m = Mat4::from_cols(q[0].into(), q[1].into(), q[2].into(), q[3].into()).transpose();
        QuatX4 {
            x: m.x_axis,
            y: m.y_axis,
            z: m.z_axis,
            w: m.w_axis,
        }
    }

    /// The lanes back into four quaternions.
    #[inline(always)]
    pub(crate) fn scatter(&self) -> [Quat; LANES] {
        let m = Mat4::from_cols(self.x, self.y, self.z, self.w).transpose();
        [m.x_axis, m.y_axis, m.z_axis, m.w_axis].map(Quat::from_vec4)
    }

    #[inline(always)]
    pub(crate) fn dot(&self, b: &QuatX4) -> Vec4 {
        self.x * b.x + self.y * b.y + self.z * b.z + self.w * b.w
    }

    #[inline(always)]
    pub(crate) fn scale(&self, k: Vec4) -> QuatX4 {
        QuatX4 {
            x: self.x * k,
            y: self.y * k,
            z: self.z * k,
            w: self.w * k,
        }
    }

    /// `self + (b − self)·t`, as `glam`'s `Vec4::lerp`.
    #[inline(always)]
    pub(crate) fn lerp(&self, b: &QuatX4, t: Vec4) -> QuatX4 {
        QuatX4 {
            x: self.x + (b.x - self.x) * t,
            y: self.y + (b.y - self.y) * t,
            z: self.z + (b.z - self.z) * t,
            w: self.w + (b.w - self.w) * t,
        }
    }

    #[inline(always)]
    pub(crate) fn select(mask: BVec4A, a: &QuatX4, b: &QuatX4) -> QuatX4 {
        QuatX4 {
            x: Vec4::select(mask, a.x, b.x),
            y: Vec4::select(mask, a.y, b.y),
            z: Vec4::select(mask, a.z, b.z),
            w: Vec4::select(mask, a.w, b.w),
        }
    }

    /// The Hamilton product `self · b`.
    #[inline(always)]
    pub(crate) fn mul(&self, b: &QuatX4) -> QuatX4 {
        let a = self;
        QuatX4 {
            x: a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
            y: a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
            z: a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
            w: a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
        }
    }

    /// `v` turned by the (unit) rotation: `v + w·t + q⃗ × t` with `t = 2 q⃗ × v`.
    #[inline(always)]
    pub(crate) fn rotate(&self, v: &Vec3X4) -> Vec3X4 {
        let q = Vec3X4 {
            x: self.x,
            y: self.y,
            z: self.z,
        };
        let t = q.cross(v).scale(Vec4::splat(2.0));
        let c = q.cross(&t);
        Vec3X4 {
            x: v.x + self.w * t.x + c.x,
            y: v.y + self.w * t.y + c.y,
            z: v.z + self.w * t.z + c.z,
        }
    }
}

impl Vec3X4 {
    /// The same vector in every lane.
    #[inline(always)]
    pub(crate) fn splat(v: Vec3) -> Vec3X4 {
        Vec3X4 {
            x: Vec4::splat(v.x),
            y: Vec4::splat(v.y),
            z: Vec4::splat(v.z),
        }
    }

    #[inline(always)]
    pub(crate) fn gather(v: [Vec3; LANES]) -> Vec3X4 {
        Vec3X4 {
            x: Vec4::new(v[0].x, v[1].x, v[2].x, v[3].x),
            y: Vec4::new(v[0].y, v[1].y, v[2].y, v[3].y),
            z: Vec4::new(v[0].z, v[1].z, v[2].z, v[3].z),
        }
    }

    #[inline(always)]
    pub(crate) fn scatter(&self) -> [Vec3; LANES] {
        let m = Mat4::from_cols(self.x, self.y, self.z, Vec4::ZERO).transpose();
        [m.x_axis, m.y_axis, m.z_axis, m.w_axis].map(|v| v.truncate())
    }

    #[inline(always)]
    pub(crate) fn dot(&self, b: &Vec3X4) -> Vec4 {
        self.x * b.x + self.y * b.y + self.z * b.z
    }

    #[inline(always)]
    pub(crate) fn cross(&self, b: &Vec3X4) -> Vec3X4 {
        Vec3X4 {
            x: self.y * b.z - self.z * b.y,
            y: self.z * b.x - self.x * b.z,
            z: self.x * b.y - self.y * b.x,
        }
    }

    #[inline(always)]
    pub(crate) fn scale(&self, k: Vec4) -> Vec3X4 {
        Vec3X4 {
            x: self.x * k,
            y: self.y * k,
            z: self.z * k,
        }
    }

    #[inline(always)]
    pub(crate) fn add(&self, b: &Vec3X4) -> Vec3X4 {
        Vec3X4 {
            x: self.x + b.x,
            y: self.y + b.y,
            z: self.z + b.z,
        }
    }

    #[inline(always)]
    pub(crate) fn sub(&self, b: &Vec3X4) -> Vec3X4 {
        Vec3X4 {
            x: self.x - b.x,
            y: self.y - b.y,
            z: self.z - b.z,
        }
    }

    #[inline(always)]
    pub(crate) fn select(mask: BVec4A, a: &Vec3X4, b: &Vec3X4) -> Vec3X4 {
        Vec3X4 {
            x: Vec4::select(mask, a.x, b.x),
            y: Vec4::select(mask, a.y, b.y),
            z: Vec4::select(mask, a.z, b.z),
        }
    }
}
