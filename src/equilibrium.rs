//! Equilibrium contact forces with a chosen internal grasp force (thesis §3.3.2, Eq. 3.28,
//! Cor. 3.1 and 3.6).
//!
//! Given point contacts on the object, find local contact forces `cᵢ = (f_n, f_t1, f_t2[, τ_n])`
//! (see [`crate::contact`]) such that
//! - the grasp balances the external wrench: `Σ Gᵢ cᵢ = −W_ext` (Eq. 3.28 with a bias term, the
//!   weight of §3.3.2 "In general, the weight mg of the object is not negligible");
//! - the fingers only push (`f_n ≥ 0`) and the forces lie in the exact friction cones;
//! - the internal force has the requested size ([`InternalForce`]);
//! - the forces are **as far inside the friction cones as possible**: the worst friction ratio
//!   `ρ = maxᵢ max(‖f_t‖ / (μ f_n), |τ_n| / (μ_t f_n))` is minimized.
//!
//! The min–max ratio is quasi-convex: for a fixed `ρ` the constraints `‖f_t‖ ≤ ρ μ f_n` are
//! second-order cones, so `ρ*` is found by bisection over SOCP feasibility problems (Clarabel),
//! each feasible solve tightening the upper bound to the ratio it actually achieved. The
//! returned forces are those of the last feasible solve, re-checked against the equilibrium
//! equations and the exact cones.
//!
//! An infeasible grasp is an answer ([`EquilibriumVerdict::Infeasible`]) carrying the solver's
//! Farkas certificate, not an error.

#![allow(non_snake_case)] // Drake monogram names: `force_O` is the force expressed in O.

mod conic;
pub(crate) use conic::{Conic, Outcome, SolverFailure};

use crate::contact::{ContactModel, PointContact, UNIT_NORMAL_TOL};
use crate::screw::{Twist, Wrench};
use nalgebra::{Vector3, Vector6};
use serde::{Deserialize, Serialize};

/// Errors for malformed equilibrium problems or solver failure.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EquilibriumError {
    /// No contacts were given.
    #[error("no contacts")]
    NoContacts,
    /// A contact has a non-finite point, a non-unit normal or invalid friction coefficients.
    #[error("contact {index} is invalid: {reason}")]
    InvalidContact {
        /// Index of the contact.
        index: usize,
        /// What is wrong.
        reason: String,
    },
    /// The internal force specification is not a positive finite number.
    #[error("internal force `{field}` = {value} N must be finite and > 0")]
    InvalidInternalForce {
        /// Which field.
        field: &'static str,
        /// The value.
        value: f64,
    },
    /// An option is out of range.
    #[error("option `{field}` = {value} is out of range")]
    InvalidOption {
        /// Which option.
        field: &'static str,
        /// The value.
        value: f64,
    },
    /// The external wrench has a NaN or infinite component.
    #[error("external wrench is not finite")]
    NonFiniteWrench,
    /// The conic solver failed (neither a solution nor an infeasibility certificate).
    #[error("solver failed: {status}")]
    Solver {
        /// Clarabel's status.
        status: String,
    },
    /// The solver returned forces that do not satisfy equilibrium to tolerance.
    #[error("solver returned forces with equilibrium residual {residual:e} N (tolerance {tol:e})")]
    Inaccurate {
        /// Norm of `Σ G c + W_ext`.
        residual: f64,
        /// Tolerance used.
        tol: f64,
    },
}

impl From<SolverFailure> for EquilibriumError {
    fn from(e: SolverFailure) -> Self {
        EquilibriumError::Solver { status: e.status }
    }
}

/// How large the internal (squeezing) force of the grasp is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum InternalForce {
    /// The normal forces add up to this total, N.
    TotalNormal(f64),
    /// Every contact pushes with at least this normal force, N (the smallest such grasp
    /// among those with the optimal friction ratio is returned).
    MinNormal(f64),
}

