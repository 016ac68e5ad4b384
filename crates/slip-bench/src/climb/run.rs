//! One closed-loop climbing run: simulator + adapter + controller, the events, the per-tick
//! record and the summary statistics.

// Monogram names (`f_C`), docs/conventions.md.
#![allow(non_snake_case)]

use std::time::Instant;

use anyhow::{Context, anyhow};
use centroidal_planner::{PlanStatus, PlannerSettings};
use climb_control::{
    BodySettings, ClimbController, ClimbSettings, ControllerMode, InfeasibleStep, Stage, StepPhase,
    TipGate,
};
use climb_core::filter::{SecondOrderLowPass, SecondOrderSettings};
use climb_sim::{MagnetLaw, SimSettings, Simulator, SolveStatus};
use contact_estimator::ContactParameters;
use indicatif::ProgressBar;
use nalgebra::Vector2;
use wbc_qp::{QpWeights, TickStatus, WbcSettings};

use super::adapter::ClimbAdapter;
use super::scenario::{
    BodyChoice, ContactSpec, MagnetChoice, RollYieldSpec, Scenario, SeatingSpec, ShortenSpec,
    TrueFrom,
};

/// Slip threshold of the statistics (the estimator's and the paper's), m/s.
pub const SLIP_THRESHOLD: f64 = 0.005;

/// Everything a run needs besides the scenario.
#[derive(Debug, Clone)]
pub struct RunConfig {
    /// Controller mode.
    pub mode: ControllerMode,
    /// Number of steps.
    pub steps: usize,
    /// Seed of the simulator's sensor noise.
    pub seed: u64,
    /// True parameters per foot (spec order), after command-line overrides.
    pub true_contact: Vec<ContactSpec>,
    /// Assumed parameters for every foot (command-line override), if any.
    pub assumed_override: Option<ContactSpec>,
    /// When `true_contact` takes effect (the scenario's `[contact] true_from`, or the
    /// command line's).
    pub true_from: TrueFrom,
}

/// One foot's state in one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootSample {
    /// In the controller's contact set.
    pub stance: bool,
    /// Commanded magnet.
    pub magnet_on: bool,
    /// The simulator's contact flag.
    pub in_contact: bool,
    /// Rim points of the pad carrying load (the simulator's ground truth).
    pub active_points: usize,
    /// The whole-body QP's reaction wrench `F_r` (foot frame, `[N; N m]`), if any.
    pub planned_reaction: Option<[f64; 6]>,
    /// Gap of the pad centre to its panel, m (`inf` off every panel).
    pub gap: f64,
    /// True tangential pad speed (ground truth), m/s.
    pub slip_speed: f64,
    /// True sliding speed of the pad's touching rim points (ground truth,
    /// `climb_sim::FootSensor::sliding_speed`), m/s.
    pub sliding_speed: f64,
    /// The estimator's filtered pad speed, m/s.
    pub speed_estimate: f64,
    /// Slippage rate.
    pub alpha_s: f64,
    /// The estimator's slip flag.
    pub slipping: bool,
    /// Measured force in `C`, N.
    pub f_C: [f64; 3],
    /// Measured F/T torque at the pad centre, foot frame, N m.
    pub tau_F: [f64; 3],
    /// The pad's measured spin about its normal (`omega_C.z`), rad/s.
    pub spin: f64,
    /// Kalman-like estimate.
    pub kalman: ContactParameters,
    /// Whether the Kalman estimate was ever updated.
    pub ever_estimated: bool,
    /// Least-squares estimate.
    pub least_squares: Option<ContactParameters>,
    /// Steady-slide `mu` estimate.
    pub mu_only: Option<f64>,
    /// Believed parameters.
    pub believed: ContactParameters,
    /// Adapted weights `(tangential, normal)`.
    pub weights: Option<(f64, f64)>,
}

/// One tick.
#[derive(Debug, Clone, PartialEq)]
pub struct TickSample {
    /// Time since the start, s.
    pub t: f64,
    /// Step index.
    pub step: Option<usize>,
    /// Phase.
    pub phase: Option<StepPhase>,
    /// Moving foot.
    pub moving: Option<usize>,
    /// CoM reference (planned) and measured, m (`W`).
    pub com_ref: [f64; 3],
    /// Measured CoM, m.
    pub com: [f64; 3],
    /// The step's CoM goal, m.
    pub com_goal: [f64; 3],
    /// Base position, m.
    pub base: [f64; 3],
    /// The step's goal base position, m.
    pub base_goal: [f64; 3],
    /// True configuration (for the replay), `nq`.
    pub q: Vec<f64>,
    /// Per foot.
    pub feet: Vec<FootSample>,
    /// A re-plan happened this tick.
    pub replanned: bool,
    /// The whole-body controller's outcome (`None` with the PD hold).
    pub body_status: Option<TickStatus>,
    /// Gauss-Seidel sweeps of the simulator's contact solve of this tick (0 without contact).
    pub solver_sweeps: usize,
    /// Whether that solve stopped at its sweep cap (`SolveStatus::MaxIterations`).
    pub solver_capped: bool,
}

