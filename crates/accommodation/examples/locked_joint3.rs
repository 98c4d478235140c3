//! §5.1 of the paper: joint 3 locked at 0°, the operating point as target, under the three task
//! priorities; the closed form beside the numeric solver; the paper's printed configuration for
//! comparison; the fault-tolerance measure. (The end-to-end run, on the crate's supervisor, is
//! `cargo xtask scenario fixtures/scenarios/accommodation.json`.)
//!
//! `cargo run --release -p ftarm-accommodation --example locked_joint3`

use ftarm_accommodation::{
    AccommodationError, Arm5R, Lock, LockedIk, LockedIkOptions, LockedIkRequest, Priority, Target,
    TaskSpace, fault_tolerance, pitch_yaw_of,
};
use ftarm_kinematics::Robot;

fn deg(q: &[f64]) -> String {
    let v: Vec<String> = q
        .iter()
        .map(|a| format!("{:7.3}", a.to_degrees()))
        .collect();
    format!("({})°", v.join(", "))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let robot = Robot::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))?;
    let chain = robot.chain();
    let q_e: Vec<f64> = [60.0f64, -4.0, 45.0, -31.0, 0.0]
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let x_e = chain.forward(&q_e)?;
    let p = x_e.translation.vector;
    println!(
        "operating point θe = {}: P = ({:.5}, {:.5}, {:.5}) m, pitch 10°, yaw 0°",
        deg(&q_e),
        p.x,
        p.y,
        p.z
    );
    let target = Target::pitch_yaw(p, 10f64.to_radians(), 0.0);
    let lock = Lock {
        joint: 2,
        angle: 0.0,
    };
    let ik = LockedIk::new(chain, LockedIkOptions::default())?;
    let arm = Arm5R::from_chain(chain)?;
    println!("\njoint 3 locked at 0°:");
    for priority in [
        Priority::OrientationFirst,
        Priority::PositionFirst,
        Priority::Pose,
    ] {
        match ik.solve(&LockedIkRequest::new(target, lock, priority)) {
            Ok(s) => {
                let x = chain.forward(&s.q)?;
                let (pitch, _) = pitch_yaw_of(&x.rotation, s.q[0]);
                let limits: Vec<String> = s
                    .active_limits
                    .iter()
                    .map(|a| {
                        format!(
                            "joint {} at its {:?} ({:.1}°)",
                            a.joint + 1,
                            a.side,
                            a.value.to_degrees()
                        )
                    })
                    .collect();
                println!(
                    "  {:<11} θ = {}  position error {:.2} mm, orientation error {:.3}° (pitch {:.2}°), met: {:?}{}",
                    priority.name(),
                    deg(&s.q),
                    s.position_error * 1e3,
                    s.orientation_error.to_degrees(),
                    pitch.to_degrees(),
                    s.met,
                    if limits.is_empty() {
                        String::new()
                    } else {
                        format!(", {}", limits.join(", "))
                    }
                );
                if priority != Priority::Pose {
                    let cf = arm.solve_locked(&target, lock, priority)?;
                    println!("  {:<11} closed form (eq. 8) {}", "", deg(&cf.q));
                }
            }
            Err(AccommodationError::Unreachable {
                position_error,
                orientation_error,
                ..
            }) => println!(
                "  {:<11} unreachable: best position error {:.2} mm with orientation error {:.2}°",
                priority.name(),
                position_error * 1e3,
                orientation_error.to_degrees()
            ),
            Err(e) => return Err(e.into()),
        }
    }
    let paper: Vec<f64> = [60.0f64, 18.0, 0.0, -8.0, 0.0]
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let xp = chain.forward(&paper)?;
    println!(
        "  paper (§5.1) θ = {}  position error {:.2} mm, orientation error {:.3}°",
        deg(&paper),
        target.position_error(&xp) * 1e3,
        target.orientation_error(&xp).to_degrees()
    );
    let ft = fault_tolerance(chain, &q_e, TaskSpace::Position)?;
    println!(
        "\nfault tolerance at θe (σ₃ of the position Jacobian without joint k's column, m/rad): {:?}",
        ft.per_joint
            .iter()
            .map(|s| (s * 1e4).round() / 1e4)
            .collect::<Vec<_>>()
    );
    Ok(())
}
