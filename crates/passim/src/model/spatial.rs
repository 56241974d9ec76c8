//! Spatial (6-D) vector algebra after Featherstone, *Rigid Body Dynamics Algorithms*
//! (Springer 2008), ch. 2, in `f64` on nalgebra 3-vectors.
//!
//! Conventions (Featherstone's): a motion vector is `[ω; v]` (angular first, `v` the
//! velocity of the point at the frame's origin), a force vector is `[n; f]` (moment about
//! the origin first). A Plücker transform `X = (E, r)` from frame A to frame B has `E` the
//! rotation taking A coordinates to B coordinates and `r` the position of B's origin in A
//! coordinates: `X = [E 0; −E r× E]`. Everything is `Copy` and lives on the
//! stack, so the algorithms built on it allocate nothing.

use nalgebra::{Matrix3, Vector3};

/// A 3-vector.
pub type Vec3 = Vector3<f64>;
/// A 3×3 matrix.
pub type Mat3 = Matrix3<f64>;

/// The cross-product matrix `a×` with `(a×) b = a × b`.
#[inline]
pub fn skew(a: &Vec3) -> Mat3 {
    Mat3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// `(a×)(b×)`, the product `skew(a) * skew(b)` with its products by the zeros of the two
/// cross-product matrices left out: each entry is the same sum of the same nonzero terms.
#[inline]
pub fn skew_mul(a: &Vec3, b: &Vec3) -> Mat3 {
    Mat3::new(
        (-a.z) * b.z + a.y * (-b.y),
        a.y * b.x,
        (-a.z) * (-b.x),
        (-a.x) * (-b.y),
        a.z * (-b.z) + (-a.x) * b.x,
        a.z * b.y,
        a.x * b.z,
        (-a.y) * (-b.z),
        (-a.y) * b.y + a.x * (-b.x),
    )
}

/// A spatial motion vector `[ω; v]` (velocity, acceleration, joint axis).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Motion {
    /// Angular part `ω`.
    pub ang: Vec3,
    /// Linear part: velocity of the point at the frame's origin.
    pub lin: Vec3,
}

/// A spatial force vector `[n; f]` (moment about the frame's origin, force).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Force {
    /// Moment about the frame's origin.
    pub ang: Vec3,
    /// Force.
    pub lin: Vec3,
}

impl Motion {
    /// The zero motion.
    pub const ZERO: Self = Self {
        ang: Vec3::new(0.0, 0.0, 0.0),
        lin: Vec3::new(0.0, 0.0, 0.0),
    };

    /// `[ang; lin]`.
    #[inline]
    pub fn new(ang: Vec3, lin: Vec3) -> Self {
        Self { ang, lin }
    }

    /// `self × m`, the motion cross product.
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            ang: self.ang.cross(&m.ang),
            lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang),
        }
    }

    /// `self ×* f`, the force cross product, `= −(self×)ᵀ f`.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin),
            lin: self.ang.cross(&f.lin),
        }
    }

    /// The scalar product `self · f` (power).
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.ang.dot(&f.ang) + self.lin.dot(&f.lin)
    }

    /// `self · s`.
    #[inline]
    pub fn scale(&self, s: f64) -> Motion {
        Motion {
            ang: self.ang * s,
            lin: self.lin * s,
        }
    }
}

impl std::ops::Add for Motion {
    type Output = Motion;
    #[inline]
    fn add(self, o: Motion) -> Motion {
        Motion {
            ang: self.ang + o.ang,
            lin: self.lin + o.lin,
        }
    }
}

impl std::ops::Sub for Motion {
    type Output = Motion;
    #[inline]
    fn sub(self, o: Motion) -> Motion {
        Motion {
            ang: self.ang - o.ang,
            lin: self.lin - o.lin,
        }
    }
}

impl Force {
    /// The zero force.
    pub const ZERO: Self = Self {
        ang: Vec3::new(0.0, 0.0, 0.0),
        lin: Vec3::new(0.0, 0.0, 0.0),
    };

