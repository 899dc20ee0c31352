//! Geometry of the IR: rigid transforms ([`Pose`]) and rigid-body inertias ([`Inertia`]).

use crate::error::{ensure, Result};
use nalgebra::{Matrix3, Rotation3, Vector3};
use serde::{Deserialize, Serialize};

/// A rigid transform: `x_parent = rot * x_child + pos`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Rotation, row-major.
    pub rot: [[f64; 3]; 3],
    /// Translation.
    pub pos: [f64; 3],
}

impl Pose {
    /// The identity transform.
    pub const IDENTITY: Pose = Pose {
        rot: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        pos: [0.0; 3],
    };

    /// A URDF `<origin xyz rpy>`: fixed-axis roll, pitch, yaw (`R = Rz(y) Ry(p) Rx(r)`).
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Pose {
        let r = Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]);
        let mut pose = Pose::IDENTITY;
        pose.pos = xyz;
        for (i, row) in pose.rot.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                // Exact zeros and ones for the common multiples of a quarter turn keep
                // the generated code free of terms like `1e-17 * x`.
                *x = clean(r[(i, j)]);
            }
        }
        pose
    }

    /// A pure rotation about a coordinate axis (`axis` 0, 1, 2 = x, y, z).
    pub fn rot_axis(axis: usize, angle: f64) -> Pose {
        let mut u = [0.0; 3];
        u[axis] = 1.0;
        Pose::rotation(u, angle)
    }

    /// A pure rotation about the unit axis `u`.
    pub fn rotation(u: [f64; 3], angle: f64) -> Pose {
        let r = Rotation3::from_axis_angle(&nalgebra::Unit::new_unchecked(Vector3::from(u)), angle);
        let mut pose = Pose::IDENTITY;
        for (i, row) in pose.rot.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x = clean(r[(i, j)]);
            }
        }
        pose
    }

    /// A pure translation.
    pub fn translation(pos: [f64; 3]) -> Pose {
        Pose {
            rot: Pose::IDENTITY.rot,
            pos,
        }
    }

    fn rot_m(&self) -> Matrix3<f64> {
        Matrix3::from_fn(|i, j| self.rot[i][j])
    }

    /// `self * other`: first `other`, then `self`.
    pub fn then(&self, other: &Pose) -> Pose {
        let r = self.rot_m() * other.rot_m();
        let p = self.apply(other.pos);
        Pose {
            rot: std::array::from_fn(|i| std::array::from_fn(|j| r[(i, j)])),
            pos: p,
        }
    }

    /// The inverse transform, `x_child = rot^T (x_parent - pos)`.
    pub fn inverse(&self) -> Pose {
        let rot = std::array::from_fn(|i| std::array::from_fn(|j| self.rot[j][i]));
        let back = Pose { rot, pos: [0.0; 3] }.rotate(self.pos);
        Pose {
            rot,
            pos: back.map(|x| -x),
        }
    }

    /// Maps a point from child to parent coordinates.
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let v = self.rot_m() * Vector3::from(p) + Vector3::from(self.pos);
        [v.x, v.y, v.z]
    }

    /// Rotates a vector from child to parent axes.
    pub fn rotate(&self, v: [f64; 3]) -> [f64; 3] {
        let v = self.rot_m() * Vector3::from(v);
        [v.x, v.y, v.z]
    }

    pub(super) fn is_finite(&self) -> bool {
        self.pos
            .iter()
            .chain(self.rot.iter().flatten())
            .all(|x| x.is_finite())
    }
}

/// Rounds values within 1e-15 of -1, 0 or 1 to them exactly.
pub(super) fn clean(x: f64) -> f64 {
    for k in [-1.0, 0.0, 1.0] {
        if (x - k).abs() < 1e-15 {
            return k;
        }
    }
    x
}

/// Mass, centre of mass and rotational inertia about the centre of mass.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Inertia {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the body frame (m).
    pub com: [f64; 3],
    /// Inertia tensor about the centre of mass, body axes (kg m^2), symmetric.
    pub inertia: [[f64; 3]; 3],
}

impl Inertia {
    /// A massless body.
    pub const ZERO: Inertia = Inertia {
        mass: 0.0,
        com: [0.0; 3],
        inertia: [[0.0; 3]; 3],
    };

    /// The same inertia seen from a parent frame, `pose` mapping this frame into it.
    pub fn transformed(&self, pose: &Pose) -> Inertia {
        let r = pose.rot_m();
        let i = Matrix3::from_fn(|a, b| self.inertia[a][b]);
        let ir = r * i * r.transpose();
        Inertia {
            mass: self.mass,
            com: pose.apply(self.com),
            inertia: std::array::from_fn(|a| std::array::from_fn(|b| ir[(a, b)])),
        }
    }

    /// The inertia of two bodies rigidly joined (both in the same frame).
    pub fn combined(&self, other: &Inertia) -> Inertia {
        let m = self.mass + other.mass;
        if m == 0.0 {
            return Inertia::ZERO;
        }
        let c: [f64; 3] =
            std::array::from_fn(|k| (self.mass * self.com[k] + other.mass * other.com[k]) / m);
        let shifted = |b: &Inertia| {
            // Parallel-axis theorem: I_c + m (|d|^2 E - d d^T), d = com_b - c.
            let d = Vector3::from(std::array::from_fn(|k| b.com[k] - c[k]));
            Matrix3::from_fn(|a, k| b.inertia[a][k])
                + b.mass * (Matrix3::identity() * d.dot(&d) - d * d.transpose())
        };
        let i = shifted(self) + shifted(other);
        Inertia {
            mass: m,
            com: c,
            inertia: std::array::from_fn(|a| std::array::from_fn(|b| i[(a, b)])),
        }
    }

    /// Checks mass and inertia: finite, non-negative mass, symmetric positive semidefinite
    /// tensor whose principal moments satisfy the triangle inequality.
    pub fn validate(&self, what: &str) -> Result<()> {
        ensure!(
            self.mass.is_finite(),
            "{what}: mass is not a finite number ({})",
            self.mass
        );
        ensure!(self.mass >= 0.0, "{what}: mass {} is negative", self.mass);
        ensure!(
            self.com.iter().all(|x| x.is_finite()),
            "{what}: centre of mass {:?} is not finite",
            self.com
        );
        ensure!(
            self.inertia.iter().flatten().all(|x| x.is_finite()),
            "{what}: inertia {:?} is not finite",
            self.inertia
        );
        let i = Matrix3::from_fn(|a, b| self.inertia[a][b]);
        let scale = i.abs().max().max(f64::MIN_POSITIVE);
        let tol = 1e-9 * scale;
        ensure!(
            (i - i.transpose()).abs().max() <= tol,
            "{what}: inertia tensor is not symmetric ({:?})",
            self.inertia
        );
        let e = i.symmetric_eigenvalues();
        let mut p = [e[0], e[1], e[2]];
        p.sort_by(f64::total_cmp);
        ensure!(
            p[0] >= -tol,
            "{what}: inertia tensor is not positive semidefinite (principal moments {:?})",
            p
        );
        ensure!(
            p[0] + p[1] >= p[2] - tol,
            "{what}: principal moments of inertia {:?} violate the triangle inequality \
             (I1 + I2 >= I3)",
            p
        );
        Ok(())
    }
}
