//! The minimum-effort stride of `limb control`, for `control --animate`: the chain
//! swinging from the hip over one period (played in a loop), with an arrow for the
//! torque of each actuated joint.

use super::chain::{motion as chain_motion, ChainRun};
use super::Motion;
use model_core::control::SwingSolution;

/// The stride of `s` for a chain of segment `lengths` (m) named `segments`.
pub fn motion(s: &SwingSolution, lengths: &[f64], segments: &[String], title: String) -> Motion {
    let dof = lengths.len();
    let t: Vec<f64> = s.samples.iter().map(|x| x.t_s).collect();
    let theta: Vec<Vec<f64>> = (0..dof)
        .map(|i| s.samples.iter().map(|x| x.state[i]).collect())
        .collect();
    // The actuated joints only: an unactuated joint's torque is zero throughout.
    let joints: Vec<String> = s.joints.iter().map(|j| j.name.clone()).collect();
    let torque: Vec<Vec<f64>> = s
        .joints
        .iter()
        .map(|j| {
            s.samples
                .iter()
                .map(|x| x.torques_nm.get(j.joint).copied().unwrap_or(0.0))
                .collect()
        })
        .collect();
    let mut m = chain_motion(&ChainRun {
        title,
        lengths,
        segments,
        t: &t,
        theta: &theta,
        joints: &joints,
        torque: &torque,
        looped: true,
    });
    // Joint j acts at the proximal end of segment j.
    for (tq, j) in m.torques.iter_mut().zip(&s.joints) {
        tq.point = j.joint.min(dof);
    }
    m
}
