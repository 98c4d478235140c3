//! Runs N ticks (argument 1, default 10 000) of the reference campaign's monitored loop on the
//! paper arm, with the true arm equal to the model (argument 2 `nominal`, the default) or drawn
//! at 5 % uncertainty with payload, current noise and the campaign's friction law (`uncertain`)
//! or the smooth one (`uncertain-smooth`), and prints the last fault-torque estimate: a program
//! to compare the per-tick cost of both with callgrind (instructions of N₂ ticks minus N₁,
//! divided by N₂ − N₁), independent of the machine's load.
//!
//! `cargo build -p ftarm-fdi --example uncertain_ticks &&
//!  valgrind --tool=callgrind target/debug/examples/uncertain_ticks 3000 uncertain`

use ftarm_control::{Arm, DesignOptions, design, operating_point};
use ftarm_fdi::{
    CampaignSetup, CampaignSpec, LoopOptions, MonitorOptions, MonitoredLoop, NoiseOptions,
    PayloadSpec, UncertaintySpec,
};
use std::sync::Arc;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let ticks: usize = std::env::args().nth(1).map_or(Ok(10_000), |s| s.parse())?;
    let mode = std::env::args().nth(2).unwrap_or_else(|| "nominal".into());
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let arm = Arm::from_file(format!("{root}/fixtures/sirts.json"))?;
    let mut spec = CampaignSpec::from_json_str(&std::fs::read_to_string(format!(
        "{root}/fixtures/campaigns/reference.json"
    ))?)?;
    spec.calibration.runs = 0;
    let q_e = [60.0f64, -4.0, 45.0, -31.0, 0.0].map(f64::to_radians);
    let op = operating_point::from_joints(&arm, &q_e)?;
    let d = Arc::new(design(&arm, &op, &DesignOptions::default())?);
    let noise = NoiseOptions::default();
    let monitor = MonitorOptions::for_model(arm.model(), &noise)?;
    let opts = LoopOptions {
        noise,
        ..LoopOptions::default()
    };
    let plant = match mode.as_str() {
        "nominal" => None,
        "uncertain" | "uncertain-smooth" => {
            let u = UncertaintySpec {
                mass_rel: 0.05,
                com_rel: 0.05,
                inertia_rel: 0.05,
                payload: Some(PayloadSpec {
                    mass_kg: [0.2, 0.5],
                    offset_m: [0.0, 0.0, 0.05],
                    offset_spread_m: 0.0,
                }),
                viscous_rel: 0.05,
                coulomb_rel: 0.05,
                smooth_friction_probability: f64::from(u8::from(mode == "uncertain-smooth")),
                torque_constant_rel: 0.05,
                amplifier_gain_rel: 0.05,
                gear_ratio_rel: 0.05,
                rotor_inertia_rel: 0.05,
                encoder_noise_std_rad: None,
                current_noise_std_a: Some([0.01, 0.01]),
            };
            spec.uncertainty = Some(u.clone());
            let setup = CampaignSetup::new(&arm, &spec, None)?;
            Some(setup.plant(&u.draw(7, 5))?)
        }
        other => return Err(format!("unknown mode {other}").into()),
    };
    let start = q_e.map(|q| q + 0.01);
    let mut ml = MonitoredLoop::with_plant(
        d,
        arm.model().clone(),
        plant.as_ref(),
        &start,
        &opts,
        &monitor,
    )?;
    let mut last = 0.0;
    for _ in 0..ticks {
        last = ml.tick()?.monitor.tau_f[2];
    }
    println!("{mode}: {ticks} ticks, last tau_f[3] = {last:.6e} N·m");
    Ok(())
}