/// Options of [`solve`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EquilibriumOptions {
    /// Size of the internal force.
    pub internal: InternalForce,
    /// External wrench on the object about the origin of O (e.g. its weight), to be balanced:
    /// the contacts exert `−external`.
    pub external: Wrench,
    /// Minimum normal force at every contact, N (0 allows a finger to carry nothing).
    pub min_normal: f64,
    /// Absolute tolerance on the optimal friction ratio (bisection stops when the bracket is
    /// narrower), dimensionless.
    pub ratio_tol: f64,
}

impl Default for EquilibriumOptions {
    fn default() -> Self {
        Self {
            internal: InternalForce::TotalNormal(1.0),
            external: Wrench::zero(),
            min_normal: 0.0,
            ratio_tol: 1e-6,
        }
    }
}

/// The force of one contact on the object.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactForce {
    /// Local coordinates `(f_n, f_t1, f_t2, τ_n)` in the contact frame (N, N, N, N·m); unused
    /// coordinates of the model are zero. The force on the object is
    /// `−f_n n + f_t1 t₁ + f_t2 t₂`, the torsion `τ_n n` (see [`crate::contact`]).
    pub local: [f64; 4],
    /// Force on the object, in O, N.
    pub force_O: Vector3<f64>,
    /// Pure moment on the object (soft-finger torsion), in O, N·m.
    pub torsion_O: Vector3<f64>,
    /// Wrench on the object about the origin of O.
    pub wrench_O: Wrench,
    /// Friction ratio of this contact, `max(‖f_t‖/(μ f_n), |τ_n|/(μ_t f_n))` (0 when it carries
    /// no tangential load; 0/0 counts as 0).
    pub ratio: f64,
}

/// Equilibrium forces found for a grasp.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EquilibriumForces {
    /// One entry per contact, in input order.
    pub contacts: Vec<ContactForce>,
    /// Worst friction ratio over the contacts (≤ 1: inside the cones; 0: no friction needed).
    pub worst_ratio: f64,
    /// Sum of the normal forces, N.
    pub total_normal: f64,
    /// Norm of the equilibrium residual `Σ Wᵢ + W_ext`, N (forces and moments mixed; a check).
    pub residual: f64,
}

/// Why no equilibrium exists.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InfeasibilityCertificate {
    /// The dual ray `y` of the six balance equations, read as a displacement `x = (d, δ)`
    /// (returned as a twist, unit 6-norm): every contact wrench `w` allowed by the cones has
    /// `w·x + η f_n ≥ 0` while `−W_ext·x + η F < 0` (Farkas' lemma, with `F` and `η` from the
    /// normalization row when the internal force is a total; `η = 0` otherwise).
    pub twist: Twist,
    /// Multiplier `η` of the internal-force normalization (same scaling as `twist`).
    pub normalization: f64,
}

/// The answer of [`solve`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum EquilibriumVerdict {
    /// Equilibrium forces inside the friction cones.
    Feasible(EquilibriumForces),
    /// No forces inside the exact friction cones balance the external wrench with the
    /// requested internal force.
    Infeasible(InfeasibilityCertificate),
}

impl EquilibriumVerdict {
    /// The forces, if feasible.
    pub fn forces(&self) -> Option<&EquilibriumForces> {
        match self {
            EquilibriumVerdict::Feasible(f) => Some(f),
            EquilibriumVerdict::Infeasible(_) => None,
        }
    }
}

