//! The free motion of a grasped object about its equilibrium: the modes of `M ẍ + K x = 0`.
//!
//! The thesis' stability (Thm 3.2) is the sign of the grasp's stiffness `K`: a positive definite
//! `K` makes the equilibrium a minimum of the springs' potential, an indefinite one a saddle.
//! Released from a small displacement, an object on springs with no damping moves in the modes
//! of `K v = μ M v` (`M` the object's spatial inertia about the same reference point): a mode
//! with `μ > 0` oscillates at `√μ` rad/s, one with `μ < 0` grows as `cosh(√(−μ) t)`. This is
//! the rate at which an unstable grasp (the inside-out triangular ring of Fig. 3.6, a sticking
//! grasp that `Kp` destabilizes, §3.3.2) turns the object away.
//!
//! With damping `C ⪰ 0` (the fingers' dampers, when a sticking fingertip moves its finger) a
//! real root `s > 0` of `det(M s² + C s + K) = 0` with mode `u` satisfies
//! `s² uᵀMu + s uᵀCu + uᵀKu = 0`, so `s² ≤ −uᵀKu / uᵀMu ≤ −μ_min`: the undamped rate
//! `√(−μ_min)` bounds the damped one from above, and no damped root has a positive real part
//! unless `K` has a negative eigenvalue (a root with `Re s > 0` and `Im s ≠ 0` needs
//! `uᴴCu < 0`).
//!
//! Coordinates are the crate's `x = (d, δ)`: `d` the displacement of the reference point Q,
//! `δ` the small rotation, both in O axes (`docs/architecture.md`).

#![allow(non_snake_case)]

use crate::screw::skew;
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Point3};

/// The spatial inertia `M` of a rigid body about the point `Q_O`, in O axes, in the coordinates
/// `x = (d, δ)` (`d` the velocity of Q, `δ` the angular velocity): the kinetic energy is
/// `½ ẋᵀ M ẋ`. With `r = c − Q` (c the centre of mass), the velocity of the centre of mass is
/// `ḋ + δ̇ × r = ḋ − [r]× δ̇`, so
/// `M = [[m 1, −m [r]×], [m [r]×, I_c − m [r]×²]]` (parallel axis theorem in the lower block).
///
/// `mass` in kg, `com_O` in m, `inertia_com_O` about the centre of mass in kg·m².
pub fn spatial_inertia(
    mass: f64,
    com_O: &Point3<f64>,
    inertia_com_O: &Matrix3<f64>,
    Q_O: &Point3<f64>,
) -> Matrix6<f64> {
    let r = skew(&(com_O - Q_O));
    let mut M = Matrix6::zeros();
    M.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(Matrix3::identity() * mass));
    M.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-mass * r));
    M.fixed_view_mut::<3, 3>(3, 0).copy_from(&(mass * r));
    M.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(inertia_com_O - mass * r * r));
    M
}

/// One mode of `K v = μ M v` on a subset of the coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    /// The generalized eigenvalue `μ`, s⁻² (`K` in N/m and N·m/rad, `M` in kg and kg·m²).
    pub mu: f64,
    /// The mode shape on the chosen coordinates, normalized so that `vᵀ M v = 1`.
    pub shape: DVector<f64>,
    /// `vᵀ M` (a row, as a column): the modal coordinate of a displacement `x` is
    /// `y = vᵀ M x`, and `x = Σ_k v_k y_k`.
    pub projector: DVector<f64>,
}

impl Mode {
    /// The growth rate `√(−μ)` of an unstable mode, 1/s; `None` when `μ ≥ 0`.
    pub fn growth_rate(&self) -> Option<f64> {
        (self.mu < 0.0).then(|| (-self.mu).sqrt())
    }

    /// The modal coordinate `y = vᵀ M x` of a displacement given on the chosen coordinates.
    pub fn coordinate(&self, x: &DVector<f64>) -> f64 {
        self.projector.dot(x)
    }
}

/// Why the modes could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ModesError {
    /// A coordinate index is not in 0..6, or repeats.
    #[error("coordinates {0:?} must be distinct indices in 0..6")]
    BadAxes(Vec<usize>),
    /// `M` restricted to the coordinates is not symmetric positive definite.
    #[error("the inertia on coordinates {0:?} is not positive definite")]
    Inertia(Vec<usize>),
    /// `K` or `M` holds a non-finite number.
    #[error("non-finite stiffness or inertia")]
    NonFinite,
}

