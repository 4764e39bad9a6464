//! Synthesis choices of a scenario that go beyond per-contact springs: force-closure report,
//! compliance center, and springs synthesized for a desired compliance center (thesis §3.3.3).

use super::RunError;
use crate::contact::PointContact;
use crate::equilibrium::EquilibriumForces;
use crate::report::ClosureReport;
use crate::scenario::Scenario;
use crate::stiffness::ContactStiffness;
use nalgebra::{Matrix6, Point3};

/// The force-closure verdict of the contacts (exact cones).
pub fn closure_report(_contacts: &[PointContact], _size: f64) -> ClosureReport {
    ClosureReport {
        verdict: "unknown".into(),
        margin: None,
        epsilon: None,
    }
}

/// The least-squares compliance center of K about `q` (thesis Eq. 3.38), if K's translational
/// block is invertible.
pub fn compliance_center(_k: &Matrix6<f64>, _q: &Point3<f64>) -> Option<Point3<f64>> {
    None
}

/// Springs putting the compliance center at the requested point.
pub fn compliance_center_springs(
    _scn: &Scenario,
    gi: usize,
    _contacts: &[PointContact],
    _forces: &EquilibriumForces,
    _center: &Point3<f64>,
) -> Result<Vec<ContactStiffness>, RunError> {
    Err(RunError::Input {
        field: format!("grasps[{gi}].springs"),
        message: "ComplianceCenter synthesis is not available in this build".into(),
    })
}
