//! The stride map P: the state just after a heel strike to the state just after the
//! next, and its Jacobian.
//!
//! The swing is integrated with DOP853 (rtol = atol = 1e-12) together with the
//! variational equations S' = J S, S(0) = I ([`Variational`]). The strike is armed
//! only after mid-stance: a first leg runs to theta1 = 0 (the hip over the stance
//! foot), a second from there to the zero of h(x) = theta1 + theta2 with h falling
//! (the swing foot, ahead of the hip, coming down to the slope); an earlier zero of h,
//! the swing foot passing the stance foot near vertical (scuffing, ignored as in
//! Garcia et al. 1998), is not a strike. Pausing the flow at mid-stance changes
//! nothing: S composes over the pause.
//!
//! At the strike time T(x0), h(x(T)) = 0, so dT/dx0 = -(dh S) / (dh f-), and
//! d x- / d x0 = (I - f- dh / (dh f-)) S: the saltation of the event time. The
//! stride map is P = Delta(x-) with Delta the strike, so dP/dx0 = dDelta(x-) (I - f- dh /
//! (dh f-)) S. (The f+ term of the full saltation matrix does not appear because the
//! map stops at the strike.)

use std::f64::consts::FRAC_PI_2;

use crate::integrate::variational::Variational;
use crate::integrate::{
    integrate, Control, Event, EventDetector, IntegrationError, Method, Observer, Options, Sampler,
};
use crate::model::dynamics::OdeSystem;
use crate::model::dynamics::{Dynamics, FirstOrder};

use super::section::{SectionStep, StraightWalker, Walking};

/// The integrator of a swing.
pub const STRIDE_METHOD: Method = Method::Dop853 {
    rtol: 1e-12,
    atol: 1e-12,
};

/// Why a stride did not end in a heel strike.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StrideError {
    /// The hip never passed over the stance foot: the walker fell (or rocked) back.
    #[error("the walker does not reach mid-stance: it falls back")]
    FellBack,
    /// The stance leg reached the slope before the swing foot did.
    #[error("the walker falls forward before the swing foot strikes")]
    FellForward,
    /// No strike within the time limit.
    #[error("no heel strike within {0} time units")]
    NoStrike(f64),
    /// A kneed walker's swing knee did not straighten (lock) within the time limit.
    #[error("the swing knee never locks (not straight within {0} time units)")]
    KneeNeverLocks(f64),
    /// A kneed walker's swing knee would hyperextend as the swing starts, instead of
    /// flexing.
    #[error("the swing knee does not flex after heel strike (it would hyperextend)")]
    KneeDoesNotFlex,
    /// A kneed walker's swing foot is below the slope, past mid-stance, when its knee
    /// locks: it would have struck with a bent knee.
    #[error("the swing foot reaches the slope before its knee locks")]
    StrikeBeforeKneeLock,
    /// The integrator failed.
    #[error(transparent)]
    Integration(#[from] IntegrationError),
}

/// One stride.
#[derive(Clone, Debug, PartialEq)]
pub struct Stride {
    /// The state just before the strike, x- (rad, rad/s).
    pub before: [f64; 4],
    /// The state just after, P(x0) = Delta(x-).
    pub after: [f64; 4],
    /// The step's duration T (s, or units of sqrt(L/g)).
    pub time: f64,
    /// dP/dx0, row-major (zero when not asked for).
    pub jacobian: [[f64; 4]; 4],
}

fn to4(x: &[f64]) -> [f64; 4] {
    [x[0], x[1], x[2], x[3]]
}

/// One stride of `walker` from x0 (the state just after a strike), with its Jacobian.
pub fn stride<W: StraightWalker + ?Sized>(
    walker: &W,
    x0: &[f64; 4],
) -> Result<Stride, StrideError> {
    stride_with(walker, x0, true)
}

/// One stride; the variational equations (and so the Jacobian) only when `jacobian`.
pub fn stride_with<W: StraightWalker + ?Sized>(
    walker: &W,
    x0: &[f64; 4],
    jacobian: bool,
) -> Result<Stride, StrideError> {
    if jacobian {
        let system = Variational::new(walker);
        let y0 = system.initial_state(x0);
        swing(walker, &system, &y0, true, &mut ())
    } else {
        swing(walker, &FirstOrder(walker), x0, false, &mut ())
    }
}

