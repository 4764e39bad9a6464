#![allow(non_snake_case)]
//! `report.json`: the machine-readable result of a scenario run. Tests and users parse it, so
//! its field names are stable; `docs/report.md` describes every field (units, frames, the
//! verdict vocabulary) and `docs/report.schema.json` is its JSON Schema, generated from these
//! types (`tests/integration/report_schema.rs`; regenerate with `UPDATE_GOLDEN=1`). Matrices
//! are row-major arrays of rows; eigenvalues ascending, of the length-normalized `K̃ = T K T`
//! (N/m). The doc comments below become the schema's descriptions.

use nalgebra::Matrix6;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Row-major rows of a 6×6 matrix.
pub fn rows6(m: &Matrix6<f64>) -> Vec<Vec<f64>> {
    (0..6)
        .map(|r| (0..6).map(|c| m[(r, c)]).collect())
        .collect()
}

/// The whole report.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct Report {
    /// Scenario name.
    pub scenario: String,
    /// The object.
    pub object: ObjectReport,
    /// Contacts of the first grasp.
    pub contacts: Vec<ContactReport>,
    /// Force-closure verdict of the first grasp.
    pub force_closure: ClosureReport,
    /// Springs of the first grasp.
    pub springs: Vec<SpringReport>,
    /// Predicted stiffness of the first grasp.
    pub predicted: PredictedReport,
    /// Measured stiffness of the first grasp (absent with `--no-sim` or without the protocol).
    pub measured: Option<MeasuredReport>,
    /// Predicted vs measured.
    pub comparison: Option<ComparisonReport>,
    /// Slip protocol results.
    pub slip: Vec<SlipReport>,
    /// Stability protocol results.
    pub stability: Option<StabilityReport>,
    /// Timings.
    pub timing: TimingReport,
    /// Every grasp of the scenario (the first one is also reported at the top level); an
    /// `Auto` grasp contributes one per executed candidate.
    pub grasps: Vec<GraspReport>,
    /// The grasp searches of the scenario's `Auto` grasps, in grasp order.
    #[serde(default)]
    pub searches: Vec<SearchReport>,
    /// Overall pass/fail of the scenario's criteria.
    pub pass: bool,
    /// Failures (execution or criteria), human-readable.
    pub failures: Vec<String>,
}

/// The object.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct ObjectReport {
    /// Shape name.
    pub name: String,
    /// Size L: diameter of the circumscribed sphere, m.
    pub size_m: f64,
}

/// One contact.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct ContactReport {
    /// Finger index.
    pub finger: usize,
    /// Face name.
    pub face: String,
    /// Contact point, in O, m.
    pub p_O: [f64; 3],
    /// Outward normal, in O.
    pub n_O: [f64; 3],
    /// Contact model name.
    pub model: String,
    /// Friction coefficient.
    pub mu: f64,
}

/// Force-closure verdict.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct ClosureReport {
    /// `force_closure` or `not_closure` (the exact-cone test, `closure::spatial::exact`);
    /// `unknown` for a grasp whose synthesis found no equilibrium (see `failures`). A test that
    /// fails numerically is an error of the run (`harness::RunError::Closure`), not a verdict.
    pub verdict: String,
    /// Exact-cone margin (see `closure`), when force closure.
    pub margin: Option<f64>,
    /// Ferrari–Canny ε (L1, torques scaled by the size), when computed.
    pub epsilon: Option<f64>,
}

/// One virtual spring.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct SpringReport {
    /// What the spring models, fixed where it is built (`stiffness::SpringRole::name`):
    /// `normal`, `tangent`, `oriented` (a freely oriented frame: the compliance-center fit) or
    /// `free` (a line of action alone). Only the linear springs are listed.
    pub kind: String,
    /// Finger index.
    pub finger: usize,
    /// Tip point, in O, m.
    pub p_O: [f64; 3],
    /// Unit direction, in O.
    pub k_O: [f64; 3],
    /// Stiffness, N/m (N·m/rad for angular).
    pub stiffness: f64,
    /// Compression σ₀ = f/k, m (rad).
    pub compression: f64,
}

/// Predicted stiffness.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct PredictedReport {
    /// Reference point Q, in O, m.
    pub reference_O: [f64; 3],
    /// Full model K (6×6, about Q, O axes).
    pub K: Vec<Vec<f64>>,
    /// Thesis Ks (configuration stiffness, Eq. 3.30).
    pub Ks: Vec<Vec<f64>>,
    /// Thesis Kp (position-dependent, sticking sign, Eq. 3.31–3.35).
    pub Kp: Vec<Vec<f64>>,
    /// What the hand adds beyond the thesis springs: K_full − (Ks + Kp).
    pub K_finger: Vec<Vec<f64>>,
    /// Eigenvalues of K̃ of the full model, ascending, N/m.
    pub eigenvalues: Vec<f64>,
    /// Eigenvalues of K̃ of Nguyen's Ks ± Kp alone, ascending, N/m.
    pub thesis_eigenvalues: Vec<f64>,
    /// Compliance center of the thesis K (least squares, Eq. 3.38), in O, m.
    pub compliance_center_O: Option<[f64; 3]>,
    /// The desired-stiffness fit behind the springs (`springs: ComplianceCenter`), if any.
    #[serde(default)]
    pub desired_fit: Option<DesiredFitReport>,
    /// The stiffness the user asked for and how the hand was set to deliver it.
    #[serde(default)]
    pub target: Option<TargetReport>,
    /// The sampled stiffness loop at the scenario's servo rate (`harness::sampled`).
    #[serde(default)]
    pub servo: Option<ServoReport>,
}

