//! Prints the paper's case: θe, its target, the controller poles, the fault.
//!
//! `cargo run -p ftarm-paper --example paper_case`

fn main() {
    let (p, pitch, yaw) = ftarm_paper::target();
    println!(
        "target P = ({:.4}, {:.4}, {:.4}) m, pitch {:.1}°, yaw {:.1}° (§4.1)",
        p[0],
        p[1],
        p[2],
        pitch.to_degrees(),
        yaw.to_degrees()
    );
    println!("θe = {:?}° (§4.1)", ftarm_paper::Q_E_DEG);
    let poles: Vec<f64> = ftarm_paper::controller_poles()
        .iter()
        .map(|c| c.re)
        .collect();
    for (j, pair) in poles.chunks(2).enumerate() {
        println!("joint {}: controller poles {:?} rad/s", j + 1, pair);
    }
    println!(
        "fault: amplifier of joint {} stuck at {} V from t = {} s (§3.3, §4.3.1)",
        ftarm_paper::FAULTY_JOINT + 1,
        ftarm_paper::STUCK_VOLTAGE,
        ftarm_paper::FAULT_TIME
    );
}
