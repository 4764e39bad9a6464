//! # graspbench
//!
//! A testbench for grasp synthesis after V.-D. Nguyen, *The Synthesis of Stable
//! Force-Closure Grasps* (MIT AI-TR 905, 1986): force closure and independent regions of
//! contact, virtual-spring stiffness and its synthesis, slip — and a simulated tendon-driven
//! three-finger hand that measures what the theory predicts.
//!
//! Conventions (fixed for the whole crate; see `screw`): SI units, wrench `W = (f, m)`,
//! twist `t = (δ, d)`, stiffness acting on `x = (d, δ)` with `W = −K·x`.
//!
//! ## Bibliography
//! - \[Nguyen 1986\] V.-D. Nguyen, *The Synthesis of Stable Force-Closure Grasps*, MIT AI-TR 905.
//! - \[Cutkosky & Kao 1989\] M. R. Cutkosky, I. Kao, *Computing and controlling the compliance
//!   of a robotic hand*, IEEE Trans. Robotics and Automation 5(2).
//! - \[Ferrari & Canny 1992\] C. Ferrari, J. Canny, *Planning optimal grasps*, ICRA 1992.
#![warn(missing_docs)]

mod check;
pub mod cli;
pub mod closure;
mod combinatorics;
pub mod contact;
pub mod equilibrium;
pub mod geometry;
pub mod hand;
pub mod harness;
pub mod insertion_map;
mod numeric;
pub mod record;
pub mod regions;
pub mod report;
pub mod scenario;
pub mod screw;
pub mod sim;
pub mod slip;
mod solver;
pub mod stiffness;
pub mod sweep;