/// The modes of `K v = μ M v` on the coordinates `axes` (all six, or a planar grasp's
/// `[0, 1, 5]`), sorted by `μ` ascending (the most unstable first). `K` is symmetrized.
///
/// By the Cholesky factor `M = L Lᵀ`: the symmetric `L⁻¹ K L⁻ᵀ` has eigenpairs `(μ, w)`, and
/// `v = L⁻ᵀ w` is M-orthonormal. O(n³) for n ≤ 6 coordinates.
pub fn modes(K: &Matrix6<f64>, M: &Matrix6<f64>, axes: &[usize]) -> Result<Vec<Mode>, ModesError> {
    let mut seen = [false; 6];
    if axes.is_empty()
        || axes
            .iter()
            .any(|&a| a >= 6 || std::mem::replace(&mut seen[a], true))
    {
        return Err(ModesError::BadAxes(axes.to_vec()));
    }
    if K.iter().chain(M.iter()).any(|x| !x.is_finite()) {
        return Err(ModesError::NonFinite);
    }
    let n = axes.len();
    let sub = |A: &Matrix6<f64>| {
        DMatrix::from_fn(n, n, |i, j| {
            0.5 * (A[(axes[i], axes[j])] + A[(axes[j], axes[i])])
        })
    };
    let (Ks, Ms) = (sub(K), sub(M));
    let L = Ms
        .clone()
        .cholesky()
        .ok_or_else(|| ModesError::Inertia(axes.to_vec()))?
        .l();
    let Linv = L
        .clone()
        .try_inverse()
        .ok_or_else(|| ModesError::Inertia(axes.to_vec()))?;
    let A = &Linv * &Ks * Linv.transpose();
    let A = (&A + A.transpose()) * 0.5;
    let eig = A.symmetric_eigen();
    let mut out: Vec<Mode> = (0..n)
        .map(|k| {
            let w = eig.eigenvectors.column(k).into_owned();
            let shape = Linv.transpose() * w;
            let projector = &Ms * &shape;
            Mode {
                mu: eig.eigenvalues[k],
                shape,
                projector,
            }
        })
        .collect();
    out.sort_by(|a, b| a.mu.total_cmp(&b.mu));
    Ok(out)
}

/// Whether mode `k` of `modes` is neutral: `|μ_k| < ZERO_EIGENVALUE_REL · max|μ|`, the
/// project's rule for a zero eigenvalue (`docs/architecture.md`, Normalization). A grasp that
/// cannot resist a motion (two hard fingers about the segment joining them, thesis Eq. 3.33)
/// has such a mode; rounding gives its `μ` either sign.
pub fn is_neutral(modes: &[Mode], k: usize) -> bool {
    let max = modes.iter().fold(0.0f64, |a, m| a.max(m.mu.abs()));
    modes[k].mu.abs() < super::ZERO_EIGENVALUE_REL * max
}

/// The unstable mode a release from `x0` (on the coordinates of `modes`, sorted as [`modes`]
/// returns them) sets growing: the index of the one with the most negative `μ` among those
/// holding at least `min_share` of the release's modal amplitude (`|y_k| ≥ min_share · ‖y‖`).
/// Neutral modes ([`is_neutral`]) are not unstable. `None`: the release excites no unstable
/// mode.
pub fn excited_unstable(modes: &[Mode], x0: &DVector<f64>, min_share: f64) -> Option<usize> {
    let ys: Vec<f64> = modes.iter().map(|m| m.coordinate(x0)).collect();
    let norm = ys.iter().map(|y| y * y).sum::<f64>().sqrt();
    if norm == 0.0 {
        return None;
    }
    (0..modes.len())
        .find(|&k| modes[k].mu < 0.0 && !is_neutral(modes, k) && ys[k].abs() >= min_share * norm)
}

