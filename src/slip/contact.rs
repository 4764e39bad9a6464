//! One contact of a spring grasp: its springs lumped ([`ContactSprings`]: `K_F = Σ k k̂ k̂ᵀ`, the
//! equilibrium force `F₀`, the bias position of Eq. 4.4) and its state after a displacement of
//! the object (thesis §4.2.1, Eq. 4.1–4.2): exact ([`SlipModel::contact_state`]) and to first
//! order ([`SlipModel::contact_state_linear`]), classified against the friction cone.

use super::{SlipError, SlipModel, check_twist, displacement_vector};
use crate::screw::{Twist, skew};
use crate::stiffness::LinearSpring;
use nalgebra::{Matrix3, Matrix3x6, Point3, Rotation3, Unit, Vector2, Vector3, Vector6};
use serde::{Deserialize, Serialize};

/// How a finger's tip moves on the object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum FingerKind {
    /// Friction: the tip sticks until the force leaves the friction cone.
    Stick,
    /// Frictionless: the tip slides; the finger can only lose contact.
    Slide,
}

/// The angular spring of a soft finger (Eq. 3.23–3.25).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Torsion {
    /// Angular stiffness, N·m/rad.
    pub stiffness: f64,
    /// Angular compression at equilibrium, rad (moment on the object `−k σ₀ n`).
    pub compression: f64,
}

/// The springs of one contact, lumped.
#[allow(non_snake_case)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactSprings {
    /// Index of the contact.
    pub contact: usize,
    /// Contact point in O, m.
    pub p_O: Point3<f64>,
    /// Outward unit normal of the object at the contact, in O.
    pub n_O: Unit<Vector3<f64>>,
    /// Coulomb coefficient μ.
    pub mu: f64,
    /// Torsional coefficient μ_t, m (soft fingers).
    pub mu_t: f64,
    /// Sticking or sliding.
    pub kind: FingerKind,
    /// `K_F = Σ k k̂ k̂ᵀ` of the finger's linear springs, in O, N/m (Eq. 4.4).
    pub stiffness_O: Matrix3<f64>,
    /// Force of the finger on the object at equilibrium, `F₀ = −Σ k σ₀ k̂`, in O, N.
    pub force_O: Vector3<f64>,
    /// The angular spring of a soft finger.
    pub torsion: Option<Torsion>,
    /// Point, normal and every spring direction lie in the plane z = 0.
    pub planar: bool,
    /// Indices of the finger's linear springs in the spring set.
    pub springs: Vec<usize>,
}

impl ContactSprings {
    /// Equilibrium normal force `f_n₀ = −F₀·n`, N.
    pub fn normal_force(&self) -> f64 {
        -self.force_O.dot(&self.n_O)
    }

    /// Equilibrium tangential force `F₀ + f_n₀ n`, N.
    pub fn tangential_force(&self) -> Vector3<f64> {
        self.force_O + self.n_O.into_inner() * self.normal_force()
    }

    /// Equilibrium torsion `τ_n₀ = −k σ₀` (moment about n on the object), N·m.
    pub fn torsion_moment(&self) -> f64 {
        self.torsion.map_or(0.0, |t| -t.stiffness * t.compression)
    }

    /// The finger's bias position `p_b = p + K_F⁻¹ F₀` (Eq. 4.4: the tip position where all its
    /// springs are relaxed; the force on the object with the tip at `y` is `K_F (p_b − y)`).
    /// `None` if `K_F` is singular.
    pub fn bias_position(&self) -> Option<Point3<f64>> {
        let k = self.completed_stiffness();
        k.cholesky().map(|c| self.p_O + c.solve(&self.force_O))
    }

    /// `K_F`, completed for planar fingers with a decoupled out-of-plane stiffness (the mean of
    /// the in-plane ones) when the finger has no spring along z: in-plane answers are unaffected.
    pub(super) fn completed_stiffness(&self) -> Matrix3<f64> {
        let mut k = self.stiffness_O;
        if self.planar && k[(2, 2)] <= 0.0 {
            k[(2, 2)] = 0.5 * (k[(0, 0)] + k[(1, 1)]).max(f64::MIN_POSITIVE);
        }
        k
    }

