//! The step problem: what the planner is given (section 3, "given the current configuration and
//! the next desired contact location").
//!
//! [`StepProblem`] is the validated library type; [`StepInput`] is its JSON form (the format of
//! `slip-bench plan --input`, documented in `docs/step-input.md`), deserialised with serde and
//! `deny_unknown_fields` so that an unknown or missing key is an error naming the key.

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::PlannerError;

/// Durations of the three phases of Table 1, s.
///
/// The authors' state machine has four periods `[Tf, Tt1, Ts, Tt2]` (full support, pre-swing
/// transition, swing, post-swing transition); their planner maps them to
/// `T1 = Tf`, `T2 = Tt1 + Ts`, `T3 = Tt2` (PAPER-NOTES section 2.2), see
/// [`PhaseDurations::from_state_machine`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseDurations {
    /// `T1`: pre-swing (full support, all feet in contact), s.
    pub t1: f64,
    /// `T2`: swing (the swing foot off, its magnet off), s.
    pub t2: f64,
    /// `T3`: post-swing (all feet in contact, the swing foot at its new position), s.
    pub t3: f64,
}

impl PhaseDurations {
    /// The three durations `T1, T2, T3`, s.
    #[must_use]
    pub fn new(t1: f64, t2: f64, t3: f64) -> Self {
        Self { t1, t2, t3 }
    }

    /// The authors' time mapping from the four state-machine periods (PAPER-NOTES 2.2):
    /// `T1 = full_support`, `T2 = pre_swing_transition + swing`, `T3 = post_swing_transition`.
    ///
    /// ```
    /// # use centroidal_planner::PhaseDurations;
    /// let d = PhaseDurations::from_state_machine(0.25, 0.05, 0.25, 0.10);
    /// assert!((d.t2 - 0.30).abs() < 1e-15);
    /// ```
    #[must_use]
    pub fn from_state_machine(
        full_support: f64,
        pre_swing_transition: f64,
        swing: f64,
        post_swing_transition: f64,
    ) -> Self {
        Self::new(
            full_support,
            pre_swing_transition + swing,
            post_swing_transition,
        )
    }

    /// Total duration `T1 + T2 + T3`, s.
    #[must_use]
    pub fn total(&self) -> f64 {
        self.t1 + self.t2 + self.t3
    }

    /// The phase at time `t` (s from the start of the step): pre-swing on `[0, T1)`, swing on
    /// `[T1, T1 + T2)`, post-swing after.
    #[must_use]
    pub fn phase_at(&self, t: f64) -> crate::Phase {
        if t < self.t1 {
            crate::Phase::PreSwing
        } else if t < self.t1 + self.t2 {
            crate::Phase::Swing
        } else {
            crate::Phase::PostSwing
        }
    }
}

/// One foot of the contact set.
#[derive(Debug, Clone, PartialEq)]
#[allow(non_snake_case)] // monogram names p_WC, R_WC (docs/conventions.md)
pub struct FootContact {
    /// Foot name (for example `"AR"`), used in reports.
    pub name: String,
    /// `p_WC`: position of the pad centre (contact frame origin) in `W`, m.
    pub p_WC: Vector3<f64>,
    /// `R_WC`: orientation of the contact frame `C` in `W` (z along the surface normal, into
    /// the robot). Contact forces of this foot are expressed in `C`.
    pub R_WC: Matrix3<f64>,
    /// Friction coefficient `mu > 0` (eq. 6 uses `mu / sqrt(2)`).
    pub mu: f64,
    /// Magnetic adhesion force `f_m >= 0`, N, pulling along `-z_C` (vector `(0, 0, -f_m)` in
    /// `C`).
    pub f_m: f64,
}

