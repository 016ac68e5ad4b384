//! Probe: first ticks of standing.
mod common;
use climb_sim::Scene;
use common::{WbcDriver, com_of, sim};
use wbc_qp::WbcSettings;

#[test]
fn probe() {
    for half in [0.02] {
        let mut sim = sim(Scene::slope());
        let mut st = WbcSettings::default();
        st.pad_half_size = [half, half];
        let mut driver = WbcDriver::new(&sim, st, 0.5, 70.0);
        driver.keep_report = true;
        let c0 = com_of(&sim);
        let mut maxd: f64 = 0.0;
        for i in 0..400 {
            sim.step_with(&mut driver).unwrap();
            let d = (com_of(&sim) - c0).norm();
            maxd = maxd.max(d);
            if i < 6 || i % 50 == 0 {
                let v = sim.v();
                let names = sim.model().joint_names();
                let mut big: Vec<(String, f64)> = (0..v.len()).filter(|&k| v[k].abs() > 0.3).map(|k| (if k < 6 { format!("base{k}") } else { names[k-6].to_string() }, (v[k]*100.0).round()/100.0)).collect();
                big.truncate(8);
                println!("  big v: {big:?}");
                let rep = driver.last.as_ref().unwrap();
                let s = &sim.sensors().feet[1];
                println!("half {half} i {i} dev {d:.2e} it {} Fr_AR {:?} sensed {:?} xdd {:?} vnorm {:.2e}", rep.qp_iterations,
                    rep.reaction[1].iter().map(|x| (x*100.0).round()/100.0).collect::<Vec<_>>(),
                    s.wrench_F.to_vector().iter().map(|x| (x*100.0).round()/100.0).collect::<Vec<_>>(),
                    rep.contact_acceleration[1].iter().map(|x| (x*1000.0).round()/1000.0).collect::<Vec<_>>(), sim.v().norm());
            }
        }
        println!("half {half}: max dev {maxd:.3e}");
    }
}

#[test]
fn probe_pd() {
    let mut sim = sim(Scene::slope());
    let mut hold = sim.pd_hold_here(20.0, 3.0);
    let c0 = com_of(&sim);
    for i in 0..300 {
        sim.step_with(&mut hold).unwrap();
        if i < 6 || i % 50 == 0 {
            println!("pd i {i} dev {:.2e} vnorm {:.2e}", (com_of(&sim) - c0).norm(), sim.v().norm());
        }
    }
}