    /// `self · s`.
    #[inline]
    pub fn scale(&self, s: f64) -> Force {
        Force {
            ang: self.ang * s,
            lin: self.lin * s,
        }
    }
}

impl std::ops::Add for Force {
    type Output = Force;
    #[inline]
    fn add(self, o: Force) -> Force {
        Force {
            ang: self.ang + o.ang,
            lin: self.lin + o.lin,
        }
    }
}

impl std::ops::AddAssign for Force {
    #[inline]
    fn add_assign(&mut self, o: Force) {
        self.ang += o.ang;
        self.lin += o.lin;
    }
}

/// A Plücker coordinate transform from frame A to frame B (Featherstone ch. 2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Rotation from A coordinates to B coordinates.
    pub e: Mat3,
    /// Position of B's origin, in A coordinates.
    pub r: Vec3,
}

impl Transform {
    /// The identity.
    pub fn identity() -> Self {
        Self {
            e: Mat3::identity(),
            r: Vec3::zeros(),
        }
    }

    /// The transform to a frame B whose origin is at `position` and whose axes are the
    /// columns of `rotation`, both in A coordinates (a URDF `<origin>`): `E = rotationᵀ`.
    pub fn from_pose(rotation: &Mat3, position: &Vec3) -> Self {
        Self {
            e: rotation.transpose(),
            r: *position,
        }
    }

    /// `X m` for a motion vector.
    #[inline(always)]
    pub fn apply_motion(&self, m: &Motion) -> Motion {
        Motion {
            ang: self.e * m.ang,
            lin: self.e * (m.lin - self.r.cross(&m.ang)),
        }
    }

    /// `X⁻¹ m`: a motion in B coordinates expressed in A coordinates.
    #[inline]
    pub fn inv_apply_motion(&self, m: &Motion) -> Motion {
        let ang = self.e.tr_mul(&m.ang);
        Motion {
            ang,
            lin: self.e.tr_mul(&m.lin) + self.r.cross(&ang),
        }
    }

    /// `X* f = X⁻ᵀ f` for a force vector (A to B).
    #[inline]
    pub fn apply_force(&self, f: &Force) -> Force {
        Force {
            ang: self.e * (f.ang - self.r.cross(&f.lin)),
            lin: self.e * f.lin,
        }
    }

    /// `Xᵀ f`: a force in B coordinates expressed in A coordinates.
    #[inline]
    pub fn inv_apply_force(&self, f: &Force) -> Force {
        let lin = self.e.tr_mul(&f.lin);
        Force {
            ang: self.e.tr_mul(&f.ang) + self.r.cross(&lin),
            lin,
        }
    }

    /// `self ∘ first`: first A → B (`first`), then B → C (`self`).
    #[inline(always)]
    pub fn compose(&self, first: &Transform) -> Transform {
        Transform {
            e: self.e * first.e,
            r: first.r + first.e.tr_mul(&self.r),
        }
    }

    /// Rotation about the unit `axis` by `angle` of the new frame relative to the old:
    /// `E = rot(axis, angle)ᵀ`, `r = 0`.
    #[inline]
    pub fn rotation(axis: &Vec3, angle: f64) -> Transform {
        let (s, c) = crate::sin_cos(angle);
        // Rodrigues for a unit axis: R = c 1 + s a× + (1 − c) a aᵀ, so Rᵀ = c 1 − s a× + (1 − c) a aᵀ.
        let e = Mat3::identity() * c - skew(axis) * s + axis * axis.transpose() * (1.0 - c);
        Transform { e, r: Vec3::zeros() }
    }

    /// Translation of the new frame by `offset` (old coordinates).
    #[inline]
    pub fn translation(offset: &Vec3) -> Transform {
        Transform {
            e: Mat3::identity(),
            r: *offset,
        }
    }
}