/// A one-step climbing problem (section 3): contact set, swing foot, CoM boundary conditions
/// and phase durations. Build it with [`StepProblem::new`] or from JSON; call
/// [`StepProblem::validate`] (the planner does) before use.
#[derive(Debug, Clone, PartialEq)]
pub struct StepProblem {
    /// Robot mass `m > 0`, kg.
    pub mass: f64,
    /// Gravity vector `g` in `W`, m/s^2 (default `(0, 0, -9.81)`).
    pub gravity: Vector3<f64>,
    /// The feet, in any number (at least 2) and any placement (non-coplanar allowed).
    pub feet: Vec<FootContact>,
    /// Index into `feet` of the foot that swings in this step.
    pub swing_foot: usize,
    /// Displacement of the swing foot in `W`, m: it lands at `p_WC + swing_displacement` with
    /// the same orientation.
    pub swing_displacement: Vector3<f64>,
    /// `p_a`: CoM position at the start of the step, in `W`, m.
    pub com_initial: Vector3<f64>,
    /// CoM velocity at the start of the step, in `W`, m/s (zero in Table 1).
    pub com_initial_velocity: Vector3<f64>,
    /// `p_b`: CoM goal position, in `W`, m (reached with zero velocity).
    pub com_goal: Vector3<f64>,
    /// Phase durations `T1, T2, T3`.
    pub durations: PhaseDurations,
    /// `L_dot`: rate of change of the centroidal angular momentum, in `W`, N m (zero in the
    /// paper).
    pub angular_momentum_rate: Vector3<f64>,
}

/// Default gravity `(0, 0, -9.81)` m/s^2.
pub const DEFAULT_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

impl StepProblem {
    /// A problem with default gravity, zero initial velocity and zero `L_dot`.
    #[must_use]
    pub fn new(
        mass: f64,
        feet: Vec<FootContact>,
        swing_foot: usize,
        swing_displacement: Vector3<f64>,
        com_initial: Vector3<f64>,
        com_goal: Vector3<f64>,
        durations: PhaseDurations,
    ) -> Self {
        Self {
            mass,
            gravity: Vector3::from(DEFAULT_GRAVITY),
            feet,
            swing_foot,
            swing_displacement,
            com_initial,
            com_initial_velocity: Vector3::zeros(),
            com_goal,
            durations,
            angular_momentum_rate: Vector3::zeros(),
        }
    }

    /// Index (into [`StepProblem::feet`]) of the foot called `name`.
    ///
    /// # Errors
    /// [`PlannerError::UnknownFoot`] naming `name` and the problem's feet.
    pub fn foot_index(&self, name: &str) -> Result<usize, PlannerError> {
        self.feet
            .iter()
            .position(|f| f.name == name)
            .ok_or_else(|| PlannerError::UnknownFoot {
                name: name.to_owned(),
                known: self.foot_names(),
            })
    }

    /// Landing position of the swing foot, `p_WC + swing_displacement`, in `W`, m.
    #[must_use]
    pub fn swing_target(&self) -> Vector3<f64> {
        self.feet
            .get(self.swing_foot)
            .map_or(Vector3::zeros(), |f| f.p_WC)
            + self.swing_displacement
    }

    /// Checks every value: finite numbers, `mass > 0`, `mu > 0`, `f_m >= 0`, durations `> 0`,
    /// orthonormal `R_WC`, a valid swing foot, at least two feet, unique names.
    /// Allocates only to build an error.
    pub fn validate(&self) -> Result<(), PlannerError> {
        if self.quick_check() {
            return Ok(());
        }
        self.validate_detailed()
    }

    /// The common case in one pass: everything finite and in range (no error to build).
    fn quick_check(&self) -> bool {
        let d = &self.durations;
        let mut ok = self.mass > 0.0
            && self.mass.is_finite()
            && d.t1 > 0.0
            && d.t2 > 0.0
            && d.t3 > 0.0
            && (d.t1 + d.t2 + d.t3).is_finite()
            && self.feet.len() >= 2
            && self.swing_foot < self.feet.len();
        let mut sum = 0.0;
        for v in [
            &self.gravity,
            &self.swing_displacement,
            &self.com_initial,
            &self.com_initial_velocity,
            &self.com_goal,
            &self.angular_momentum_rate,
        ] {
            sum += v[0] + v[1] + v[2];
        }
        for (i, f) in self.feet.iter().enumerate() {
            sum += f.p_WC[0] + f.p_WC[1] + f.p_WC[2] + f.R_WC.sum();
            ok &= f.mu > 0.0 && f.mu.is_finite() && f.f_m >= 0.0 && f.f_m.is_finite();
            ok &= nearly_rotation(&f.R_WC);
            let name = f.name.as_bytes();
            ok &= !self.feet[..i].iter().any(|g| {
                let other = g.name.as_bytes();
                other.len() == name.len() && other.iter().zip(name).all(|(a, b)| a == b)
            });
        }
        ok && sum.is_finite()
    }

