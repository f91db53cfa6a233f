//! A planar jumper with ankle, knee and hip: HAT, thigh, shank and foot of OpenSim's
//! gait10dof18musc (`body`), both legs together, free in the sagittal plane and landing on
//! compliant contact spheres at heel and ball of the foot (`contact`), driven by the force
//! of each of the file's nine muscle groups along its own path (`paths`).
//!
//! The equations of motion are Lagrange's for q = (pelvis_tx, pelvis_ty, pelvis_tilt,
//! hip_flexion, knee_angle, ankle_angle), derived in docs/jumper.md: M(q) q̈ = Q, with
//! M = Σ m_i J_iᵀ J_i + I_i e_i e_iᵀ over the segments' centres of mass, and Q the sum of
//! the velocity terms −Σ m_i J_iᵀ (J̇_i q̇), gravity Σ J_iᵀ m_i g, the contact forces
//! Σ J_cᵀ F_c, each muscle's virtual work −n_legs F ∂l_MT/∂q and joint torques (applied,
//! and springs and dampers for tests). M is solved by nalgebra's Cholesky factorization.

pub mod body;
pub mod contact;
pub mod paths;
#[cfg(test)]
mod tests;

use crate::ode::{Integrator, Pair, Rhs};
use body::{velocity, Body, Frames, Segment, DOF, HIP, JOINT_RANGES, SEGMENTS};
use contact::{ContactModel, Sphere, SphereContact, HEEL, TOE};
use nalgebra::{SMatrix, SVector};
use paths::{PathLength, GROUPS, GROUP_COUNT};

/// The state: q and q̇.
pub const STATES: usize = 2 * DOF;

/// Torques at the hip, knee and ankle coordinates besides the muscles': an applied torque,
/// and a spring and damper about a rest angle (zero unless set: a test's locked joints).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointTorques {
    /// τ [N m], both legs together, in the coordinate's sense.
    pub applied: [f64; 3],
    /// [N m/rad]
    pub stiffness: [f64; 3],
    /// [N m s/rad]
    pub damping: [f64; 3],
    /// [rad]
    pub rest: [f64; 3],
}

impl JointTorques {
    /// The torque on joint coordinate j (0 hip, 1 knee, 2 ankle) at angle θ and rate θ̇.
    #[inline]
    pub fn torque(&self, j: usize, angle: f64, rate: f64) -> f64 {
        self.applied[j] - self.stiffness[j] * (angle - self.rest[j]) - self.damping[j] * rate
    }

    /// The springs' energy [J].
    pub fn energy(&self, q: &[f64; DOF]) -> f64 {
        (0..3)
            .map(|j| 0.5 * self.stiffness[j] * (q[HIP + j] - self.rest[j]).powi(2))
            .sum()
    }
}

/// The model: body, feet, contact, muscle groups and joint torques.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jumper {
    pub body: Body,
    /// Heel and ball-of-foot spheres, in that order.
    pub spheres: [Sphere; 2],
    pub contact: ContactModel,
    pub joints: JointTorques,
}

/// The mass matrix could not be factorized (it is positive definite for every finite q:
/// only a non-finite state gets here).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Singular {
    pub q: [f64; DOF],
}

/// Everything the model reports at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outputs {
    /// l_MT and dl_MT/dt of each group [m, m/s], in [`GROUPS`]' order.
    pub mt_length: [f64; GROUP_COUNT],
    pub mt_rate: [f64; GROUP_COUNT],
    /// hip_flexion, knee_angle and ankle_angle [rad].
    pub joint_angles: [f64; 3],
    /// Ground reaction on both feet, horizontal and vertical [N].
    pub ground_reaction: [f64; 2],
    /// x of the centre of pressure [m] (NaN without contact).
    pub centre_of_pressure: f64,
    /// Each sphere's (heel, ball) vertical and horizontal force on both feet [N], the x
    /// where they act [m] and its gap [m].
    pub sphere_normal: [f64; 2],
    pub sphere_friction: [f64; 2],
    pub sphere_x: [f64; 2],
    pub sphere_gap: [f64; 2],
    /// Centre of mass [m] and its velocity [m/s].
    pub com: [f64; 2],
    pub com_velocity: [f64; 2],
    /// Kinetic energy; gravity's potential from the floor; the contact's and the joint
    /// springs' elastic energy [J].
    pub kinetic: f64,
    pub gravitational: f64,
    pub elastic: f64,
    /// The power of the contact's damping and friction on both feet [W], ≤ 0.
    pub contact_dissipation: f64,
}

impl Outputs {
    /// E_pot: gravitational and elastic.
    pub fn potential(&self) -> f64 {
        self.gravitational + self.elastic
    }

    /// How far the centre of mass rises from here in free flight, v_y²/(2g) while it moves
    /// up, else 0 [m]: the rebound height when read at lift-off.
    pub fn rebound_height(&self, gravity: f64) -> f64 {
        let v = self.com_velocity[1].max(0.0);
        v * v / (2.0 * gravity)
    }
}

