//! Tendon routing: the n+1 arrangement of the Stanford/JPL hand (thesis §3.4.2; Salisbury
//! 1982) — four series-elastic tendons per three-joint finger.
//!
//! # Sign convention (one for the whole module, also documented in the RON asset)
//! - Excursion `ℓ(θ) = ℓ₀ + R·θ` (m): the motor take-up at which tendon i just becomes taut.
//!   `R_ij > 0` means a positive rotation of joint j *shortens* tendon i's path (so the motor
//!   must take up `R_ij·dθ_j` to keep it taut).
//! - Tension `t = k_t·max(0, x_motor − ℓ(θ))` (N), series-elastic, slack at zero.
//! - Joint torque `τ = Rᵀ·t` (N·m): by virtual work, a taut tendon of tension t whose path
//!   shortens by `R_ij·dθ_j` does work `t·R_ij·dθ_j` on joint j.
//! - Hence with the motors held, `∂τ/∂θ = −Rᵀ·diag(k_t)·R` over taut tendons: a restoring
//!   (passive) joint stiffness `K_passive = Rᵀ·diag(k_t)·R`, the ceiling of any stiffness the
//!   hand can hold without active control (thesis §3.4.2: "the maximum stiffness is the
//!   stiffness of the tendons").
//!
//! # The n+1 condition
//! Tendons can only pull, so any joint torque is achievable with all tendons taut iff R has
//! rank n (= 3) and a strictly positive internal tension `t > 0` with `Rᵀt = 0` exists; then
//! `t_part + s·t_int` covers every τ for large enough s. Checked at load with a Clarabel LP.

use crate::solver::{Problem, Settings, Status};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{NonnegativeConeT, ZeroConeT};
use nalgebra::{Matrix3, Matrix4x3, Vector3, Vector4};
use serde::Deserialize;

use super::HandError;

/// Largest pulley radius accepted, m (a finger's pulleys are millimetres to centimetres).
pub const MAX_PULLEY_RADIUS_M: f64 = 0.1;
/// Largest tendon stiffness accepted, N/m (a 1 mm steel cable of 0.3 m is ≈ 5e5 N/m).
pub const MAX_TENDON_STIFFNESS_N_PER_M: f64 = 1e8;
/// Largest |excursion offset| accepted, m.
pub const MAX_EXCURSION_OFFSET_M: f64 = 1.0;
/// Largest tendon tension accepted, N.
pub const MAX_TENSION_N: f64 = 1e5;

/// The routing file as written (`*.tendons.ron`); validated into [`TendonRouting`].
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct TendonFile {
    stiffness_n_per_m: Vec<f64>,
    t_min_n: f64,
    t_max_n: f64,
    excursion_offset_m: Vec<f64>,
    tendons: Vec<TendonSpec>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct TendonSpec {
    name: String,
    pulley_radii_m: Vec<f64>,
}

/// A validated n+1 tendon routing of a three-joint finger (four tendons).
#[derive(Debug, Clone, PartialEq)]
pub struct TendonRouting {
    /// Tendon names.
    pub names: [String; 4],
    /// Routing matrix R (tendon i × joint j): signed pulley radii, m (see the module docs).
    pub R: Matrix4x3<f64>,
    /// Tendon stiffness k_t per tendon, N/m.
    pub k_t: Vector4<f64>,
    /// Minimum tension (pretension), N.
    pub t_min: f64,
    /// Maximum tension, N.
    pub t_max: f64,
    /// Excursion offsets ℓ₀, m.
    pub l0: Vector4<f64>,
    /// A strictly positive internal tension (Rᵀ·t_int = 0), normalised to max entry 1: the
    /// Clarabel LP maximiser of min_i t_i.
    pub internal: Vector4<f64>,
}

/// Whether a tension vector respects the tendon bounds (an answer of [`TendonRouting::check`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TensionVerdict {
    /// Every tension is within `[t_min, t_max]`.
    Within,
    /// Some tension is outside the bounds.
    OutOfBounds {
        /// The offending tendon.
        tendon: usize,
        /// Its tension, N.
        tension: f64,
    },
}

