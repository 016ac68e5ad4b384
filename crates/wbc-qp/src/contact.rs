//! Per-foot contact input of one tick and the per-foot QP weights after the phase blends and
//! the slip adaptation of eq. 25.

// `!(x > y)` is used on purpose: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::error::WbcError;
use crate::settings::{AdaptationRule, QpWeights, WbcSettings};

/// What the controller believes about one foot this tick (spec foot order). The phase machine
/// ([`crate::StepTimer::write_contacts`]) fills `stance`, `magnet_on`, `blend` and
/// `load_sharing`; the loop fills the believed `mu`, `f_m` and the slippage rate `alpha_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootContact {
    /// The pad is in the contact set: its wrench `F_r` is a QP variable and its pad is held by
    /// the first task of the hierarchy. `false` for the swing foot.
    pub stance: bool,
    /// Believed friction coefficient (>= 0).
    pub mu: f64,
    /// Believed magnet pull when the magnet is on, N (>= 0), along `-z_F`.
    pub f_m: f64,
    /// Believed magnet state: when off, `F_m = 0` for this foot.
    pub magnet_on: bool,
    /// Contact blend in `[0, 1]`: `1` in contact, `0` released (end of the pre-swing
    /// transition). Interpolates the maximum normal force and the normal weights
    /// ([`QpWeights::rf_normal`], [`QpWeights::xddot`] and their `_released` values).
    pub blend: f64,
    /// Slippage rate `alpha_s >= 1` of section 5.1 (1 when not slipping).
    pub alpha_s: f64,
    /// The foot takes load off a slipping foot (eq. 25's inverse weights). `false` for the
    /// moving foot during its transitions.
    pub load_sharing: bool,
}

impl FootContact {
    /// A firm stance foot with the given belief: magnet on, full contact, not slipping.
    #[must_use]
    pub fn stance(mu: f64, f_m: f64) -> Self {
        Self {
            stance: true,
            mu,
            f_m,
            magnet_on: true,
            blend: 1.0,
            alpha_s: 1.0,
            load_sharing: true,
        }
    }

    /// Checks the values of foot `k`.
    ///
    /// # Errors
    /// [`WbcError::InvalidParameter`] naming `contacts[k].field`.
    pub fn validate(&self, k: usize) -> Result<(), WbcError> {
        // The name is formatted only on failure: the tick must not allocate.
        let bad = |field: &str, value: f64, reason: &'static str| WbcError::InvalidParameter {
            name: format!("contacts[{k}].{field}"),
            value,
            reason,
        };
        if !(self.mu.is_finite() && self.mu >= 0.0) {
            return Err(bad(
                "mu",
                self.mu,
                "friction coefficient must be finite and >= 0",
            ));
        }
        if !(self.f_m.is_finite() && self.f_m >= 0.0) {
            return Err(bad(
                "f_m",
                self.f_m,
                "magnet pull must be finite and >= 0 N",
            ));
        }
        if !(self.blend.is_finite() && (0.0..=1.0).contains(&self.blend)) {
            return Err(bad("blend", self.blend, "contact blend must lie in [0, 1]"));
        }
        if !(self.alpha_s.is_finite() && self.alpha_s >= 1.0) {
            return Err(bad(
                "alpha_s",
                self.alpha_s,
                "slippage rate must be finite and >= 1",
            ));
        }
        Ok(())
    }

    /// The believed magnet pull actually applied, N (`f_m` when on, else 0).
    #[must_use]
    pub fn pull(&self) -> f64 {
        if self.magnet_on { self.f_m } else { 0.0 }
    }

    /// Maximum net normal reaction `F_r,z = F_c,z - f_m` for this blend, N (see
    /// `docs/wbc.md`, "maximum normal force").
    #[must_use]
    pub fn max_normal_force(&self, settings: &WbcSettings) -> f64 {
        lerp(
            settings.max_normal_force_released,
            settings.max_normal_force,
            self.blend,
        )
    }
}

/// Diagonal QP weights of one stance pad, foot frame, `[linear; angular]` order.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FootWeights {
    /// `W_f` on `F_r` (`[f_x, f_y, f_z, tau_x, tau_y, tau_z]`).
    pub w_f: [f64; 6],
    /// `W_x` on the contact acceleration `xdd_c`.
    pub w_x: [f64; 6],
}