/// The swing from y0 to the strike; `extra` sees the flow too (up to each stop).
fn swing<W: StraightWalker + ?Sized, S: crate::model::dynamics::OdeSystem>(
    walker: &W,
    system: &S,
    y0: &[f64],
    with_jacobian: bool,
    extra: &mut dyn Observer,
) -> Result<Stride, StrideError> {
    let options = Options::default();
    // Generous: a step of the shipped gaits takes about 4 sqrt(L/g).
    let limit = 40.0 * (walker.leg_length() / walker.gravity()).sqrt();

    // Mid-stance, or omega1 turning positive before it: the walker rocks back.
    let mut mid = EventDetector::new(vec![
        Event::zero_of(0).falling().terminal(),
        Event::zero_of(2).rising().terminal(),
    ]);
    let first = integrate(
        system,
        STRIDE_METHOD,
        0.0,
        y0,
        limit,
        &options,
        (&mut mid, &mut *extra),
    )?;
    if !matches!(mid.hits().last(), Some(h) if h.event == 0) {
        return Err(StrideError::FellBack);
    }
    let mut strike = EventDetector::new(vec![
        Event::when(|_, y: &[f64]| y[0] + y[1]).falling().terminal(),
        Event::when(|_, y: &[f64]| y[0] + FRAC_PI_2)
            .falling()
            .terminal(),
    ]);
    integrate(
        system,
        STRIDE_METHOD,
        first.t,
        &first.x,
        first.t + limit,
        &options,
        (&mut strike, &mut *extra),
    )?;
    let hit = match strike.hits().last() {
        Some(h) if h.event == 0 => h,
        Some(_) => return Err(StrideError::FellForward),
        None => return Err(StrideError::NoStrike(limit)),
    };
    let before = to4(&hit.x[..4]);
    let after = walker.strike(&before);
    if !with_jacobian {
        return Ok(Stride {
            before,
            after,
            time: hit.t,
            jacobian: [[0.0; 4]; 4],
        });
    }
    let s = &hit.x[4..20];
    let mut acc = [0.0; 2];
    walker.accelerations(&before[..2], &before[2..], &mut acc);
    let f = [before[2], before[3], acc[0], acc[1]];
    let dh = [1.0, 1.0, 0.0, 0.0];
    let dh_f: f64 = (0..4).map(|k| dh[k] * f[k]).sum();
    // dx-/dx0 = (I - f dh / (dh f)) S
    let mut dx = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            let dh_s: f64 = (0..4).map(|k| dh[k] * s[k * 4 + j]).sum();
            dx[i][j] = s[i * 4 + j] - f[i] * dh_s / dh_f;
        }
    }
    let d_strike = walker.strike_jacobian(&before);
    let mut jacobian = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            jacobian[i][j] = (0..4).map(|k| d_strike[i][k] * dx[k][j]).sum();
        }
    }
    Ok(Stride {
        before,
        after,
        time: hit.t,
        jacobian,
    })
}

/// Appends to `out` the samples (t, map(x)) of `system`'s flow from (t0, x0) on the
/// grid t = k dt (k = 0, 1, ..) for t0 <= t < t1, integrated as a stride is
/// ([`STRIDE_METHOD`]); for drawing a stride whose events are already known.
pub(crate) fn sample_flow<S: OdeSystem + ?Sized>(
    system: &S,
    (t0, x0): (f64, &[f64]),
    t1: f64,
    dt: f64,
    out: &mut Vec<(f64, Vec<f64>)>,
    map: impl Fn(&[f64]) -> Vec<f64>,
) -> Result<(), StrideError> {
    let sampler = Sampler::every(dt, |t, x: &[f64]| {
        if t >= t0 && t < t1 {
            out.push((t, map(x)));
        }
        Control::Continue
    })?
    .anchored_at(0.0);
    integrate(
        system,
        STRIDE_METHOD,
        t0,
        x0,
        t1,
        &Options::default(),
        sampler,
    )?;
    Ok(())
}

/// After a strike of a straight-legged walker theta2 = -theta1, so the section
/// coordinates are z = (theta1, omega1, omega2) and x0 = (z0, -z0, z1, z2).
fn embed3(z: &[f64]) -> [f64; 4] {
    [z[0], -z[0], z[1], z[2]]
}