    fn validate_detailed(&self) -> Result<(), PlannerError> {
        fn finite(v: &[f64], what: impl FnOnce() -> String) -> Result<(), PlannerError> {
            if v.iter().all(|x| x.is_finite()) {
                Ok(())
            } else {
                Err(PlannerError::NonFinite { what: what() })
            }
        }
        finite(&[self.mass], || "mass".into())?;
        if self.mass <= 0.0 {
            return Err(PlannerError::InvalidParameter {
                name: "mass".into(),
                value: self.mass,
                reason: "must be > 0 kg",
            });
        }
        finite(self.gravity.as_slice(), || "gravity".into())?;
        finite(self.swing_displacement.as_slice(), || {
            "swing_displacement".into()
        })?;
        finite(self.com_initial.as_slice(), || "com_initial".into())?;
        finite(self.com_initial_velocity.as_slice(), || {
            "com_initial_velocity".into()
        })?;
        finite(self.com_goal.as_slice(), || "com_goal".into())?;
        finite(self.angular_momentum_rate.as_slice(), || {
            "angular_momentum_rate".into()
        })?;
        let d = &self.durations;
        for (name, v) in [
            ("durations[0]", d.t1),
            ("durations[1]", d.t2),
            ("durations[2]", d.t3),
        ] {
            finite(&[v], || name.into())?;
            if v <= 0.0 {
                return Err(PlannerError::InvalidParameter {
                    name: name.into(),
                    value: v,
                    reason: "phase durations must be > 0 s",
                });
            }
        }
        if self.feet.len() < 2 {
            return Err(PlannerError::TooFewFeet {
                got: self.feet.len(),
            });
        }
        for (i, f) in self.feet.iter().enumerate() {
            finite(f.p_WC.as_slice(), || format!("feet[{i}].position"))?;
            finite(f.R_WC.as_slice(), || format!("feet[{i}].orientation"))?;
            let e = orthonormality_error(&f.R_WC);
            if e > 1e-6 || f.R_WC.determinant() <= 0.0 {
                return Err(PlannerError::InvalidParameter {
                    name: format!("feet[{i}].orientation"),
                    value: e,
                    reason: "R_WC must be a rotation (orthonormal, det +1)",
                });
            }
            finite(&[f.mu], || format!("feet[{i}].mu"))?;
            if f.mu <= 0.0 {
                return Err(PlannerError::InvalidParameter {
                    name: format!("feet[{i}].mu"),
                    value: f.mu,
                    reason: "friction coefficient must be > 0",
                });
            }
            finite(&[f.f_m], || format!("feet[{i}].f_m"))?;
            if f.f_m < 0.0 {
                return Err(PlannerError::InvalidParameter {
                    name: format!("feet[{i}].f_m"),
                    value: f.f_m,
                    reason: "magnetic force must be >= 0 N",
                });
            }
            if self.feet[..i].iter().any(|g| g.name == f.name) {
                return Err(PlannerError::DuplicateFoot {
                    name: f.name.clone(),
                });
            }
        }
        if self.swing_foot >= self.feet.len() {
            return Err(PlannerError::UnknownSwingFoot {
                name: self.swing_foot.to_string(),
                known: self.foot_names(),
            });
        }
        Ok(())
    }

