//! Diagnostics of the stance-pad bursts at contact switches (issue 11): one line per tick and
//! foot of the climbing-rig slope steps, written to `$BURST_PROBE_OUT` (default
//! `target/burst_probe.tsv`), with the step test's goal rule. Ignored: a study tool, not a check.

#![allow(non_snake_case)]

mod common;

use std::io::Write;

use climb_sim::Scene;
use common::{
    Rig, StepGoal, WbcDriver, climb_step_observed, landing_of, magnet_release_of, sim_with,
};

const ORDER: [&str; 4] = ["AR", "BL", "BR", "AL"];

const SLOPE: [(&str, f64, f64); 4] = [
    ("AL", 0.5, 70.0),
    ("AR", 0.3, 30.0),
    ("BL", 0.5, 70.0),
    ("BR", 0.5, 70.0),
];

const COLUMN: [(&str, f64, f64); 4] = [
    ("AL", 0.7, 80.0),
    ("AR", 0.7, 80.0),
    ("BL", 0.7, 80.0),
    ("BR", 0.7, 80.0),
];

/// Friction usage `|f_t| / (mu f_n)` of a wrench `[f; tau]` with net normal `f_z + pull`.
fn usage(w: &[f64], mu: f64, pull: f64) -> f64 {
    let fn_ = w[2] + pull;
    let ft = (w[0] * w[0] + w[1] * w[1]).sqrt();
    if fn_ <= 0.0 {
        return f64::INFINITY;
    }
    ft / (mu * fn_)
}

/// Smallest slack of the contact wrench cone rows, scaled by the normal force (negative:
/// outside).
fn cone_slack(w: &[f64], mu: f64, pull: f64, half: [f64; 2]) -> f64 {
    let mut c = [0.0; 6];
    c.copy_from_slice(&w[..6]);
    c[2] += pull;
    let rows = climb_core::cone::contact_wrench_cone_rows(mu, half[0], half[1]);
    let mut m = f64::INFINITY;
    for row in rows.iter() {
        let s: f64 = row.iter().zip(&c).map(|(a, b)| a * b).sum();
        m = m.min(s);
    }
    m / c[2].abs().max(1e-9)
}