/// A spatial rigid-body inertia at the frame's origin: mass `m`, first moment `h = m c`,
/// rotational inertia `Ī` about the origin (Featherstone ch. 2: `I = [Ī h×; h×ᵀ m1]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    /// Mass.
    pub m: f64,
    /// First moment of mass `m c` (`c` the centre of mass).
    pub h: Vec3,
    /// Rotational inertia about the frame's origin.
    pub ibar: Mat3,
}

/// Number of inertial parameters per body.
pub const N_BODY_PARAMS: usize = 10;

/// Names of a body's inertial parameters in the order of [`Inertia::to_params`]:
/// mass, first moment `m c`, and the rotational inertia at the body frame's origin (the
/// order Pinocchio's `Inertia.toDynamicParameters` uses).
pub const BODY_PARAM_NAMES: [&str; N_BODY_PARAMS] =
    ["m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz"];

impl Inertia {
    /// No mass.
    pub fn zero() -> Self {
        Self {
            m: 0.0,
            h: Vec3::zeros(),
            ibar: Mat3::zeros(),
        }
    }

    /// No mass, no first moment, no rotational inertia (every entry zero).
    #[inline]
    pub fn is_zero(&self) -> bool {
        self.m == 0.0 && self.h == Vec3::zeros() && self.ibar == Mat3::zeros()
    }

    /// Mass `m` with centre `com` and rotational inertia `i_com` about the centre
    /// (`Ī = I_c + m (cᵀc 1 − c cᵀ)`, the parallel-axis theorem).
    pub fn from_com(m: f64, com: &Vec3, i_com: &Mat3) -> Self {
        let ibar = i_com + (Mat3::identity() * com.dot(com) - com * com.transpose()) * m;
        Self { m, h: com * m, ibar }
    }

    /// The 10 standard parameters (Atkeson, An & Hollerbach 1986), order [`BODY_PARAM_NAMES`].
    pub fn to_params(&self) -> [f64; N_BODY_PARAMS] {
        let i = &self.ibar;
        [
            self.m,
            self.h.x,
            self.h.y,
            self.h.z,
            i[(0, 0)],
            i[(0, 1)],
            i[(1, 1)],
            i[(0, 2)],
            i[(1, 2)],
            i[(2, 2)],
        ]
    }

    /// The inertia of parameters `p` (order [`BODY_PARAM_NAMES`]).
    pub fn from_params(p: &[f64; N_BODY_PARAMS]) -> Self {
        Self {
            m: p[0],
            h: Vec3::new(p[1], p[2], p[3]),
            ibar: Mat3::new(p[4], p[5], p[7], p[5], p[6], p[8], p[7], p[8], p[9]),
        }
    }

    /// `I a`.
    #[inline]
    pub fn mul_motion(&self, a: &Motion) -> Force {
        Force {
            ang: self.ibar * a.ang + self.h.cross(&a.lin),
            lin: a.lin * self.m - self.h.cross(&a.ang),
        }
    }

    /// The sum of two inertias in the same frame.
    #[inline]
    pub fn add(&self, o: &Inertia) -> Inertia {
        Inertia {
            m: self.m + o.m,
            h: self.h + o.h,
            ibar: self.ibar + o.ibar,
        }
    }

    /// `Xᵀ I X` with `X` from A (the frame wanted) to B (this inertia's frame): the same
    /// body's inertia in A coordinates (without dividing by `m`, so massless and basis inertias work too).
    #[inline]
    pub fn to_parent(&self, x: &Transform) -> Inertia {
        let y = x.e.tr_mul(&self.h);
        let ibar =
            x.e.tr_mul(&(self.ibar * x.e)) - skew_mul(&x.r, &y) - skew_mul(&y, &x.r) - skew_mul(&x.r, &x.r) * self.m;
        Inertia {
            m: self.m,
            h: y + x.r * self.m,
            ibar,
        }
    }

