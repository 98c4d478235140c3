//! Robot files (JSON): a typed error or a robot whose models accept it or say why; never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(robot) = ftarm_kinematics::Robot::from_json_str(text) {
        let n = robot.dof();
        let _ = robot.chain().forward(&vec![0.3; n]);
        let _ = ftarm_kinematics::Robot::from_json_str(&robot.to_json_string())
            .expect("a loaded robot round-trips");
        if n <= 64
            && let Ok(model) = ftarm_dynamics::Model::new(&robot)
        {
            let mut d = ftarm_dynamics::Data::new(&model);
            let _ = ftarm_dynamics::actuated_forward_dynamics(
                &model, &mut d, &vec![0.1; n], &vec![0.2; n], &vec![1.0; n], true,
            );
        }
    }
});
