//! URDF documents: a typed error or a valid robot; never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data)
        && let Ok(robot) = ftarm_kinematics::Robot::from_urdf_str(text)
    {
        let _ = robot.to_urdf();
    }
});