    /// The Christoffel-consistent body term `B(I, v) w` of Echeandia & Wensing (2021),
    /// `½ (v ×* (I w) + w ×* (I v) − I (v × w))`: with it, `f = I a_r + B(I, v) v_r` is the
    /// body force of the Niemeyer–Slotine (1991) modified Newton–Euler recursion, whose
    /// `C(q, q̇)` has `Ṁ − 2C` skew-symmetric and is the Christoffel one. `B(I, v) v = v ×* I v`.
    #[inline]
    pub fn coriolis(&self, v: &Motion, w: &Motion) -> Force {
        let iw = self.mul_motion(w);
        let iv = self.mul_motion(v);
        let ivw = self.mul_motion(&v.cross_motion(w));
        (v.cross_force(&iw) + w.cross_force(&iv) + ivw.scale(-1.0)).scale(0.5)
    }
}

/// A spatial inertia with its rotational part kept as the six entries of a symmetric
/// matrix (the composite inertias of the composite-rigid-body algorithm): mass `m`, first
/// moment `h`, and `Ī` as `[Ixx, Ixy, Iyy, Ixz, Iyz, Izz]` (the order of
/// [`BODY_PARAM_NAMES`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SymInertia {
    /// Mass.
    pub m: f64,
    /// First moment of mass `m c`.
    pub h: Vec3,
    /// Rotational inertia about the frame's origin, `[Ixx, Ixy, Iyy, Ixz, Iyz, Izz]`.
    pub ibar: [f64; 6],
}

impl SymInertia {
    /// No mass.
    pub const ZERO: Self = Self {
        m: 0.0,
        h: Vec3::new(0.0, 0.0, 0.0),
        ibar: [0.0; 6],
    };

    /// `I a`.
    #[inline]
    pub fn mul_motion(&self, a: &Motion) -> Force {
        let [xx, xy, yy, xz, yz, zz] = self.ibar;
        let w = &a.ang;
        Force {
            ang: Vec3::new(
                xx * w.x + xy * w.y + xz * w.z,
                xy * w.x + yy * w.y + yz * w.z,
                xz * w.x + yz * w.y + zz * w.z,
            ) + self.h.cross(&a.lin),
            lin: a.lin * self.m - self.h.cross(&a.ang),
        }
    }

    /// `I e_z` for the motion `[e_z; 0]` (a revolute joint about its frame's `z` axis):
    /// `Ī`'s third column and `−h × e_z`, without the products by zeros.
    #[inline]
    pub fn mul_ez(&self) -> Force {
        Force {
            ang: Vec3::new(self.ibar[3], self.ibar[4], self.ibar[5]),
            lin: Vec3::new(-self.h.y, self.h.x, 0.0),
        }
    }

    /// `Xᵀ I X` with `X` from A (the frame wanted) to B (this inertia's frame), as
    /// [`Inertia::to_parent`] but with the symmetry used: `Eᵀ Ī E` as `Ī E` and the six dot
    /// products of its upper triangle, and the three cross-product terms of the
    /// parallel-axis shift as `2 (r·w) 1 − (w rᵀ + r wᵀ)` with `y = Eᵀ h`, `w = y + m r / 2`
    /// (`(a×)(b×) = b aᵀ − (a·b) 1`).
    #[inline]
    pub fn to_parent(&self, x: &Transform) -> SymInertia {
        let (e, r, m) = (&x.e, &x.r, self.m);
        let [xx, xy, yy, xz, yz, zz] = self.ibar;
        let y = e.tr_mul(&self.h);
        // Ī E, column by column (E's columns are e.column(l)).
        let ie = |l: usize| {
            let c = e.column(l);
            Vec3::new(
                xx * c[0] + xy * c[1] + xz * c[2],
                xy * c[0] + yy * c[1] + yz * c[2],
                xz * c[0] + yz * c[1] + zz * c[2],
            )
        };
        let (a0, a1, a2) = (ie(0), ie(1), ie(2));
        let (c0, c1, c2) = (e.column(0), e.column(1), e.column(2));
        let dot = |c: &nalgebra::VectorView3<f64>, a: &Vec3| c[0] * a.x + c[1] * a.y + c[2] * a.z;
        let w = y + r * (0.5 * m);
        let d = 2.0 * r.dot(&w);
        SymInertia {
            m,
            h: y + r * m,
            ibar: [
                dot(&c0, &a0) - 2.0 * (w.x * r.x) + d,
                dot(&c0, &a1) - (w.x * r.y + r.x * w.y),
                dot(&c1, &a1) - 2.0 * (w.y * r.y) + d,
                dot(&c0, &a2) - (w.x * r.z + r.x * w.z),
                dot(&c1, &a2) - (w.y * r.z + r.y * w.z),
                dot(&c2, &a2) - 2.0 * (w.z * r.z) + d,
            ],
        }
    }
}