#[test]
#[ignore = "study tool: writes a per-tick table of the climbing-rig slope (or column) steps"]
fn burst_probe() {
    let out_path = std::env::var("BURST_PROBE_OUT").unwrap_or_else(|_| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../target/burst_probe.tsv").into()
    });
    let mut out = std::io::BufWriter::new(std::fs::File::create(&out_path).unwrap());
    let mut lim_out =
        std::io::BufWriter::new(std::fs::File::create(format!("{out_path}.limits")).unwrap());
    writeln!(
        out,
        "step\ttick\tphase\ttp\tk\tstance\tmagnet\tblend\tv_raw\tv_filt\tpoints\tgap\tstatus\t\
         qp_fx\tqp_fy\tqp_fz\tqp_tx\tqp_ty\tqp_tz\t\
         s_fx\ts_fy\ts_fz\ts_tx\ts_ty\ts_tz\tqp_use\ts_use\tqp_slack\ts_slack\t\
         xdd_lin\txdd_ang\tcom_ax\tcom_ay\tcom_az\tsw_ax\tsw_ay\tsw_az\tclamped\tpull\t\
         qpW_x\tqpW_y\tqpW_z\tsW_x\tsW_y\tsW_z\tpd_max\tpd_leg\tg1\tg2\tg3\tbx\tby\tbz"
    )
    .unwrap();
    let rig = Rig::Climbing;
    // BURST_PROBE_RELEASE=pre: the authors' magnet release at the start of the pre-swing.
    let magnet_release = match std::env::var("BURST_PROBE_RELEASE").as_deref() {
        Ok("pre") => wbc_qp::MagnetRelease::PreSwingStart,
        _ => magnet_release_of(rig),
    };
    // BURST_PROBE_SCENE=column: the hexagonal column with the step test's settings (pads
    // seated, 0.7 / 80 N, step 0.07 m, height 0.03 m, [0.30, 0.05, 0.30, 0.15] s).
    let column = std::env::var("BURST_PROBE_SCENE").as_deref() == Ok("column");
    let (scene, values, step, height, durations) = if column {
        let mut scene = Scene::hexagonal_column();
        scene.initial.as_mut().unwrap().seat_pads = true;
        (scene, COLUMN, 0.07, 0.03, [0.30, 0.05, 0.30, 0.15])
    } else {
        (Scene::slope(), SLOPE, 0.1, 0.05, [0.25, 0.05, 0.25, 0.10])
    };
    let mut sim = sim_with(scene, rig);
    let spec = sim.spec().clone();
    let nf = spec.feet.len();
    let mut params = vec![(0.0, 0.0); nf];
    for &(name, mu, fm) in &values {
        let k = sim.foot_index(name).unwrap();
        sim.set_foot_params(k, mu, fm).unwrap();
        params[k] = (mu, fm);
    }
    println!(
        "spec foot order: {:?}",
        spec.feet.iter().map(|f| f.name.clone()).collect::<Vec<_>>()
    );
    let mut settings = common::settings_with(rig);
    // BURST_PROBE_WX: the stance contact-acceleration weight W_x (default 100).
    if let Ok(x) = std::env::var("BURST_PROBE_WX") {
        settings.weights.xddot = x.parse().unwrap();
    }
    // The column's goal rule and CoM task (as the column scenarios) unless
    // BURST_PROBE_GOAL says otherwise.
    let body_shift = match std::env::var("BURST_PROBE_GOAL").as_deref() {
        Ok("body-shift") => true,
        Ok(_) => false,
        Err(_) => column,
    };
    if body_shift {
        // The column step test's controller: the carried swing leg, the joint-limit task and
        // the swing task's gimbal feed-forward (and, below, the roll hold at touchdown).
        settings.swing_leg_com = wbc_qp::SwingLegCom::Carried;
        settings.passive_limit_margin = Some(0.01);
        settings.swing_gimbal_feedforward = true;
    }
    let mut driver = WbcDriver::new(&sim, settings, 0.5, 70.0);
    driver.seating = common::seating_of(rig);
    if body_shift {
        driver.roll = Some(wbc_qp::RollYield::default());
    }
    for (k, c) in driver.refs.contacts.iter_mut().enumerate() {
        c.mu = params[k].0;
        c.f_m = params[k].1;
    }
    for _ in 0..500 {
        sim.step_with(&mut driver).unwrap();
    }
    // The step goal of the step test: the goal IK on the slope, the body shift with the
    // carried swing leg on the column (as the shipped scenarios); BURST_PROBE_GOAL=centroid |
    // ik | body-shift overrides.
    let ik_goal = match std::env::var("BURST_PROBE_GOAL").as_deref() {
        Ok("ik") => true,
        Ok(_) => false,
        _ => !column,
    };
    if ik_goal {
        driver.goal = StepGoal::ik(&sim);
    } else if body_shift {
        driver.goal = common::column_goal(&sim);
    }
    let half = driver.wbc.settings().pad_half_size;
    for (si, name) in ORDER.iter().enumerate() {
        let k_move = sim.foot_index(name).unwrap();
        {
            let m = sim.model();
            let q = sim.q();
            let v: Vec<String> = spec
                .passive
                .iter()
                .map(|&j| format!("{} {:.3}", m.joints[j].name, q[m.joints[j].idx_q]))
                .collect();
            println!("before {name}: passive joints {v:?}");
        }
        let mut tick = 0usize;
        // The simulator's sensed wrench of a tick arrives with the next tick's sensors: keep
        // the previous tick's report to print both of the same step.
        let mut prev: Option<(wbc_qp::TickReport, Vec<wbc_qp::FootContact>, String, f64)> = None;
        let mut prev_com = nalgebra::Vector3::zeros();
        let mut prev_sw = nalgebra::Vector3::zeros();
        let mut prev_R = vec![nalgebra::Matrix3::identity(); nf];
        let mut prev_pd = [0.0f64; 12];
        let mut pd_leg = vec![0.0f64; nf];
        let mut prev_g = vec![[0.0f64; 3]; nf];
        let mut prev_b = nalgebra::Vector3::zeros();
        let s = climb_step_observed(
            &mut sim,
            &mut driver,
            k_move,
            &params,
            step,
            height,
            durations,
            0.1,
            if body_shift {
                common::column_landing()
            } else {
                landing_of(rig)
            },
            magnet_release,
            &mut |v| {
                let sens = v.sim.sensors();
                if let Some((rep, contacts, phase, tp)) = &prev {
                    let pd_max = prev_pd.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                    for k in 0..nf {
                        let c = &contacts[k];
                        let f = &sens.feet[k];
                        let qp = rep.reaction[k];
                        let sw = [
                            f.wrench_F.linear.x,
                            f.wrench_F.linear.y,
                            f.wrench_F.linear.z,
                            f.wrench_F.angular.x,
                            f.wrench_F.angular.y,
                            f.wrench_F.angular.z,
                        ];
                        let a = rep.contact_acceleration[k];
                        let lin = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
                        let ang = (a[3] * a[3] + a[4] * a[4] + a[5] * a[5]).sqrt();
                        let status = match rep.status {
                            wbc_qp::TickStatus::Solved => "ok".to_string(),
                            wbc_qp::TickStatus::ContactsNotHeld { foot, .. } => {
                                format!("nh{foot}")
                            }
                            wbc_qp::TickStatus::Fallback(_) => "fb".into(),
                        };
                        let pull = c.pull();
                        let R = prev_R[k];
                        let qpW = R * nalgebra::Vector3::new(qp[0], qp[1], qp[2]);
                        let sW = R * nalgebra::Vector3::new(sw[0], sw[1], sw[2]);
                        let true_pull = f.magnet_pull;
                        // The test's filter and raw slip speed are of the state this tick
                        // starts from, i.e. the result of the previous tick's step.
                        writeln!(
                            out,
                            "{name}\t{}\t{phase}\t{tp:.4}\t{k}\t{}\t{}\t{:.3}\t{:.5}\t{:.5}\t{}\t{:.5}\t{status}\t\
                             {:.3}\t{:.3}\t{:.3}\t{:.4}\t{:.4}\t{:.4}\t\
                             {:.3}\t{:.3}\t{:.3}\t{:.4}\t{:.4}\t{:.4}\t{:.3}\t{:.3}\t{:.4}\t{:.4}\t\
                             {:.4}\t{:.4}\t{:.4}\t{:.4}\t{:.4}\t{:.3}\t{:.3}\t{:.3}\t{}\t{:.2}\t\
                             {:.3}\t{:.3}\t{:.3}\t{:.3}\t{:.3}\t{:.3}\t{:.3}\t{:.3}\t{:.4}\t{:.4}\t{:.4}\t{:.5}\t{:.5}\t{:.5}",
                            tick - 1,
                            c.stance as u8,
                            c.magnet_on as u8,
                            c.blend,
                            f.slip_velocity_C.norm(),
                            v.filtered[k].norm(),
                            f.active_points,
                            f.gap,
                            qp[0], qp[1], qp[2], qp[3], qp[4], qp[5],
                            sw[0], sw[1], sw[2], sw[3], sw[4], sw[5],
                            if c.stance { usage(&qp, c.mu, pull) } else { 0.0 },
                            usage(&sw, c.mu, true_pull),
                            if c.stance { cone_slack(&qp, c.mu, pull, half) } else { 0.0 },
                            cone_slack(&sw, c.mu, true_pull, half),
                            lin,
                            ang,
                            prev_com[0], prev_com[1], prev_com[2],
                            prev_sw[0], prev_sw[1], prev_sw[2],
                            rep.clamped,
                            true_pull,
                            qpW[0], qpW[1], qpW[2], sW[0], sW[1], sW[2],
                            pd_max,
                            pd_leg[k],
                            prev_g[k][0],
                            prev_g[k][1],
                            prev_g[k][2],
                            prev_b[0],
                            prev_b[1],
                            prev_b[2],
                        )
                        .unwrap();
                    }
                }
                {
                    let m = v.sim.model();
                    let q = v.sim.q();
                    let mut worst = (f64::INFINITY, String::new());
                    for j in m.joints.iter().skip(1) {
                        let i = j.idx_q;
                        let lo = m.lower_position_limit[i];
                        let hi = m.upper_position_limit[i];
                        if lo.is_finite() && hi.is_finite() && hi > lo {
                            let g = (q[i] - lo).min(hi - q[i]);
                            if g < worst.0 {
                                worst = (g, j.name.clone());
                            }
                        }
                    }
                    if worst.0 < 0.03 {
                        writeln!(lim_out, "{name}\t{tick}\t{}\t{:.4}", worst.1, worst.0).unwrap();
                    }
                }
                let d = v.driver;
                prev = Some((
                    d.last.clone().unwrap(),
                    d.refs.contacts.clone(),
                    v.timer.phase().to_string(),
                    v.timer.time_in_phase(),
                ));
                prev_com = d.refs.com.acceleration;
                prev_b = nalgebra::Vector3::new(v.sim.q()[0], v.sim.q()[1], v.sim.q()[2]);
                for k in 0..nf {
                    prev_R[k] = v.sim.foot_pose(k).rotation;
                    for g in 0..3 {
                        let j = &v.sim.model().joints[spec.passive[3 * k + g]];
                        prev_g[k][g] = v.sim.q()[j.idx_q];
                    }
                }
                let tff = &d.wbc.output().tau_ff;
                for (i, t) in d.tau.iter().enumerate() {
                    prev_pd[i] = t - tff[i];
                }
                for k in 0..nf {
                    pd_leg[k] = (0..3).map(|j| prev_pd[3 * k + j].abs()).fold(0.0, f64::max);
                }
                prev_sw = d
                    .refs
                    .swing
                    .map_or(nalgebra::Vector3::zeros(), |s| s.linear_acceleration);
                tick += 1;
            },
        );
        println!(
            "{si} {name}: landing {:.2} mm, stance speed {:.2} mm/s (foot, phase, t: {:?}), not held {}",
            s.landing_error * 1e3,
            s.max_stance_speed * 1e3,
            s.worst,
            s.not_held
        );
    }
}
