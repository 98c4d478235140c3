//! From the fault vocabulary of files (the fmea crate's [`FaultLink`], used by scenario files
//! and FMEA rows alike) to the dynamics crate's fault values.

use crate::error::{Result, bail};
use ftarm_dynamics::{Fault, FaultKind};
use ftarm_fmea::FaultLink;

/// The dynamics fault that represents `link`, starting at `onset` [s].
///
/// `brake_slip` has no single dynamics counterpart in a powered run (a brake only acts once
/// the power is cut), so it is refused here with the reason; scenarios that cut the power
/// engage the brake themselves.
pub fn to_dynamics(link: &FaultLink, onset: f64) -> Result<Fault> {
    let kind = match *link {
        FaultLink::TorqueLoss { joint } => FaultKind::TorqueLoss { joint },
        FaultLink::FrictionScale { joint, factor } => FaultKind::CoulombScale { joint, factor },
        FaultLink::AmplifierStuck { joint, voltage } => {
            FaultKind::AmplifierStuck { joint, voltage }
        }
        FaultLink::GainLoss { joint, factor } => FaultKind::AmplifierGain { joint, factor },
        FaultLink::Locked { joint } => FaultKind::Locked { joint },
        FaultLink::EncoderOffset { joint, offset_rad } => FaultKind::EncoderOffset {
            joint,
            offset: offset_rad,
        },
        FaultLink::EncoderDrift { joint, rate_rad_s } => FaultKind::EncoderDrift {
            joint,
            rate: rate_rad_s,
        },
        FaultLink::AdditiveTorque { joint, torque_nm } => FaultKind::AdditiveTorque {
            joint,
            torque: torque_nm,
        },
        FaultLink::BrakeSlip { .. } => bail!(
            "{link}: a brake acts only when the power is cut, which a monitored powered run never does"
        ),
        _ => bail!("{link}: no dynamics fault model for this kind"),
    };
    Ok(Fault::new(kind, onset))
}
