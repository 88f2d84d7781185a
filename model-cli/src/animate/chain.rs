//! A hanging chain's motion from its absolute angles: the forward kinematics of
//! `docs/conventions.md` "Angles" (hip at the origin, x forward, y up, each angle
//! from the downward vertical, positive forward), so joint k + 1 sits at
//! sum_{i <= k} L_i (sin theta_i, -cos theta_i).

use super::{Motion, Role, Torque, Trace, ViewRule};

/// The chain's points (m) for absolute angles `theta` (rad) and lengths `lengths` (m):
/// the hip, then the end of each segment.
pub fn points(lengths: &[f64], theta: &[f64]) -> Vec<[f64; 2]> {
    let mut p = [0.0, 0.0];
    let mut out = Vec::with_capacity(lengths.len() + 1);
    out.push(p);
    for (l, th) in lengths.iter().zip(theta) {
        p = [p[0] + l * th.sin(), p[1] - l * th.cos()];
        out.push(p);
    }
    out
}

/// What a chain's motion is made of.
pub struct ChainRun<'a> {
    /// The title line.
    pub title: String,
    /// Segment lengths (m), proximal first.
    pub lengths: &'a [f64],
    /// Segment names, proximal first.
    pub segments: &'a [String],
    /// Sample times (s).
    pub t: &'a [f64],
    /// `theta[i][k]`: angle of segment i at sample k (rad).
    pub theta: &'a [Vec<f64>],
    /// Joint names and `torque[j][k]` (N m) of joint j (at the proximal end of
    /// segment j) at sample k; empty for a passive run.
    pub joints: &'a [String],
    /// The joints' torques.
    pub torque: &'a [Vec<f64>],
    /// True when the samples are one period.
    pub looped: bool,
}

/// The motion of a chain swinging from a fixed hip, its distal end trailed.
pub fn motion(run: &ChainRun<'_>) -> Motion {
    let n = run.lengths.len();
    let points = (0..run.t.len())
        .map(|k| {
            let th: Vec<f64> = run.theta.iter().map(|v| v[k]).collect();
            points(run.lengths, &th)
        })
        .collect();
    let angles = run
        .theta
        .iter()
        .enumerate()
        .map(|(i, v)| Trace {
            name: format!("theta{} ({})", i + 1, run.segments[i]),
            values: v.clone(),
        })
        .collect();
    let torques = run
        .joints
        .iter()
        .zip(run.torque)
        .enumerate()
        .filter(|(j, _)| *j < n)
        .map(|(j, (name, values))| Torque {
            name: name.clone(),
            point: j,
            values: values.clone(),
        })
        .collect();
    Motion {
        title: run.title.clone(),
        t: run.t.to_vec(),
        points,
        segments: run.segments.to_vec(),
        roles: vec![Role::Stance; n],
        angles,
        torques,
        ground: None,
        strikes: Vec::new(),
        trail: n,
        looped: run.looped,
        view: ViewRule::Reach(run.lengths.iter().sum()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ankle_is_where_the_conventions_put_it() {
        let (l1, l2, t1, t2) = (0.4, 0.45, 0.3f64, -0.2f64);
        let p = points(&[l1, l2], &[t1, t2]);
        assert_eq!(p[0], [0.0, 0.0]);
        let x = l1 * t1.sin() + l2 * t2.sin();
        let y = -l1 * t1.cos() - l2 * t2.cos();
        assert!((p[2][0] - x).abs() < 1e-15 && (p[2][1] - y).abs() < 1e-15);
        // Hanging straight down, the ankle is L1 + L2 below the hip.
        assert_eq!(points(&[l1, l2], &[0.0, 0.0])[2], [0.0, -(l1 + l2)]);
    }
}