/// The contact at one state, both spheres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    pub spheres: [SphereContact; 2],
}

impl Contact {
    /// The event function of the whole foot: the lowest sphere's gap. Its sign changes
    /// from + to − at touch-down and from − to + at lift-off.
    pub fn foot_gap(&self) -> f64 {
        self.spheres[0].gap.min(self.spheres[1].gap)
    }
}

impl Jumper {
    /// gait10dof18musc's body with 2D_gait's contact, no joint torques.
    pub fn gait10dof18musc() -> Jumper {
        Jumper {
            body: Body::gait10dof18musc(),
            spheres: [HEEL, TOE],
            contact: ContactModel::GAIT_2D,
            joints: JointTorques::default(),
        }
    }

    pub fn frames(&self, q: &[f64; DOF]) -> Frames {
        self.body.frames(q)
    }

    pub fn contact_at(&self, f: &Frames, qd: &[f64; DOF]) -> Contact {
        Contact {
            spheres: [
                self.spheres[0].contact(&self.contact, f, qd),
                self.spheres[1].contact(&self.contact, f, qd),
            ],
        }
    }

    /// Every group's path at `f`.
    pub fn paths(f: &Frames) -> [PathLength; GROUP_COUNT] {
        std::array::from_fn(|g| GROUPS[g].path(f))
    }

    /// M(q) and the generalized forces other than the muscles' at (q, q̇).
    fn mass_matrix_and_forces(
        &self,
        f: &Frames,
        q: &[f64; DOF],
        qd: &[f64; DOF],
    ) -> (SMatrix<f64, DOF, DOF>, SVector<f64, DOF>, Contact) {
        let b = &self.body;
        let mut m = SMatrix::<f64, DOF, DOF>::zeros();
        let mut forces = SVector::<f64, DOF>::zeros();
        for &s in &SEGMENTS {
            let seg = &b.segments[s as usize];
            let p = f.point(s, seg.com);
            let j = f.jacobian(s, p);
            let a = f.velocity_product(s, p, qd);
            let load = [-seg.mass * a[0], seg.mass * (-b.gravity - a[1])];
            for r in 0..DOF {
                for c in 0..DOF {
                    m[(r, c)] += seg.mass * (j[0][r] * j[0][c] + j[1][r] * j[1][c]);
                }
                forces[r] += j[0][r] * load[0] + j[1][r] * load[1];
            }
            // e_i: the segment turns with the tilt and every joint above it.
            let turns = body::PELVIS_TILT..=body::PELVIS_TILT + s as usize;
            for r in turns.clone() {
                for c in turns.clone() {
                    m[(r, c)] += seg.inertia;
                }
            }
        }
        let contact = self.contact_at(f, qd);
        for s in &contact.spheres {
            let load = [b.legs * s.friction, b.legs * s.normal];
            for (r, force) in forces.iter_mut().enumerate() {
                *force += s.jacobian[0][r] * load[0] + s.jacobian[1][r] * load[1];
            }
        }
        for j in 0..3 {
            forces[HIP + j] += self.joints.torque(j, q[HIP + j], qd[HIP + j]);
        }
        (m, forces, contact)
    }

    /// The generalized forces of the muscle groups, `force` [N] in each group of each leg.
    pub fn muscle_forces(&self, f: &Frames, force: &[f64; GROUP_COUNT]) -> [f64; DOF] {
        let mut q = [0.0; DOF];
        for (g, &fg) in force.iter().enumerate() {
            if fg == 0.0 {
                continue;
            }
            let path = GROUPS[g].path(f);
            for (qi, grad) in q.iter_mut().zip(path.gradient) {
                *qi -= self.body.legs * fg * grad;
            }
        }
        q
    }

    /// q̈ at (q, q̇) with muscle forces `force` [N per leg and group].
    pub fn accelerations(
        &self,
        q: &[f64; DOF],
        qd: &[f64; DOF],
        force: &[f64; GROUP_COUNT],
    ) -> Result<[f64; DOF], Singular> {
        let f = self.frames(q);
        let (m, mut forces, _) = self.mass_matrix_and_forces(&f, q, qd);
        for (r, qm) in self.muscle_forces(&f, force).into_iter().enumerate() {
            forces[r] += qm;
        }
        let qdd = m.cholesky().ok_or(Singular { q: *q })?.solve(&forces);
        Ok(std::array::from_fn(|i| qdd[i]))
    }

    /// The kinetic energy ½ q̇ᵀ M q̇ [J].
    pub fn kinetic_energy(&self, q: &[f64; DOF], qd: &[f64; DOF]) -> f64 {
        let f = self.frames(q);
        SEGMENTS
            .iter()
            .map(|&s| {
                let seg = &self.body.segments[s as usize];
                let v = velocity(&f.jacobian(s, f.point(s, seg.com)), qd);
                let w = Frames::angular_velocity(s, qd);
                0.5 * (seg.mass * (v[0] * v[0] + v[1] * v[1]) + seg.inertia * w * w)
            })
            .sum()
    }

