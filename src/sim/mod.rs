//! The Rapier simulation of the tendon-driven hand and the grasped object.
//!
//! `sim` is the only module that speaks Rapier. Its API uses nalgebra types and the crate's
//! [`Wrench`](crate::screw::Wrench)/[`Twist`](crate::screw::Twist); Rapier's `[v; ω]` order and
//! glam types never leave it.
//!
//! # Model
//! - The palm (`links[0]`) is a kinematic body: it stays where it is put and can be moved
//!   smoothly with [`Sim::set_palm_pose`].
//! - Each finger is a chain of dynamic links connected by Rapier **impulse joints** (revolute,
//!   with limits). Multibody joints were measured not to settle in frictional contact
//!   (`notes/RAPIER.md`). Link mass properties are set explicitly from the spec; colliders
//!   carry no mass.
//! - Joint damping is the joint's implicit velocity motor (`MotorModel::ForceBased`, target
//!   velocity 0, factor = damping, in N·m·s/rad), so stiff control stays stable for light links.
//!   Joint torques are explicit: `+τ·a` on the child, `−τ·a` on the parent.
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
//!   ≈15% of one step's travel before it is pushed back (`limits_are_respected`).
//! - A pressed contact at rest shows a small solver pseudo-velocity in
//!   [`Sim::joint_velocities`] (≈2e-7 rad/s with the default 4 Gauss–Seidel sweeps, 1e-3 rad/s
//!   with Rapier's default of 1 — see [`SimConfig::pgs_iterations`]).
//! - Contact compliance is only normal (`k = m_eff·ω²`); friction is a rigid sticking
//!   constraint with no tangential compliance, torsional or rolling friction (hard finger).
//!
//! # Determinism
//! Stepping is deterministic on one machine (identical runs give bit-identical states; tested).
//! Cross-platform determinism would need Rapier's `enhanced-determinism` feature.

#![allow(non_snake_case)]

pub mod config;
mod contacts;
mod convert;
mod error;
mod hull;
pub mod spec;
mod world;

pub use config::{CollisionFilter, ContactSoftness, JointModel, SimConfig};
pub use contacts::SimContact;
pub use error::SimError;
pub use hull::MAX_ERODED_PLANES;
pub use spec::{ArticulationSpec, JointSpec, LinkSpec, ObjectSpec, Primitive, ShapeSpec};
pub use world::Sim;

#[cfg(test)]
pub(crate) mod fixtures;