/// The servo-limit protocol (thesis §3.4.2): the factor on every finger's joint stiffness
/// (damping and force unchanged) at which the sampled loop at the scenario's servo rate stops
/// being stable, predicted (`harness::sampled`, about the settled grasp with the simulator's
/// contact stiffness) and measured (trials from fresh grasps, released, switched and kicked).
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct ServoLimitReport {
    /// Servo rate, Hz.
    pub servo_rate_hz: f64,
    /// The predicted factor; `None` when the sampled loop cannot be built or does not cross.
    pub predicted_limit: Option<f64>,
    /// The measured factor: the geometric mean of the bracket.
    pub measured_limit: Option<f64>,
    /// The last stable and the first unstable factor tried.
    pub bracket: Option<[f64; 2]>,
    /// `measured / predicted − 1`.
    pub rel_err: Option<f64>,
    /// The trials, in order.
    pub trials: Vec<ServoTrialReport>,
}

/// One servo-limit trial.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct ServoTrialReport {
    /// The factor on the joint stiffness.
    pub factor: f64,
    /// Whether the kicked grasp stayed stable.
    pub stable: bool,
    /// The joints' peak speed over the window's last third against its middle third (above 1:
    /// growing).
    pub growth: f64,
    /// Why the execution stopped, if it did.
    pub stopped: Option<String>,
}

/// The sampled stiffness loop (thesis §3.4.2; `harness::sampled`): the grasp linearized at its
/// planned equilibrium (rigid contacts) with the tendons' series elasticity, the dampers and
/// the controller's zero-order hold.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct ServoReport {
    /// Servo rate, Hz.
    pub servo_rate_hz: f64,
    /// Spectral radius of the closed loop over one servo period: below 1, stable.
    pub spectral_radius: f64,
    /// Whether the sampled loop is stable (`spectral_radius < 1`).
    pub stable: bool,
    /// Whether the loop with an infinitely fast servo is asymptotically stable (every mode
    /// decays). False for a grasp with a negative stiffness or a free direction (frictionless
    /// fingers let the object slide): the servo rate is then not what limits it, and no
    /// stiffness limit is given.
    pub continuous_stable: bool,
    /// The factor on every finger's joint stiffness (damping scaled by its square root) at
    /// which the loop at this rate stops being stable: above 1 the margin of a stable loop,
    /// below 1 how far an unstable one must soften. `None`: no crossing within 10⁻³ to 10³.
    pub stiffness_limit: Option<f64>,
}

/// The target stiffness of a grasp and its realization by the hand (`harness::realization`).
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct TargetReport {
    /// `springs` (the synthesized springs' K in Nguyen's model, `PerContact`) or `desired`
    /// (the desired K, `ComplianceCenter`).
    pub kind: String,
    /// The target K (6×6, about Q, O axes).
    pub K: Vec<Vec<f64>>,
    /// Eigenvalues of its K̃, ascending, N/m.
    pub eigenvalues: Vec<f64>,
    /// `control.realization`: `Nguyen` (thesis Eq. 3.14) or `Compensated`.
    pub realization: String,
    /// `compensated`, `thesis mapping` (realization `Nguyen`), or why the compensation was not
    /// applied.
    pub status: String,
    /// At the planned equilibrium (rigid contacts), per eigenvalue, the relative error of the
    /// full model's K̃ against the target with the joint stiffness used …
    pub predicted_rel_err: Vec<f64>,
    /// … and with the thesis mapping (Eq. 3.14 with the Cutkosky–Kao term).
    pub thesis_mapping_rel_err: Vec<f64>,
    /// `‖W(K̃ − K̃_t)W‖_F`, `W = |K̃_t|^-½`, of the full model with the joint stiffness used
    /// (what no joint stiffness removes, when compensated) … (None: not assessed, see `status`)
    pub weighted_residual: Option<f64>,
    /// … and with the thesis mapping.
    pub thesis_mapping_weighted_residual: Option<f64>,
    /// Gauss–Newton iterations of the compensation (0 with the thesis mapping).
    pub iterations: usize,
}

/// How decoupled a measured K is (`stiffness::decoupling_center`, `normalized_coupling`).
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct CouplingReport {
    /// `‖K_t^-½ K_c K_r^-½‖₂` at the measured compliance centre (0: decoupled; < 1 for a
    /// positive definite K) …
    pub at_center: Option<f64>,
    /// … and at the requested centre (`springs: ComplianceCenter`).
    pub at_requested: Option<f64>,
}