/// A run's event.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// Time, s.
    pub t: f64,
    /// `contact-loss`, `fall`, `step-completed`, `replan`, `accepted-estimate`,
    /// `plan-infeasible`, `pre-swing-outside`, `step-shortened`, `goal-not-converged`,
    /// `early-touchdown`.
    pub kind: &'static str,
    /// Foot name, if any.
    pub foot: Option<String>,
    /// Free text.
    pub detail: String,
}

/// Per-foot summary.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FootStats {
    /// Largest true slip speed in stance, m/s.
    pub max_slip_speed: f64,
    /// Largest slip speed as the paper's slip detector sees it (eq. 26: the pad velocity
    /// through a low-pass), m/s: the true tangential pad velocity (contact frame `C`) through
    /// the authors' 30 Hz, `zeta = 0.9` second-order filter
    /// (`climb_core::filter::SecondOrderSettings::default`), restarted whenever the pad
    /// leaves the contact set or its panel. Taken from the first step on, over the stance
    /// feet, without the moving foot in its own pre- and post-swing transitions (the pad is
    /// being released or seated there), as the `wbc-qp` step test counts its stance pads.
    /// This is the figure the slip threshold applies to (docs/climbing.md section 10).
    pub max_filtered_slip_speed: f64,
    /// Distance slid in stance above the threshold, m.
    pub slip_distance: f64,
    /// Time slipping in stance above the threshold, s.
    pub slip_time: f64,
    /// Largest true sliding speed of the touching rim points in stance, m/s
    /// (`climb_sim::FootSensor::sliding_speed`: sees spin, not rocking or rolling).
    pub max_sliding_speed: f64,
    /// Distance the touching rim points slid in stance above the threshold (the integral of
    /// the sliding speed), m.
    pub sliding_distance: f64,
}

/// The outcome of one run.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// Mode.
    pub mode: ControllerMode,
    /// Foot names (spec order).
    pub feet: Vec<String>,
    /// Joint names in `q` order after the base (`nq - 7`).
    pub joints: Vec<String>,
    /// True parameters (spec order).
    pub true_contact: Vec<ContactSpec>,
    /// Time from which each foot has `true_contact` (s; 0 from the start). Before it the
    /// foot has `true_before` (`TrueFrom::FirstStep`; infinite for a foot that never stepped).
    pub true_since: Vec<f64>,
    /// The true parameters of a foot before `true_since` (the scenario's `true_default`).
    pub true_before: ContactSpec,
    /// Per tick.
    pub ticks: Vec<TickSample>,
    /// Events.
    pub events: Vec<Event>,
    /// Steps planned.
    pub steps_planned: usize,
    /// Steps completed (post-swing ended with the moving pad in contact, no loss, no fall).
    pub steps_completed: usize,
    /// Contact losses `(foot, time)`.
    pub contact_loss: Vec<(String, f64)>,
    /// Whether the robot fell.
    pub fell: bool,
    /// Per-foot statistics.
    pub stats: Vec<FootStats>,
    /// Ticks whose whole-body QP solution let a stance pad accelerate by more than
    /// `WbcSettings::max_contact_acceleration` (`TickStatus::ContactsNotHeld`; the torques were
    /// applied, best effort).
    pub contacts_not_held_ticks: usize,
    /// Ticks on the whole-body controller's safe fallback command (`TickStatus::Fallback`).
    pub fallback_ticks: usize,
    /// Swings ended by early touchdown.
    pub early_touchdowns: usize,
    /// Ticks whose contact solve in the simulator stopped at its sweep cap.
    pub solver_capped_ticks: usize,
    /// Simulated time, s.
    pub sim_time: f64,
    /// Wall time, s.
    pub wall_time: f64,
}