    /// Whether point and normal lie in z = 0 and every spring is in-plane or along ±ẑ (the
    /// in-plane behaviour is then decoupled from z).
    pub(super) fn in_plane(&self) -> bool {
        self.p_O.z == 0.0
            && self.n_O.z == 0.0
            && self.stiffness_O[(0, 2)] == 0.0
            && self.stiffness_O[(1, 2)] == 0.0
            && self.force_O.z == 0.0
    }

    /// Tangent basis of the contact: `(t, ẑ)` with `t = ẑ × n` for in-plane fingers (so that the
    /// first tangent is the in-plane one), else [`crate::contact::tangent_basis`].
    pub(super) fn tangents(&self) -> (Vector3<f64>, Vector3<f64>) {
        let n = self.n_O.into_inner();
        if self.in_plane() {
            (Vector3::z().cross(&n), Vector3::z())
        } else {
            crate::contact::tangent_basis(&n)
        }
    }
}

/// The state of one contact after a displacement (Eq. 4.1–4.2).
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactState {
    /// Index of the contact.
    pub contact: usize,
    /// Force on the object, in O (space-fixed axes), N.
    pub force_O: Vector3<f64>,
    /// The contact normal after the displacement, `R n`, in O.
    pub normal_O: Vector3<f64>,
    /// Normal force `f_n = −F·(R n)`, N (≤ 0: contact lost).
    pub normal_force: f64,
    /// Tangential force `F + f_n R n`, in O, N (zero for sliding fingers).
    pub tangential_O: Vector3<f64>,
    /// Torsion about the displaced normal, N·m (soft fingers; else 0).
    pub torsion: f64,
    /// Friction angle `ψ = atan2(‖f_t‖, f_n)` to the displaced normal, rad.
    pub psi: f64,
    /// Friction angle to the undisplaced normal (the thesis' Eq. 4.2 as written, which neglects
    /// the turning of the cone), rad.
    pub psi_fixed: f64,
    /// `max(‖f_t‖/(μ f_n), |τ|/(μ_t f_n))`: < 1 sticks; ∞ when `f_n ≤ 0` (0/0 counts as 0).
    pub ratio: f64,
    /// Classification.
    pub status: ContactStatus,
}

impl ContactState {
    /// Signed planar friction angle (Eq. 4.2): `tan ψ = −(F·t)/f_n` with `t = ẑ × (R n)`; with
    /// springs along `n` and `t` this is `k_t σ_t / (k_n σ_n)`.
    pub fn planar_angle(&self) -> f64 {
        let t = Vector3::z().cross(&self.normal_O);
        (-self.force_O.dot(&t)).atan2(self.normal_force)
    }
}

/// Whether a contact sticks, slips or has lost contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ContactStatus {
    /// Inside the friction cone (or a sliding finger in contact).
    Stick,
    /// On or outside the friction cone (translational or torsional).
    Slip,
    /// Normal force ≤ 0 (or the tip left the arc it slides on).
    Lost,
}

impl SlipModel {
    /// The exact state of contact `contact` after the finite displacement `t` about the
    /// reference point (rotation `exp([δ]×)` about it, then translation `d`).
    ///
    /// Thesis Eq. 4.1: `σ = σ₀ + (R p − p)·k̂ + d·k̂` per spring, i.e. `F = F₀ − K_F (p' − p)`
    /// for a sticking finger; Eq. 4.2: `tan ψ = k_t σ_t / (k_n σ_n)` generalized to
    /// `ψ = atan2(‖f_t‖, f_n)` against the displaced normal `R n` (and `psi_fixed` against the
    /// undisplaced one, as printed). Sliding fingers: the normal force `Σ k σ` with the exact
    /// compressions of [`LinearSpring::exact_compression`]. O(springs of the finger).
    pub fn contact_state(&self, contact: usize, t: &Twist) -> Result<ContactState, SlipError> {
        check_twist("t", t)?;
        let i = self.finger_index(contact)?;
        let r = Rotation3::new(t.rotation);
        Ok(self.state_exact(i, &r, &t.translation))
    }