/// How well the springs reach the desired stiffness (thesis Eq. 3.37, see
/// `stiffness::DesiredStiffnessResult`).
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct DesiredFitReport {
    /// `‖W(K̃ − K̃_des)W‖_F` with `W = K̃_des^-½` (dimensionless, relative per entry), of the
    /// fit used.
    pub weighted_residual: f64,
    /// Which fit the springs come from: `scalar` (springs on oriented directions, §3.3.3) or
    /// `psd` (any positive semidefinite fingertip stiffness, `stiffness::psd_fit`), whichever
    /// is closer.
    #[serde(default)]
    pub fit: String,
    /// The scalar springs' residual …
    #[serde(default)]
    pub scalar_weighted_residual: f64,
    /// … and the positive semidefinite fit's (None when it found the constraints infeasible),
    /// …
    #[serde(default)]
    pub psd_weighted_residual: Option<f64>,
    /// … within the tendons' passive stiffness (`true`), or without that bound because no fit
    /// within it exists (`false`).
    #[serde(default)]
    pub psd_within_tendons: bool,
    /// The largest tendon-bound ratio of the springs used over the fingers at their touch
    /// postures (`hand::tendon_bound`; > 1: more joint stiffness than the tendons hold
    /// passively, thesis §3.4.2; None when a finger does not reach its contact).
    #[serde(default)]
    pub tendon_ratio: Option<f64>,
    /// The part of it that no springs can remove (the target outside their span).
    pub unreachable_residual: f64,
    /// Rank of the spring map onto the 21 entries of K̃ (≤ 20).
    pub rank: usize,
    /// Whether the plain fit was not positive definite and was refitted under K̃ ⪰ μ·K̃_des.
    pub stability_constrained: bool,
    /// The last-resort uniform stiffness scale (1 when not needed).
    pub stability_scale: f64,
    /// The stiffest fitted spring, N/m.
    pub max_spring_n_per_m: f64,
}

/// Measured stiffness.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct MeasuredReport {
    /// Measured K (6×6, about Q, O axes), first amplitude pair.
    pub K: Vec<Vec<f64>>,
    /// Eigenvalues of K̃ of the symmetric part, ascending, N/m.
    pub eigenvalues: Vec<f64>,
    /// ‖K − Kᵀ‖/‖K‖ (Frobenius).
    pub asymmetry: f64,
    /// Amplitude pairs used (translation m, rotation rad).
    pub amplitudes: Vec<[f64; 2]>,
    /// Eigenvalues per amplitude pair (creep / nonlinearity check).
    pub eigenvalues_per_amplitude: Vec<Vec<f64>>,
    /// Loading vs unloading hysteresis: max relative difference of the restoring wrench
    /// between the two visits of each displaced pose.
    pub hysteresis: f64,
    /// The point about which the measured K is best decoupled: least `‖K_t^-½ K_c‖_F` (thesis
    /// Eq. 3.38 in the translational stiffness' metric), in O, m.
    #[serde(default)]
    pub compliance_center_O: Option<[f64; 3]>,
    /// Its distance to the requested compliance centre (`springs: ComplianceCenter`), m.
    #[serde(default)]
    pub compliance_center_error_m: Option<f64>,
    /// The normalized coupling there and at the requested centre.
    #[serde(default)]
    pub coupling: Option<CouplingReport>,
}

/// Predicted vs measured.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct ComparisonReport {
    /// Per eigenvalue: relative error of measured vs full model (zero eigenvalues: absolute
    /// error over λ_max).
    pub eigen_rel_err: Vec<f64>,
    /// Max of `eigen_rel_err`.
    pub max_rel_err: f64,
    /// Per eigenvalue: error of Nguyen's model vs measured (same convention).
    pub thesis_rel_err: Vec<f64>,
    /// Per eigenvalue: error of the measured K̃ against the target (`predicted.target`), same
    /// convention: what the user gets against what they asked for.
    #[serde(default)]
    pub target_rel_err: Vec<f64>,
    /// Max of `target_rel_err`.
    #[serde(default)]
    pub max_target_rel_err: f64,
    /// Tolerance used.
    pub tolerance: f64,
    /// Whether `max_rel_err ≤ tolerance`.
    pub pass: bool,
}