impl TendonRouting {
    /// Parse and validate a routing from RON text (format: `assets/hand/*.tendons.ron`).
    ///
    /// # Errors
    /// [`HandError::Ron`] for a parse error, an unknown field included (a misspelt field is
    /// never silently ignored); [`HandError::InvalidTendon`] (naming the field's RON path, e.g.
    /// `tendons[2].pulley_radii_m`) for a tendon count other than four, a radius list other
    /// than one per joint, an empty or repeated tendon name, and the ranges of
    /// [`TendonRouting::new`]; [`HandError::TendonRank`], [`HandError::NotNPlusOne`] as there.
    pub fn from_ron(text: &str) -> Result<Self, HandError> {
        let file: TendonFile = ron::from_str(text).map_err(|e| HandError::Ron {
            at: (e.span.start.line, e.span.start.col),
            message: e.code.to_string(),
        })?;
        let count = |field: String, n: usize, what: &str| {
            if n == 4 {
                Ok(())
            } else {
                Err(HandError::InvalidTendon {
                    field,
                    value: format!("{n} entries"),
                    allowed: format!("needs 4 ({what})"),
                })
            }
        };
        count(
            "tendons".into(),
            file.tendons.len(),
            "n+1 tendons for three joints",
        )?;
        count(
            "stiffness_n_per_m".into(),
            file.stiffness_n_per_m.len(),
            "one per tendon",
        )?;
        count(
            "excursion_offset_m".into(),
            file.excursion_offset_m.len(),
            "one per tendon",
        )?;
        for (i, t) in file.tendons.iter().enumerate() {
            if t.pulley_radii_m.len() != 3 {
                return Err(HandError::InvalidTendon {
                    field: format!("tendons[{i}].pulley_radii_m"),
                    value: format!("{} entries", t.pulley_radii_m.len()),
                    allowed: "needs 3, one per joint [abd, flex1, flex2]".into(),
                });
            }
            let name = t.name.trim();
            let repeated = file.tendons[..i].iter().any(|u| u.name.trim() == name);
            if name.is_empty() || repeated {
                return Err(HandError::InvalidTendon {
                    field: format!("tendons[{i}].name"),
                    value: format!("{:?}", crate::check::shorten(&t.name)),
                    allowed: "tendon names must be non-empty and distinct".into(),
                });
            }
        }
        let R = Matrix4x3::from_fn(|i, j| file.tendons[i].pulley_radii_m[j]);
        Self::new(
            std::array::from_fn(|i| file.tendons[i].name.clone()),
            R,
            Vector4::from_iterator(file.stiffness_n_per_m.iter().copied()),
            file.t_min_n,
            file.t_max_n,
            Vector4::from_iterator(file.excursion_offset_m.iter().copied()),
        )
    }