impl From<&Inertia> for SymInertia {
    fn from(i: &Inertia) -> Self {
        let b = &i.ibar;
        Self {
            m: i.m,
            h: i.h,
            ibar: [b[(0, 0)], b[(0, 1)], b[(1, 1)], b[(0, 2)], b[(1, 2)], b[(2, 2)]],
        }
    }
}

impl std::ops::AddAssign for SymInertia {
    #[inline]
    fn add_assign(&mut self, o: SymInertia) {
        self.m += o.m;
        self.h += o.h;
        for (a, b) in self.ibar.iter_mut().zip(o.ibar) {
            *a += b;
        }
    }
}

/// The 10 columns of `f = I a + B(I, v) w` as a linear function of the parameters of `I`
/// (order [`BODY_PARAM_NAMES`]): `f = Σ_k p_k out[k]`.
#[inline]
pub fn body_regressor(a: &Motion, v: &Motion, w: &Motion, out: &mut [Force; N_BODY_PARAMS]) {
    // f = I (a − ½ v × w) + ½ (v ×* (I w) + w ×* (I v)); each term linear in I.
    let a2 = a - v.cross_motion(w).scale(0.5);
    for (k, col) in out.iter_mut().enumerate() {
        let (ia, iw, iv) = (basis_mul(k, &a2), basis_mul(k, w), basis_mul(k, v));
        *col = ia + (v.cross_force(&iw) + w.cross_force(&iv)).scale(0.5);
    }
}

/// The 10 columns of [`body_regressor`] with their zeros left out: the mass's column has
/// no moment (`v × w + w × v = 0` of the two linear parts), the six rotational-inertia
/// columns no force (`I_k x` has none, nor has `v ×*` of a pure moment).
#[derive(Clone, Copy, Debug)]
pub struct BodyRegressor {
    /// Column 0 (`m`): its force.
    pub mass: Vec3,
    /// Columns 1–3 (`mcx`, `mcy`, `mcz`).
    pub first_moment: [Force; 3],
    /// Columns 4–9 (`Ixx`, `Ixy`, `Iyy`, `Ixz`, `Iyz`, `Izz`): their moments.
    pub rotational: [Vec3; 6],
}