/// Slip protocol result for one direction.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct SlipReport {
    /// Direction of the ramped force, in O.
    pub direction_O: [f64; 3],
    /// Predicted external force magnitude of the first finger event (Ch. 4), N.
    pub predicted_onset_n: Option<f64>,
    /// Which finger the prediction says slips first.
    pub predicted_finger: Option<usize>,
    /// What the prediction's first event is (`Slip`, or `LossOfContact`: the finger's normal
    /// force reaches 0 first, which is compared with `measured_contact_loss_n`, not with the
    /// slip onset).
    #[serde(default)]
    pub predicted_event: Option<crate::slip::EventKind>,
    /// The full model's first event under the same ramp (`harness::model::FullModel::
    /// load_onset`: the hand as built, to all orders in the displacement): load, N …
    #[serde(default)]
    pub full_model_onset_n: Option<f64>,
    /// … finger …
    #[serde(default)]
    pub full_model_finger: Option<usize>,
    /// … and kind. The pass criterion compares the measurement with this prediction (the
    /// Ch. 4 one when the full model failed).
    #[serde(default)]
    pub full_model_event: Option<crate::slip::EventKind>,
    /// Why the full model gave no prediction, when it failed.
    #[serde(default)]
    pub full_model_error: Option<String>,
    /// Measured external force at which a finger first lost contact, N (None: none did
    /// before the slip onset or the max force) …
    #[serde(default)]
    pub measured_contact_loss_n: Option<f64>,
    /// … and that finger.
    #[serde(default)]
    pub measured_contact_loss_finger: Option<usize>,
    /// Measured onset force, N (None if no slip up to the max force).
    pub measured_onset_n: Option<f64>,
    /// Which finger slipped first.
    pub measured_finger: Option<usize>,
    /// Net tangential slip per finger at the end (norm of the integrated tangential velocity, in O), m.
    pub slip_m: Vec<f64>,
    /// Max |f_t|/(μ f_n) per finger over the protocol.
    pub max_ratio: Vec<f64>,
    /// After the onset, with the onset force held (0.2 s, 0.05 s with `--quick`): per finger,
    /// the net slip at the end, m (empty when there was no onset), …
    #[serde(default)]
    pub slip_after_hold_m: Vec<f64>,
    /// … and whether the finger stuck again (stopped sliding).
    #[serde(default)]
    pub stuck_after_hold: Vec<bool>,
    /// Slip that stabilizes (thesis §4.3.2, Cor. 4.4): after the hold the load is removed and
    /// the grasp is examined where it came to rest, without regrasping. `None` when no finger
    /// slipped.
    #[serde(default)]
    pub after_slip: Option<AfterSlipReport>,
    /// Per finger, the net tangential motion during the ramp while its friction was inside the
    /// cone: the contact solver's creep of a sticking contact, m (not counted as slip; above
    /// `harness::run::CREEP_MAX_M` it is a failure).
    #[serde(default)]
    pub creep_m: Vec<f64>,
}

/// Response to one disturbance.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct DisturbanceReport {
    /// `impulse` or `sustained` (a force through the centre of mass), `angular_impulse` or
    /// `sustained_moment` (a moment).
    pub kind: String,
    /// Direction of the force, or axis of the moment, in O.
    pub direction_O: [f64; 3],
    /// Impulse (N·s), force (N), angular impulse (N·m·s) or moment (N·m).
    pub magnitude: f64,
    /// Largest translation of the reference point from the hold pose, m.
    pub peak_m: f64,
    /// Translation of the reference point at the end of the observation, m (the static
    /// deflection for a sustained force).
    pub final_m: f64,
    /// For a sustained force: the full model's static deflection `|(K⁻¹ W)_d|`, m.
    pub predicted_m: Option<f64>,
    /// Largest rotation from the hold pose, rad.
    #[serde(default)]
    pub peak_rad: f64,
    /// Rotation at the end of the observation, rad.
    #[serde(default)]
    pub final_rad: f64,
    /// For a sustained force or moment: the full model's static rotation `|(K⁻¹ W)_δ|`, rad.
    #[serde(default)]
    pub predicted_rad: Option<f64>,
    /// For a sustained force or moment: `|x_end − K⁻¹W| / |K⁻¹W|` with `|x| = |(d, L·δ)|`, L the
    /// object size; above the scenario's `pass.eigen_rel_tol` it is a failure.
    #[serde(default)]
    pub static_rel_err: Option<f64>,
    /// Time until the motion stays within 10% of its final value, s.
    pub settle_time_s: Option<f64>,
}

/// Stability protocol.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct StabilityReport {
    /// Per axis tried.
    pub axes: Vec<StabilityAxis>,
    /// The largest-return search per axis (`protocols.stability.doublings > 0`).
    #[serde(default)]
    pub limits: Vec<StabilityLimit>,
    /// How many times the grasp was executed again from the start during the run, after a
    /// protocol that may have left the fingers slipped: a release the object did not return
    /// from, a search trial that broke the execution, the slip protocol (each fresh grasp of
    /// the deterministic simulation settles in the same state as the first).
    #[serde(default)]
    pub regrasps: u32,
}