impl<W: StraightWalker> Walking for W {
    fn stride_samples(&self, z: &[f64], dt: f64) -> Result<Vec<(f64, Vec<f64>)>, StrideError> {
        let x0 = embed3(z);
        let step = stride_with(self, &x0, false)?;
        let mut out = Vec::new();
        sample_flow(
            &FirstOrder(self),
            (0.0, &x0),
            step.time,
            dt,
            &mut out,
            <[f64]>::to_vec,
        )?;
        out.push((step.time, step.before.to_vec()));
        Ok(out)
    }
    fn points(&self, x: &[f64]) -> Vec<[f64; 2]> {
        // Stance leg foot to hip (-sin, cos), swing leg hip to foot (sin, -cos)
        // (`model_symbolic::walker`).
        let l = StraightWalker::leg_length(self);
        let hip = [-l * x[0].sin(), l * x[0].cos()];
        vec![
            [0.0, 0.0],
            hip,
            [hip[0] + l * x[1].sin(), hip[1] - l * x[1].cos()],
        ]
    }
    fn name(&self) -> &str {
        StraightWalker::name(self)
    }
    fn slope(&self) -> f64 {
        StraightWalker::slope(self)
    }
    fn leg_length(&self) -> f64 {
        StraightWalker::leg_length(self)
    }
    fn gravity(&self) -> f64 {
        Dynamics::gravity(self)
    }
    fn dimensionless(&self) -> bool {
        StraightWalker::dimensionless(self)
    }
    fn state_names(&self) -> Vec<String> {
        ["theta1", "theta2", "omega1", "omega2"]
            .map(String::from)
            .to_vec()
    }
    fn section_dim(&self) -> usize {
        3
    }
    fn embed(&self, z: &[f64]) -> Vec<f64> {
        embed3(z).to_vec()
    }
    fn reduce(&self, x: &[f64]) -> Vec<f64> {
        vec![x[0], x[2], x[3]]
    }
    /// The reduced map P_z(z) = R P(E z), with Jacobian R dP E (R drops theta2).
    fn step(&self, z: &[f64], jacobian: bool) -> Result<SectionStep, StrideError> {
        let s = stride_with(self, &embed3(z), jacobian)?;
        let rows = [0, 2, 3];
        let j = &s.jacobian;
        let dp = jacobian.then(|| {
            nalgebra::DMatrix::from_fn(3, 3, |r, c| {
                let i = rows[r];
                match c {
                    0 => j[i][0] - j[i][1],
                    1 => j[i][2],
                    _ => j[i][3],
                }
            })
        });
        Ok(SectionStep {
            z: vec![s.after[0], s.after[2], s.after[3]],
            before: s.before.to_vec(),
            after: s.after.to_vec(),
            time: s.time,
            jacobian: dp,
        })
    }
    /// A grid scaled by the slope (Garcia's stance angle ~ gamma^(1/3) law); the swing
    /// rate from the simplest walker's strike (Garcia's Eq. 4 after the exchange), a fair
    /// start for the others too.
    fn starts(&self) -> Vec<Vec<f64>> {
        let gamma = StraightWalker::slope(self).abs().max(1e-6);
        let rate = (Dynamics::gravity(self) / StraightWalker::leg_length(self)).sqrt();
        let mut out = Vec::new();
        for theta_scale in [0.93, 0.96, 1.0, 1.05, 0.8, 1.2, 1.5, 0.6, 2.0] {
            let theta = (theta_scale * gamma.cbrt()).min(0.6);
            for rate_scale in [1.0, 1.05, 0.95, 0.9, 1.1, 1.2, 1.3, 1.45, 0.8] {
                let omega1 = -rate_scale * theta * rate;
                out.push(vec![theta, omega1, omega1 * (2.0 * theta).cos()]);
            }
        }
        out
    }
    /// 2 L sin(theta1+).
    fn step_length(&self, step: &SectionStep) -> f64 {
        2.0 * StraightWalker::leg_length(self) * step.after[0].sin().abs()
    }
    /// (theta2- - theta1-)/2.
    fn half_interleg_angle(&self, step: &SectionStep) -> f64 {
        0.5 * (step.before[1] - step.before[0])
    }
    fn energy(&self, x: &[f64]) -> f64 {
        Dynamics::energy(self, &x[..2], &x[2..4])
    }
}

#[cfg(test)]
mod sample_tests {
    use crate::walk::builtin_walker;

    #[test]
    fn a_sampled_stride_starts_at_x0_and_ends_at_the_strike_of_the_unsampled_one() {
        let walker = builtin_walker("compass", 0.05).unwrap().unwrap();
        let z = [0.27, -1.09, -0.38];
        let stride = walker.step(&z, false).unwrap();
        let (t, x): (Vec<f64>, Vec<Vec<f64>>) =
            walker.stride_samples(&z, 0.01).unwrap().into_iter().unzip();
        assert_eq!(t[0], 0.0);
        assert_eq!(x[0], walker.embed(&z));
        // Every 10 ms up to the strike, which ends the samples at its own time.
        assert!(t
            .windows(2)
            .all(|w| w[1] > w[0] && w[1] - w[0] <= 0.01 + 1e-12));
        assert!((t[t.len() - 1] - stride.time).abs() < 1e-12);
        let last = &x[x.len() - 1];
        for (a, b) in last.iter().zip(&stride.before) {
            assert!((a - b).abs() < 1e-9, "{last:?} vs {:?}", stride.before);
        }
    }
}