/// [`body_regressor`]'s columns of `f = I a + B(I, v) w` as a [`BodyRegressor`], with the
/// double cross products of `B` expanded (`a × (b × c) = b (a·c) − c (a·b)`) for the unit
/// first moments and the basis inertias: the same columns to round-off, not the same bits.
///
/// With `a₂ = a − ½ v × w` and `h = e_c`, the first-moment column is
/// `(h × a₂_l + ½ (w_a (v_l·h) + v_a (w_l·h) − w_l (v_a·h) − v_l (w_a·h)),
///   a₂_a × h + ½ (w_a (v_a·h) + v_a (w_a·h)) − h (v_a·w_a))`; with
/// `t_c = ½ (w_a[c] v_a + v_a[c] w_a)`, the rotational inertia's column of `Ī_cc` is the
/// moment `Ī_cc a₂_a + t_c × e_c`, that of `Ī_cd` (`c ≠ d`) `Ī_cd a₂_a + t_d × e_c + t_c × e_d`
/// (`Ī_k` the basis inertia of the parameter).
#[inline]
pub fn body_regressor_parts(a: &Motion, v: &Motion, w: &Motion) -> BodyRegressor {
    let a2 = a - v.cross_motion(w).scale(0.5);
    let (va, vl, wa, wl) = (&v.ang, &v.lin, &w.ang, &w.lin);
    let mass = a2.lin + (va.cross(wl) + wa.cross(vl)) * 0.5;
    // e_c × x (and x × e_c = −(e_c × x)).
    let unit_cross = |c: usize, x: &Vec3| match c {
        0 => Vec3::new(0.0, -x.z, x.y),
        1 => Vec3::new(x.z, 0.0, -x.x),
        _ => Vec3::new(-x.y, x.x, 0.0),
    };
    let d = va.dot(wa);
    let first = |c: usize| {
        let ang = unit_cross(c, &a2.lin) + ((wa * vl[c] + va * wl[c]) - (wl * va[c] + vl * wa[c])) * 0.5;
        let mut lin = (wa * va[c] + va * wa[c]) * 0.5 - unit_cross(c, &a2.ang);
        lin[c] -= d;
        Force { ang, lin }
    };
    let t = [0, 1, 2].map(|c| (va * wa[c] + wa * va[c]) * 0.5);
    let x = &a2.ang;
    // Ī_k a₂_a for the basis inertias, order Ixx, Ixy, Iyy, Ixz, Iyz, Izz.
    let rotational = [
        Vec3::new(x.x, 0.0, 0.0) - unit_cross(0, &t[0]),
        Vec3::new(x.y, x.x, 0.0) - unit_cross(0, &t[1]) - unit_cross(1, &t[0]),
        Vec3::new(0.0, x.y, 0.0) - unit_cross(1, &t[1]),
        Vec3::new(x.z, 0.0, x.x) - unit_cross(0, &t[2]) - unit_cross(2, &t[0]),
        Vec3::new(0.0, x.z, x.y) - unit_cross(1, &t[2]) - unit_cross(2, &t[1]),
        Vec3::new(0.0, 0.0, x.z) - unit_cross(2, &t[2]),
    ];
    BodyRegressor {
        mass,
        first_moment: [first(0), first(1), first(2)],
        rotational,
    }
}

/// `I_k x` for the inertia whose parameter `k` is 1 and the others 0, written out.
#[inline]
fn basis_mul(k: usize, x: &Motion) -> Force {
    let z = Vec3::zeros();
    let (w, l) = (&x.ang, &x.lin);
    match k {
        // m: f = m v.
        0 => Force { ang: z, lin: *l },
        // h = e_c: n = h × v, f = −h × ω = ω × h.
        1..=3 => {
            let mut e = Vec3::zeros();
            e[k - 1] = 1.0;
            Force {
                ang: e.cross(l),
                lin: w.cross(&e),
            }
        }
        // Ī entries (Ixx, Ixy, Iyy, Ixz, Iyz, Izz): n = Ī_k ω.
        4 => Force {
            ang: Vec3::new(w.x, 0.0, 0.0),
            lin: z,
        },
        5 => Force {
            ang: Vec3::new(w.y, w.x, 0.0),
            lin: z,
        },
        6 => Force {
            ang: Vec3::new(0.0, w.y, 0.0),
            lin: z,
        },
        7 => Force {
            ang: Vec3::new(w.z, 0.0, w.x),
            lin: z,
        },
        8 => Force {
            ang: Vec3::new(0.0, w.z, w.y),
            lin: z,
        },
        _ => Force {
            ang: Vec3::new(0.0, 0.0, w.z),
            lin: z,
        },
    }
}

