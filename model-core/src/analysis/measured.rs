//! Measured gait from a motion-capture file: the conversion from the data layer's
//! [`C3d`] to the analysis's [`MeasuredGait`], kept on the analysis side so that `data`
//! depends only on `model`.

use crate::analysis::asymmetry::MeasuredGait;
use crate::data::c3d::{C3d, C3dError};

impl MeasuredGait {
    /// The measured gait of a C3D file's Plug-in-Gait outputs: the X components
    /// (sagittal flexion, degrees per `POINT:ANGLE_UNITS`) of `LHipAngles`,
    /// `LKneeAngles`, `RHipAngles`, `RKneeAngles`, and the `Foot Strike` events per side
    /// as heel strikes.
    pub fn from_c3d(c3d: &C3d) -> Result<Self, C3dError> {
        if let Some(units) = c3d
            .parameter("POINT", "ANGLE_UNITS")
            .and_then(|p| p.strings())
        {
            if units
                .first()
                .is_some_and(|u| !u.eq_ignore_ascii_case("deg"))
            {
                return Err(C3dError::WrongParameter {
                    group: "POINT".into(),
                    name: "ANGLE_UNITS".into(),
                    reason: format!("expected deg, found {:?}", units[0]),
                });
            }
        }
        Ok(MeasuredGait {
            time_s: c3d.times(),
            left_hip_deg: c3d.point_component("LHipAngles", 0)?,
            left_knee_deg: c3d.point_component("LKneeAngles", 0)?,
            right_hip_deg: c3d.point_component("RHipAngles", 0)?,
            right_knee_deg: c3d.point_component("RKneeAngles", 0)?,
            left_heel_strikes_s: c3d.event_times("Foot Strike", "Left"),
            right_heel_strikes_s: c3d.event_times("Foot Strike", "Right"),
        })
    }
}