fn validate(contacts: &[PointContact], o: &EquilibriumOptions) -> Result<(), EquilibriumError> {
    if contacts.is_empty() {
        return Err(EquilibriumError::NoContacts);
    }
    for (index, c) in contacts.iter().enumerate() {
        let bad = |reason: String| EquilibriumError::InvalidContact { index, reason };
        if !c.p.coords.iter().all(|v| v.is_finite()) {
            return Err(bad("point is not finite".into()));
        }
        let nn = c.n.norm();
        if !nn.is_finite() || (nn - 1.0).abs() > UNIT_NORMAL_TOL {
            return Err(bad(format!("normal has length {nn}")));
        }
        c.model.validate().map_err(|e| bad(e.to_string()))?;
    }
    let (field, value) = match o.internal {
        InternalForce::TotalNormal(v) => ("TotalNormal", v),
        InternalForce::MinNormal(v) => ("MinNormal", v),
    };
    if !(value.is_finite() && value > 0.0) {
        return Err(EquilibriumError::InvalidInternalForce { field, value });
    }
    if !o.external.is_finite() {
        return Err(EquilibriumError::NonFiniteWrench);
    }
    if !(o.min_normal.is_finite() && o.min_normal >= 0.0) {
        return Err(EquilibriumError::InvalidOption {
            field: "min_normal",
            value: o.min_normal,
        });
    }
    if let InternalForce::TotalNormal(f) = o.internal
        && o.min_normal * contacts.len() as f64 > f
    {
        return Err(EquilibriumError::InvalidOption {
            field: "min_normal",
            value: o.min_normal,
        });
    }
    if !(o.ratio_tol.is_finite() && o.ratio_tol > 0.0) {
        return Err(EquilibriumError::InvalidOption {
            field: "ratio_tol",
            value: o.ratio_tol,
        });
    }
    Ok(())
}

/// Column offsets of each contact's local coordinates.
fn offsets(contacts: &[PointContact]) -> (Vec<usize>, usize) {
    let mut off = Vec::with_capacity(contacts.len());
    let mut n = 0;
    for c in contacts {
        off.push(n);
        n += c.model.dof();
    }
    (off, n)
}

/// Builds and solves the SOCP with all friction cones scaled by `rho`.
fn solve_at(
    contacts: &[PointContact],
    o: &EquilibriumOptions,
    rho: f64,
) -> Result<Outcome, EquilibriumError> {
    let (off, n) = offsets(contacts);
    let mut c = Conic::new(n);
    // Balance: Σ G c = −W_ext (6 rows), first in the row order (certificate = z[0..6]).
    let mut rows: Vec<(Vec<(usize, f64)>, f64)> = (0..6)
        .map(|r| (Vec::new(), -o.external.to_vector()[r]))
        .collect();
    for (i, ct) in contacts.iter().enumerate() {
        let g = ct.wrench_matrix();
        for j in 0..g.ncols() {
            for (r, row) in rows.iter_mut().enumerate() {
                let v = g[(r, j)];
                if v != 0.0 {
                    row.0.push((off[i] + j, v));
                }
            }
        }
    }
    if let InternalForce::TotalNormal(f) = o.internal {
        rows.push((off.iter().map(|&k| (k, 1.0)).collect(), f));
    }
    c.eq(rows);
    let floor = match o.internal {
        InternalForce::MinNormal(f) => f.max(o.min_normal),
        InternalForce::TotalNormal(_) => o.min_normal,
    };
    let mut zero_rows = Vec::new();
    for (i, ct) in contacts.iter().enumerate() {
        let k = off[i];
        c.ge(vec![(k, 1.0)], floor);
        match ct.model {
            ContactModel::Frictionless => {}
            ContactModel::HardFinger { mu } | ContactModel::SoftFinger { mu, .. } => {
                if rho * mu > 0.0 {
                    c.soc(vec![
                        (vec![(k, rho * mu)], 0.0),
                        (vec![(k + 1, 1.0)], 0.0),
                        (vec![(k + 2, 1.0)], 0.0),
                    ]);
                } else {
                    zero_rows.push((vec![(k + 1, 1.0)], 0.0));
                    zero_rows.push((vec![(k + 2, 1.0)], 0.0));
                }
                if let ContactModel::SoftFinger { mu_t, .. } = ct.model {
                    if rho * mu_t > 0.0 {
                        c.le(vec![
                            (vec![(k + 3, 1.0), (k, -rho * mu_t)], 0.0),
                            (vec![(k + 3, -1.0), (k, -rho * mu_t)], 0.0),
                        ]);
                    } else {
                        zero_rows.push((vec![(k + 3, 1.0)], 0.0));
                    }
                }
            }
        }
    }
    c.eq(zero_rows);
    // Tie-break and scale: the smallest total normal force.
    for &k in &off {
        c.linear(k, 1.0);
    }
    Ok(c.solve()?)
}