    /// Build and validate a routing.
    ///
    /// Ranges (finite, SI): pulley radii |R_ij| ≤ [`MAX_PULLEY_RADIUS_M`], tendon stiffness
    /// `0 < k_t ≤` [`MAX_TENDON_STIFFNESS_N_PER_M`], excursion offsets |ℓ₀| ≤
    /// [`MAX_EXCURSION_OFFSET_M`], `0 ≤ t_min < t_max ≤` [`MAX_TENSION_N`].
    ///
    /// # Errors
    /// [`HandError::InvalidTendon`] for non-finite or out-of-range values;
    /// [`HandError::TendonRank`] if rank R < 3; [`HandError::NotNPlusOne`] if no strictly
    /// positive internal tension exists; [`HandError::Solver`] if the LP fails numerically.
    pub fn new(
        names: [String; 4],
        R: Matrix4x3<f64>,
        k_t: Vector4<f64>,
        t_min: f64,
        t_max: f64,
        l0: Vector4<f64>,
    ) -> Result<Self, HandError> {
        let bad = |field: String, value: f64, allowed: String| {
            Err(HandError::InvalidTendon {
                field,
                value: crate::check::num(value),
                allowed,
            })
        };
        for i in 0..4 {
            for j in 0..3 {
                let r = R[(i, j)];
                if !(r.is_finite() && r.abs() <= MAX_PULLEY_RADIUS_M) {
                    return bad(
                        format!("tendons[{i}].pulley_radii_m[{j}]"),
                        r,
                        format!("must be finite, |r| ≤ {MAX_PULLEY_RADIUS_M} m"),
                    );
                }
            }
            if !(k_t[i].is_finite() && k_t[i] > 0.0 && k_t[i] <= MAX_TENDON_STIFFNESS_N_PER_M) {
                return bad(
                    format!("stiffness_n_per_m[{i}]"),
                    k_t[i],
                    format!("must be in (0, {MAX_TENDON_STIFFNESS_N_PER_M:e}] N/m"),
                );
            }
            if !(l0[i].is_finite() && l0[i].abs() <= MAX_EXCURSION_OFFSET_M) {
                return bad(
                    format!("excursion_offset_m[{i}]"),
                    l0[i],
                    format!("must be finite, |ℓ₀| ≤ {MAX_EXCURSION_OFFSET_M} m"),
                );
            }
        }
        if !(0.0..MAX_TENSION_N).contains(&t_min) {
            return bad(
                "t_min_n".into(),
                t_min,
                format!("must be in [0, {MAX_TENSION_N:e}) N"),
            );
        }
        if !(t_max.is_finite() && t_max > t_min && t_max <= MAX_TENSION_N) {
            return bad(
                "t_max_n".into(),
                t_max,
                format!(
                    "must be in (t_min_n = {}, {MAX_TENSION_N:e}] N",
                    crate::check::num(t_min)
                ),
            );
        }
        // Rank by singular values, relative to the largest (1e-9: far below any pulley-radius
        // ratio a real routing would use).
        let sv = R.singular_values();
        let rank = sv.iter().filter(|&&s| s > 1e-9 * sv.max()).count();
        if rank < 3 || sv.max() == 0.0 {
            return Err(HandError::TendonRank { rank, joints: 3 });
        }
        let internal = max_min_internal_tension(&R)?;
        Ok(Self {
            names,
            R,
            k_t,
            t_min,
            t_max,
            l0,
            internal,
        })
    }

    /// Tendon excursions `ℓ(θ) = ℓ₀ + R·θ`, m.
    pub fn excursion(&self, theta: &Vector3<f64>) -> Vector4<f64> {
        self.l0 + self.R * theta
    }

    /// Tensions of series-elastic tendons, `t = k_t·max(0, x_motor − ℓ(θ))`, N.
    pub fn tensions(&self, x_motor: &Vector4<f64>, theta: &Vector3<f64>) -> Vector4<f64> {
        (x_motor - self.excursion(theta))
            .component_mul(&self.k_t)
            .map(|t| t.max(0.0))
    }

    /// Motor positions that produce tensions `t` (N, ≥ 0) at posture θ:
    /// `x_motor = ℓ(θ) + t/k_t`, m.
    pub fn motor_positions(&self, theta: &Vector3<f64>, t: &Vector4<f64>) -> Vector4<f64> {
        self.excursion(theta) + t.component_div(&self.k_t)
    }

    /// Joint torques of tensions t: `τ = Rᵀ·t`, N·m.
    pub fn torque(&self, t: &Vector4<f64>) -> Vector3<f64> {
        self.R.transpose() * t
    }

    /// Passive joint stiffness with the motors held, `Rᵀ·diag(k_t)·R` over the taut tendons
    /// (`taut[i]`), N·m/rad.
    pub fn passive_stiffness(&self, taut: &[bool; 4]) -> Matrix3<f64> {
        let mut K = Matrix3::zeros();
        for (i, &taut_i) in taut.iter().enumerate() {
            if taut_i {
                let r = self.R.row(i).transpose();
                K += self.k_t[i] * r * r.transpose();
            }
        }
        K
    }

