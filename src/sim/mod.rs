//! The Rapier simulation of the tendon-driven hand and the grasped object.
//!
//! `sim` is the only module that speaks Rapier. Its API uses nalgebra types and the crate's
//! [`Wrench`](crate::screw::Wrench)/[`Twist`](crate::screw::Twist); Rapier's `[v; ω]` order and
//! glam types never leave it.
//!
//! # Model
//! - The palm (`links[0]`) is a fixed body at the pose it is put; [`Sim::set_palm_pose`]
//!   moves it (and the fingers with it) by pose updates.
//! - Each finger is a chain of dynamic links with revolute joints (with limits), simulated as
//!   a Rapier **multibody** rooted at the palm ([`JointModel::Multibody`], the default): the
//!   joints hold exactly and the iterative solver only sees contacts and limits. Impulse joints
//!   ([`JointModel::Impulse`], kinematic palm) remain available; under load they need ~64×
//!   more solver sweeps for the same fidelity (`SimConfig` docs, `world::tests`). Link mass
//!   properties are set explicitly from the spec; colliders carry no mass.
//! - Joint damping is implicit, so stiff control stays stable for light links: Rapier's
//!   per-DoF multibody damping (in the augmented mass `M + h·D`), or, for impulse joints, the
//!   joint's velocity motor (`MotorModel::ForceBased`, target 0, factor = damping), both in
//!   N·m·s/rad. Joint torques are explicit: `+τ·a` on the child, `−τ·a` on the parent.
//! - The object is a dynamic rounded convex hull that can be switched to kinematic and driven
//!   along a pose path ([`Sim::set_object_kinematic`], [`Sim::set_object_target_pose`]) — how
//!   the harness measures grasp stiffness (thesis §3.3: the restoring wrench of a displaced
//!   object is the contact wrench on it).
//! - Contacts: Coulomb friction (exact isotropic cone, one μ per pair — the thesis' hard
//!   finger, §2.3.1), no contact recycling, soft normal with the compliance
//!   `k = m_eff·(2πf)²` of [`config`] (measured in the tests).
//!
//! # Limitations (measured)
//! - Joint limits are not speculative: a link hitting its limit at speed overshoots by up to
//!   ≈30% of one step's travel before it is pushed back (`limits_are_respected`).
//! - With impulse joints a pressed contact at rest shows a small solver pseudo-velocity in
//!   [`Sim::joint_velocities`] (≈2e-7 rad/s with 4 Gauss–Seidel sweeps, 1e-3 rad/s with
//!   Rapier's default of 1 — see [`SimConfig::pgs_iterations`]); multibody fingers come to
//!   rest (`world::tests::loaded_fingers_transmit_their_joint_torques`).
//! - Multibody fingers are planar chains: friction along a joint axis at a contact with a
//!   *held* (kinematic) object is statically indeterminate and the solver may leave it
//!   anywhere in the cone (`contacts::tests::kinematic_hold_balances_joint_torque`). The
//!   measured grasp stiffness is unaffected (scenarios: 0.005–0.06% of the full model).
//! - Contact compliance is only normal (`k = m_eff·ω²`); friction is a rigid sticking
//!   constraint with no tangential compliance or rolling friction (hard finger). A soft
//!   finger's torsional friction is added per link as a pad about the normal
//!   ([`Sim::set_torsion`], `torsion`: an angular spring with the limit `μ_t·f_n`).
//!
//! # Determinism
//! Stepping is deterministic on one machine (identical runs give bit-identical states; tested).
//! Cross-platform determinism would need Rapier's `enhanced-determinism` feature.

#![allow(non_snake_case)]

mod clearance;
pub mod config;
mod contacts;
mod convert;
mod error;
mod fixture;
mod hull;
pub mod spec;
mod torsion;
mod world;

pub use clearance::{ClearanceShapes, LinkClearance, link_clearances};
pub use config::{CollisionFilter, ContactSoftness, JointModel, SimConfig};
pub use contacts::SimContact;
pub use error::SimError;
pub use fixture::{FixtureContact, FixtureSpec};
pub use spec::{ArticulationSpec, JointSpec, LinkSpec, ObjectSpec, Primitive, ShapeSpec};
pub use torsion::{TorsionReading, TorsionSpring};
pub use world::{PLANE_ALIGNMENT_TOL, Sim, world_axis};

#[cfg(test)]
pub(crate) mod fixtures;