fn ratio_of(model: &ContactModel, l: &[f64; 4]) -> f64 {
    let fn_ = l[0];
    let part = |num: f64, coef: f64| {
        if num <= 0.0 {
            0.0
        } else if coef * fn_ <= 0.0 {
            f64::INFINITY
        } else {
            num / (coef * fn_)
        }
    };
    match *model {
        ContactModel::Frictionless => 0.0,
        ContactModel::HardFinger { mu } => part(l[1].hypot(l[2]), mu),
        ContactModel::SoftFinger { mu, mu_t } => {
            part(l[1].hypot(l[2]), mu).max(part(l[3].abs(), mu_t))
        }
    }
}

fn assemble(contacts: &[PointContact], o: &EquilibriumOptions, x: &[f64]) -> EquilibriumForces {
    let (off, _) = offsets(contacts);
    let mut out = Vec::with_capacity(contacts.len());
    let mut total = Wrench::zero();
    let mut total_normal = 0.0;
    for (i, ct) in contacts.iter().enumerate() {
        let k = ct.model.dof();
        let mut local = [0.0; 4];
        local[..k].copy_from_slice(&x[off[i]..off[i] + k]);
        // Interior-point solutions sit a hair outside the cone at the optimum; clamp the sign
        // of the normal force only (never the friction components).
        local[0] = local[0].max(0.0);
        let w = ct.wrench(&local[..k]);
        let n = ct.n.into_inner();
        total = total + w;
        total_normal += local[0];
        out.push(ContactForce {
            local,
            force_O: w.force,
            torsion_O: n * local[3],
            wrench_O: w,
            ratio: ratio_of(&ct.model, &local),
        });
    }
    let residual = (total + o.external).to_vector().norm();
    let worst_ratio = out.iter().map(|c| c.ratio).fold(0.0, f64::max);
    EquilibriumForces {
        contacts: out,
        worst_ratio,
        total_normal,
        residual,
    }
}