    /// Passive joint stiffness with all tendons taut, N·m/rad.
    pub fn passive_stiffness_all(&self) -> Matrix3<f64> {
        self.passive_stiffness(&[true; 4])
    }

    /// Whether tensions respect `[t_min, t_max]` (with a 1e-9 N slack for solver rounding).
    pub fn check(&self, t: &Vector4<f64>) -> TensionVerdict {
        for i in 0..4 {
            if !(t[i] >= self.t_min - 1e-9 && t[i] <= self.t_max + 1e-9) {
                return TensionVerdict::OutOfBounds {
                    tendon: i,
                    tension: t[i],
                };
            }
        }
        TensionVerdict::Within
    }
}

/// Clarabel LP: `max s` s.t. `Rᵀt = 0`, `t_i ≥ s`, `t_i ≤ 1`; returns t if s > 0. Clarabel's
/// default settings ([`Settings::QUIET`]); infeasibility is a solver failure here (the box
/// problem is always feasible: `t = 0, s = 0`).
fn max_min_internal_tension(R: &Matrix4x3<f64>) -> Result<Vector4<f64>, HandError> {
    // variables x = (t₀..t₃, s); minimise −s.
    let P = CscMatrix::zeros((5, 5));
    let q = [0.0, 0.0, 0.0, 0.0, -1.0];
    let mut rows: Vec<[f64; 5]> = Vec::with_capacity(11);
    for j in 0..3 {
        rows.push([R[(0, j)], R[(1, j)], R[(2, j)], R[(3, j)], 0.0]);
    }
    for i in 0..4 {
        // s − t_i ≤ 0
        let mut r = [0.0; 5];
        r[i] = -1.0;
        r[4] = 1.0;
        rows.push(r);
    }
    for i in 0..4 {
        // t_i ≤ 1
        let mut r = [0.0; 5];
        r[i] = 1.0;
        rows.push(r);
    }
    let A = CscMatrix::from(&rows);
    let b = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0];
    let cones = [ZeroConeT(3), NonnegativeConeT(8)];
    let problem = Problem {
        p: &P,
        q: &q,
        a: &A,
        b: &b,
        cones: &cones,
    };
    let solver = problem
        .solve(&Settings::QUIET)
        .map_err(|e| HandError::Solver {
            what: "n+1 internal-tension LP",
            status: e.to_string(),
        })?;
    let status = solver.solution.status;
    if Status::from(status) != Status::Solved {
        return Err(HandError::Solver {
            what: "n+1 internal-tension LP",
            status: format!("{status:?}"),
        });
    }
    let x = &solver.solution.x;
    let s = x[4];
    // 1e-7: above the LP's feasibility tolerance (1e-8) on the unit-box-normalised problem.
    if s <= 1e-7 {
        return Err(HandError::NotNPlusOne { min_tension: s });
    }
    let t = Vector4::new(x[0], x[1], x[2], x[3]);
    Ok(t / t.max())
}

#[cfg(test)]
mod tests {
    use super::super::model::GRASPBENCH_HAND_TENDONS;
    use super::*;
    use approx::assert_relative_eq;

    fn routing() -> TendonRouting {
        TendonRouting::from_ron(GRASPBENCH_HAND_TENDONS).expect("asset loads")
    }

    #[test]
    fn asset_satisfies_n_plus_one() {
        let r = routing();
        // Independent check: the null space of Rᵀ (1-D for rank 3) by SVD of the 4×4 RRᵀ
        // has one sign, and the LP's internal tension is on it.
        let svd = (r.R * r.R.transpose()).symmetric_eigen();
        let k = svd.eigenvalues.imin();
        let mut n = svd.eigenvectors.column(k).into_owned();
        if n.sum() < 0.0 {
            n = -n;
        }
        assert!(n.min() > 0.0, "null vector {n} must be strictly positive");
        assert_relative_eq!(n / n.max(), r.internal, epsilon = 1e-6);
        assert!((r.R.transpose() * r.internal).norm() < 1e-8);
        // documented closed form t ∝ (3, 3, 5, 2)
        assert_relative_eq!(
            r.internal,
            Vector4::new(3.0, 3.0, 5.0, 2.0) / 5.0,
            epsilon = 1e-6
        );
        assert_eq!(r.R.rank(1e-9), 3);
    }

