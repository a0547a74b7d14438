//! The Cartesian impedance law, in plain `f64` so it can be tested without a physics world.
//!
//! Each control step the end-effector receives the wrench
//! `F = K (x_target - x) - D v` and `tau = K_r e_R - D_r w`, where `K`, `D`, `K_r`, `D_r` are
//! diagonal in the end-effector frame, `e_R` is the rotation vector (axis x angle, world frame) of
//! `R_target R^T`, and the damping is `D = 2 zeta sqrt(K m)` (critical for `zeta = 1`).
//! The force is then clamped to a maximum norm (`force_limit`) and the torque to `torque_limit`;
//! clamping only rescales, so the damping part can never inject energy.

/// A 3-vector.
pub type V3 = [f64; 3];
/// A unit quaternion `[x, y, z, w]`.
pub type Quat = [f64; 4];

/// Gains of the impedance law for one waypoint (all diagonal in the end-effector frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gains {
    /// Translational stiffness, N/m, per end-effector axis.
    pub k: V3,
    /// Translational damping, N s/m.
    pub d: V3,
    /// Rotational stiffness, N m/rad.
    pub k_rot: V3,
    /// Rotational damping, N m s/rad.
    pub d_rot: V3,
    /// Maximum force norm, N.
    pub force_limit: f64,
    /// Maximum torque norm, N m.
    pub torque_limit: f64,
}

impl Gains {
    /// Gains with damping `2 zeta sqrt(k m)` per axis (translation, mass `mass` kg) and
    /// `2 zeta sqrt(k_rot I)` (rotation, principal inertia `inertia` kg m^2 per end-effector axis).
    pub fn with_damping(
        k: V3,
        k_rot: V3,
        mass: f64,
        inertia: V3,
        zeta: f64,
        force_limit: f64,
        torque_limit: f64,
    ) -> Gains {
        let crit = |k: f64, m: f64| 2.0 * zeta * (k.max(0.0) * m).sqrt();
        Gains {
            k,
            d: k.map(|k| crit(k, mass)),
            k_rot,
            d_rot: [
                crit(k_rot[0], inertia[0]),
                crit(k_rot[1], inertia[1]),
                crit(k_rot[2], inertia[2]),
            ],
            force_limit,
            torque_limit,
        }
    }
}

/// Rotate `v` by the unit quaternion `q`.
pub fn rotate(q: Quat, v: V3) -> V3 {
    let [x, y, z, w] = q;
    let u = [x, y, z];
    let t = cross(u, v).map(|c| 2.0 * c);
    let c = cross(u, t);
    [
        v[0] + w * t[0] + c[0],
        v[1] + w * t[1] + c[1],
        v[2] + w * t[2] + c[2],
    ]
}

/// Conjugate (inverse) of a unit quaternion.
pub fn conj(q: Quat) -> Quat {
    [-q[0], -q[1], -q[2], q[3]]
}

/// Hamilton product `a * b`.
pub fn qmul(a: Quat, b: Quat) -> Quat {
    let [ax, ay, az, aw] = a;
    let [bx, by, bz, bw] = b;
    [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]
}

/// Quaternion of the rotation vector `r` (axis times angle, radians).
pub fn from_rotvec(r: V3) -> Quat {
    let a = norm(r);
    if a < 1e-12 {
        return [r[0] / 2.0, r[1] / 2.0, r[2] / 2.0, 1.0];
    }
    let s = (a / 2.0).sin() / a;
    [r[0] * s, r[1] * s, r[2] * s, (a / 2.0).cos()]
}

/// Rotation vector (axis times angle in `[0, pi]`) of a unit quaternion.
pub fn to_rotvec(q: Quat) -> V3 {
    let q = if q[3] < 0.0 { q.map(|c| -c) } else { q };
    let s = norm([q[0], q[1], q[2]]);
    if s < 1e-12 {
        return [2.0 * q[0], 2.0 * q[1], 2.0 * q[2]];
    }
    let angle = 2.0 * s.atan2(q[3]);
    [q[0] / s * angle, q[1] / s * angle, q[2] / s * angle]
}

fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Euclidean norm.
pub fn norm(v: V3) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn clamp_norm(v: V3, limit: f64) -> V3 {
    let n = norm(v);
    if n > limit && n > 0.0 {
        v.map(|c| c * limit / n)
    } else {
        v
    }
}

/// Apply a diagonal gain given in the frame `q` to a world vector: `R diag(g) R^T v`.
fn diag_in_frame(q: Quat, g: V3, v: V3) -> V3 {
    let local = rotate(conj(q), v);
    rotate(q, [g[0] * local[0], g[1] * local[1], g[2] * local[2]])
}

/// The impedance wrench `(F, tau)` in world coordinates for the end-effector at position `x`
/// (m), orientation `q`, linear velocity `v` (m/s) and angular velocity `w` (rad/s), tracking the
/// target pose `(x_t, q_t)`. Gains are diagonal in the current end-effector frame `q`.
pub fn impedance_wrench(
    gains: &Gains,
    x: V3,
    q: Quat,
    v: V3,
    w: V3,
    x_t: V3,
    q_t: Quat,
) -> (V3, V3) {
    let e = [x_t[0] - x[0], x_t[1] - x[1], x_t[2] - x[2]];
    let kp = diag_in_frame(q, gains.k, e);
    let dv = diag_in_frame(q, gains.d, v);
    let f = [kp[0] - dv[0], kp[1] - dv[1], kp[2] - dv[2]];
    let e_r = to_rotvec(qmul(q_t, conj(q)));
    let kr = diag_in_frame(q, gains.k_rot, e_r);
    let dw = diag_in_frame(q, gains.d_rot, w);
    let tau = [kr[0] - dw[0], kr[1] - dw[1], kr[2] - dw[2]];
    (
        clamp_norm(f, gains.force_limit),
        clamp_norm(tau, gains.torque_limit),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gains() -> Gains {
        Gains::with_damping(
            [300.0, 50.0, 800.0],
            [2.0, 2.0, 2.0],
            0.2,
            [1e-4, 1e-5, 1e-4],
            1.0,
            10.0,
            1.0,
        )
    }

    #[test]
    fn wrench_pulls_toward_the_target() {
        let q = from_rotvec([0.1, -0.2, 0.3]);
        for &(ex, ey, ez) in &[(0.01, 0.0, 0.0), (-0.02, 0.005, 0.003), (0.0, -0.01, 0.04)] {
            let (f, _) =
                impedance_wrench(&gains(), [0.0; 3], q, [0.0; 3], [0.0; 3], [ex, ey, ez], q);
            assert!(f[0] * ex + f[1] * ey + f[2] * ez > 0.0);
            assert!(norm(f) <= 10.0 + 1e-12);
        }
        let qt = qmul(from_rotvec([0.0, 0.3, 0.0]), q);
        let (_, tau) = impedance_wrench(&gains(), [0.0; 3], q, [0.0; 3], [0.0; 3], [0.0; 3], qt);
        assert!(
            tau[1] > 0.0 && tau[0].abs() < 1e-9 && tau[2].abs() < 1e-9,
            "{tau:?}"
        );
    }

    #[test]
    fn damping_never_adds_energy() {
        let q = from_rotvec([0.4, 0.1, -0.2]);
        let mut s = 1u64;
        let mut r = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for _ in 0..1000 {
            let v = [r(), r(), r()];
            let w = [r() * 10.0, r() * 10.0, r() * 10.0];
            let x = [r(), r(), r()];
            let (f, tau) = impedance_wrench(&gains(), x, q, v, w, x, q);
            assert!(f[0] * v[0] + f[1] * v[1] + f[2] * v[2] <= 1e-15);
            assert!(tau[0] * w[0] + tau[1] * w[1] + tau[2] * w[2] <= 1e-15);
        }
    }

    #[test]
    fn quaternion_helpers_round_trip() {
        let r = [0.3, -0.5, 0.2];
        let back = to_rotvec(from_rotvec(r));
        assert!((0..3).all(|i| (back[i] - r[i]).abs() < 1e-12));
        let v = rotate(
            from_rotvec([0.0, std::f64::consts::FRAC_PI_2, 0.0]),
            [1.0, 0.0, 0.0],
        );
        assert!((v[2] + 1.0).abs() < 1e-12, "{v:?}");
    }
}