impl std::ops::Sub<Motion> for &Motion {
    type Output = Motion;
    #[inline]
    fn sub(self, o: Motion) -> Motion {
        *self - o
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn m(a: [f64; 6]) -> Motion {
        Motion::new(Vec3::new(a[0], a[1], a[2]), Vec3::new(a[3], a[4], a[5]))
    }

    #[test]
    fn the_written_out_skew_product_is_the_matrix_product_bit_for_bit() {
        let vs = [
            Vec3::new(0.3, -1.7, 0.25),
            Vec3::new(0.0, 2.5, -0.0),
            Vec3::new(-1e-3, 0.0, 4.0),
            Vec3::new(1.0 / 3.0, std::f64::consts::PI, -7.1),
        ];
        for a in &vs {
            for b in &vs {
                let (got, want) = (skew_mul(a, b), skew(a) * skew(b));
                for i in 0..9 {
                    assert!(
                        got[i].to_bits() == want[i].to_bits() || (got[i] == 0.0 && want[i] == 0.0),
                        "{a:?} {b:?}: entry {i}: {} vs {}",
                        got[i],
                        want[i]
                    );
                }
            }
        }
    }

    #[test]
    fn the_symmetric_inertia_moves_and_multiplies_as_the_full_one() {
        let i = Inertia::from_com(
            2.5,
            &Vec3::new(0.1, -0.3, 0.2),
            &Mat3::new(0.3, 0.01, -0.02, 0.01, 0.25, 0.03, -0.02, 0.03, 0.2),
        );
        let x = Transform::rotation(&Vec3::new(0.0, 0.6, 0.8), 0.4)
            .compose(&Transform::translation(&Vec3::new(0.5, 0.1, -0.2)));
        let (full, sym) = (i.to_parent(&x), SymInertia::from(&i).to_parent(&x));
        assert_eq!(SymInertia::from(&full).m, sym.m);
        assert_relative_eq!(full.h, sym.h, epsilon = 1e-15);
        for (a, b) in SymInertia::from(&full).ibar.iter().zip(&sym.ibar) {
            assert_relative_eq!(*a, *b, epsilon = 1e-14);
        }
        let a = m([0.2, 0.1, -0.3, 0.4, 0.5, -0.6]);
        let (f, g) = (full.mul_motion(&a), sym.mul_motion(&a));
        assert_relative_eq!(f.ang, g.ang, epsilon = 1e-14);
        assert_relative_eq!(f.lin, g.lin, epsilon = 1e-14);
        let ez = i.mul_motion(&m([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]));
        let got = SymInertia::from(&i).mul_ez();
        assert_eq!((got.ang, got.lin), (ez.ang, ez.lin));
        let mut sum = SymInertia::from(&i);
        sum += sym;
        assert_eq!(sum.m, i.m + full.m);
    }

    #[test]
    fn transforms_preserve_power_and_compose() {
        let x1 = Transform::rotation(&Vec3::new(0.0, 0.6, 0.8), 0.7)
            .compose(&Transform::translation(&Vec3::new(0.3, -0.2, 1.1)));
        let x2 = Transform::rotation(&Vec3::new(1.0, 0.0, 0.0), -1.3);
        let v = m([0.1, -0.4, 0.9, 1.5, 0.2, -0.7]);
        let f = Force {
            ang: Vec3::new(0.3, 0.8, -0.1),
            lin: Vec3::new(-1.2, 0.4, 2.0),
        };
        // Power is frame-invariant: (X v)·(X* f) = v·f.
        assert_relative_eq!(x1.apply_motion(&v).dot(&x1.apply_force(&f)), v.dot(&f), epsilon = 1e-14);
        // Inverses.
        let back = x1.inv_apply_motion(&x1.apply_motion(&v));
        assert_relative_eq!(back.ang, v.ang, epsilon = 1e-14);
        assert_relative_eq!(back.lin, v.lin, epsilon = 1e-14);
        let fb = x1.inv_apply_force(&x1.apply_force(&f));
        assert_relative_eq!(fb.lin, f.lin, epsilon = 1e-14);
        assert_relative_eq!(fb.ang, f.ang, epsilon = 1e-14);
        // Composition.
        let x12 = x2.compose(&x1);
        let a = x12.apply_motion(&v);
        let b = x2.apply_motion(&x1.apply_motion(&v));
        assert_relative_eq!(a.ang, b.ang, epsilon = 1e-14);
        assert_relative_eq!(a.lin, b.lin, epsilon = 1e-14);
    }

    #[test]
    fn inertia_transform_keeps_kinetic_energy_and_regressor_is_linear() {
        let i = Inertia::from_com(
            2.5,
            &Vec3::new(0.1, -0.3, 0.2),
            &Mat3::new(0.3, 0.01, -0.02, 0.01, 0.25, 0.03, -0.02, 0.03, 0.2),
        );
        let x = Transform::rotation(&Vec3::new(0.0, 0.0, 1.0), 0.4)
            .compose(&Transform::translation(&Vec3::new(0.5, 0.1, -0.2)));
        let v_a = m([0.3, -0.2, 0.5, 1.0, -0.4, 0.25]);
        let v_b = x.apply_motion(&v_a);
        let ia = i.to_parent(&x);
        let t_a = v_a.dot(&ia.mul_motion(&v_a));
        let t_b = v_b.dot(&i.mul_motion(&v_b));
        assert_relative_eq!(t_a, t_b, epsilon = 1e-13);
        // Regressor columns reproduce I a + B(I, v) w.
        let (a, w) = (m([0.2, 0.1, -0.3, 0.4, 0.5, -0.6]), m([-0.7, 0.2, 0.1, 0.3, -0.1, 0.9]));
        let mut cols = [Force::ZERO; N_BODY_PARAMS];
        body_regressor(&a, &v_a, &w, &mut cols);
        let p = i.to_params();
        let mut f = Force::ZERO;
        for k in 0..N_BODY_PARAMS {
            f += cols[k].scale(p[k]);
        }
        let direct = i.mul_motion(&a) + i.coriolis(&v_a, &w);
        assert_relative_eq!(f.ang, direct.ang, epsilon = 1e-13);
        assert_relative_eq!(f.lin, direct.lin, epsilon = 1e-13);
        // Each written-out basis product equals the inertia of that unit parameter.
        for k in 0..N_BODY_PARAMS {
            let mut p = [0.0; N_BODY_PARAMS];
            p[k] = 1.0;
            let want = Inertia::from_params(&p).mul_motion(&a);
            let got = basis_mul(k, &a);
            assert_eq!((got.ang, got.lin), (want.ang, want.lin), "parameter {k}");
        }
        // The columns without their zeros are the columns.
        let parts = body_regressor_parts(&a, &v_a, &w);
        assert_relative_eq!(parts.mass, cols[0].lin, epsilon = 1e-14);
        assert_relative_eq!(cols[0].ang.norm(), 0.0);
        for c in 0..3 {
            assert_relative_eq!(parts.first_moment[c].ang, cols[1 + c].ang, epsilon = 1e-14);
            assert_relative_eq!(parts.first_moment[c].lin, cols[1 + c].lin, epsilon = 1e-14);
        }
        for k in 0..6 {
            assert_relative_eq!(parts.rotational[k], cols[4 + k].ang, epsilon = 1e-14);
            assert_relative_eq!(cols[4 + k].lin.norm(), 0.0);
        }
        // B(I, v) v = v ×* I v.
        let bvv = i.coriolis(&v_a, &v_a);
        let ref_ = v_a.cross_force(&i.mul_motion(&v_a));
        assert_relative_eq!(bvv.ang, ref_.ang, epsilon = 1e-13);
        assert_relative_eq!(bvv.lin, ref_.lin, epsilon = 1e-13);
    }
}