    /// [`SlipModel::contact_state`] for a planar displacement (rotation about z).
    pub fn contact_state_2d(
        &self,
        contact: usize,
        t: &crate::screw::Twist2,
    ) -> Result<ContactState, SlipError> {
        self.contact_state(contact, &t.to_3d())
    }

    /// The first-order state after the displacement `x` (module docs: `F̃(x) = F₀ − K_F (d + δ×r)
    /// − δ × F₀` in the object frame; the normal is then the undisplaced one).
    pub fn contact_state_linear(
        &self,
        contact: usize,
        x: &Twist,
    ) -> Result<ContactState, SlipError> {
        check_twist("x", x)?;
        let i = self.finger_index(contact)?;
        let f = &self.fingers[i];
        let n = f.n_O.into_inner();
        let xv = displacement_vector(x);
        let (force, torsion) = match f.kind {
            FingerKind::Stick => {
                let j = self.stick_jacobian(i);
                let tau = f.torsion_moment()
                    - f.torsion
                        .map_or(0.0, |tr| tr.stiffness * n.dot(&x.rotation));
                (f.force_O + j * xv, tau)
            }
            FingerKind::Slide => {
                let q = self.reference_O();
                let fn_: f64 = f
                    .springs
                    .iter()
                    .map(|&j| {
                        let s = &self.springs.linear[j];
                        s.stiffness * (s.compression + s.spatial_vector(&q).dot(&xv))
                    })
                    .sum();
                (-n * fn_, 0.0)
            }
        };
        Ok(classify(f, force, n, n, torsion))
    }

    pub(super) fn state_exact(
        &self,
        i: usize,
        r: &Rotation3<f64>,
        d: &Vector3<f64>,
    ) -> ContactState {
        let f = &self.fingers[i];
        let q = self.reference_O();
        let n0 = f.n_O.into_inner();
        let n = r * n0;
        match f.kind {
            FingerKind::Stick => {
                let u = (q + r * (f.p_O - q) + d) - f.p_O;
                let force = f.force_O - f.stiffness_O * u;
                let torsion = f.torsion.map_or(0.0, |tr| {
                    let a = crate::stiffness::AngularSpring {
                        axis: f.n_O,
                        p: f.p_O,
                        stiffness: tr.stiffness,
                        compression: tr.compression,
                        contact: None,
                    };
                    -tr.stiffness * a.exact_compression(r) * n0.dot(&n)
                });
                classify(f, force, n, n0, torsion)
            }
            FingerKind::Slide => {
                let mut fn_ = 0.0;
                for &j in &f.springs {
                    let s: &LinearSpring = &self.springs.linear[j];
                    match s.exact_compression(&q, r, d) {
                        Some(sigma) => fn_ += s.stiffness * sigma,
                        None => {
                            return ContactState {
                                contact: f.contact,
                                force_O: Vector3::zeros(),
                                normal_O: n,
                                normal_force: 0.0,
                                tangential_O: Vector3::zeros(),
                                torsion: 0.0,
                                psi: 0.0,
                                psi_fixed: 0.0,
                                ratio: f64::INFINITY,
                                status: ContactStatus::Lost,
                            };
                        }
                    }
                }
                // The springs push along their fixed lines of action; the thesis' frictionless
                // model transmits that force as a normal force (§4.3.1).
                let mut st = classify(f, -n * fn_, n, n0, 0.0);
                st.psi_fixed = 0.0;
                st
            }
        }
    }

