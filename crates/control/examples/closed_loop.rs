//! The paper's operating-point move (§4.1–4.2, Fig. 5) on the reference arm: design at θe,
//! drive the nonlinear arm from θ0 = 0, print the step-response figures.
//!
//! `cargo run -p ftarm-control --example closed_loop --release [-- --integral] [-- --robust]
//! [-- --continuous]`

use ftarm_control::{
    Arm, Implementation, IntegralChoice, IntegralOptions, Method, ScenarioOptions, Target,
    operating_point_scenario,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/sirts.json");
    let arm = Arm::from_file(path)?;
    let args: Vec<String> = std::env::args().collect();
    // The paper's case, given explicitly: from θ0 = 0 to its Cartesian target (§4.1).
    let (p, pitch, yaw) = ftarm_paper::target();
    let mut opts = ScenarioOptions::new(vec![0.0; 5], Target::Cartesian { p, pitch, yaw });
    if args.iter().any(|a| a == "--integral") {
        opts.design.integral = IntegralChoice::On(IntegralOptions::default());
    }
    if args.iter().any(|a| a == "--robust") {
        opts.design.method = Method::Robust;
        opts.design.observer_method = Method::Robust;
    }
    if args.iter().any(|a| a == "--continuous") {
        opts.loop_options.implementation = Implementation::Continuous { step: 1e-4 };
    }
    let run = operating_point_scenario(&arm, &opts)?;
    let r = &run.report;
    println!("θe = {:.3?} deg, v_e = {:.3?} V", r.q_e_deg, r.v_e);
    println!(
        "method {} ({}), observer {} ({}), {:?}",
        r.design.method,
        r.design.variant,
        r.design.observer_method,
        r.design.observer_variant,
        r.implementation
    );
    println!(
        "joint  rise[s]  settle1°[s]  settle2%[s]  overshoot[°]  ss-err[°]  peak v_cmd[V]  saturated[s]"
    );
    for j in &r.joints {
        let o = |x: Option<f64>| x.map_or("-".to_owned(), |v| format!("{v:.3}"));
        println!(
            "{:>5}  {:>7}  {:>11}  {:>11}  {:>12.3}  {:>9.4}  {:>13.2}  {:>12.3}",
            j.joint,
            o(j.rise_time_s),
            o(j.settling_time_abs_s),
            o(j.settling_time_rel_s),
            j.overshoot_deg,
            j.steady_state_error_deg,
            j.peak_command_v,
            j.time_saturated_s
        );
    }
    println!(
        "all joints within 1° after {:?} s; largest steady-state error {:.4}°",
        r.settling_time_abs_s, r.max_steady_state_error_deg
    );
    Ok(())
}
