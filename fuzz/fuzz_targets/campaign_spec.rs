//! Campaign specs: a typed error, or a valid spec whose every run's draw is finite (the
//! `start_offset_rad = 1e308` panic of issue 16 was here).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    // Validated against the paper's arm (five joints, ±10 V), the reference campaign's.
    let paper_arm = ftarm_fdi::ArmLimits {
        dof: 5,
        v_max: 10.0,
    };
    if let Ok(spec) = ftarm_fdi::CampaignSpec::from_json_str(text)
        && spec.validate(&paper_arm).is_ok()
    {
        for id in [0, spec.runs / 2, spec.runs - 1] {
            let r = spec.run(id);
            assert!(r.start_offset_rad.iter().all(|x| x.is_finite()));
        }
    }
});