/// The largest-return search along one axis: the amplitude is doubled from the protocol's until
/// the object no longer returns, so the limit lies in `[largest_returned, first_failed]`.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct StabilityLimit {
    /// Axis 0..6 (x, y, z, rx, ry, rz about Q).
    pub axis: usize,
    /// Largest amplitude tried that the object returned from (m or rad), if any.
    pub largest_returned: Option<f64>,
    /// Smallest amplitude tried that it did not return from, if any within the doublings.
    pub first_failed: Option<f64>,
    /// Every release tried, in order.
    pub trials: Vec<StabilityAxis>,
    /// Why the search stopped early: a release broke the execution (the search on this axis
    /// ends there; the next axis starts from a fresh grasp), or the next amplitude is beyond
    /// what a release observes (a tenth of the object's size, `MAX_FREE_ROTATION_RAD`).
    #[serde(default)]
    pub stopped_by: Option<String>,
    /// The search on this axis started from a fresh grasp of the same plan (the previous axis
    /// or the slip protocol may have left the fingers slipped).
    #[serde(default)]
    pub fresh_grasp: bool,
    /// The amplitude the model predicts the grasp stops returning at (`harness::limits`,
    /// thesis Cor. 4.3: a sliding contact leaving its face, or the full model no longer
    /// restoring); `None` when none lies within the search's reach.
    #[serde(default)]
    pub predicted: Option<f64>,
    /// What ends the predicted limit.
    #[serde(default)]
    pub predicted_by: Option<String>,
    /// Whether the bracket was bisected (`protocols.stability.bisections`): the limit is then
    /// judged against the prediction.
    #[serde(default)]
    pub bisected: bool,
}

/// Stability along one axis.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct StabilityAxis {
    /// Axis 0..6 (x, y, z, rx, ry, rz about Q).
    pub axis: usize,
    /// Initial displacement (m or rad).
    pub amplitude: f64,
    /// Whether the object returned to within 10% of the initial displacement and stayed.
    pub returned: bool,
    /// Residual displacement along the axis at the end, same unit.
    pub residual: f64,
    /// Time to get within 10%, s.
    pub settle_time_s: Option<f64>,
    /// The full model's diagonal stiffness `K_aa` along this axis, about Q in O axes (N/m, or
    /// N·m/rad for a rotation): its sign says whether the object should return.
    pub predicted_stiffness: f64,
    /// Largest net tangential slip of a fingertip while the object moved freely, m.
    #[serde(default)]
    pub max_slip_m: f64,
    /// Largest |displacement along the axis| over the free motion, over the amplitude.
    #[serde(default)]
    pub peak_ratio: f64,
    /// The free motion stayed within [`BOUNDED_PEAK_RATIO`] times the amplitude: stable in
    /// Lyapunov's sense, which is all an undamped (frictionless) grasp can show, since its
    /// springs conserve energy (thesis §4.3.1).
    #[serde(default)]
    pub bounded: bool,
    /// How many times the displacement along the axis crossed the hold pose during the free
    /// motion (an undamped oscillation about it crosses twice a period).
    #[serde(default)]
    pub crossings: u32,
    /// The unstable mode this release excites, when the full model predicts one: its growth
    /// rate, predicted and measured.
    #[serde(default)]
    pub growth: Option<GrowthReport>,
    /// The displacement along the axis the full model cannot restore, same unit as
    /// `amplitude`: the release's part on the model's neutral modes (zero eigenvalue, e.g.
    /// two hard fingers about the segment joining them, thesis Eq. 3.33), when it holds at
    /// least a tenth of the release and no unstable mode is excited. The object should stay
    /// there (`residual` within [`NEUTRAL_RESIDUAL_TOL`] of the amplitude from it).
    #[serde(default)]
    pub neutral_residual: Option<f64>,
}

/// A release onto a neutral mode must end within this fraction of the amplitude of the
/// displacement the model cannot restore ([`StabilityAxis::neutral_residual`]).
pub const NEUTRAL_RESIDUAL_TOL: f64 = 0.25;

/// A free motion within this many times the release amplitude is bounded.
pub const BOUNDED_PEAK_RATIO: f64 = 2.0;

/// A release that excites an unstable mode must carry the object this many times the release
/// amplitude away (along the axis) to count as having turned away.
pub const TURNED_AWAY_PEAK_RATIO: f64 = 3.0;

/// The growth of an unstable mode after a release (`stiffness::modes`, `harness::growth`).
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct GrowthReport {
    /// The full model's growth rate, 1/s: the root `s > 0` of `det(M s² + K(s)) = 0` for the
    /// mode, `M` the object's spatial inertia about Q and `K(s)` the fingers' dynamic
    /// stiffness (their quasi-static share under `K_θ + M_f s² + C_f s`: the fingers' inertia
    /// and dampers), on the measured axes. The pass criterion.
    pub predicted_rate_per_s: f64,
    /// `√(−μ)` of the mode `K v = μ M v` (the full model's quasi-static K on the rigid object,
    /// as if the hand were massless): the thesis' rate, 1/s.
    pub quasi_static_rate_per_s: f64,
    /// The mode's shape on the measured axes at the predicted rate, scaled to a largest
    /// component of 1 (m and rad).
    pub mode: Vec<f64>,
    /// The rate fitted to the mode's coordinate `vᵀ M x(t)` over the free motion while it
    /// stayed within [`GROWTH_FIT_RATIO`] times its initial value, 1/s; `None` when no fit.
    pub measured_rate_per_s: Option<f64>,
    /// `measured / predicted − 1`.
    pub rel_err: Option<f64>,
    /// `measured / quasi_static − 1`.
    pub quasi_static_rel_err: Option<f64>,
    /// The fit's RMS residual over the largest excursion of the mode's coordinate.
    pub fit_rel_rms: Option<f64>,
    /// The fitted window, s.
    pub fit_window_s: Option<f64>,
    /// The object turned away ([`TURNED_AWAY_PEAK_RATIO`]), or the predicted growth over the
    /// observation reaches it (`cosh(s·T) ≥ 3`); when neither, the mode is too slow to be seen
    /// turning away within the protocol's window and the release is not judged.
    pub observable: bool,
    /// Sticking fingers slid during the free motion (by more than a thousandth of the object's
    /// size): the grasp the model linearizes is gone, so the rate is reported but not judged
    /// (turning away still is). Always false for frictionless fingers, which slide by design.
    pub fingers_slid: bool,
}