    /// Every output at (q, q̇).
    pub fn outputs(&self, q: &[f64; DOF], qd: &[f64; DOF]) -> Outputs {
        let f = self.frames(q);
        let b = &self.body;
        let paths = Self::paths(&f);
        let contact = self.contact_at(&f, qd);
        let mass = b.total_mass();
        let (mut com, mut com_velocity, mut gravitational) = ([0.0; 2], [0.0; 2], 0.0);
        for &s in &SEGMENTS {
            let seg = &b.segments[s as usize];
            let p = f.point(s, seg.com);
            let v = velocity(&f.jacobian(s, p), qd);
            for i in 0..2 {
                com[i] += seg.mass * p[i] / mass;
                com_velocity[i] += seg.mass * v[i] / mass;
            }
            gravitational += seg.mass * b.gravity * p[1];
        }
        let sphere_normal = contact.spheres.map(|s| b.legs * s.normal);
        let vertical: f64 = sphere_normal.iter().sum();
        let horizontal: f64 = contact.spheres.iter().map(|s| b.legs * s.friction).sum();
        let moment: f64 = contact
            .spheres
            .iter()
            .map(|s| b.legs * s.normal * s.x)
            .sum();
        let elastic = contact
            .spheres
            .iter()
            .map(|s| b.legs * s.energy)
            .sum::<f64>()
            + self.joints.energy(q);
        Outputs {
            mt_length: paths.map(|p| p.length),
            mt_rate: paths.map(|p| p.rate(qd)),
            joint_angles: [q[HIP], q[HIP + 1], q[HIP + 2]],
            ground_reaction: [horizontal, vertical],
            centre_of_pressure: if vertical > 0.0 {
                moment / vertical
            } else {
                f64::NAN
            },
            sphere_normal,
            sphere_friction: contact.spheres.map(|s| b.legs * s.friction),
            sphere_x: contact.spheres.map(|s| s.x),
            sphere_gap: contact.spheres.map(|s| s.gap),
            com,
            com_velocity,
            kinetic: self.kinetic_energy(q, qd),
            gravitational,
            elastic,
            contact_dissipation: contact.spheres.iter().map(|s| b.legs * s.dissipation).sum(),
        }
    }

    /// The first joint outside the file's range at q, as (coordinate index, angle), if any.
    pub fn outside_range(q: &[f64; DOF]) -> Option<(usize, f64)> {
        (0..3)
            .map(|j| (HIP + j, q[HIP + j]))
            .find(|&(j, a)| !(a >= JOINT_RANGES[j - HIP].0 && a <= JOINT_RANGES[j - HIP].1))
    }

    /// The event function of touch-down and lift-off at q (see [`Contact::foot_gap`]).
    pub fn foot_gap(&self, q: &[f64; DOF]) -> f64 {
        let f = self.frames(q);
        self.spheres
            .iter()
            .map(|s| f.point(Segment::Foot, s.centre)[1] - s.radius)
            .fold(f64::INFINITY, f64::min)
    }

    /// One step of `h` from the state `y` = (q, q̇) with the muscle forces held, integrated
    /// by `integrator` with `pair` (Dormand–Prince 5(4), `ode::DP54`, for a run). With an
    /// infinite tolerance every call is one fixed step of h.
    pub fn step(
        &self,
        pair: &Pair,
        integrator: &mut Integrator,
        t: f64,
        h: f64,
        y: [f64; STATES],
        force: &[f64; GROUP_COUNT],
    ) -> Result<[f64; STATES], Singular> {
        let mut motion = Motion {
            jumper: self,
            force,
        };
        let dy = motion.eval(t, &y)?;
        Ok(integrator.advance(pair, &mut motion, t, h, y, dy)?.0)
    }
}

/// Splits a state into q and q̇.
pub fn split(y: &[f64; STATES]) -> ([f64; DOF], [f64; DOF]) {
    (
        std::array::from_fn(|i| y[i]),
        std::array::from_fn(|i| y[DOF + i]),
    )
}

/// Joins q and q̇ into a state.
pub fn join(q: &[f64; DOF], qd: &[f64; DOF]) -> [f64; STATES] {
    std::array::from_fn(|i| if i < DOF { q[i] } else { qd[i - DOF] })
}

/// The right-hand side (q̇, q̈) with the muscle forces held.
pub struct Motion<'a> {
    pub jumper: &'a Jumper,
    pub force: &'a [f64; GROUP_COUNT],
}

impl Rhs<STATES> for Motion<'_> {
    type Error = Singular;
    fn eval(&mut self, _t: f64, y: &[f64; STATES]) -> Result<[f64; STATES], Singular> {
        let (q, qd) = split(y);
        let qdd = self.jumper.accelerations(&q, &qd, self.force)?;
        Ok(join(&qd, &qdd))
    }
}