    /// `J = ∂F̃/∂x` (3×6) of a sticking finger: `[−K_F, K_F [r]× + [F₀]×]`, `r = p − q`.
    fn stick_jacobian(&self, i: usize) -> Matrix3x6<f64> {
        let f = &self.fingers[i];
        let r = f.p_O - self.reference_O();
        let mut j = Matrix3x6::zeros();
        j.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-f.stiffness_O));
        j.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(f.stiffness_O * skew(&r) + skew(&f.force_O)));
        j
    }

    /// Normal-force gradient of a sliding finger, `∂f_n/∂x = Σ k s_j` (6).
    fn slide_gradient(&self, i: usize) -> Vector6<f64> {
        let q = self.reference_O();
        self.fingers[i]
            .springs
            .iter()
            .map(|&j| {
                let s = &self.springs.linear[j];
                s.spatial_vector(&q) * s.stiffness
            })
            .fold(Vector6::zeros(), |a, b| a + b)
    }

    /// The first-order state of finger `i` as an affine function of `x`:
    /// `(f_n, f_t, τ) = (a0 + aᵀx, c0 + C x, τ0 + τᵀx)`.
    #[allow(clippy::type_complexity)]
    pub(super) fn affine(
        &self,
        i: usize,
    ) -> (
        f64,
        Vector6<f64>,
        Vector2<f64>,
        nalgebra::Matrix2x6<f64>,
        f64,
        Vector6<f64>,
    ) {
        let f = &self.fingers[i];
        let n = f.n_O.into_inner();
        let (t1, t2) = f.tangents();
        match f.kind {
            FingerKind::Stick => {
                let j = self.stick_jacobian(i);
                let a = -(j.transpose() * n);
                let c0 = Vector2::new(f.force_O.dot(&t1), f.force_O.dot(&t2));
                let mut cm = nalgebra::Matrix2x6::zeros();
                cm.row_mut(0).copy_from(&(t1.transpose() * j));
                cm.row_mut(1).copy_from(&(t2.transpose() * j));
                let mut tau = Vector6::zeros();
                if let Some(tr) = f.torsion {
                    tau.fixed_rows_mut::<3>(3).copy_from(&(-n * tr.stiffness));
                }
                (f.normal_force(), a, c0, cm, f.torsion_moment(), tau)
            }
            FingerKind::Slide => (
                f.normal_force(),
                self.slide_gradient(i),
                Vector2::zeros(),
                nalgebra::Matrix2x6::zeros(),
                0.0,
                Vector6::zeros(),
            ),
        }
    }
}

