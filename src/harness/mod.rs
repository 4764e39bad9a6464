//! The perturbation harness: predicted stiffness models and the protocols that measure the
//! simulated grasp (stiffness, stability, slip, disturbances).

pub mod model;
