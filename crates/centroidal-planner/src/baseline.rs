//! A direct-transcription centroidal planner in the style of Ponton et al. (2018), the
//! comparison of the paper's Table 3: the "what a user would otherwise write" peer.
//!
//! Decision variables: the CoM position `p_k` at every time step `t_k = k dt`, `k = 0..N`,
//! and the contact force `f_i,k` (contact frame, N) of every foot in contact at the interior
//! steps `k = 1..N-1`, with the same phase sequence, contact sets, magnet model
//! (`(0, 0, -f_m)` in `C`) and friction pyramid (eq. 6) as the planner. With
//! `a_k = (p_{k+1} - 2 p_k + p_{k-1}) / dt^2` (second differences):
//!
//! ```text
//! min  sum_k  w_acc m^2 |a_k|^2 + w_force sum_i f_i,k^T W_i f_i,k      (W_i = diag(1/mu^2, 1/mu^2, 1))
//! s.t. sum_i R_i (f_i,k + f_m,i) = m (a_k - g)                          (linear momentum)
//!      sum_i p_i x R_i (f_i,k + f_m,i) - m p_k x (a_k - g) = L_dot      (angular momentum)
//!      U(mu_i) f_i,k >= 0,   p_0 = p_a, p_1 = p_a + v_a dt,   p_{N-1} = p_N = p_b
//! ```
//!
//! The angular-momentum equation is bilinear (`p_k x a_k`); Ponton et al. convexify it with
//! auxiliary variables and SOC bounds. Here it is handled the way a user would with a QP
//! solver: sequential linearisation (`p x a ~ p~ x a + p x a~ - p~ x a~` around the previous
//! iterate, starting from the straight line `p_a -> p_b`) until the CoM changes by less than
//! [`BaselineSettings::tolerance`], each QP solved by clarabel. At convergence the discrete
//! dynamics hold exactly (the reported residual). Sparse matrices are assembled once per
//! iteration from triplets.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{Matrix3, Vector3};

use crate::error::PlannerError;
use crate::phase::{Phase, friction_pyramid};
use crate::problem::StepProblem;

/// Settings of the direct-transcription baseline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaselineSettings {
    /// Time step `dt`, s (Table 3: 0.01 and 0.05).
    pub dt: f64,
    /// Weight of the CoM acceleration term (on `m^2 |a|^2`, N^2). Default 1.
    pub w_acc: f64,
    /// Weight of the force term `f^T W f` (N^2). Default 1e-2.
    pub w_force: f64,
    /// Maximum number of sequential linearisations. Default 20.
    pub max_iterations: usize,
    /// Convergence: largest CoM change between iterations, m. Default 1e-9.
    pub tolerance: f64,
}

impl Default for BaselineSettings {
    fn default() -> Self {
        Self {
            dt: 0.01,
            w_acc: 1.0,
            w_force: 1e-2,
            max_iterations: 20,
            tolerance: 1e-9,
        }
    }
}

/// Outcome of the baseline.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BaselineStatus {
    /// Converged: every QP solved and the CoM stopped changing.
    Solved,
    /// clarabel reported the (linearised) problem infeasible.
    Infeasible,
    /// The linearisation did not converge in `max_iterations`.
    NotConverged,
    /// clarabel stopped for another reason (iterations, numerics).
    SolverFailure,
}

/// Result of [`solve`].
#[derive(Debug, Clone)]
pub struct BaselineOutput {
    /// Status.
    pub status: BaselineStatus,
    /// Times `t_k`, s.
    pub t: Vec<f64>,
    /// CoM positions `p_k` in `W`, m.
    pub com: Vec<Vector3<f64>>,
    /// Contact forces at step `k` (interior steps only; empty at `k = 0, N`): `(foot, f)` with
    /// `f` in the foot's contact frame, N.
    pub forces: Vec<Vec<(usize, Vector3<f64>)>>,
    /// Sequential linearisations performed.
    pub iterations: usize,
    /// Interior-point iterations summed over the QPs.
    pub qp_iterations: usize,
    /// Largest residual of the (nonlinear) angular-momentum equation, N m.
    pub angular_residual: f64,
    /// Smallest friction-pyramid row over all steps and feet, N.
    pub min_margin: f64,
    /// Number of QP variables.
    pub variables: usize,
}