/// The growth rate is fitted while the mode's coordinate is within this many times its value
/// at the release (the linear regime of `K`).
pub const GROWTH_FIT_RATIO: f64 = 8.0;

/// The grasp after a slip, at rest without the load (`harness::run::Execution::unload`).
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct AfterSlipReport {
    /// Time from the end of the unloading until the object came to rest, s; `None` if it did not
    /// within 0.5 s.
    pub rest_s: Option<f64>,
    /// Per finger: it touches its face and does not slide there (sliding speed below 1e-5 m/s).
    pub stuck: Vec<bool>,
    /// The hand's virtual-spring energy `Σ ½ ΔθᵀK_θΔθ` before the slip ramp, J.
    pub energy_before_j: f64,
    /// The same at rest after the slip, J. Friction dissipates what the slip releases, so the
    /// thesis expects it lower (§4.3.2).
    pub energy_after_j: f64,
    /// Eigenvalues of the measured K̃ at rest after the slip (the stiffness protocol's
    /// amplitudes), N/m, ascending; empty without the stiffness protocol.
    pub eigenvalues: Vec<f64>,
    /// Every eigenvalue positive (the zero rule of the comparison: above −1e-6 λ_max is not
    /// negative; a positive definite K̃ needs λ0 > 1e-6 λ_max).
    pub positive_definite: bool,
    /// A small release from there along the axis of the lowest measured stiffness (the
    /// stability protocol's amplitude, or the stiffness protocol's), if it ran.
    pub release: Option<StabilityAxis>,
    /// Per finger, its contact point at rest, in O, m.
    pub contact_O: Vec<Option<[f64; 3]>>,
    /// Per finger, how far its contact moved from the planned point, m.
    pub shift_m: Vec<Option<f64>>,
    /// Per finger, whether the contact at rest lies in its stick region of Cor. 4.2 (Nguyen's
    /// springs about the planned point: the ellipse where the face cuts the stick cone); `None`
    /// for a frictionless finger or an unbounded region.
    pub in_stick_region: Vec<Option<bool>>,
}

/// Timings.
#[derive(Debug, Clone, Default, Serialize, Deserialize, JsonSchema)]
pub struct TimingReport {
    /// Synthesis (geometry → springs → IK), s.
    pub synthesis_s: f64,
    /// Simulation and protocols, s.
    pub sim_s: f64,
    /// Physics steps.
    pub steps: u64,
    /// Physics steps per wall-clock second (including the controller).
    pub steps_per_s: f64,
}

/// Everything about one grasp.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct GraspReport {
    /// Label.
    pub label: String,
    /// Contacts.
    pub contacts: Vec<ContactReport>,
    /// Closure verdict.
    pub force_closure: ClosureReport,
    /// Springs.
    pub springs: Vec<SpringReport>,
    /// Predicted.
    pub predicted: PredictedReport,
    /// Measured.
    pub measured: Option<MeasuredReport>,
    /// Comparison.
    pub comparison: Option<ComparisonReport>,
    /// Stability.
    pub stability: Option<StabilityReport>,
    /// Slip.
    pub slip: Vec<SlipReport>,
    /// Disturbances.
    #[serde(default)]
    pub disturbance: Vec<DisturbanceReport>,
    /// Failures during execution of this grasp.
    pub failures: Vec<String>,
    /// The servo-limit protocol (`protocols.servo`).
    #[serde(default)]
    pub servo_limit: Option<ServoLimitReport>,
    /// Why the simulated execution stopped early (the object was lost, a contact diverged, the
    /// tendons saturated, …); `None` when it ran to the end or was not simulated.
    #[serde(default)]
    pub execution_failure: Option<String>,
    /// The peg-in-hole insertion protocol (`protocols.insertion`): one trial per error pair.
    #[serde(default)]
    pub insertion: Option<InsertionReport>,
}

/// The peg-in-hole insertion (`harness::insertion`, thesis Fig. 3.7): the hole and its trials.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct InsertionReport {
    /// The square hole's side, m.
    pub hole_side_m: f64,
    /// The hole's depth, m.
    pub depth_m: f64,
    /// The chamfer's width on each side of the mouth, m.
    pub chamfer_width_m: f64,
    /// The chamfer's angle from the hole's axis, rad.
    pub chamfer_angle_rad: f64,
    /// The depth that counts as inserted, m.
    pub target_depth_m: f64,
    /// The hole's speed against the peg, m/s.
    pub speed_m_per_s: f64,
    /// The force against the insertion that counts as a jam, N.
    pub max_force_n: f64,
    /// The trials, lateral errors outer, angular inner, in the file's order.
    pub trials: Vec<InsertionTrialReport>,
}