/// Classifies a force against the cone of finger `f` with displaced normal `n` (and the
/// undisplaced normal `n0` for `psi_fixed`).
fn classify(
    f: &ContactSprings,
    force: Vector3<f64>,
    n: Vector3<f64>,
    n0: Vector3<f64>,
    torsion: f64,
) -> ContactState {
    let fn_ = -force.dot(&n);
    let ft = force + n * fn_;
    let fn0 = -force.dot(&n0);
    let ft0 = (force + n0 * fn0).norm();
    let ratio = if fn_ <= 0.0 {
        f64::INFINITY
    } else {
        let r = |num: f64, mu: f64| {
            if num == 0.0 {
                0.0
            } else if mu > 0.0 {
                num / (mu * fn_)
            } else {
                f64::INFINITY
            }
        };
        match f.kind {
            FingerKind::Stick => r(ft.norm(), f.mu).max(r(torsion.abs(), f.mu_t)),
            FingerKind::Slide => 0.0,
        }
    };
    let status = if fn_ <= 0.0 {
        ContactStatus::Lost
    } else if ratio >= 1.0 {
        ContactStatus::Slip
    } else {
        ContactStatus::Stick
    };
    ContactState {
        contact: f.contact,
        force_O: force,
        normal_O: n,
        normal_force: fn_,
        tangential_O: ft,
        torsion,
        psi: ft.norm().atan2(fn_),
        psi_fixed: ft0.atan2(fn0),
        ratio,
        status,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::screw::Twist2;
    use crate::slip::fixtures::{cube4, planar_finger};

    #[test]
    fn planar_friction_angle_matches_eq_4_3() {
        // Equal stiffnesses (the case of Eq. 4.3), finger on the right face x = a.
        let (a, sn, st, k) = (0.03, 2e-3, 0.5e-3, 800.0);
        let (c, s) = planar_finger(Vector2::new(a, 0.0), Vector2::x(), (k, k), (sn, st), 0.8);
        let m = SlipModel::new(&c, &s, Point3::origin()).unwrap();
        for &x in &[-1e-3, -0.3e-3, 0.0, 0.4e-3, 2e-3] {
            let st_x = m
                .contact_state_2d(0, &Twist2::new(0.0, Vector2::new(x, 0.0)))
                .unwrap();
            let want = st / (sn + x);
            let got = st_x.planar_angle().tan();
            assert!((got - want).abs() < 1e-12, "tan ψ(x={x}): {got} vs {want}");
            let st_y = m
                .contact_state_2d(0, &Twist2::new(0.0, Vector2::new(0.0, x)))
                .unwrap();
            let want = st / sn + x / sn;
            let got = st_y.planar_angle().tan();
            assert!((got - want).abs() < 1e-12, "tan ψ(y={x}): {got} vs {want}");
        }
        // Rotation about a point on the normal, |p| = 0.03 inside: reference at that point.
        let rho = 0.02;
        let q = Point3::new(a - rho, 0.0, 0.0);
        let m = SlipModel::new(&c, &s, q).unwrap();
        for &th in &[-0.05, -0.01, 0.002, 0.03, 0.08] {
            let stt = m
                .contact_state(0, &Twist::new(Vector3::z() * th, Vector3::zeros()))
                .unwrap();
            let want = (st + rho * th.sin()) / (sn + rho * (th.cos() - 1.0));
            // Against the undisplaced normal (Eq. 4.3 as printed): force components on x, y.
            let got = -stt.force_O.y / -stt.force_O.x;
            assert!(
                (got - want).abs() < 1e-10 * (1.0 + want.abs()),
                "tan ψ(θ={th}): {got} vs {want}"
            );
            assert!((stt.psi_fixed - want.atan().abs()).abs() < 1e-10);
            // Against the displaced normal the cone turned by θ.
            let turned = stt.planar_angle();
            assert!(
                (turned - (want.atan() - th)).abs() < 1e-10,
                "ψ − θ: {turned} vs {}",
                want.atan() - th
            );
        }
    }

    #[test]
    fn linear_state_is_the_derivative_of_the_exact_one() {
        let (c, s) = cube4(1000.0, 1.0, 0.7, 0.02);
        let m = SlipModel::new(&c, &s, Point3::new(0.003, -0.002, 0.001)).unwrap();
        let x = Twist::new(
            Vector3::new(0.3, -0.2, 0.5),
            Vector3::new(0.01, 0.02, -0.015),
        );
        let eps = 1e-6;
        for f in m.fingers() {
            let lin = m.contact_state_linear(f.contact, &x.scaled(1.0)).unwrap();
            let plus = m.contact_state(f.contact, &x.scaled(eps)).unwrap();
            let minus = m.contact_state(f.contact, &x.scaled(-eps)).unwrap();
            // Force in the object frame: Rᵀ F.
            let obj =
                |st: &ContactState, s: f64| Rotation3::new(x.rotation * s).inverse() * st.force_O;
            let fd = (obj(&plus, eps) - obj(&minus, -eps)) / (2.0 * eps);
            let slope = lin.force_O - f.force_O;
            assert!(
                (fd - slope).norm() < 1e-6 * (1.0 + slope.norm()),
                "finger {}: fd {fd:?} vs J x {slope:?}",
                f.contact
            );
        }
    }

    impl Twist {
        fn scaled(&self, s: f64) -> Twist {
            Twist::new(self.rotation * s, self.translation * s)
        }
    }
}