/// Plans the step by direct transcription (see the module documentation).
pub fn solve(
    problem: &StepProblem,
    settings: &BaselineSettings,
) -> Result<BaselineOutput, PlannerError> {
    problem.validate()?;
    if !(settings.dt.is_finite() && settings.dt > 0.0) {
        return Err(PlannerError::InvalidParameter {
            name: "baseline.dt".into(),
            value: settings.dt,
            reason: "must be finite and > 0 s",
        });
    }
    let d = problem.durations;
    let total = d.total();
    let n_steps = (total / settings.dt).round().max(3.0) as usize;
    let dt = total / n_steps as f64;
    let m = problem.mass;
    let g = problem.gravity;
    let target = problem.swing_target();
    let t: Vec<f64> = (0..=n_steps).map(|k| k as f64 * dt).collect();

    // contact set of each interior step: (foot, position, R, mu, f_m) and force variable offset
    let phase_of = |tk: f64| {
        if tk < d.t1 {
            Phase::PreSwing
        } else if tk < d.t1 + d.t2 {
            Phase::Swing
        } else {
            Phase::PostSwing
        }
    };
    struct Contact {
        foot: usize,
        p: Vector3<f64>,
        r: Matrix3<f64>,
        mu: f64,
        f_m: f64,
        var: usize,
    }
    let n_p = 3 * (n_steps + 1);
    let mut nvar = n_p;
    let mut contacts: Vec<Vec<Contact>> = Vec::with_capacity(n_steps + 1);
    for (k, &tk) in t.iter().enumerate() {
        let mut set = Vec::new();
        if k > 0 && k < n_steps {
            let phase = phase_of(tk);
            for (i, f) in problem.feet.iter().enumerate() {
                let p = match phase {
                    Phase::Swing if i == problem.swing_foot => continue,
                    Phase::PostSwing if i == problem.swing_foot => target,
                    _ => f.p_WC,
                };
                set.push(Contact {
                    foot: i,
                    p,
                    r: f.R_WC,
                    mu: f.mu,
                    f_m: f.f_m,
                    var: nvar,
                });
                nvar += 3;
            }
        }
        contacts.push(set);
    }

    // cost (upper triangle, repeated entries are summed by clarabel)
    let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
    let wa = settings.w_acc * m * m / (dt * dt * dt * dt);
    let stencil = [1.0, -2.0, 1.0];
    for k in 1..n_steps {
        for c in 0..3 {
            for (a, sa) in stencil.iter().enumerate() {
                for (b, sb) in stencil.iter().enumerate() {
                    let (r, col) = (3 * (k - 1 + a) + c, 3 * (k - 1 + b) + c);
                    if r <= col {
                        pi.push(r);
                        pj.push(col);
                        pv.push(wa * sa * sb);
                    }
                }
            }
        }
        for ct in &contacts[k] {
            let w = [1.0 / (ct.mu * ct.mu), 1.0 / (ct.mu * ct.mu), 1.0];
            for (c, wc) in w.iter().enumerate() {
                pi.push(ct.var + c);
                pj.push(ct.var + c);
                pv.push(settings.w_force * wc);
            }
        }
    }
    let p_mat = CscMatrix::new_from_triplets(nvar, nvar, pi, pj, pv);
    let q = vec![0.0; nvar];

    // initial guess: straight line
    let mut com: Vec<Vector3<f64>> = t
        .iter()
        .map(|&tk| problem.com_initial + (problem.com_goal - problem.com_initial) * (tk / total))
        .collect();
    let mut x = vec![0.0; nvar];
    let mut status = BaselineStatus::NotConverged;
    let mut iterations = 0;
    let mut qp_iterations = 0;
    for _ in 0..settings.max_iterations {
        iterations += 1;
        let (mut ai, mut aj, mut av) = (Vec::new(), Vec::new(), Vec::new());
        let mut b = Vec::new();
        let mut row = 0;
        // boundary conditions
        let bc = [
            (0, problem.com_initial),
            (1, problem.com_initial + problem.com_initial_velocity * dt),
            (n_steps - 1, problem.com_goal),
            (n_steps, problem.com_goal),
        ];
        for (k, value) in bc {
            for c in 0..3 {
                ai.push(row);
                aj.push(3 * k + c);
                av.push(1.0);
                b.push(value[c]);
                row += 1;
            }
        }
        // dynamics
        for k in 1..n_steps {
            let pbar = com[k];
            let abar = (com[k + 1] - com[k] * 2.0 + com[k - 1]) / (dt * dt);
            let mut mag_f = Vector3::zeros();
            let mut mag_m = Vector3::zeros();
            for ct in &contacts[k] {
                let fm = ct.r.column(2) * (-ct.f_m);
                mag_f += fm;
                mag_m += ct.p.cross(&fm);
            }
            // linear: sum R f - m a = -m g - sum R f_m
            for c in 0..3 {
                for ct in &contacts[k] {
                    for j in 0..3 {
                        ai.push(row + c);
                        aj.push(ct.var + j);
                        av.push(ct.r[(c, j)]);
                    }
                }
                for (s, sv) in stencil.iter().enumerate() {
                    ai.push(row + c);
                    aj.push(3 * (k - 1 + s) + c);
                    av.push(-m * sv / (dt * dt));
                }
                b.push(-m * g[c] - mag_f[c]);
            }
            row += 3;
            // angular (linearised): sum [p_i]x R f - m [pbar]x a + m [abar]x p - m [g]x p
            //   = L_dot - sum p_i x R f_m - m pbar x abar
            let pb_x = pbar.cross_matrix();
            let ag_x = (abar - g).cross_matrix();
            let rhs = problem.angular_momentum_rate - mag_m - pbar.cross(&abar) * m;
            for c in 0..3 {
                for ct in &contacts[k] {
                    let pr = ct.p.cross_matrix() * ct.r;
                    for j in 0..3 {
                        ai.push(row + c);
                        aj.push(ct.var + j);
                        av.push(pr[(c, j)]);
                    }
                }
                for (s, sv) in stencil.iter().enumerate() {
                    for j in 0..3 {
                        let mut v = -m * pb_x[(c, j)] * sv / (dt * dt);
                        if s == 1 {
                            v += m * ag_x[(c, j)];
                        }
                        if v != 0.0 {
                            ai.push(row + c);
                            aj.push(3 * (k - 1 + s) + j);
                            av.push(v);
                        }
                    }
                }
                b.push(rhs[c]);
            }
            row += 3;
        }
        let n_eq = row;
        // friction pyramid: -U f + s = 0, s >= 0
        for set in &contacts {
            for ct in set {
                for u in friction_pyramid(ct.mu) {
                    for j in 0..3 {
                        if u[j] != 0.0 {
                            ai.push(row);
                            aj.push(ct.var + j);
                            av.push(-u[j]);
                        }
                    }
                    b.push(0.0);
                    row += 1;
                }
            }
        }
        let a_mat = CscMatrix::new_from_triplets(row, nvar, ai, aj, av);
        let cones = [
            SupportedConeT::ZeroConeT(n_eq),
            SupportedConeT::NonnegativeConeT(row - n_eq),
        ];
        let cl = DefaultSettingsBuilder::default()
            .verbose(false)
            .build()
            .map_err(|e| PlannerError::Json(format!("clarabel settings: {e}")))?;
        let mut solver = DefaultSolver::new(&p_mat, &q, &a_mat, &b, &cones, cl)
            .map_err(|e| PlannerError::Json(format!("clarabel setup: {e:?}")))?;
        solver.solve();
        qp_iterations += solver.solution.iterations as usize;
        match solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {}
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                status = BaselineStatus::Infeasible;
                break;
            }
            _ => {
                status = BaselineStatus::SolverFailure;
                break;
            }
        }
        x.copy_from_slice(&solver.solution.x);
        let mut change: f64 = 0.0;
        for (k, pk) in com.iter_mut().enumerate() {
            let new = Vector3::new(x[3 * k], x[3 * k + 1], x[3 * k + 2]);
            change = change.max((new - *pk).amax());
            *pk = new;
        }
        if change < settings.tolerance {
            status = BaselineStatus::Solved;
            break;
        }
    }

    // forces, exact residual and margins
    let mut forces = Vec::with_capacity(n_steps + 1);
    let mut angular_residual: f64 = 0.0;
    let mut min_margin = f64::INFINITY;
    for (k, set) in contacts.iter().enumerate() {
        let mut fk = Vec::with_capacity(set.len());
        if k > 0 && k < n_steps {
            let a = (com[k + 1] - com[k] * 2.0 + com[k - 1]) / (dt * dt);
            let mut mom = Vector3::zeros();
            for ct in set {
                let f = Vector3::new(x[ct.var], x[ct.var + 1], x[ct.var + 2]);
                let fr = ct.r * (f + Vector3::new(0.0, 0.0, -ct.f_m));
                mom += ct.p.cross(&fr);
                for u in friction_pyramid(ct.mu) {
                    min_margin = min_margin.min(Vector3::from(u).dot(&f));
                }
                fk.push((ct.foot, f));
            }
            let res = mom - com[k].cross(&(a - g)) * m - problem.angular_momentum_rate;
            angular_residual = angular_residual.max(res.amax());
        }
        forces.push(fk);
    }
    Ok(BaselineOutput {
        status,
        t,
        com,
        forces,
        iterations,
        qp_iterations,
        angular_residual,
        min_margin,
        variables: nvar,
    })
}