/// One insertion trial, from a fresh grasp.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct InsertionTrialReport {
    /// The hole's lateral offset from the tip, m.
    pub lateral_error_m: f64,
    /// The hole's tilt against the peg's axis, rad.
    pub angular_error_rad: f64,
    /// `inserted`, `jammed`, `slipped` or `stuck`.
    pub outcome: String,
    /// Why it ended, in words.
    pub reason: String,
    /// Its duration, s.
    pub time_s: f64,
    /// The largest force against the insertion, N.
    pub peak_force_n: f64,
    /// The largest force across the hole's axis, N.
    pub peak_lateral_force_n: f64,
    /// The depth of the tip below the mouth at the end, m.
    pub depth_m: f64,
    /// The force profile, every `harness::insertion::SAMPLE_EVERY` steps and the last.
    pub samples: Vec<InsertionSampleReport>,
    /// Whitney's chamfer crossing against the trial (trials without angular error only).
    #[serde(default)]
    pub chamfer: Option<ChamferReport>,
    /// Whitney's two-point contact against the trial.
    #[serde(default)]
    pub two_point: Option<TwoPointReport>,
}

/// Whitney's two-point contact (`harness::insertion::two_point_contact`) for a trial, from the
/// full model's compliance about the tip, against the first step the peg touched two
/// opposite walls.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct TwoPointReport {
    /// The predicted depth of two-point contact, m (null: none within the hole).
    pub predicted_depth_m: Option<f64>,
    /// The predicted tilt of the peg against the hole then, rad.
    pub predicted_tilt_rad: Option<f64>,
    /// The predicted normal force of the first contact then, N.
    pub predicted_wall_force_n: Option<f64>,
    /// The predicted first contact: `tip` (the tip's edge on a wall) or `edge` (a wall's edge
    /// on the peg's side).
    #[serde(default)]
    pub predicted_pinned: Option<String>,
    /// Whitney's wedging condition holds at the predicted depth.
    pub wedging_predicted: bool,
    /// The measured depth, m (null: the trial ended before).
    pub measured_depth_m: Option<f64>,
    /// measured / predicted − 1 of the depths below the wall's edge (the chamfer's depth),
    /// where both exist.
    pub rel_err: Option<f64>,
    /// The depth at which the two-point phase's force against the insertion would pass the
    /// protocol's jam limit, m (null: not within the hole).
    #[serde(default)]
    pub predicted_jam_depth_m: Option<f64>,
    /// The trial's last sample in two-point contact (null: none): its depth, m.
    #[serde(default)]
    pub at_depth_m: Option<f64>,
    /// The two-point phase's predicted force against the insertion there, N.
    #[serde(default)]
    pub predicted_insertion_force_n: Option<f64>,
    /// The measured one, N.
    #[serde(default)]
    pub measured_insertion_force_n: Option<f64>,
}

/// Whitney's quasi-static chamfer crossing (`harness::insertion::chamfer_crossing`) for a
/// trial, from the full model's lateral compliance at the tip, against the trial's last
/// sample within the chamfer.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct ChamferReport {
    /// The lateral stiffness at the tip along the error (the peg free to turn), N/m.
    pub lateral_stiffness_n_per_m: f64,
    /// The depth at which the peg meets the chamfer, m (null: it does not).
    pub contact_depth_m: Option<f64>,
    /// The error is beyond the chamfer: the peg lands on the block's top.
    pub lands_on_top: bool,
    /// The sample compared: the last within the chamfer's depth, m (null: none touched).
    pub at_depth_m: Option<f64>,
    /// The predicted force against the insertion there, N.
    pub predicted_insertion_force_n: Option<f64>,
    /// The measured one, N.
    pub measured_insertion_force_n: Option<f64>,
    /// The predicted and measured lateral forces there, N.
    pub predicted_lateral_force_n: Option<f64>,
    /// The measured lateral force there, N.
    pub measured_lateral_force_n: Option<f64>,
    /// `measured / predicted − 1` of the force against the insertion.
    pub rel_err: Option<f64>,
    /// The fingertips' slip on the peg there, m: a grasp that slides yields where Whitney's
    /// rigid support would not.
    pub slip_m: Option<f64>,
}

/// A sample of an insertion trial.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct InsertionSampleReport {
    /// Time since the trial started, s.
    pub t_s: f64,
    /// The tip's depth below the mouth, m (negative: above it).
    pub depth_m: f64,
    /// The hole's force on the peg against the insertion, N.
    pub insertion_force_n: f64,
    /// Its magnitude across the hole's axis, N.
    pub lateral_force_n: f64,
    /// The magnitude of its moment about the tip, N·m.
    pub moment_n_m: f64,
    /// The angle between the peg's axis and the hole's, rad.
    pub tilt_rad: f64,
    /// The fingertips' largest contact-point migration on the peg since the start, m
    /// (sliding and rolling).
    pub slip_m: f64,
    /// The fingertips' largest net sliding on the peg since the start, m (rolling excluded).
    #[serde(default)]
    pub sliding_m: f64,
    /// How many faces of the hole the peg touches.
    pub faces_touched: usize,
}