/// The part of a release from `x0` that no spring restores: `Σ v_k·y_k` over the neutral
/// modes ([`is_neutral`]), on the coordinates of `modes`. A grasp whose other modes are stable
/// and damped leaves the object there. `None` when no neutral mode holds at least `min_share`
/// of the release's modal amplitude.
pub fn neutral_part(modes: &[Mode], x0: &DVector<f64>, min_share: f64) -> Option<DVector<f64>> {
    let ys: Vec<f64> = modes.iter().map(|m| m.coordinate(x0)).collect();
    let norm = ys.iter().map(|y| y * y).sum::<f64>().sqrt();
    let neutral: Vec<usize> = (0..modes.len()).filter(|&k| is_neutral(modes, k)).collect();
    if norm == 0.0 || !neutral.iter().any(|&k| ys[k].abs() >= min_share * norm) {
        return None;
    }
    Some(neutral.iter().fold(DVector::zeros(x0.len()), |x, &k| {
        x + &modes[k].shape * ys[k]
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Vector3, Vector6};
    use proptest::prelude::*;

    /// Point masses of a rigid body: their centre of mass and inertia about it.
    fn bodies(pts: &[(f64, Point3<f64>)]) -> (f64, Point3<f64>, Matrix3<f64>) {
        let m: f64 = pts.iter().map(|p| p.0).sum();
        let c = Point3::from(
            pts.iter()
                .map(|(mi, p)| p.coords * *mi)
                .sum::<Vector3<f64>>()
                / m,
        );
        let I = pts.iter().fold(Matrix3::zeros(), |I, (mi, p)| {
            let r = p - c;
            I + (Matrix3::identity() * r.norm_squared() - r * r.transpose()) * *mi
        });
        (m, c, I)
    }

    proptest! {
        /// The kinetic energy `½ ẋᵀ M ẋ` equals `Σ ½ mᵢ |ḋ + δ̇ × (pᵢ − Q)|²` of the point masses
        /// the inertia was computed from (an independent derivation of the parallel-axis blocks).
        #[test]
        fn kinetic_energy_of_point_masses(
            raw in proptest::collection::vec((0.1..2.0f64, -1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64), 4..9),
            q in (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64),
            v in proptest::array::uniform6(-1.0..1.0f64),
        ) {
            let pts: Vec<(f64, Point3<f64>)> = raw.iter().map(|&(m, x, y, z)| (m, Point3::new(x, y, z))).collect();
            let (m, c, I) = bodies(&pts);
            let Q = Point3::new(q.0, q.1, q.2);
            let M = spatial_inertia(m, &c, &I, &Q);
            let xd = Vector6::from_row_slice(&v);
            let (d, w) = (xd.fixed_rows::<3>(0).into_owned(), xd.fixed_rows::<3>(3).into_owned());
            let t_points: f64 = pts.iter().map(|(mi, p)| 0.5 * mi * (d + w.cross(&(p - Q))).norm_squared()).sum();
            let t_model = 0.5 * (xd.transpose() * M * xd)[0];
            prop_assert!((t_points - t_model).abs() <= 1e-12 * (1.0 + t_points), "{t_points} vs {t_model}");
        }
    }

    /// One coordinate: a spring of stiffness k < 0 on a mass m grows at √(−k/m); the shape is
    /// 1/√m.
    #[test]
    fn scalar_rate() {
        let mut K = Matrix6::identity();
        K[(5, 5)] = -0.02;
        let M = spatial_inertia(
            0.1,
            &Point3::origin(),
            &Matrix3::from_diagonal_element(5e-5),
            &Point3::origin(),
        );
        let ms = modes(&K, &M, &[0, 1, 5]).unwrap();
        let rate = ms[0].growth_rate().unwrap();
        assert!(
            (rate - (0.02f64 / 5e-5).sqrt()).abs() < 1e-9 * rate,
            "{rate}"
        );
        assert!((ms[0].shape[2].abs() - 1.0 / 5e-5f64.sqrt()).abs() < 1e-6);
        assert!(ms[1].growth_rate().is_none());
    }

    /// The modes solve `K v = μ M v` and are M-orthonormal; a release along one unstable mode
    /// excites it, one along a stable mode does not.
    #[test]
    fn generalized_eigenproblem() {
        let K = Matrix6::from_fn(|i, j| {
            if i == j {
                [3.0, 2.0, 1.0, -0.5, 0.2, 0.1][i]
            } else {
                0.05 * (i + j) as f64
            }
        });
        let K = (K + K.transpose()) * 0.5;
        let (m, c, I) = bodies(&[
            (1.0, Point3::new(0.1, 0.0, 0.0)),
            (2.0, Point3::new(0.0, 0.2, 0.1)),
            (0.5, Point3::new(-0.1, 0.1, -0.2)),
            (1.0, Point3::new(0.0, 0.0, 0.3)),
        ]);
        let M = spatial_inertia(m, &c, &I, &Point3::new(0.05, 0.0, 0.0));
        let axes = [0, 1, 2, 3, 4, 5];
        let ms = modes(&K, &M, &axes).unwrap();
        let Kd = DMatrix::from_fn(6, 6, |i, j| K[(i, j)]);
        let Md = DMatrix::from_fn(6, 6, |i, j| M[(i, j)]);
        for (a, ma) in ms.iter().enumerate() {
            let r = &Kd * &ma.shape - &Md * &ma.shape * ma.mu;
            assert!(
                r.norm() < 1e-9 * Kd.norm(),
                "mode {a}: residual {}",
                r.norm()
            );
            for (b, mb) in ms.iter().enumerate() {
                let g = (ma.shape.transpose() * &Md * &mb.shape)[0];
                assert!(
                    (g - f64::from(u8::from(a == b))).abs() < 1e-9,
                    "vᵀMv {a} {b}: {g}"
                );
            }
        }
        assert!(
            ms[0].mu < 0.0 && ms[5].mu > 0.0,
            "{:?}",
            ms.iter().map(|m| m.mu).collect::<Vec<_>>()
        );
        assert_eq!(excited_unstable(&ms, &ms[0].shape, 0.1), Some(0));
        assert_eq!(excited_unstable(&ms, &ms[5].shape, 0.1), None);
        // A release mixing the two unstable modes sets the faster one growing.
        let mix = &ms[0].shape * 0.5 + &ms[1].shape;
        assert_eq!(excited_unstable(&ms, &mix, 0.1), Some(0));
        assert_eq!(excited_unstable(&ms, &mix, 0.6), Some(1));
    }

    /// Two hard fingers on parallel faces (thesis Eq. 3.33): `K` has no stiffness about the
    /// segment joining them (rx here), rounding gives it a tiny negative eigenvalue. The mode is
    /// neutral, not unstable; a release along rx is all neutral, one along a mix keeps exactly
    /// its rx part (checked against the hand computation `x − Σ_stable v_k y_k`).
    #[test]
    fn a_zero_mode_is_neutral_and_keeps_its_part_of_a_release() {
        let mut K = Matrix6::from_diagonal(&Vector6::new(2000.0, 1000.0, 1000.0, -1e-9, 0.8, 0.8));
        K[(1, 5)] = 5.0;
        K[(5, 1)] = 5.0;
        let (m, c, I) = bodies(&[
            (0.05, Point3::new(0.02, 0.0, 0.0)),
            (0.05, Point3::new(-0.02, 0.0, 0.0)),
            (0.05, Point3::new(0.0, 0.01, 0.0)),
            (0.05, Point3::new(0.0, -0.01, 0.0)),
        ]);
        let M = spatial_inertia(m, &c, &I, &Point3::origin())
            + Matrix6::from_diagonal(&Vector6::new(0.0, 0.0, 0.0, 1e-5, 1e-5, 1e-5));
        let axes = [0, 1, 2, 3, 4, 5];
        let ms = modes(&K, &M, &axes).unwrap();
        let k0 = (0..6)
            .find(|&k| is_neutral(&ms, k))
            .expect("a neutral mode");
        assert_eq!((0..6).filter(|&k| is_neutral(&ms, k)).count(), 1);
        assert!(ms[k0].mu < 0.0, "rounding's sign is kept in μ");
        let rx = DVector::from_column_slice(&[0.0, 0.0, 0.0, 4e-3, 0.0, 0.0]);
        assert_eq!(
            excited_unstable(&ms, &rx, 0.1),
            None,
            "neutral is not unstable"
        );
        let mix = DVector::from_column_slice(&[1e-4, 2e-4, 0.0, 4e-3, 3e-3, 1e-3]);
        let part = neutral_part(&ms, &mix, 0.1).expect("rx holds most of it");
        let stable = (0..6).filter(|&k| k != k0).fold(DVector::zeros(6), |x, k| {
            x + &ms[k].shape * ms[k].coordinate(&mix)
        });
        assert!(
            (&part - (&mix - stable)).norm() < 1e-12,
            "{part} vs the hand computation"
        );
        // No stiffness about rx and, with the centre of mass at the origin and no product of
        // inertia with rx, nothing couples to it: the part is the rx share.
        assert!(
            (part[3] - 4e-3).abs() < 1e-9
                && part
                    .iter()
                    .enumerate()
                    .all(|(i, v)| i == 3 || v.abs() < 1e-9),
            "{part}"
        );
        let ty = DVector::from_column_slice(&[0.0, 1e-4, 0.0, 0.0, 0.0, 0.0]);
        assert!(neutral_part(&ms, &ty, 0.1).is_none());
    }

    #[test]
    fn rejects_bad_input() {
        let K = Matrix6::identity();
        assert!(matches!(
            modes(&K, &K, &[0, 0]),
            Err(ModesError::BadAxes(_))
        ));
        assert!(matches!(modes(&K, &K, &[6]), Err(ModesError::BadAxes(_))));
        assert!(matches!(modes(&K, &K, &[]), Err(ModesError::BadAxes(_))));
        assert!(matches!(
            modes(&K, &Matrix6::zeros(), &[0]),
            Err(ModesError::Inertia(_))
        ));
        let mut bad = K;
        bad[(1, 1)] = f64::NAN;
        assert_eq!(modes(&bad, &K, &[0]), Err(ModesError::NonFinite));
    }
}