impl RunResult {
    /// Foot `k`'s true parameters at time `t` (s).
    #[must_use]
    pub fn true_at(&self, k: usize, t: f64) -> ContactSpec {
        if t < self.true_since[k] {
            self.true_before
        } else {
            self.true_contact[k]
        }
    }
}

/// Whether a pad with this gap (m, `inf` over no panel) is off its panel.
fn off_panel(gap: f64, distance: f64) -> bool {
    gap.is_nan() || gap > distance
}

/// Runs one controller on the scenario.
///
/// # Errors
/// Simulator or controller construction errors, a controller error during the run, a
/// diverged simulation.
pub fn run(scenario: &Scenario, cfg: &RunConfig, bar: &ProgressBar) -> anyhow::Result<RunResult> {
    let spec = scenario.spec.clone();
    let model = scenario.model.clone();
    let f = &scenario.file;
    let sim_settings = SimSettings {
        seed: cfg.seed,
        noise: f.sim.noise.to_sensor_noise(),
        passive_stiffness: f.robot.passive_stiffness,
        pad_yaw_stiffness: f.robot.pad_yaw_stiffness,
        rim_points: f.sim.rim_points,
        pad_radius: f.sim.pad_radius,
        rim_phase: f.sim.rim_phase,
        magnet: match f.sim.magnet {
            MagnetChoice::Decaying => MagnetLaw::default(),
            MagnetChoice::Constant => MagnetLaw::constant(),
        },
        midpoint_contacts: f.sim.midpoint_contacts,
        ..SimSettings::default()
    };
    let mut sim = Simulator::new(
        model.clone(),
        spec.clone(),
        scenario.scene.clone(),
        sim_settings,
    )
    .context("building the simulator")?;
    // The feet's true parameters, or with `TrueFrom::FirstStep` the default until each foot's
    // first step (`pending`).
    let mut pending: Vec<Option<ContactSpec>> = vec![None; cfg.true_contact.len()];
    for (k, &c) in cfg.true_contact.iter().enumerate() {
        let now = match cfg.true_from {
            TrueFrom::Start => c,
            TrueFrom::FirstStep if c == f.contact.true_default => c,
            TrueFrom::FirstStep => {
                pending[k] = Some(c);
                f.contact.true_default
            }
        };
        sim.set_foot_params(k, now.mu, now.f_m)
            .with_context(|| format!("true contact of foot {}", spec.feet[k].name))?;
    }
    let assumed = |c: ContactSpec| ContactParameters {
        mu: c.mu,
        f_m: c.f_m,
    };
    let mut settings = ClimbSettings {
        mode: cfg.mode,
        script: f.motion.clone(),
        steps: cfg.steps,
        assumed: assumed(cfg.assumed_override.unwrap_or(f.contact.assumed)),
        steady_slide: f.controller.steady_slide,
        initial_hold: f.controller.initial_hold,
        body: match f.controller.body {
            BodyChoice::Wbc => BodySettings::Wbc(WbcSettings {
                passive_stiffness: f.robot.passive_stiffness,
                pad_yaw_stiffness: f.robot.pad_yaw_stiffness,
                pad_half_size: f.controller.cop_half_size,
                swing_leg_com: f.controller.swing_leg_com.into(),
                passive_limit_margin: f.controller.passive_limit_margin,
                swing_gimbal_feedforward: f.controller.swing_gimbal_feedforward,
                weights: QpWeights {
                    friction_normalised: f.controller.friction_normalised,
                    capacity_normalised: f.controller.capacity_normalised,
                    ..QpWeights::default()
                },
                ..WbcSettings::default()
            }),
            BodyChoice::JointPdHold => BodySettings::JointPdHold,
        },
        landing: f
            .controller
            .landing
            .map(|l| l.to_landing(f.controller.cop_half_size)),
        seating: f.controller.seating.map(SeatingSpec::to_seating),
        roll_yield: f.controller.roll_yield.map(RollYieldSpec::to_roll_yield),
        magnet_release: f.controller.magnet_release.into(),
        planner: PlannerSettings {
            alpha_max: f.controller.alpha_max,
            pre_swing: f.controller.pre_swing_check.into(),
            ..PlannerSettings::default()
        },
        infeasible_step: f
            .controller
            .shorten_infeasible
            .map_or(InfeasibleStep::Execute, ShortenSpec::to_policy),
        tip_gate: Some(TipGate {
            half_size: f.controller.cop_half_size,
            ..TipGate::default()
        }),
        goal_rule: f.controller.goal.into(),
        goal: climb_control::GoalSettings {
            limit_margin: f.controller.goal_limit_margin,
            ..climb_control::GoalSettings::default()
        },
        seating_alpha_gate: f.controller.seating_alpha_gate,
        ..ClimbSettings::default()
    };
    if cfg.assumed_override.is_none() {
        for (name, c) in &f.contact.assumed_feet {
            settings.assumed_feet.insert(name.clone(), assumed(*c));
        }
    }
    let controller = ClimbController::new(model.clone(), spec.clone(), settings)
        .map_err(|e| anyhow!("{}: controller settings: {e}", scenario.path.display()))?;
    // An upper bound: early touchdown shortens the steps; the run ends `tail` after them.
    let scripted = controller.scripted_duration();
    let total = scripted + f.sim.tail;
    let dt = sim.settings().dt;
    let n_ticks = (total / dt).round() as u64;
    let tail_ticks = (f.sim.tail / dt).round() as u64;
    let mut adapter = ClimbAdapter::new(controller);

    let feet: Vec<String> = spec.feet.iter().map(|x| x.name.clone()).collect();
    let mut joints = vec![String::new(); model.nq - 7];
    for j in &model.joints[1..] {
        if j.idx_q >= 7 && j.idx_q < model.nq {
            joints[j.idx_q - 7] = j.name.clone();
        }
    }
    let nf = feet.len();
    let mut result = RunResult {
        mode: cfg.mode,
        feet: feet.clone(),
        joints,
        true_contact: cfg.true_contact.clone(),
        true_since: pending
            .iter()
            .map(|p| if p.is_some() { f64::INFINITY } else { 0.0 })
            .collect(),
        true_before: f.contact.true_default,
        ticks: Vec::with_capacity(n_ticks as usize),
        events: Vec::new(),
        steps_planned: cfg.steps,
        steps_completed: 0,
        contact_loss: Vec::new(),
        fell: false,
        stats: vec![FootStats::default(); nf],
        contacts_not_held_ticks: 0,
        fallback_ticks: 0,
        early_touchdowns: 0,
        solver_capped_ticks: 0,
        sim_time: 0.0,
        wall_time: 0.0,
    };
    let t_start = sim.time();
    let wall = Instant::now();
    let mut done_ticks = 0;
    let mut early = false;
    let mut slip_filters =
        vec![
            SecondOrderLowPass::<Vector2<f64>>::try_new(SecondOrderSettings::default())
                .expect("the default filter settings are valid");
            nf
        ];
    bar.set_length(n_ticks);
    for _ in 0..n_ticks {
        if let Err(e) = sim.step_with(&mut adapter) {
            if let Some(ce) = adapter.error.take() {
                return Err(anyhow!(
                    "the controller failed at t = {:.3} s: {ce}",
                    sim.time()
                ));
            }
            // A diverged simulation is a fall of the model, reported as an error: it is not
            // a physical outcome.
            return Err(anyhow!(
                "the simulation failed at t = {:.3} s: {e}",
                sim.time()
            ));
        }
        bar.inc(1);
        let rep = adapter.controller.report();
        // The moving foot's true parameters from its first step on (`TrueFrom::FirstStep`):
        // set before the next tick, the first of its full support after the planning tick.
        if let Some((k, c)) = rep
            .moving_foot
            .and_then(|k| Some((k, pending.get_mut(k)?.take()?)))
        {
            sim.set_foot_params(k, c.mu, c.f_m)
                .with_context(|| format!("true contact of foot {}", spec.feet[k].name))?;
            result.true_since[k] = sim.time();
            result.events.push(Event {
                t: sim.time(),
                kind: "true-contact",
                foot: Some(feet[k].clone()),
                detail: format!("mu {}, f_m {} N from its first step", c.mu, c.f_m),
            });
        }
        let (solver_sweeps, solver_capped) = match sim.last_solve() {
            SolveStatus::Empty => (0, false),
            SolveStatus::Converged { iterations } => (iterations, false),
            SolveStatus::MaxIterations { iterations, .. } => (iterations, true),
        };
        result.solver_capped_ticks += usize::from(solver_capped);
        let sensors = sim.sensors();
        let t = (sensors.step as f64) * dt;
        // An event of the step's moving foot at this tick.
        let moving_event = |kind: &'static str, detail: String| Event {
            t,
            kind,
            foot: rep.moving_foot.map(|k| feet[k].clone()),
            detail,
        };
        // A step finished this tick (the report's moving foot is already the next step's):
        // how long it waited for its pad to seat, and completed if the pad touches its panel.
        if let Some(i) = rep.completed_step {
            let m = f.motion.sequence[i % f.motion.sequence.len()].clone();
            if rep.seating_wait > 0.0 {
                result.events.push(Event {
                    t,
                    kind: if rep.ended_unseated {
                        "unseated"
                    } else {
                        "seated"
                    },
                    foot: Some(m.clone()),
                    detail: format!(
                        "step {i}: waited {:.3} s for the pad to lie flat",
                        rep.seating_wait
                    ),
                });
            }
            let k = spec.foot(&m).unwrap_or(0);
            if sensors.feet[k].in_contact {
                result.steps_completed += 1;
                result.events.push(Event {
                    t,
                    kind: "step-completed",
                    foot: Some(m),
                    detail: format!("step {i}"),
                });
            }
        }
        if rep.touched_down_early && !early {
            result.early_touchdowns += 1;
            result.events.push(moving_event(
                "early-touchdown",
                format!("step {}", rep.step.unwrap_or(0)),
            ));
        }
        early = rep.touched_down_early;
        match rep.body_status {
            Some(TickStatus::ContactsNotHeld { .. }) => result.contacts_not_held_ticks += 1,
            Some(TickStatus::Fallback(_)) => result.fallback_ticks += 1,
            _ => {}
        }
        if rep.planned && rep.step_scale < 1.0 {
            result.events.push(moving_event(
                "step-shortened",
                format!(
                    "step {}: {:.3} of the script's step",
                    rep.step.unwrap_or(0),
                    rep.step_scale
                ),
            ));
        }
        // A step's plan that the planner reports infeasible (the loop follows it, as the
        // authors do): the cause of most failures on the column.
        if rep.planned {
            let detail = match rep.plan_status {
                Some(PlanStatus::Infeasible(i)) => Some(format!(
                    "step {}: {} {:.1} N in {:?}",
                    rep.step.unwrap_or(0),
                    feet.get(i.foot).map_or("?", String::as_str),
                    i.violation,
                    i.phase
                )),
                None => Some(format!(
                    "step {}: the planner failed",
                    rep.step.unwrap_or(0)
                )),
                Some(PlanStatus::Solved) => None,
            };
            if let Some(detail) = detail {
                result.events.push(moving_event("plan-infeasible", detail));
            }
            // The pre-swing phase, which the paper's QP does not constrain (section 5).
            if let Some(m) = rep.pre_swing_margin.filter(|&m| m < 0.0) {
                result.events.push(moving_event(
                    "pre-swing-outside",
                    format!(
                        "step {}: a planned force leaves its pyramid by {:.1} N in the pre-swing",
                        rep.step.unwrap_or(0),
                        -m
                    ),
                ));
            }
        }
        // A goal configuration the IK did not reach: the controller reports whether the step
        // uses it anyway (the body-shift rule, unless the solve failed numerically) or the
        // feet-centroid goals.
        if let Some(g) = rep.goal.filter(|g| rep.planned && !g.usable()) {
            result.events.push(moving_event(
                "goal-not-converged",
                format!(
                    "step {}: feet {:.2e} m / {:.2e} rad off after {} iterations{}",
                    rep.step.unwrap_or(0),
                    g.position_error,
                    g.orientation_error,
                    g.iterations,
                    if g.numerical_failure {
                        "; numerical failure: feet-centroid rule"
                    } else if rep.goal_used {
                        "; used as it is"
                    } else {
                        ": feet-centroid rule"
                    }
                ),
            ));
        }
        if let Some(r) = rep.replan {
            result.events.push(Event {
                t,
                kind: "replan",
                foot: None,
                detail: format!("{r:?}"),
            });
        }
        let mut sample = TickSample {
            t,
            step: rep.step.filter(|_| rep.stage == Stage::Stepping),
            phase: rep.phase,
            moving: rep.moving_foot,
            com_ref: rep.com_reference[0].into(),
            com: rep.com.into(),
            com_goal: rep.com_goal.into(),
            base: [sensors.q[0], sensors.q[1], sensors.q[2]],
            base_goal: rep.base_goal.into(),
            q: sim.q().iter().copied().collect(),
            feet: Vec::with_capacity(nf),
            replanned: rep.replan.is_some(),
            body_status: rep.body_status,
            solver_sweeps,
            solver_capped,
        };
        let mut lost = None;
        for k in 0..nf {
            let fr = &rep.feet[k];
            let s = &sensors.feet[k];
            let speed = s.slip_velocity_C.norm();
            let filtered = if fr.stance && s.in_contact {
                slip_filters[k]
                    .update(s.slip_velocity_C)
                    .map_or(speed, |v| v.norm())
            } else {
                slip_filters[k].reset();
                0.0
            };
            let transition = rep.moving_foot == Some(k)
                && matches!(rep.phase, Some(StepPhase::PreSwing | StepPhase::PostSwing));
            // From the first step on, as the events: in the hold the pads seat.
            let touching = fr.stance && s.in_contact && rep.stage != Stage::Settling;
            if touching {
                let st = &mut result.stats[k];
                st.max_slip_speed = st.max_slip_speed.max(speed);
                if !transition {
                    st.max_filtered_slip_speed = st.max_filtered_slip_speed.max(filtered);
                }
                if speed > SLIP_THRESHOLD {
                    st.slip_distance += speed * dt;
                    st.slip_time += dt;
                }
                st.max_sliding_speed = st.max_sliding_speed.max(s.sliding_speed);
                if s.sliding_speed > SLIP_THRESHOLD {
                    st.sliding_distance += s.sliding_speed * dt;
                }
            }
            if fr.accepted {
                result.events.push(Event {
                    t,
                    kind: "accepted-estimate",
                    foot: Some(feet[k].clone()),
                    detail: format!("mu {:.4}, f_m {:.2} N", fr.believed.mu, fr.believed.f_m),
                });
            }
            // Should be in stance: in the contact set, and not the moving foot landing in
            // its post-swing transition.
            let landing = rep.moving_foot == Some(k) && rep.phase == Some(StepPhase::PostSwing);
            let climbing = rep.stage != Stage::Settling;
            if climbing
                && fr.stance
                && !landing
                && off_panel(s.gap, f.sim.contact_loss_distance)
                && lost.is_none()
            {
                lost = Some(k);
            }
            sample.feet.push(FootSample {
                stance: fr.stance,
                magnet_on: fr.magnet_on,
                in_contact: s.in_contact,
                active_points: s.active_points,
                planned_reaction: fr.planned_reaction,
                gap: s.gap,
                slip_speed: speed,
                sliding_speed: s.sliding_speed,
                speed_estimate: fr.speed,
                alpha_s: fr.alpha_s,
                slipping: fr.slipping,
                f_C: fr.measurement.f_C.into(),
                tau_F: s.wrench_F.angular.into(),
                spin: fr.measurement.omega_C.z,
                kalman: fr.kalman,
                ever_estimated: fr.ever_estimated,
                least_squares: fr.least_squares,
                mu_only: fr.mu_only,
                believed: fr.believed,
                weights: fr.weights.map(|w| (w.tangential, w.normal)),
            });
        }
        result.ticks.push(sample);
        if let Some(k) = lost {
            result.contact_loss.push((feet[k].clone(), t));
            result.events.push(Event {
                t,
                kind: "contact-loss",
                foot: Some(feet[k].clone()),
                detail: format!(
                    "gap {:.4} m > {} m while in stance",
                    sensors.feet[k].gap, f.sim.contact_loss_distance
                ),
            });
        }
        let base = nalgebra::Vector3::new(sensors.q[0], sensors.q[1], sensors.q[2]);
        // Distance to each panel's rectangle, not to its plane within the rectangle's prism:
        // on the column the base stands above the edge between two faces, outside both prisms.
        let near = sim
            .scene()
            .panels
            .iter()
            .any(|p| p.distance(&base) <= f.sim.fall_distance);
        // During the initial hold the pads may still be seating (a scene start pose that is
        // not seated): losses and detachment count from the first step on.
        let all_lost = rep.stage != Stage::Settling
            && sensors
                .feet
                .iter()
                .all(|s| off_panel(s.gap, f.sim.contact_loss_distance));
        if !near || all_lost {
            result.fell = true;
            result.events.push(Event {
                t,
                kind: "fall",
                foot: None,
                detail: if all_lost {
                    "every pad left its panel".into()
                } else {
                    format!(
                        "the base is farther than {} m from every panel",
                        f.sim.fall_distance
                    )
                },
            });
        }
        if lost.is_some() || result.fell {
            break;
        }
        if rep.stage == Stage::Done {
            done_ticks += 1;
            if done_ticks > tail_ticks {
                break;
            }
        }
    }
    result.sim_time = sim.time() - t_start;
    result.wall_time = wall.elapsed().as_secs_f64();
    Ok(result)
}
