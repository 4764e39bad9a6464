//! The perturbation harness: plans a scenario's grasps, executes them in the simulator,
//! measures the object's stiffness (and stability, slip), and compares with the predictions of
//! the full quasi-static model and of Nguyen's Ks ± Kp.

#![allow(non_snake_case)]

pub use crate::hand::damping;
mod fork;
pub mod growth;
pub mod insertion;
pub mod limits;
pub mod model;
mod protocols;
pub use protocols::sim_config;
pub mod realization;
pub mod run;
pub mod sampled;
pub mod search;
pub mod setup;
pub mod synthesis;

use crate::contact::ContactModel;
use crate::report::*;
use crate::scenario::{Scenario, SignExpectation};
use crate::slip::EventKind;
use crate::stiffness::{LinearSpring, ZERO_EIGENVALUE_REL};
use nalgebra::{Matrix6, Point3};
use std::time::Instant;

/// Errors of a run. Input errors name the scenario field.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// A scenario value that cannot be used.
    #[error("{field}: {message}")]
    Input {
        /// Dotted field path in the scenario.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// Degenerate geometry.
    #[error("object geometry: {0}")]
    Geometry(#[from] crate::geometry::GeometryError),
    /// The hand cannot do it (unreachable point, joint limit, bad model).
    #[error("hand: {0}")]
    Hand(#[from] crate::hand::HandError),
    /// No equilibrium can be synthesized: an answer about the grasp (see [`InfeasibleGrasp`]),
    /// which [`run_scenario`] records as the grasp's failure.
    #[error("infeasible: {0}")]
    Infeasible(InfeasibleGrasp),
    /// The equilibrium solver failed (bad input or numerical failure; an infeasible grasp is
    /// [`RunError::Infeasible`]).
    #[error("synthesis: {0}")]
    Equilibrium(#[source] crate::equilibrium::EquilibriumError),
    /// The springs or their stiffness matrix cannot be built.
    #[error("synthesis: {0}")]
    Stiffness(#[from] crate::stiffness::StiffnessError),
    /// The force-closure test failed numerically (a grasp that is not force closure is an
    /// answer, `not_closure`, not this error).
    #[error("synthesis: force closure: {0}")]
    Closure(#[source] crate::closure::ClosureError),
    /// A finger's joint stiffness `Jᵀ K_F J − H` (thesis Eq. 3.14) is singular, so no joint
    /// set-point realizes the planned contact force.
    #[error("synthesis: finger {finger}: joint stiffness is singular")]
    SingularJointStiffness {
        /// Finger index.
        finger: usize,
    },
    /// A finger's loaded mass matrix at the touch posture is not positive definite, so its
    /// modal damping does not exist.
    #[error(
        "synthesis: finger {finger}: the mass matrix at the touch posture is not positive definite"
    )]
    MassMatrixNotPositiveDefinite {
        /// Finger index.
        finger: usize,
    },
    /// A finger's mass matrix is not invertible, so its discrete-time damper does not exist.
    #[error("synthesis: finger {finger}: the mass matrix is not invertible")]
    MassMatrixNotInvertible {
        /// Finger index.
        finger: usize,
    },
    /// A finger of the hand is neither grasping nor parked in the plan (the planner plans
    /// every finger).
    #[error("synthesis: finger {finger} is neither grasping nor parked in the plan")]
    FingerNotPlanned {
        /// Finger index.
        finger: usize,
    },
    /// A planned spring models no contact (every spring the planner builds has one).
    #[error("synthesis: spring {spring} models no contact")]
    SpringWithoutContact {
        /// Index of the linear spring.
        spring: usize,
    },
    /// The simulator rejected its input.
    #[error("simulator: {0}")]
    Sim(#[from] crate::sim::SimError),
    /// The grasp failed during execution.
    #[error("execution failed at step {step}: {reason}")]
    Execution {
        /// Physics step.
        step: u64,
        /// Why.
        reason: String,
    },
    /// The prediction model failed.
    #[error("model: {0}")]
    Model(#[from] model::ModelError),
}

/// Why a grasp has no equilibrium: an answer about the grasp, not a failure of the run. The
/// data to act on (the Farkas certificate, the friction ratio) are fields; `Display` is the
/// sentence of the report.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum InfeasibleGrasp {
    /// No contact forces inside the friction cones balance the weight with the requested
    /// internal force; the certificate is the dual ray of Farkas' lemma.
    #[error(
        "grasp `{label}`: no equilibrium contact forces within the friction cones for an internal force of {internal_force} N and the weight. Farkas certificate (O axes, about O's origin, unit norm): along the motion d = [{:.4}, {:.4}, {:.4}], δ = [{:.4}, {:.4}, {:.4}] the contact forces allowed by the cones and the internal force cannot balance the external wrench",
        .certificate.twist.translation.x,
        .certificate.twist.translation.y,
        .certificate.twist.translation.z,
        .certificate.twist.rotation.x,
        .certificate.twist.rotation.y,
        .certificate.twist.rotation.z
    )]
    NoEquilibrium {
        /// Grasp label.
        label: String,
        /// Requested total normal (internal) force, N.
        internal_force: f64,
        /// The dual ray: a motion along which the cones cannot balance the external wrench.
        certificate: crate::equilibrium::InfeasibilityCertificate,
    },
    /// The grasp search found no grasp the hand can execute.
    #[error("grasp `{label}`: no grasp found: {reason}")]
    NoGrasp {
        /// Grasp label.
        label: String,
        /// Why (the search report's reason).
        reason: String,
    },
    /// The solver's forces leave a friction cone.
    #[error("grasp `{label}`: equilibrium needs |f_t|/(μ f_n) = {worst_ratio:.3} > 1")]
    OutsideFrictionCone {
        /// Grasp label.
        label: String,
        /// Worst friction ratio `|f_t|/(μ f_n)` of the forces.
        worst_ratio: f64,
    },
}

/// Options of a run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Short protocols (CI).
    pub quick: bool,
    /// Synthesis only, no simulation.
    pub no_sim: bool,
    /// Seed for anything random (none of the protocols is random today; kept for the CLI).
    pub seed: u64,
    /// Placements sampled across the regions of each `Auto` grasp's chosen candidate and
    /// executed ([`search::region_samples`]); 0: none.
    pub region_samples: usize,
}

/// The coordinates compared for a spatial grasp: all six.
pub const SPATIAL_AXES: [usize; 6] = [0, 1, 2, 3, 4, 5];
/// The coordinates compared for a planar grasp: `(d_x, d_y, δ_z)`.
pub const PLANAR_AXES: [usize; 3] = [0, 1, 5];

/// Eigenvalues of the length-normalized symmetric part `K̃ = T·sym(K)·T` on `axes`, ascending,
/// with values below `ZERO_EIGENVALUE_REL`·λ_max reported as zero: the comparison rule
/// [`stiffness::normalized_eigenvalues`](crate::stiffness::normalized_eigenvalues) for an
/// object's size.
///
/// # Panics
/// If `size` is not finite and positive (an object's size, the diameter of the circumscribed
/// sphere of a validated shape, always is).
pub fn normalized_eigenvalues(K: &Matrix6<f64>, size: f64, axes: &[usize]) -> Vec<f64> {
    crate::stiffness::normalized_eigenvalues(K, size, axes)
        .expect("an object's size is finite and positive")
}

/// Relative errors of measured vs predicted eigenvalues; predicted zeros
/// (|λ| < `ZERO_EIGENVALUE_REL`·λ_max) are compared in absolute terms against λ_max.
pub fn eigen_errors(measured: &[f64], predicted: &[f64]) -> Vec<f64> {
    let lmax = predicted.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    measured
        .iter()
        .zip(predicted)
        .map(|(m, p)| {
            if p.abs() < ZERO_EIGENVALUE_REL * lmax || *p == 0.0 {
                (m - p).abs() / lmax
            } else {
                (m - p).abs() / p.abs()
            }
        })
        .collect()
}

/// The report of linear spring `j`: its role and contact as the spring was built
/// (`SpringSet::from_contacts` gives every planned spring its contact).
fn spring_report(j: usize, s: &LinearSpring) -> Result<SpringReport, RunError> {
    let finger = s
        .contact
        .ok_or(RunError::SpringWithoutContact { spring: j })?;
    Ok(SpringReport {
        kind: s.role.name().into(),
        finger,
        p_O: p3(&s.p),
        k_O: v3(&s.k_hat),
        stiffness: s.stiffness,
        compression: s.compression,
    })
}

fn p3(p: &Point3<f64>) -> [f64; 3] {
    [p.x, p.y, p.z]
}

fn v3(v: &nalgebra::Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Runs a scenario end to end and returns its report (execution failures are recorded in the
/// report and make it fail; input errors are `Err`).
pub fn run_scenario(
    scn: &Scenario,
    opts: &RunOptions,
    obs: &mut dyn run::Observer,
) -> Result<Report, RunError> {
    let object = setup::build_object(&scn.shape)?;
    let hand = crate::hand::HandModel::load(&scn.urdf, &scn.tendons)?;
    let axes: Vec<usize> = if scn.planar {
        PLANAR_AXES.to_vec()
    } else {
        SPATIAL_AXES.to_vec()
    };
    let bench = Bench {
        scn,
        opts,
        object: &object,
        hand: &hand,
        axes: &axes,
    };
    let mut grasps = Vec::new();
    let mut searches = Vec::new();
    let mut clock = Clock::default();
    // Every grasp simulates from step 0: one after the other on the observer's timeline.
    let mut sequenced = run::Sequenced::new(obs);
    let obs: &mut dyn run::Observer = &mut sequenced;
    for gi in 0..scn.grasps.len() {
        match &scn.grasps[gi].points {
            crate::scenario::GraspPoints::Placed(_) => {
                grasps.push(run_grasp(&bench, gi, obs, &mut clock)?);
            }
            crate::scenario::GraspPoints::Auto(auto) => {
                let t0 = Instant::now();
                let found = search::search(scn, gi, &object, &hand, *auto)?;
                clock.synthesis_s += t0.elapsed().as_secs_f64();
                searches.push(run_candidates(
                    &bench,
                    gi,
                    found,
                    obs,
                    &mut clock,
                    &mut grasps,
                )?);
            }
        }
    }
    let mut report = assemble_report(&scn.name, &object, grasps, &clock);
    report.searches = searches;
    Ok(report)
}

/// Executes the feasible candidates of an `Auto` grasp's search (at most the grasp's
/// `candidates`), each like a placed grasp, and returns the search report with their
/// statuses; no feasible candidate is a failed grasp report saying why.
fn run_candidates(
    bench: &Bench<'_>,
    gi: usize,
    found: search::Search,
    obs: &mut dyn run::Observer,
    clock: &mut Clock,
    grasps: &mut Vec<GraspReport>,
) -> Result<crate::report::SearchReport, RunError> {
    let crate::scenario::GraspPoints::Auto(auto) = bench.scn.grasps[gi].points else {
        unreachable!("run_candidates is called for Auto grasps");
    };
    let label = bench.scn.grasps[gi].label.clone();
    let mut report = found.report.clone();
    let chosen = found.to_execute(auto.candidates);
    if chosen.is_empty() {
        let why = InfeasibleGrasp::NoGrasp {
            label: label.clone(),
            reason: report.reason.clone().unwrap_or_default(),
        };
        grasps.push(infeasible_grasp(&label, &why));
        return Ok(report);
    }
    for (k, &c) in chosen.iter().enumerate() {
        let Some(feasible) = &found.candidates[c].plan else {
            continue;
        };
        let mut placed = feasible.scenario.clone();
        let name = if auto.candidates == 1 {
            label.clone()
        } else {
            format!("{label}-{}", k + 1)
        };
        placed.grasps[gi].label = name.clone();
        let b = Bench {
            scn: &placed,
            ..*bench
        };
        let mut plan = feasible.planned.clone();
        plan.label = name.clone();
        grasps.push(run_planned(&b, gi, plan, obs, clock)?);
        report.candidates[c].status = "executed".into();
        report.candidates[c].executed_as = Some(name);
    }
    if bench.opts.region_samples > 0
        && let Some(best) = found.candidates[chosen[0]].plan.as_ref()
    {
        let grasp = &found.candidates[chosen[0]].grasp;
        for (j, sample) in search::region_samples(grasp, best, gi, bench.opts.region_samples)
            .into_iter()
            .enumerate()
        {
            let mut placed = best.scenario.clone();
            let name = format!("{label}-s{}", j + 1);
            placed.grasps[gi].label = name.clone();
            placed.grasps[gi].points = sample.points;
            let b = Bench {
                scn: &placed,
                ..*bench
            };
            let g = match run_grasp(&b, gi, obs, clock) {
                Ok(g) => g,
                Err(e) => {
                    let why = InfeasibleGrasp::NoGrasp {
                        label: name.clone(),
                        reason: format!("region sample {} cannot be planned: {e}", j + 1),
                    };
                    infeasible_grasp(&name, &why)
                }
            };
            report
                .region_samples
                .push(search::sample_report(&name, &sample.rho, &placed, gi, &g));
            grasps.push(g);
        }
    }
    Ok(report)
}

/// What every grasp of a run shares.
struct Bench<'a> {
    scn: &'a Scenario,
    opts: &'a RunOptions,
    object: &'a setup::Object,
    hand: &'a crate::hand::HandModel,
    /// The measured axes (`[0, 1, 5]` for a planar scenario).
    axes: &'a [usize],
}

/// Wall-clock time and physics steps of a run, summed over its grasps.
#[derive(Debug, Default)]
struct Clock {
    synthesis_s: f64,
    sim_s: f64,
    steps: u64,
}

/// The synthesis side of one grasp's report: what is known without a simulator.
struct Synthesized {
    /// Nguyen's K = Ks + Kp of the planned springs about the reference point.
    thesis: crate::stiffness::GraspStiffness,
    /// Length-normalized eigenvalues of Nguyen's K.
    thesis_eigs: Vec<f64>,
    contacts: Vec<ContactReport>,
    springs: Vec<SpringReport>,
    force_closure: ClosureReport,
}

/// What the simulation of one grasp adds to its report.
#[derive(Default)]
struct Measurement {
    measured: Option<MeasuredReport>,
    comparison: Option<ComparisonReport>,
    stability: Option<StabilityReport>,
    slip: Vec<SlipReport>,
    disturbance: Vec<DisturbanceReport>,
    servo_limit: Option<crate::report::ServoLimitReport>,
    insertion: Option<InsertionReport>,
}

/// Plans, simulates and judges grasp `gi`. An infeasible grasp is an answer: its report
/// carries the certificate as its failure, and the other grasps still run.
fn run_grasp(
    bench: &Bench<'_>,
    gi: usize,
    obs: &mut dyn run::Observer,
    clock: &mut Clock,
) -> Result<GraspReport, RunError> {
    let t0 = Instant::now();
    let plan = match setup::plan_grasp(bench.scn, gi, bench.object, bench.hand) {
        Ok(p) => p,
        // Infeasible is an answer: the grasp fails, with the certificate, and the other
        // grasps still run.
        Err(RunError::Infeasible(why)) => {
            return Ok(infeasible_grasp(&bench.scn.grasps[gi].label, &why));
        }
        Err(e) => return Err(e),
    };
    clock.synthesis_s += t0.elapsed().as_secs_f64();
    run_planned(bench, gi, plan, obs, clock)
}

/// Simulates and judges grasp `gi` as planned (`plan` is `setup::plan_grasp` of `bench.scn`,
/// e.g. the grasp search's plan of a candidate).
fn run_planned(
    bench: &Bench<'_>,
    gi: usize,
    plan: setup::PlannedGrasp,
    obs: &mut dyn run::Observer,
    clock: &mut Clock,
) -> Result<GraspReport, RunError> {
    let (scn, opts, object) = (bench.scn, bench.opts, bench.object);
    let t0 = Instant::now();
    let syn = synthesize(&plan, object.size, bench.axes)?;
    clock.synthesis_s += t0.elapsed().as_secs_f64();
    let Q = plan.reference_O;
    let mut failures = Vec::new();
    let mut predicted = PredictedReport {
        reference_O: p3(&Q),
        K: rows6(&syn.thesis.k),
        Ks: rows6(&syn.thesis.ks),
        Kp: rows6(&syn.thesis.kp),
        K_finger: rows6(&Matrix6::zeros()),
        eigenvalues: syn.thesis_eigs.clone(),
        thesis_eigenvalues: syn.thesis_eigs.clone(),
        compliance_center_O: synthesis::compliance_center(&syn.thesis.k, &Q).map(|c| p3(&c)),
        desired_fit: plan.desired_fit.clone(),
        target: Some(target_report(scn, gi, &plan, object.size, bench.axes)),
        servo: servo_report(scn, bench.hand, object, &plan),
    };
    let mut m = Measurement::default();
    let mut execution_failure = None;
    // Whose K̃ `predicted.eigenvalues` holds.
    let mut which = "Nguyen's";
    if !opts.no_sim {
        let t1 = Instant::now();
        let r = protocols::simulate(scn, opts, object, bench.hand, plan.clone(), bench.axes, obs);
        clock.sim_s += t1.elapsed().as_secs_f64();
        match r {
            Ok(sim) => {
                clock.steps += sim.steps;
                let full_eigs = normalized_eigenvalues(&sim.K_full, object.size, bench.axes);
                m = judge_simulation(bench, gi, &plan, &syn, &sim, &full_eigs, &mut failures);
                predicted.K = rows6(&sim.K_full);
                predicted.K_finger = rows6(&(sim.K_full - syn.thesis.k));
                predicted.eigenvalues = full_eigs;
                which = "the full model's";
            }
            Err(e @ RunError::Execution { step, .. }) => {
                clock.steps += step;
                failures.push(format!("grasp `{}`: {e}", plan.label));
                execution_failure = Some(e.to_string());
            }
            Err(e) => return Err(e),
        }
    }
    // A released grasp must be stable (thesis §3.2: K positive definite); one with a
    // negative stiffness can only be measured held in its fixture. The full model's K̃
    // when simulated (the hand's), Nguyen's otherwise.
    if !scn.hold_in_fixture {
        failures.extend(unstable_failure(
            &plan.label,
            &predicted.eigenvalues,
            which,
            m.measured.as_ref(),
        ));
    }
    Ok(GraspReport {
        label: plan.label.clone(),
        contacts: syn.contacts,
        force_closure: syn.force_closure,
        springs: syn.springs,
        predicted,
        measured: m.measured,
        comparison: m.comparison,
        stability: m.stability,
        slip: m.slip,
        disturbance: m.disturbance,
        servo_limit: m.servo_limit,
        insertion: m.insertion,
        failures,
        execution_failure,
    })
}

/// The synthesis report of a planned grasp: Nguyen's stiffness and its normalized
/// eigenvalues, the contacts, the springs and the force-closure verdict.
fn synthesize(
    plan: &setup::PlannedGrasp,
    size: f64,
    axes: &[usize],
) -> Result<Synthesized, RunError> {
    let Q = plan.reference_O;
    let thesis = plan.springs.stiffness(&Q)?;
    let contacts: Vec<ContactReport> = plan
        .fingers
        .iter()
        .map(|f| ContactReport {
            finger: f.index,
            face: f.face.0.clone(),
            p_O: p3(&f.contact.p),
            n_O: v3(&f.contact.n),
            model: f.contact.model.name().into(),
            mu: f.contact.model.mu(),
        })
        .collect();
    let springs = plan
        .springs
        .linear
        .iter()
        .enumerate()
        .map(|(j, s)| spring_report(j, s))
        .collect::<Result<Vec<_>, _>>()?;
    let force_closure = synthesis::closure_report(&plan.contacts, size)?;
    let thesis_eigs = normalized_eigenvalues(&thesis.k, size, axes);
    Ok(Synthesized {
        thesis,
        thesis_eigs,
        contacts,
        springs,
        force_closure,
    })
}

/// Judges a simulated grasp against the scenario's pass criteria (each protocol's failures
/// go to `failures`, in protocol order) and gathers its measured reports.
fn judge_simulation(
    bench: &Bench<'_>,
    gi: usize,
    plan: &setup::PlannedGrasp,
    syn: &Synthesized,
    sim: &SimResult,
    full_eigs: &[f64],
    failures: &mut Vec<String>,
) -> Measurement {
    let (scn, object, axes) = (bench.scn, bench.object, bench.axes);
    // Frictionless fingers slide: nothing damps the released object (stability_failures).
    let sliding = matches!(scn.contact, ContactModel::Frictionless);
    if let Some(st) = &sim.stability {
        failures.extend(stability_failures(
            &plan.label,
            st,
            sliding,
            scn.pass.growth_rate_rel_tol,
        ));
        failures.extend(limit_failures(
            &plan.label,
            st,
            scn.pass.release_limit_rel_tol,
        ));
    }
    if let Some(sv) = &sim.servo_limit {
        failures.extend(servo_failure(&plan.label, sv, scn.pass.servo_limit_rel_tol));
    }
    let eigen_tol = scn.pass.eigen_rel_tol;
    failures.extend(disturbance_failures(
        &plan.label,
        &sim.disturbance,
        eigen_tol,
    ));
    let criteria = SlipCriteria {
        max_force: scn.protocols.slip.as_ref().map_or(0.0, |p| p.max_force),
        rate_n_per_s: scn.protocols.slip.as_ref().map_or(0.0, |p| p.rate_n_per_s),
        onset_rel_tol: scn.pass.slip_onset_rel_tol,
    };
    failures.extend(slip_failures(
        &plan.label,
        &sim.slip,
        &criteria,
        &sim.K_full,
        scn.mass,
    ));
    for a in sim.slip.iter().filter_map(|s| s.after_slip.as_ref()) {
        failures.extend(after_slip_failures(
            &plan.label,
            a,
            sliding,
            scn.pass.growth_rate_rel_tol,
        ));
    }
    let mut m = Measurement {
        stability: sim.stability.clone(),
        slip: sim.slip.clone(),
        disturbance: sim.disturbance.clone(),
        servo_limit: sim.servo_limit.clone(),
        insertion: sim.insertion.clone(),
        ..Default::default()
    };
    if let Some(Km) = sim.K_measured.first() {
        let m_eigs = normalized_eigenvalues(Km, object.size, axes);
        let tol = scn.pass.eigen_rel_tol;
        let target_eigs = normalized_eigenvalues(&plan.target_K, object.size, axes);
        let comparison =
            compare_eigenvalues(&m_eigs, full_eigs, &syn.thesis_eigs, &target_eigs, tol);
        failures.extend(comparison_failure(&plan.label, &comparison));
        failures.extend(neutral_failures(&plan.label, &m_eigs, full_eigs));
        m.comparison = Some(comparison);
        m.measured = Some(MeasuredReport {
            K: rows6(Km),
            eigenvalues: m_eigs.clone(),
            asymmetry: (Km - Km.transpose()).norm() / Km.norm(),
            amplitudes: sim.amplitudes.iter().map(|(a, b)| [*a, *b]).collect(),
            eigenvalues_per_amplitude: sim
                .K_measured
                .iter()
                .map(|k| normalized_eigenvalues(k, object.size, axes))
                .collect(),
            hysteresis: sim.hysteresis,
            ..decoupling_report(Km, &plan.reference_O, requested_center(scn, gi))
        });
        let rot = rz_sign(Km, scn.grasps[gi].expect_rz_stiffness);
        if let Some(msg) = rot {
            failures.push(format!("grasp `{}`: {msg}", plan.label));
        }
    } else if scn.grasps[gi].expect_rz_stiffness != SignExpectation::Any {
        failures.push(format!(
            "grasp `{}`: expect_rz_stiffness needs the stiffness protocol (protocols.stiffness is None)",
            plan.label
        ));
    }
    m
}

/// Stability protocol judgement (thesis Thm 3.2, §3.2.2, §4.3.1):
/// - a release that excites an unstable mode of the full model must turn the object away
///   (at least [`TURNED_AWAY_PEAK_RATIO`] times the amplitude along the axis) at the predicted
///   rate ([`GrowthReport::predicted_rate_per_s`]) within `growth_tol` (relative); not judged
///   when the predicted growth cannot reach that within the window
///   ([`GrowthReport::observable`]), the rate not judged when the fingers slid
///   ([`GrowthReport::fingers_slid`]);
/// - a release onto a neutral mode of the full model (no stiffness, thesis Eq. 3.33;
///   [`StabilityAxis::neutral_residual`]) must stay bounded and end within
///   [`NEUTRAL_RESIDUAL_TOL`] of the amplitude from the part the model cannot restore;
/// - otherwise a stable axis (K positive along it) must bring the object back within 10%, or
///   keep it within [`BOUNDED_PEAK_RATIO`] of the amplitude: when the fingers slide without
///   friction (`sliding`: no damper acts on the object and its energy is conserved), or when it
///   oscillates about the hold pose (crossing it at least twice) with no damper acting on the
///   mode. An object that stays away from the hold pose without oscillating fails.
fn stability_failures(
    label: &str,
    st: &StabilityReport,
    sliding: bool,
    growth_tol: f64,
) -> Vec<String> {
    let mut failures = Vec::new();
    // The largest-return search's trials are judged only where they excite an unstable mode
    // (a stable axis' search is meant to find where it stops returning).
    let trials = st.limits.iter().flat_map(|l| l.trials.iter());
    for g in trials.filter_map(|a| a.growth.as_ref().map(|g| (a, g))) {
        failures.extend(growth_failure(label, g.0, g.1, growth_tol));
    }
    for a in &st.axes {
        if let Some(g) = &a.growth {
            failures.extend(growth_failure(label, a, g, growth_tol));
            continue;
        }
        if let Some(r) = a.neutral_residual {
            let off = (a.residual - r).abs();
            if !a.bounded || off > NEUTRAL_RESIDUAL_TOL * a.amplitude.abs() {
                failures.push(format!(
                    "grasp `{label}`: stability: release along axis {} from {:e} is on a neutral mode (no stiffness: it should stay at {r:.3e}), but it ended at {:.3e} (peak {:.2}× the amplitude)",
                    a.axis, a.amplitude, a.residual, a.peak_ratio
                ));
            }
            continue;
        }
        if a.predicted_stiffness > 0.0 && !release_held(a, sliding) {
            let slid = if a.max_slip_m > run::SLIP_ONSET_M {
                format!(
                    "; the fingers slid up to {:.1} µm: {:e} is beyond the stick region, try a smaller amplitude",
                    a.max_slip_m * 1e6,
                    a.amplitude
                )
            } else {
                String::new()
            };
            failures.push(format!(
                "grasp `{label}`: stability: not back within 10% after release along axis {} (residual {:.3e}{slid})",
                a.axis, a.residual
            ));
        }
    }
    failures
}

/// Neutral modes, measured (thesis Eq. 3.33: two hard fingers do not resist a rotation about
/// the segment joining them): where the full model's normalized eigenvalue is zero
/// (`|λ| < ZERO_EIGENVALUE_REL·λ_max`), the measured one must be zero by the same rule, i.e.
/// within the noise floor `ZERO_EIGENVALUE_REL·λ_max` of the measured `K̃`. Eigenvalues are
/// matched in ascending order (both sorted).
fn neutral_failures(label: &str, measured: &[f64], full: &[f64]) -> Vec<String> {
    let lmax = measured.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    measured
        .iter()
        .zip(full)
        .enumerate()
        .filter(|(_, (m, p))| **p == 0.0 && **m != 0.0)
        .map(|(k, (m, _))| {
            format!(
                "grasp `{label}`: the full model has no stiffness along mode λ{k} (a neutral mode), but the measured λ{k} = {m:.4e} N/m is above the noise floor {:.1e}·λ_max = {:.2e} N/m",
                ZERO_EIGENVALUE_REL,
                ZERO_EIGENVALUE_REL * lmax
            )
        })
        .collect()
}

/// Release limits (thesis Cor. 4.3): a bisected limit must agree with the model's prediction
/// within `tol`: the prediction no further than `tol` outside the measured bracket (the largest
/// returned and the first failed amplitude; the largest returned alone when every release
/// returned). A predicted limit that no release reached is not judged.
fn limit_failures(label: &str, st: &StabilityReport, tol: f64) -> Vec<String> {
    st.limits
        .iter()
        .filter(|l| l.bisected)
        .filter_map(|l| {
            let p = l.predicted?.abs();
            let lo = l.largest_returned.map_or(0.0, f64::abs);
            let hi = l.first_failed.map_or(f64::INFINITY, f64::abs);
            let inside = lo <= p * (1.0 + tol) && p * (1.0 - tol) <= hi;
            (!inside).then(|| {
                format!(
                    "grasp `{label}`: release limit along axis {}: returned up to {lo:.4e}, failed from {hi:.4e}, predicted {p:.4e} ({}), beyond {:.0}%",
                    l.axis,
                    l.predicted_by.as_deref().unwrap_or(""),
                    100.0 * tol
                )
            })
        })
        .collect()
}

/// Whether a release counts as held: back within 10%, or near the hold pose without coming to
/// rest (bounded, and sliding fingers, which nothing damps, or at least two crossings of the
/// hold pose). The stability protocol's judgement, and the sweeps' `returned` column.
pub fn release_held(a: &StabilityAxis, sliding: bool) -> bool {
    a.returned || (a.bounded && (sliding || a.crossings >= 2))
}

/// Slip that stabilizes (thesis §4.3.2, Cor. 4.4): at rest after the slip, without regrasping,
/// the measured K̃ must be positive definite, a small release must pass [`stability_failures`],
/// and the springs' energy must not have grown (friction only dissipates). Where the fingers
/// came to rest against their Cor. 4.2 stick regions is reported, not judged (the regions are
/// Nguyen's springs', not the hand's).
fn after_slip_failures(
    label: &str,
    a: &AfterSlipReport,
    sliding: bool,
    growth_tol: f64,
) -> Vec<String> {
    let mut failures = Vec::new();
    if !a.eigenvalues.is_empty() && !a.positive_definite {
        failures.push(format!(
            "grasp `{label}`: after the slip K̃ is not positive definite (λ0 = {:.3} N/m)",
            a.eigenvalues[0]
        ));
    }
    if let Some(r) = &a.release {
        let st = StabilityReport {
            axes: vec![r.clone()],
            limits: Vec::new(),
            regrasps: 0,
        };
        failures.extend(
            stability_failures(label, &st, sliding, growth_tol)
                .into_iter()
                .map(|f| format!("{f} (after the slip)")),
        );
    }
    if a.energy_after_j > a.energy_before_j {
        failures.push(format!(
            "grasp `{label}`: the springs' energy grew through the slip: {:.4e} J before, {:.4e} J after",
            a.energy_before_j, a.energy_after_j
        ));
    }
    failures
}

/// The judgement of a release that excites an unstable mode ([`stability_failures`]).
fn growth_failure(label: &str, a: &StabilityAxis, g: &GrowthReport, tol: f64) -> Option<String> {
    let head = format!(
        "grasp `{label}`: stability: release along axis {} from {:e} excites an unstable mode (predicted growth {:.2} /s)",
        a.axis, a.amplitude, g.predicted_rate_per_s
    );
    if !g.observable {
        // Too slow to turn away within the window: nothing to judge.
        return None;
    }
    if a.peak_ratio < TURNED_AWAY_PEAK_RATIO {
        return Some(format!(
            "{head}, but the object did not turn away: it moved at most {:.2}× the amplitude",
            a.peak_ratio
        ));
    }
    if g.fingers_slid {
        // It turned away, on a grasp the fingers' sliding changed: the rate is not the model's.
        return None;
    }
    let Some(m) = g.measured_rate_per_s else {
        return Some(format!(
            "{head}: no growth rate could be fitted to its motion"
        ));
    };
    let err = m / g.predicted_rate_per_s - 1.0;
    (err.abs() > tol).then(|| {
        format!(
            "{head}: measured {m:.2} /s, {:+.1}% off (tolerance {:.1}%)",
            100.0 * err,
            100.0 * tol
        )
    })
}

/// Disturbance protocol judgement: a static deflection under a sustained wrench that differs
/// from the full model's `K⁻¹W` by more than `tol` (relative) is a failure.
fn disturbance_failures(label: &str, disturbance: &[DisturbanceReport], tol: f64) -> Vec<String> {
    let mut failures = Vec::new();
    for d in disturbance {
        if let Some(e) = d.static_rel_err.filter(|e| *e > tol) {
            failures.push(format!(
                "grasp `{label}`: disturbance {}: static deflection differs from the full model's K⁻¹W by {:.2}% > {:.2}%",
                d.kind,
                e * 100.0,
                tol * 100.0
            ));
        }
    }
    failures
}

/// The slip protocol's pass criteria.
#[derive(Debug, Clone, Copy)]
struct SlipCriteria {
    /// Largest force of the ramp, N (0 without a slip protocol).
    max_force: f64,
    /// Ramp rate, N/s (0 without a slip protocol).
    rate_n_per_s: f64,
    /// Tolerance on the relative error of the measured onset.
    onset_rel_tol: f64,
}

/// Slip protocol judgement: creep while sticking beyond [`run::CREEP_MAX_M`], and the measured
/// first finger event against the prediction (thesis Ch. 4), like with like: a predicted loss
/// of contact against the measured one, a predicted slip against the slip onset. `K` (the
/// full model's stiffness) and `mass` (kg) explain a ramp that is not quasi-static.
fn slip_failures(
    label: &str,
    slips: &[SlipReport],
    criteria: &SlipCriteria,
    K: &Matrix6<f64>,
    mass: f64,
) -> Vec<String> {
    let mut failures = Vec::new();
    let max_force = criteria.max_force;
    let rate = criteria.rate_n_per_s;
    let tol = criteria.onset_rel_tol;
    for sl in slips {
        if let Some((i, c)) = sl
            .creep_m
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            && *c > run::CREEP_MAX_M
        {
            failures.push(format!(
                "grasp `{label}`: finger {i} crept {:.1} µm while sticking (> {:.0} µm) during the slip ramp: the contact solver does not hold it under this loading; lower rate_n_per_s or raise sim.substeps",
                c * 1e6,
                run::CREEP_MAX_M * 1e6
            ));
        }
        // Against the full model (the hand as built; Ch. 4's Nguyen springs
        // are reported beside it), or Ch. 4 when the model failed. Like with
        // like: a predicted loss of contact against the measured one, a
        // predicted slip against the slip onset.
        let (predicted, event, source) = if sl.full_model_error.is_none() {
            (sl.full_model_onset_n, sl.full_model_event, "the full model")
        } else {
            (sl.predicted_onset_n, sl.predicted_event, "Ch. 4")
        };
        let loss = event == Some(EventKind::LossOfContact);
        let measured = if loss {
            sl.measured_contact_loss_n
        } else {
            sl.measured_onset_n
        };
        let what = if loss { "contact loss" } else { "slip onset" };
        match (predicted, measured) {
            (Some(p), Some(m)) if ((m - p) / p).abs() > tol => {
                failures.push(format!(
                    "grasp `{label}`: {what} measured {m:.3} N, predicted {p:.3} N by {source} ({:.1}% > {:.1}%){}",
                    ((m - p) / p).abs() * 100.0,
                    tol * 100.0,
                    ramp_hint(K, mass, p, rate)
                ));
            }
            (None, Some(m)) if sl.full_model_error.is_none() && m * (1.0 + tol) < max_force => {
                failures.push(format!(
                    "grasp `{label}`: {what} measured at {m:.3} N, the full model predicts no finger event up to {max_force:.3} N"
                ));
            }
            (Some(p), None) if p * (1.0 + tol) < max_force => {
                failures.push(format!(
                    "grasp `{label}`: no {what} up to {max_force:.3} N, {source} predicts it at {p:.3} N"
                ));
            }
            _ => {}
        }
    }
    failures
}

/// The comparison of measured eigenvalues of K̃ with the full model's (the pass criterion, at
/// tolerance `tol`) and with Nguyen's.
fn compare_eigenvalues(
    measured: &[f64],
    full: &[f64],
    thesis: &[f64],
    target: &[f64],
    tol: f64,
) -> ComparisonReport {
    let errs = eigen_errors(measured, full);
    let max = errs.iter().fold(0.0f64, |a, b| a.max(*b));
    let target_rel_err = eigen_errors(measured, target);
    ComparisonReport {
        thesis_rel_err: eigen_errors(measured, thesis),
        max_target_rel_err: target_rel_err.iter().fold(0.0f64, |a, b| a.max(*b)),
        target_rel_err,
        eigen_rel_err: errs,
        max_rel_err: max,
        tolerance: tol,
        pass: max <= tol,
    }
}

/// The requested compliance centre of grasp `gi` (`springs: ComplianceCenter`), in O.
fn requested_center(scn: &Scenario, gi: usize) -> Option<Point3<f64>> {
    match &scn.grasps[gi].springs {
        crate::scenario::SpringSynthesis::ComplianceCenter(cc) => Some(cc.center_O),
        crate::scenario::SpringSynthesis::PerContact { .. } => None,
    }
}

/// Where the measured `K` (about `reference_O`) is best decoupled, how far that is from the
/// requested centre, and the normalized coupling at both (`stiffness::decoupling_center`).
fn decoupling_report(
    K: &Matrix6<f64>,
    reference_O: &Point3<f64>,
    requested: Option<Point3<f64>>,
) -> MeasuredReport {
    let d = crate::stiffness::decoupling_center(K, reference_O);
    MeasuredReport {
        K: Vec::new(),
        eigenvalues: Vec::new(),
        asymmetry: 0.0,
        amplitudes: Vec::new(),
        eigenvalues_per_amplitude: Vec::new(),
        hysteresis: 0.0,
        compliance_center_O: d.map(|d| p3(&d.center)),
        compliance_center_error_m: d.zip(requested).map(|(d, r)| (d.center - r).norm()),
        coupling: d.map(|d| CouplingReport {
            at_center: d.coupling,
            at_requested: requested
                .and_then(|r| crate::stiffness::normalized_coupling(K, reference_O, &r)),
        }),
    }
}

/// The target of grasp `gi` and its realization at the planned equilibrium.
fn target_report(
    scn: &Scenario,
    gi: usize,
    plan: &setup::PlannedGrasp,
    size: f64,
    axes: &[usize],
) -> TargetReport {
    let target_eigs = normalized_eigenvalues(&plan.target_K, size, axes);
    let errs =
        |K: &Matrix6<f64>| eigen_errors(&normalized_eigenvalues(K, size, axes), &target_eigs);
    let (status, predicted_rel_err, thesis_mapping_rel_err, weighted, thesis_weighted, iterations) =
        match &plan.realization {
            Ok(r) => (
                r.status.describe(),
                errs(&r.K),
                errs(&r.K_start),
                Some(r.weighted_residual),
                Some(r.start_weighted_residual),
                r.iterations,
            ),
            Err(why) => (
                format!("not assessed: {why}; the thesis mapping is used"),
                Vec::new(),
                Vec::new(),
                None,
                None,
                0,
            ),
        };
    TargetReport {
        kind: match requested_center(scn, gi) {
            Some(_) => "desired",
            None => "springs",
        }
        .into(),
        K: rows6(&plan.target_K),
        eigenvalues: target_eigs.clone(),
        realization: scn.control.realization.name().into(),
        status,
        predicted_rel_err,
        thesis_mapping_rel_err,
        weighted_residual: weighted,
        thesis_mapping_weighted_residual: thesis_weighted,
        iterations,
    }
}

/// The failure of a comparison beyond its tolerance.
fn comparison_failure(label: &str, c: &ComparisonReport) -> Option<String> {
    (c.max_rel_err > c.tolerance).then(|| {
        format!(
            "grasp `{label}`: measured eigenvalues differ from the full model by {:.2}% > {:.2}%",
            c.max_rel_err * 100.0,
            c.tolerance * 100.0
        )
    })
}

/// A released grasp must be stable (thesis §3.2: K positive definite): the failure when the
/// smallest of the `predicted` eigenvalues of K̃ (`which` model's, ascending) is negative
/// beyond round-off (1e-6 of the largest).
fn unstable_failure(
    label: &str,
    predicted: &[f64],
    which: &str,
    measured: Option<&MeasuredReport>,
) -> Option<String> {
    let lmax = predicted.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let &l0 = predicted.first()?;
    (l0 < -1e-6 * lmax).then(|| {
        let m = measured
            .and_then(|m| m.eigenvalues.first())
            .map_or(String::new(), |m| format!(" (measured {m:.3} N/m)"));
        format!(
            "grasp `{label}`: unstable: {which} K̃ has λ0 = {l0:.3} N/m < 0{m}, so the released object does not stay; set `object.hold_in_fixture: true` to measure an unstable grasp"
        )
    })
}

/// The report of a run: its grasps, the first one's results at the top level (the report
/// format of single-grasp scenarios), every grasp's failures, and the timing.
fn assemble_report(
    scenario: &str,
    object: &setup::Object,
    grasps: Vec<GraspReport>,
    clock: &Clock,
) -> Report {
    let first = grasps[0].clone();
    let failures: Vec<String> = grasps.iter().flat_map(|g| g.failures.clone()).collect();
    let pass = failures.is_empty();
    let (synthesis_s, sim_s, steps) = (clock.synthesis_s, clock.sim_s, clock.steps);
    Report {
        scenario: scenario.to_string(),
        object: ObjectReport {
            name: object.name.clone(),
            size_m: object.size,
        },
        contacts: first.contacts,
        force_closure: first.force_closure,
        springs: first.springs,
        predicted: first.predicted,
        measured: first.measured,
        comparison: first.comparison,
        slip: first.slip,
        stability: first.stability,
        timing: TimingReport {
            synthesis_s,
            sim_s,
            steps,
            steps_per_s: if sim_s > 0.0 {
                steps as f64 / sim_s
            } else {
                0.0
            },
        },
        grasps,
        searches: Vec::new(),
        pass,
        failures,
    }
}

/// Servo-limit judgement (thesis §3.4.2): the measured limit within `tol` of the prediction;
/// a limit that could not be bracketed near the prediction is a failure too.
fn servo_failure(label: &str, s: &crate::report::ServoLimitReport, tol: f64) -> Option<String> {
    match (s.predicted_limit, s.measured_limit, s.rel_err) {
        (Some(p), Some(m), Some(e)) if e.abs() > tol => Some(format!(
            "grasp `{label}`: servo limit at {} Hz: measured ×{m:.3}, predicted ×{p:.3} ({:+.1}%, beyond {:.0}%)",
            s.servo_rate_hz,
            100.0 * e,
            100.0 * tol
        )),
        (Some(p), None, _) => Some(format!(
            "grasp `{label}`: servo limit at {} Hz: predicted ×{p:.3}, not bracketed by the trials ({})",
            s.servo_rate_hz,
            s.trials
                .iter()
                .map(|t| format!(
                    "×{:.3} {}",
                    t.factor,
                    if t.stable { "stable" } else { "unstable" }
                ))
                .collect::<Vec<_>>()
                .join(", ")
        )),
        (None, _, _) => Some(format!(
            "grasp `{label}`: servo limit at {} Hz: the sampled loop gives no prediction",
            s.servo_rate_hz
        )),
        _ => None,
    }
}

/// The sampled loop of a planned grasp at the scenario's servo rate ([`sampled`]); `None` when
/// its plant cannot be built (a singular reduced mass matrix, a model that does not converge).
fn servo_report(
    scn: &Scenario,
    hand: &crate::hand::HandModel,
    object: &setup::Object,
    plan: &setup::PlannedGrasp,
) -> Option<crate::report::ServoReport> {
    let M_Q = object_inertia(object, scn.mass, &plan.reference_O);
    let sticking = !matches!(scn.contact, ContactModel::Frictionless);
    let sampled::PlannedLoop {
        plant,
        K_theta: K,
        damping: D,
    } = sampled::planned(hand, plan, &scn.X_HO, sticking, &M_Q)?;
    let hz = scn.control.servo_rate_hz;
    let continuous_stable = crate::numeric::eigenvalues(&plant.continuous_loop(&K))
        .is_some_and(|ev| ev.iter().all(|z| z.re < 0.0));
    let (rho, limit) = if continuous_stable {
        sampled::limit(&plant, &K, &D, 1.0 / hz, sampled::Damping::Modal)
    } else {
        (plant.spectral_radius(&K, 1.0 / hz), None)
    };
    rho.is_finite().then_some(crate::report::ServoReport {
        servo_rate_hz: hz,
        spectral_radius: rho,
        stable: rho < 1.0,
        continuous_stable,
        stiffness_limit: limit,
    })
}

/// The report of a grasp whose synthesis found no equilibrium: only its label and the failure
/// (with the certificate).
fn infeasible_grasp(label: &str, why: &InfeasibleGrasp) -> GraspReport {
    GraspReport {
        label: label.to_string(),
        contacts: Vec::new(),
        force_closure: ClosureReport {
            verdict: "unknown".into(),
            margin: None,
            epsilon: None,
        },
        springs: Vec::new(),
        predicted: PredictedReport {
            reference_O: [0.0; 3],
            K: Vec::new(),
            Ks: Vec::new(),
            Kp: Vec::new(),
            K_finger: Vec::new(),
            eigenvalues: Vec::new(),
            thesis_eigenvalues: Vec::new(),
            compliance_center_O: None,
            desired_fit: None,
            target: None,
            servo: None,
        },
        measured: None,
        comparison: None,
        stability: None,
        slip: Vec::new(),
        disturbance: Vec::new(),
        failures: vec![format!("infeasible: {why}")],
        servo_limit: None,
        execution_failure: None,
        insertion: None,
    }
}

/// Periods of the slowest mode a released object is observed for, at least.
const SETTLE_PERIODS: f64 = 8.0;
/// Longest automatic observation of a released object, s.
const MAX_OBSERVE_S: f64 = crate::scenario::MAX_OBSERVE_S;

/// The period of the slowest vibration mode of the rigid object (mass `m`, `object`'s inertia)
/// on the grasp stiffness `K` about `q` (O axes), over `axes`: `2π/ω_min` with
/// `K x = ω² M x`, `M` the object's spatial inertia about `q`. `None` when K is not positive
/// definite on those axes (no oscillation to wait for).
fn slowest_period(
    K: &Matrix6<f64>,
    object: &setup::Object,
    m: f64,
    q: &nalgebra::Point3<f64>,
    axes: &[usize],
) -> Option<f64> {
    let modes = crate::stiffness::modes::modes(K, &object_inertia(object, m, q), axes).ok()?;
    let w2 = modes.first()?.mu;
    (w2.is_finite() && w2 > 0.0).then(|| 2.0 * std::f64::consts::PI / w2.sqrt())
}

/// The spatial inertia of the object (mass `m`, `object`'s shape) about `q`, in O axes
/// ([`crate::stiffness::modes::spatial_inertia`]).
fn object_inertia(object: &setup::Object, m: f64, q: &nalgebra::Point3<f64>) -> Matrix6<f64> {
    let i_com = object.unit_inertia * (m / object.volume);
    crate::stiffness::modes::spatial_inertia(m, &object.com, &i_com, q)
}

/// Why a slip onset may be off: a ramp reaching the predicted onset `p` (N) at `rate` (N/s)
/// within three periods of the object's slowest translational mode on the grasp (mass `m`,
/// the translational block of K) is not quasi-static, which Ch. 4 assumes. Empty otherwise.
fn ramp_hint(K: &Matrix6<f64>, m: f64, p: f64, rate: f64) -> String {
    let kt = K.fixed_view::<3, 3>(0, 0).into_owned();
    let kmin = nalgebra::SymmetricEigen::new((kt + kt.transpose()) * 0.5)
        .eigenvalues
        .min();
    if !(kmin > 0.0 && m > 0.0 && rate > 0.0) {
        return String::new();
    }
    let period = 2.0 * std::f64::consts::PI * (m / kmin).sqrt();
    let periods = p / rate / period;
    // 50 N/s on the cube (1.1 periods) still measures the onset within 2%, 100 N/s (0.5) not.
    if periods < 3.0 {
        format!(
            "; the ramp reaches it in {:.3} s, {periods:.1} periods of the slowest translational mode ({:.1} Hz): not quasi-static, lower rate_n_per_s",
            p / rate,
            1.0 / period
        )
    } else {
        String::new()
    }
}

fn rz_sign(K: &Matrix6<f64>, expect: SignExpectation) -> Option<String> {
    let k = K[(5, 5)];
    match expect {
        SignExpectation::Any => None,
        SignExpectation::Positive if k > 0.0 => None,
        SignExpectation::Negative if k < 0.0 => None,
        s => Some(format!(
            "expected a {s:?} rotational stiffness K[rz][rz], measured {k:.4e} N·m/rad"
        )),
    }
}

/// Results of simulating one grasp.
pub struct SimResult {
    /// Measured K per amplitude pair.
    pub K_measured: Vec<Matrix6<f64>>,
    /// Amplitude pairs.
    pub amplitudes: Vec<(f64, f64)>,
    /// Hysteresis.
    pub hysteresis: f64,
    /// Full model K at the settled equilibrium.
    pub K_full: Matrix6<f64>,
    /// Physics steps.
    pub steps: u64,
    /// Stability protocol results.
    pub stability: Option<StabilityReport>,
    /// Slip protocol result.
    pub slip: Vec<SlipReport>,
    /// Disturbance responses.
    pub disturbance: Vec<DisturbanceReport>,
    /// The servo-limit protocol.
    pub servo_limit: Option<crate::report::ServoLimitReport>,
    /// The insertion protocol.
    pub insertion: Option<InsertionReport>,
}

#[cfg(test)]
mod tests;