    fn foot_names(&self) -> String {
        self.feet
            .iter()
            .map(|f| f.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Reads, parses and validates a JSON step file (`docs/step-input.md`; any path type:
    /// `&str`, `String`, `&Path`, `PathBuf`).
    ///
    /// ```
    /// use centroidal_planner::{PlannerError, StepProblem};
    /// let e = StepProblem::from_file("no/such/step.json").unwrap_err();
    /// assert!(matches!(&e, PlannerError::Io { path, .. } if path == "no/such/step.json"));
    /// ```
    ///
    /// # Errors
    /// [`PlannerError::Io`] naming the path if the file cannot be read,
    /// [`PlannerError::Json`] prefixed with the path if it is not a valid step description,
    /// then as [`StepProblem::validate`].
    pub fn from_file(path: impl AsRef<std::path::Path>) -> Result<Self, PlannerError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| PlannerError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_json(&text).map_err(|e| match e {
            PlannerError::Json(m) => PlannerError::Json(format!("{}: {m}", path.display())),
            other => other,
        })
    }

    /// Parses and validates a JSON step description (see [`StepInput`]).
    ///
    /// # Errors
    /// [`PlannerError::Json`] for malformed JSON (serde names the key), then as
    /// [`StepProblem::validate`].
    pub fn from_json(text: &str) -> Result<Self, PlannerError> {
        let input: StepInput =
            serde_json::from_str(text).map_err(|e| PlannerError::Json(e.to_string()))?;
        Self::try_from(input)
    }

    /// The JSON form of this problem.
    #[must_use]
    pub fn to_input(&self) -> StepInput {
        StepInput {
            mass: self.mass,
            gravity: self.gravity.into(),
            feet: self
                .feet
                .iter()
                .map(|f| {
                    let q = UnitQuaternion::from_matrix(&f.R_WC);
                    FootInput {
                        name: f.name.clone(),
                        position: f.p_WC.into(),
                        orientation_xyzw: [q.i, q.j, q.k, q.w],
                        mu: f.mu,
                        f_m: f.f_m,
                    }
                })
                .collect(),
            swing_foot: self
                .feet
                .get(self.swing_foot)
                .map_or(String::new(), |f| f.name.clone()),
            swing_displacement: self.swing_displacement.into(),
            com_initial: self.com_initial.into(),
            com_initial_velocity: (self.com_initial_velocity != Vector3::zeros())
                .then(|| self.com_initial_velocity.into()),
            com_goal: self.com_goal.into(),
            durations: [self.durations.t1, self.durations.t2, self.durations.t3],
            angular_momentum_rate: self.angular_momentum_rate.into(),
        }
    }
}

/// Largest entry of `|R^T R - I|` (unrolled: this runs in every plan).
/// Quick sufficient test (the detailed check decides when it fails): the six entries of
/// `R^T R - I` have a sum of squares `<= 1e-12` (so each is `<= 1e-6`) and
/// `det R = c_2 . (c_0 x c_1) > 0`.
fn nearly_rotation(r: &Matrix3<f64>) -> bool {
    let c = |k: usize| [r[(0, k)], r[(1, k)], r[(2, k)]];
    let (a, b, c2) = (c(0), c(1), c(2));
    let dot = |u: &[f64; 3], v: &[f64; 3]| u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    let e = [
        dot(&a, &a) - 1.0,
        dot(&b, &b) - 1.0,
        dot(&c2, &c2) - 1.0,
        dot(&a, &b),
        dot(&a, &c2),
        dot(&b, &c2),
    ];
    let e2: f64 = e.iter().map(|v| v * v).sum();
    let cross = [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ];
    e2 <= 1e-12 && dot(&cross, &c2) > 0.0
}

fn orthonormality_error(r: &Matrix3<f64>) -> f64 {
    let (c0, c1, c2) = (r.column(0), r.column(1), r.column(2));
    let e = [
        c0.dot(&c0) - 1.0,
        c1.dot(&c1) - 1.0,
        c2.dot(&c2) - 1.0,
        c0.dot(&c1),
        c0.dot(&c2),
        c1.dot(&c2),
    ];
    e.iter().fold(0.0, |m: f64, v| m.max(v.abs()))
}

fn default_gravity() -> [f64; 3] {
    DEFAULT_GRAVITY
}

/// One foot in the JSON step description.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FootInput {
    /// Foot name, unique in the step.
    pub name: String,
    /// Pad centre in `W`, m.
    pub position: [f64; 3],
    /// Contact-frame orientation in `W` as a unit quaternion `(x, y, z, w)` (z along the
    /// surface normal, into the robot).
    pub orientation_xyzw: [f64; 4],
    /// Friction coefficient, `> 0`.
    pub mu: f64,
    /// Magnetic adhesion force, N, `>= 0`.
    pub f_m: f64,
}

/// The JSON step description (input of `slip-bench plan`, `docs/step-input.md`).
///
/// `gravity`, `angular_momentum_rate` and `com_initial_velocity` may be omitted (defaults
/// `(0, 0, -9.81)`, zero, zero); every other key is required and unknown keys are rejected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepInput {
    /// Robot mass, kg.
    pub mass: f64,
    /// Gravity in `W`, m/s^2.
    #[serde(default = "default_gravity")]
    pub gravity: [f64; 3],
    /// The contact set.
    pub feet: Vec<FootInput>,
    /// Name of the swing foot.
    pub swing_foot: String,
    /// Swing-foot displacement in `W`, m.
    pub swing_displacement: [f64; 3],
    /// Initial CoM `p_a` in `W`, m.
    pub com_initial: [f64; 3],
    /// Initial CoM velocity in `W`, m/s (optional extension, zero when omitted).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub com_initial_velocity: Option<[f64; 3]>,
    /// Goal CoM `p_b` in `W`, m.
    pub com_goal: [f64; 3],
    /// `[T1, T2, T3]`, s (Table 1).
    pub durations: [f64; 3],
    /// `L_dot` in `W`, N m.
    #[serde(default)]
    pub angular_momentum_rate: [f64; 3],
}