/// Capacity-normalised tangential weights ([`QpWeights::capacity_normalised`], ours): for
/// every stance foot `k`, `W_f,xy <- W_f,xy (c_mean / c_k)^2` with the friction capacity
/// `c_k = mu_k max(F_c,z, floor)`, N, and `c_mean` the mean of the stance feet's capacities.
/// `F_c,z = normal_reaction[k] + pull` is the foot's contact normal force (foot frame `z`, N):
/// its net normal reaction `F_r,z` from the previous tick plus this tick's believed pull
/// ([`FootContact::pull`]). The ratio is capped
/// at 100 (a foot of `mu = 0`); with every stance capacity 0 nothing changes. Applied to the
/// output of [`foot_weights`]: the scalings commute.
///
/// Why (docs/climbing.md section 11): the minimum-norm cost of the paper spreads the
/// tangential load without regard to how much friction each pad has left, and on the slope
/// the upper pads, pulled in tension, sat at 96-100 % of their cone when a touchdown jolted
/// them.
///
/// # Panics
/// If the three slices differ in length (a caller bug).
pub fn capacity_weights(
    contacts: &[FootContact],
    normal_reaction: &[f64],
    floor: f64,
    out: &mut [FootWeights],
) {
    assert!(
        contacts.len() == normal_reaction.len() && contacts.len() == out.len(),
        "capacity_weights: one normal force and one output per foot"
    );
    let capacity = |c: &FootContact, f_rz: f64| c.mu * (f_rz + c.pull()).max(floor);
    let (mut sum, mut n) = (0.0, 0usize);
    for (c, &f) in contacts.iter().zip(normal_reaction) {
        if c.stance {
            sum += capacity(c, f);
            n += 1;
        }
    }
    if n == 0 || !(sum > 0.0) {
        return;
    }
    let mean = sum / n as f64;
    for ((c, &f), w) in contacts.iter().zip(normal_reaction).zip(out.iter_mut()) {
        if c.stance {
            let r = (mean / capacity(c, f).max(0.01 * mean)).powi(2);
            w.w_f[0] *= r;
            w.w_f[1] *= r;
        }
    }
}

/// Exact at both ends (`blend = 0` gives `released`, `1` gives `contact`).
fn lerp(released: f64, contact: f64, blend: f64) -> f64 {
    released * (1.0 - blend) + contact * blend
}

/// The adaptation factor `a` of a slippage rate under `rule` (`1` when off).
#[must_use]
pub fn adaptation_factor(rule: AdaptationRule, alpha_s: f64) -> f64 {
    match rule {
        AdaptationRule::Off => 1.0,
        AdaptationRule::Paper => alpha_s.max(1.0),
        AdaptationRule::Authors { cap } => (alpha_s * alpha_s).clamp(1.0, cap),
    }
}

/// Per-foot weights for one tick: the nominal weights blended by each foot's contact blend,
/// then adapted to slip (section 5.2, eq. 25). For every stance foot `s` with `alpha_s > 1`
/// and `a = adaptation_factor(rule, alpha_s)`:
/// - foot `s`: `w_fx, w_fy <- a w_fx, a w_fy` and `w_fz <- w_fz / a` (eq. 25, first case);
/// - every other stance foot with `load_sharing`: the inverse, `w_fxy / a` and `a w_fz`, so that
///   they take the load (PAPER-NOTES 4.4; eq. 25 as printed only changes the slipping foot).
///
/// With [`AdaptationRule::Authors`] the tangential contact-acceleration weights `W_x,xy` are
/// scaled like `W_f,xy`. Several slipping feet compose multiplicatively. Nothing accumulates
/// across ticks: the weights are recomputed from the nominal ones every tick, so they return to
/// nominal as soon as the slip ends, and at every phase change.
///
/// Non-stance feet get zero weights (they have no QP variables).
///
/// # Panics
/// If `out.len() != contacts.len()` (a caller bug).
pub fn foot_weights(
    weights: &QpWeights,
    rule: AdaptationRule,
    contacts: &[FootContact],
    out: &mut [FootWeights],
) {
    assert_eq!(
        out.len(),
        contacts.len(),
        "foot_weights: one output per foot"
    );
    for (c, w) in contacts.iter().zip(out.iter_mut()) {
        if !c.stance {
            *w = FootWeights::default();
            continue;
        }
        let wz = lerp(weights.rf_normal_released, weights.rf_normal, c.blend);
        let xz = lerp(weights.xddot_normal_released, weights.xddot, c.blend);
        // mu may be 0 (validated >= 0): the ratio is capped at 100 (weight x 1e4).
        let wt = weights
            .friction_normalised
            .map_or(weights.rf_tangential, |m| {
                weights.rf_tangential * (m / c.mu.max(0.01 * m)).powi(2)
            });
        w.w_f = [
            wt,
            wt,
            wz,
            weights.rf_moment,
            weights.rf_moment,
            weights.rf_moment,
        ];
        // The pad's normal and angular accelerations are released together: a pad that can
        // only take its ramped normal force cannot take the moments of its (modelled) gimbal
        // spring either, so holding its orientation would contort the rest of the robot.
        w.w_x = [weights.xddot, weights.xddot, xz, xz, xz, xz];
    }
    if rule == AdaptationRule::Off {
        return;
    }
    let scale_x = matches!(rule, AdaptationRule::Authors { .. });
    for s in 0..contacts.len() {
        let cs = &contacts[s];
        if !cs.stance || !(cs.alpha_s > 1.0) {
            continue;
        }
        let a = adaptation_factor(rule, cs.alpha_s);
        for (o, (c, w)) in contacts.iter().zip(out.iter_mut()).enumerate() {
            if !c.stance {
                continue;
            }
            let (xy, z) = if o == s {
                (a, 1.0 / a)
            } else if c.load_sharing {
                (1.0 / a, a)
            } else {
                continue;
            };
            w.w_f[0] *= xy;
            w.w_f[1] *= xy;
            w.w_f[2] *= z;
            if scale_x {
                w.w_x[0] *= xy;
                w.w_x[1] *= xy;
            }
        }
    }
}