    #[test]
    fn routing_without_positive_internal_tension_is_rejected() {
        let r = routing();
        // Make the two extensors pure abductors: rank 3 but the null vector changes sign.
        let mut R = r.R;
        R.set_row(2, &nalgebra::RowVector3::new(0.0, -0.008, -0.006));
        R.set_row(3, &nalgebra::RowVector3::new(0.0, -0.008, -0.006 + 1e-3));
        R.set_row(1, &nalgebra::RowVector3::new(-0.006, 0.008, 0.006));
        let e = TendonRouting::new(r.names.clone(), R, r.k_t, 2.0, 100.0, r.l0).unwrap_err();
        assert!(
            matches!(
                e,
                HandError::NotNPlusOne { .. } | HandError::TendonRank { .. }
            ),
            "{e}"
        );
        // rank deficient: two tendons identical, abduction unseen
        let mut R2 = r.R;
        R2.set_column(0, &Vector4::zeros());
        assert!(matches!(
            TendonRouting::new(r.names.clone(), R2, r.k_t, 2.0, 100.0, r.l0),
            Err(HandError::TendonRank { rank: 2, .. })
        ));
        // bad bounds and stiffness
        assert!(matches!(
            TendonRouting::new(r.names.clone(), r.R, r.k_t, 5.0, 1.0, r.l0),
            Err(HandError::InvalidTendon { ref field, .. }) if field == "t_max_n"
        ));
        let mut k = r.k_t;
        k[2] = 0.0;
        assert!(matches!(
            TendonRouting::new(r.names.clone(), r.R, k, 2.0, 100.0, r.l0),
            Err(HandError::InvalidTendon { ref field, .. }) if field == "stiffness_n_per_m[2]"
        ));
    }

    #[test]
    fn series_elastic_tendons_torque_and_passive_stiffness_agree() {
        let r = routing();
        let th = Vector3::new(0.1, 0.5, 0.8);
        let t = Vector4::new(10.0, 12.0, 20.0, 6.0);
        let x = r.motor_positions(&th, &t);
        assert_relative_eq!(r.tensions(&x, &th), t, epsilon = 1e-9);
        // slack tendon has zero tension, not negative
        let mut x2 = x;
        x2[3] -= 1.0;
        assert_eq!(r.tensions(&x2, &th)[3], 0.0);
        // passive stiffness = −∂τ/∂θ with motors held (FD)
        let tau = |th: &Vector3<f64>| r.torque(&r.tensions(&x, th));
        let K = r.passive_stiffness_all();
        for j in 0..3 {
            let mut tp = th;
            let mut tm = th;
            tp[j] += 1e-7;
            tm[j] -= 1e-7;
            let col = -(tau(&tp) - tau(&tm)) / 2e-7;
            assert_relative_eq!(col, K.column(j).into_owned(), epsilon = 1e-5);
        }
        // virtual work: τ·dθ = −t·dℓ... with τ = Rᵀt and dℓ = R dθ, t·dℓ = τ·dθ
        let dth = Vector3::new(1e-3, -2e-3, 3e-3);
        let dl = r.excursion(&(th + dth)) - r.excursion(&th);
        assert_relative_eq!(t.dot(&dl), r.torque(&t).dot(&dth), epsilon = 1e-12);
    }

    #[test]
    fn parse_errors_are_reported() {
        assert!(matches!(
            TendonRouting::from_ron("(nonsense"),
            Err(HandError::Ron { .. })
        ));
        let three = GRASPBENCH_HAND_TENDONS.replace(
            r#"(name: "extensor_dist", pulley_radii_m: [0.0, -0.004, -0.008]),"#,
            "",
        );
        assert!(matches!(
            TendonRouting::from_ron(&three),
            Err(HandError::InvalidTendon { ref field, ref value, .. })
                if field == "tendons" && value == "3 entries"
        ));
    }
}