impl TryFrom<StepInput> for StepProblem {
    type Error = PlannerError;

    fn try_from(input: StepInput) -> Result<Self, PlannerError> {
        let mut feet = Vec::with_capacity(input.feet.len());
        for (i, f) in input.feet.iter().enumerate() {
            let [x, y, z, w] = f.orientation_xyzw;
            if ![x, y, z, w].iter().all(|v| v.is_finite()) {
                return Err(PlannerError::NonFinite {
                    what: format!("feet[{i}].orientation_xyzw"),
                });
            }
            let norm = (x * x + y * y + z * z + w * w).sqrt();
            if (norm - 1.0).abs() > 1e-6 {
                return Err(PlannerError::InvalidParameter {
                    name: format!("feet[{i}].orientation_xyzw"),
                    value: norm,
                    reason: "quaternion must have unit norm (within 1e-6)",
                });
            }
            let q = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z));
            feet.push(FootContact {
                name: f.name.clone(),
                p_WC: Vector3::from(f.position),
                R_WC: q.to_rotation_matrix().into_inner(),
                mu: f.mu,
                f_m: f.f_m,
            });
        }
        let swing_foot = feet
            .iter()
            .position(|f| f.name == input.swing_foot)
            .ok_or_else(|| PlannerError::UnknownSwingFoot {
                name: input.swing_foot.clone(),
                known: input
                    .feet
                    .iter()
                    .map(|f| f.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })?;
        let problem = StepProblem {
            mass: input.mass,
            gravity: Vector3::from(input.gravity),
            feet,
            swing_foot,
            swing_displacement: Vector3::from(input.swing_displacement),
            com_initial: Vector3::from(input.com_initial),
            com_initial_velocity: Vector3::from(input.com_initial_velocity.unwrap_or([0.0; 3])),
            com_goal: Vector3::from(input.com_goal),
            durations: PhaseDurations::new(
                input.durations[0],
                input.durations[1],
                input.durations[2],
            ),
            angular_momentum_rate: Vector3::from(input.angular_momentum_rate),
        };
        problem.validate()?;
        Ok(problem)
    }
}