/// The grasp search of an `Auto` grasp (`harness::search`): the ranked region sets of the
/// synthesis (thesis §2.4) tried against the hand, best first.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct SearchReport {
    /// The grasp's label in the scenario.
    pub grasp: String,
    /// The ranking key: `region_radius`, the smallest independent-region radius (m), the
    /// largest finger-placement error that keeps force closure (thesis §1.3, §2.4).
    pub quality: String,
    /// Contact model.
    pub model: String,
    /// Angular margin of the regions inside the friction cones, rad.
    pub margin_rad: f64,
    /// Whether the search chose the object's pose in the palm (`object.pose` absent).
    pub choose_pose: bool,
    /// Face tuples of the hull (pairs for soft fingers, triples for hard ones).
    pub tuples: u64,
    /// Tuples found with independent regions (the best of them are the candidates).
    pub with_regions: u64,
    /// Tuples never constructed: their radius bound could not reach the candidates.
    pub pruned_by_bound: u64,
    /// What became of every tuple, as a sentence (`regions::SearchCounts`).
    pub counts: String,
    /// The region sets tried against the hand, in ranking order (the search stops once it has
    /// as many feasible candidates as it executes).
    pub candidates: Vec<CandidateReport>,
    /// `found` or `no_grasp`.
    pub verdict: String,
    /// Why no grasp was found.
    pub reason: Option<String>,
    /// Wall-clock time of the search (synthesis and hand checks), s.
    pub search_s: f64,
    /// Placements sampled across the chosen candidate's regions and executed
    /// (`--region-samples N`), in order.
    #[serde(default)]
    pub region_samples: Vec<RegionSampleReport>,
}

/// One placement sampled inside the regions of a search's chosen candidate, executed like a
/// grasp (its grasp report has the label).
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct RegionSampleReport {
    /// The grasp report's label (`<grasp>-s<k>`).
    pub label: String,
    /// Finger contact points, in O, m.
    pub points_O: Vec<[f64; 3]>,
    /// Each finger's distance from its region's centre, as a fraction of the region radius
    /// (1: on the rim).
    pub rho: Vec<f64>,
    /// Exact-cone verdict at these points.
    pub force_closure: String,
    /// Whether the object returned after every release of the stability protocol (`None`
    /// without it).
    pub returned: Option<bool>,
    /// Smallest measured eigenvalue of K̃, N/m (`None` when not measured).
    pub lambda_min_measured: Option<f64>,
    /// Whether the grasp passed all its criteria.
    pub pass: bool,
}

/// One candidate of a grasp search.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct CandidateReport {
    /// 1-based position in the ranking.
    pub rank: usize,
    /// Faces of the regions.
    pub faces: Vec<String>,
    /// Region centres (the grasp points), in O, m.
    pub points_O: Vec<[f64; 3]>,
    /// Hard fingers: the grasp class, counter-overlapping pairs (thesis §2.4.3, Fig. 2.17).
    pub class: Option<usize>,
    /// Region (disk) radii, m.
    pub region_radii: Vec<f64>,
    /// The smallest, m: the ranking key.
    pub min_radius: f64,
    /// Exact-cone margin of the grasp at the region centres.
    pub margin: Option<f64>,
    /// Ferrari–Canny ε (L1) of the grasp at the region centres.
    pub epsilon: Option<f64>,
    /// Feasible: finger `i` takes region `finger_regions[i]`.
    pub finger_regions: Option<Vec<usize>>,
    /// Feasible: the object's pose in the palm.
    pub X_HO: Option<PoseReport>,
    /// Feasible: the smallest joint-limit margin of the touch postures, relative to the joint
    /// ranges.
    pub joint_margin: Option<f64>,
    /// Feasible: the worst friction use `|f_t|/(μ f_n)` of the planned equilibrium with the
    /// object's weight (≤ 1).
    pub friction_use: Option<f64>,
    /// `executed`, `feasible` (not executed) or `rejected`.
    pub status: String,
    /// Why it was rejected.
    pub reason: Option<String>,
    /// The label of the grasp report of its execution.
    pub executed_as: Option<String>,
}

/// A pose: position (m) and roll–pitch–yaw (degrees, R = Rz·Ry·Rx, as in scenario files).
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
pub struct PoseReport {
    /// Position, m.
    pub position: [f64; 3],
    /// Roll, pitch, yaw, degrees.
    pub rpy_deg: [f64; 3],
}

impl From<&nalgebra::Isometry3<f64>> for PoseReport {
    fn from(x: &nalgebra::Isometry3<f64>) -> Self {
        let t = x.translation.vector;
        let (r, p, y) = x.rotation.euler_angles();
        Self {
            position: [t.x, t.y, t.z],
            rpy_deg: [r.to_degrees(), p.to_degrees(), y.to_degrees()],
        }
    }
}