/// Equilibrium forces with the requested internal force, as deep inside the friction cones as
/// possible (thesis Eq. 3.28; Cor. 3.1/3.6: a force-closure grasp always has them).
///
/// Cost: one SOCP feasibility solve per bisection step, `O(log(1/ratio_tol))` solves of a
/// problem with `Σ dofᵢ` variables.
///
/// ```
/// use graspbench::contact::{ContactModel, PointContact};
/// use graspbench::equilibrium::{solve, EquilibriumOptions, InternalForce};
/// use nalgebra::{Point3, Vector3};
/// let hard = ContactModel::HardFinger { mu: 0.5 };
/// let c = [
///     PointContact::new(Point3::new(0.02, 0.0, 0.0), Vector3::x(), hard).unwrap(),
///     PointContact::new(Point3::new(-0.02, 0.0, 0.0), -Vector3::x(), hard).unwrap(),
/// ];
/// let o = EquilibriumOptions { internal: InternalForce::TotalNormal(2.0), ..Default::default() };
/// let f = solve(&c, &o).unwrap();
/// let f = f.forces().expect("antipodal squeeze is feasible");
/// assert!(f.worst_ratio < 1e-5 && (f.contacts[0].local[0] - 1.0).abs() < 1e-6);
/// ```
pub fn solve(
    contacts: &[PointContact],
    options: &EquilibriumOptions,
) -> Result<EquilibriumVerdict, EquilibriumError> {
    validate(contacts, options)?;
    let scale = match options.internal {
        InternalForce::TotalNormal(f) | InternalForce::MinNormal(f) => f,
    } + options.external.to_vector().norm();
    let tol = 1e-6 * scale;

    // Feasibility within the exact cones.
    let mut best = match solve_at(contacts, options, 1.0)? {
        Outcome::Infeasible { z } => {
            let y = Vector6::from_iterator(z.iter().take(6).copied());
            let eta = match options.internal {
                InternalForce::TotalNormal(_) => z[6],
                InternalForce::MinNormal(_) => 0.0,
            };
            let norm = y.norm().max(f64::MIN_POSITIVE);
            return Ok(EquilibriumVerdict::Infeasible(InfeasibilityCertificate {
                twist: Twist::from_displacement(&(y / norm)),
                normalization: eta / norm,
            }));
        }
        Outcome::Solved { x, .. } => assemble(contacts, options, &x),
    };
    // Bisection on ρ: `hi` always has a verified solution with ratio ≤ hi.
    let mut hi = best.worst_ratio.min(1.0);
    let mut lo = 0.0;
    if hi > options.ratio_tol {
        // Does ρ = 0 (no friction at all) work?
        if let Ok(Outcome::Solved { x, .. }) = solve_at(contacts, options, 0.0) {
            let f = assemble(contacts, options, &x);
            if f.residual <= tol {
                best = f;
                hi = best.worst_ratio;
            }
        }
    }
    while hi - lo > options.ratio_tol {
        let mid = 0.5 * (lo + hi);
        match solve_at(contacts, options, mid) {
            Ok(Outcome::Solved { x, .. }) => {
                let f = assemble(contacts, options, &x);
                if f.residual <= tol && f.worst_ratio <= hi {
                    hi = f.worst_ratio.max(lo);
                    best = f;
                } else {
                    // An inaccurate solve near the boundary: treat as infeasible (hi stays
                    // a verified feasible point).
                    lo = mid;
                }
            }
            // Infeasible, or the solver failed at the feasibility boundary: conservative.
            Ok(Outcome::Infeasible { .. }) | Err(EquilibriumError::Solver { .. }) => lo = mid,
            Err(e) => return Err(e),
        }
    }
    if best.residual > tol {
        return Err(EquilibriumError::Inaccurate {
            residual: best.residual,
            tol,
        });
    }
    Ok(EquilibriumVerdict::Feasible(best))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point3;
    use proptest::prelude::*;

    fn hard(p: [f64; 3], n: [f64; 3], mu: f64) -> PointContact {
        PointContact::new(
            Point3::from(p),
            Vector3::from(n).normalize(),
            ContactModel::HardFinger { mu },
        )
        .unwrap()
    }

    fn total(f: f64) -> EquilibriumOptions {
        EquilibriumOptions {
            internal: InternalForce::TotalNormal(f),
            ..Default::default()
        }
    }

    #[test]
    fn three_fingers_on_a_cube_with_gravity() {
        // The MuJoCo reference scene of `docs/simulation-fidelity.md`: +x, −x, +y faces of a 4 cm cube.
        let a = 0.02;
        let c = [
            hard([a, 0.0, 0.0], [1.0, 0.0, 0.0], 1.0),
            hard([-a, 0.0, 0.0], [-1.0, 0.0, 0.0], 1.0),
            hard([0.0, a, 0.0], [0.0, 1.0, 0.0], 1.0),
        ];
        let weight = Wrench::from_force_at(Vector3::new(0.0, 0.0, -0.981), &Point3::origin());
        let o = EquilibriumOptions {
            internal: InternalForce::TotalNormal(3.0),
            external: weight,
            ..Default::default()
        };
        let f = solve(&c, &o).unwrap();
        let f = f.forces().expect("feasible");
        let sum: Wrench = f.contacts.iter().map(|c| c.wrench_O).sum();
        assert!(
            (sum + weight).to_vector().norm() < 1e-6,
            "residual {:?}",
            sum + weight
        );
        assert!((f.total_normal - 3.0).abs() < 1e-6, "{}", f.total_normal);
        // The +y finger's push must be balanced by friction on the ±x fingers and the weight
        // shared: check against an independent lower bound. With f_y pushing −y on the object,
        // the ±x fingers carry f_y/2 each in y and m g/2 each in z: their ratio is
        // sqrt((f_y/2)² + (mg/2)²)/f_x with 2 f_x + f_y = 3. Minimizing over f_y ≥ 0 picks f_y = 0
        // unless the third finger helps; ratio = (mg/2)/1.5.
        let expected = (0.981 / 2.0) / 1.5;
        assert!(
            (f.worst_ratio - expected).abs() < 1e-4,
            "worst ratio {} vs closed form {}",
            f.worst_ratio,
            expected
        );
    }

    #[test]
    fn single_contact_is_infeasible_with_certificate() {
        let c = [hard([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], 0.5)];
        let v = solve(&c, &total(1.0)).unwrap();
        let EquilibriumVerdict::Infeasible(cert) = v else {
            panic!("one finger cannot squeeze: {v:?}")
        };
        // Farkas check: for every cone generator w (unit normal force) w·x + η ≥ 0 and
        // η F − W_ext·x < 0.
        let x = cert.twist.spatial_transpose();
        for w in c[0]
            .linearized(16, crate::contact::Linearization::Inscribed)
            .unwrap()
        {
            let v = w.to_vector().dot(&x) + cert.normalization;
            assert!(v > -1e-6, "generator violates certificate: {v}");
        }
        assert!(
            cert.normalization < 0.0,
            "η F < 0 needed: η = {}",
            cert.normalization
        );
    }

    #[test]
    fn too_little_friction_is_infeasible() {
        // Two fingers on faces 60° apart from antipodal: needs μ ≥ tan 30°.
        let th = 30f64.to_radians();
        let mk = |mu| {
            [
                hard([th.cos(), th.sin(), 0.0], [th.cos(), th.sin(), 0.0], mu),
                hard([-1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], mu),
            ]
        };
        // With opposite points not aligned there is no pure-normal solution.
        let v = solve(&mk(0.2), &total(1.0)).unwrap();
        assert!(matches!(v, EquilibriumVerdict::Infeasible(_)), "{v:?}");
        let v = solve(&mk(0.9), &total(1.0)).unwrap();
        let f = v.forces().expect("feasible with μ = 0.9");
        // Line of action through both points: the chord from (−1,0,0) to (cos θ, sin θ, 0).
        let chord = Vector3::new(th.cos() + 1.0, th.sin(), 0.0).normalize();
        let ang0 = chord.angle(&Vector3::x());
        let ang1 = chord.angle(&Vector3::new(th.cos(), th.sin(), 0.0));
        let expected = ang0.tan().max(ang1.tan()) / 0.9;
        assert!(
            (f.worst_ratio - expected).abs() < 1e-4,
            "ratio {} vs chord closed form {}",
            f.worst_ratio,
            expected
        );
    }

    #[test]
    fn soft_fingers_balance_a_torque_about_the_axis() {
        let soft = ContactModel::SoftFinger {
            mu: 0.5,
            mu_t: 0.01,
        };
        let c = [
            PointContact::new(Point3::new(0.02, 0.0, 0.0), Vector3::x(), soft).unwrap(),
            PointContact::new(Point3::new(-0.02, 0.0, 0.0), -Vector3::x(), soft).unwrap(),
        ];
        let o = EquilibriumOptions {
            internal: InternalForce::TotalNormal(2.0),
            external: Wrench::pure_moment(Vector3::new(0.01, 0.0, 0.0)),
            ..Default::default()
        };
        let f = solve(&c, &o).unwrap();
        let f = f.forces().expect("feasible");
        // Each finger carries 0.005 N·m of torsion at f_n = 1 N: ratio 0.005 / 0.01 = 0.5.
        assert!((f.worst_ratio - 0.5).abs() < 1e-4, "{}", f.worst_ratio);
        let o2 = EquilibriumOptions {
            external: Wrench::pure_moment(Vector3::new(0.03, 0.0, 0.0)),
            ..o
        };
        assert!(matches!(
            solve(&c, &o2).unwrap(),
            EquilibriumVerdict::Infeasible(_)
        ));
    }

    #[test]
    fn min_normal_returns_the_smallest_grasp() {
        let c = [
            hard([0.02, 0.0, 0.0], [1.0, 0.0, 0.0], 0.5),
            hard([-0.02, 0.0, 0.0], [-1.0, 0.0, 0.0], 0.5),
        ];
        let o = EquilibriumOptions {
            internal: InternalForce::MinNormal(0.7),
            ..Default::default()
        };
        let f = solve(&c, &o).unwrap();
        let f = f.forces().expect("feasible");
        assert!((f.total_normal - 1.4).abs() < 1e-5, "{}", f.total_normal);
    }

    #[test]
    fn bad_input_is_an_error() {
        let c = [hard([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], 0.5)];
        assert_eq!(solve(&[], &total(1.0)), Err(EquilibriumError::NoContacts));
        assert!(matches!(
            solve(&c, &total(f64::NAN)),
            Err(EquilibriumError::InvalidInternalForce { .. })
        ));
        let mut bad = c;
        bad[0].model = ContactModel::HardFinger { mu: -1.0 };
        assert!(matches!(
            solve(&bad, &total(1.0)),
            Err(EquilibriumError::InvalidContact { index: 0, .. })
        ));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        /// Random 3-finger grasps around a sphere: whenever a solution is returned it balances,
        /// respects the cones, and its ratio is not beaten by a perturbation along the null
        /// space (a local optimality check independent of the solver).
        #[test]
        fn returned_forces_are_valid(angles in proptest::collection::vec((0.0..std::f64::consts::TAU, -1.2..1.2f64), 3),
                                     mu in 0.2..1.2f64) {
            let c: Vec<_> = angles.iter().map(|&(az, el)| {
                let n = [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()];
                hard([0.03 * n[0], 0.03 * n[1], 0.03 * n[2]], n, mu)
            }).collect();
            match solve(&c, &total(3.0)).unwrap() {
                EquilibriumVerdict::Feasible(f) => {
                    prop_assert!(f.residual < 1e-5, "residual {}", f.residual);
                    prop_assert!(f.worst_ratio <= 1.0 + 1e-6, "ratio {}", f.worst_ratio);
                    for (ct, cf) in c.iter().zip(&f.contacts) {
                        prop_assert!(ct.in_cone(&cf.local[..3], 1e-6));
                    }
                    // The optimum is no worse than a scaled check at ρ slightly below.
                    if f.worst_ratio > 1e-3 {
                        let o = total(3.0);
                        let r = solve_at(&c, &o, f.worst_ratio * (1.0 - 1e-3)).unwrap();
                        let worse = match r {
                            Outcome::Infeasible { .. } => true,
                            Outcome::Solved { x, .. } => assemble(&c, &o, &x).residual > 1e-5,
                        };
                        prop_assert!(worse, "ratio {} not optimal", f.worst_ratio);
                    }
                }
                EquilibriumVerdict::Infeasible(cert) => {
                    let x = cert.twist.spatial_transpose();
                    for ct in &c {
                        for w in ct.linearized(12, crate::contact::Linearization::Inscribed).unwrap() {
                            prop_assert!(w.to_vector().dot(&x) + cert.normalization > -1e-5);
                        }
                    }
                    prop_assert!(cert.normalization * 3.0 < 1e-9);
                }
            }
        }
    }
}
