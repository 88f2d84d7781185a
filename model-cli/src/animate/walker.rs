//! A passive walker's motion over a few strides of a gait, for `walk --animate`: each
//! stride sampled by [`Walking::stride_samples`], its points placed at the stance
//! foot's position along the slope, and the slope's frame turned by the slope angle
//! gamma so that the ground descends to the right: a point (x along the slope
//! downhill, y along its normal) is drawn at (x cos gamma + y sin gamma,
//! -x sin gamma + y cos gamma).

use super::{Motion, Role, Strike, Trace, ViewRule};
use model_core::walk::{StrideError, Walking};

/// The number of strides `walk --animate` draws.
pub const STRIDES: usize = 4;

/// The motion of `strides` strides of `walker` from the post-strike section point `z`
/// (a gait's fixed point), sampled every `dt` (s, or sqrt(L/g)).
pub fn motion(
    walker: &dyn Walking,
    z: &[f64],
    strides: usize,
    dt: f64,
    title: String,
) -> Result<Motion, StrideError> {
    let (sin, cos) = walker.slope().sin_cos();
    let world = |p: [f64; 2]| [p[0] * cos + p[1] * sin, -p[0] * sin + p[1] * cos];
    let names = walker.state_names();
    let dof = names.len() / 2;
    let mut angles: Vec<Trace> = names[..dof]
        .iter()
        .map(|n| Trace {
            name: n.clone(),
            values: Vec::new(),
        })
        .collect();
    let (mut t, mut points, mut strikes) = (Vec::new(), Vec::new(), Vec::new());
    let (mut foot, mut t0, mut z) = (0.0, 0.0, z.to_vec());
    for _ in 0..strides {
        let samples = walker.stride_samples(&z, dt)?;
        for (ts, x) in &samples {
            t.push(t0 + ts);
            points.push(
                walker
                    .points(x)
                    .into_iter()
                    .map(|p| world([p[0] + foot, p[1]]))
                    .collect::<Vec<_>>(),
            );
            for (a, v) in angles.iter_mut().zip(x) {
                a.values.push(*v);
            }
        }
        let (t_end, x_end) = samples.last().ok_or(StrideError::NoStrike(0.0))?;
        // The swing foot where it strikes becomes the next stance foot.
        let swing_foot = walker.points(x_end).last().copied().unwrap_or([0.0, 0.0]);
        foot += swing_foot[0];
        strikes.push(Strike {
            t: t0 + t_end,
            at: world([foot, 0.0]),
        });
        t0 += t_end;
        z = walker.step(&z, false)?.z;
    }
    let segments: Vec<String> = match dof {
        2 => vec!["stance leg".into(), "swing leg".into()],
        _ => vec![
            "stance leg".into(),
            "swing thigh".into(),
            "swing shank".into(),
        ],
    };
    let mut roles = vec![Role::Swing; segments.len()];
    roles[0] = Role::Stance;
    let leg = walker.leg_length();
    Ok(Motion {
        title,
        t,
        points,
        roles,
        trail: 1,
        segments,
        angles,
        torques: Vec::new(),
        ground: Some([world([-leg, 0.0]), world([foot + leg, 0.0])]),
        strikes,
        looped: false,
        view: ViewRule::Fit,
    })
}
