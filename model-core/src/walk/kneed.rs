//! A kneed walker at run time: the two phases and two impacts of
//! [`model_symbolic::kneed`] with numbers for the parameters, compiled to register
//! machines, and its stride map on the section just after a heel strike.
//!
//! # State and section
//!
//! The full state is x = (theta1, theta2, theta3, omega1, omega2, omega3) (rad, rad/s):
//! stance leg, swing thigh, swing shank, angles from the slope normal, positive with the
//! distal end downhill (see `model_symbolic::kneed`). Just after a heel strike the new
//! swing leg leaves the ground straight and turning as one body: theta2 = theta3 =
//! theta1- (the old stance leg), which the locked strike condition theta1- + theta2- = 0
//! of legs of equal length makes -theta1+, and omega3 = omega2. The section coordinates
//! are therefore z = (theta1, omega1, omega2) and x0 = (z0, -z0, -z0, z1, z2, z2).
//! (omega3 is left out for the same reason theta2 is: the strike fixes it. A start with
//! omega3 != omega2 would have the knee opening at once or driven into its stop at
//! t = 0, so the stride map is not smooth across omega3 = omega2.)
//!
//! # One stride
//!
//! 1. **unlocked** (3 DOF) until the knee straightens: phi = theta3 - theta2 rises
//!    through zero (the swing starts at phi = 0 with the knee flexing, phi'' < 0;
//!    otherwise [`StrideError::KneeDoesNotFlex`]);
//! 2. **knee lock**: omega+ (2) = K(q-) omega- (3), a plastic impact;
//! 3. **locked** (2 DOF) until the heel strike, theta1 + theta2 falling through zero,
//!    armed only after mid-stance (theta1 falling through 0) as in [`super::stride`];
//! 4. **heel strike**: x+ = (theta2-, theta1-, theta1-, G(q-) omega-).
//!
//! Mid-stance may come before or after the knee lock. Before it, omega1 turning positive
//! is a fall back ([`StrideError::FellBack`]); theta1 < -pi/2 in either phase a fall
//! forward. If the knee locks past mid-stance with the swing foot already below the
//! slope (theta1 + theta2 < 0), the foot would have struck with a bent knee:
//! [`StrideError::StrikeBeforeKneeLock`]. The swing foot passing the slope during the
//! unlocked phase is otherwise not an event (as scuffing near mid-stance is not for the
//! straight walker, Garcia et al. 1998).
//!
//! # Sensitivity
//!
//! Each phase is integrated with DOP853 (rtol = atol = 1e-12) with its variational
//! equations S' = J S. At the knee lock, an event in the middle of the stride, the full
//! saltation matrix carries S across:
//! Xi = dDelta + (f+ - dDelta f-) dh / (dh f-), h = theta3 - theta2, f- the unlocked
//! field before and f+ the locked field after (4 x 6). At the final heel strike the
//! map stops, so the truncated form dDelta (I - f- dh / (dh f-)) of [`super::stride`]
//! applies. dP/dx0 = dDelta_hs (I - f- dh/(dh f-)) S_locked Xi S_unlocked. (In this
//! product Xi's f+ term drops out: the locked flow carries f+ to the field at the
//! strike, S_locked f+ = f_s, which the final truncation annihilates. It is kept so
//! that S_locked Xi S_unlocked is the true sensitivity of the state between the
//! impacts.)
//!
//! # Evaluation
//!
//! The stride runs on [`KneedEquations`]: the eight numeric functions of
//! `model_symbolic::kneed_functions` (M and f of each phase with their derivatives, the
//! energies, the impact maps with their derivatives in q). A walker declared in
//! `limb_model!` implements it with generated code; [`super::KneedRuntimeWalker`] with
//! register machines. M q'' = f is solved numerically (n <= 3) at each evaluation.
//! [`impl_kneed_walking!`](crate::__impl_kneed_walking) gives either the
//! [`Walking`] interface on the section.

use std::f64::consts::FRAC_PI_2;

use nalgebra::DMatrix;

use crate::integrate::{integrate, Event, EventDetector, Options};
use crate::model::dynamics::OdeSystem;
use crate::numeric::linalg::{lu_factor, lu_solve};

use super::section::SectionStep;
use super::stride::{StrideError, STRIDE_METHOD};

/// A kneed walker's constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KneedConstants {
    /// Leg length hip to foot, thigh plus shank (m; 1 for a dimensionless walker).
    pub leg_length: f64,
    /// g (m/s^2; 1 for a dimensionless walker).
    pub gravity: f64,
    /// The slope gamma (rad).
    pub slope: f64,
    /// The machine's total mass (kg): hip, two legs, two feet.
    pub total_mass: f64,
    /// True when times are in units of sqrt(L/g) and lengths of L.
    pub dimensionless: bool,
}

/// A kneed walker's equations: the functions of `model_symbolic::kneed_functions`
/// evaluated for numbers. The unlocked phase has q, w = (theta1, theta2, theta3) and
/// their rates; the locked phase (theta1, theta2). Layouts are those of
/// `model_symbolic::kneed_functions::KneedFunction`: matrices row-major, derivatives in
/// q_k as blocks `[k][i][j]`.
pub trait KneedEquations: Sync {
    /// The walker's name.
    fn walker_name(&self) -> &str;
    /// Its constants.
    fn constants(&self) -> KneedConstants;
    /// Unlocked: M (3 x 3), f (3).
    fn unlocked_equations(&self, q: &[f64; 3], w: &[f64; 3]) -> [f64; 12];
    /// Unlocked: M, f, df/dq (`[i][k]`), df/dw (`[i][k]`), dM/dq (`[k][i][j]`).
    fn unlocked_parts(&self, q: &[f64; 3], w: &[f64; 3]) -> [f64; 57];
    /// Unlocked: K, V (J).
    fn unlocked_energies(&self, q: &[f64; 3], w: &[f64; 3]) -> [f64; 2];
    /// Locked: M (2 x 2), f (2).
    fn locked_equations(&self, q: &[f64; 2], w: &[f64; 2]) -> [f64; 6];
    /// Locked: M, f, df/dq, df/dw, dM/dq.
    fn locked_parts(&self, q: &[f64; 2], w: &[f64; 2]) -> [f64; 22];
    /// Locked: K, V (J).
    fn locked_energies(&self, q: &[f64; 2], w: &[f64; 2]) -> [f64; 2];
    /// The knee lock's system at the unlocked q: A (2 x 2), B (2 x 3), then dA/dq_k,
    /// dB/dq_k for each k, with (omega1+, omega2+) = A^-1 B w-.
    fn knee_lock_system(&self, q: &[f64; 3]) -> [f64; 40];
    /// The heel strike's system at the locked q: A (2 x 2), B (2 x 2), then dA/dq_k,
    /// dB/dq_k, with v = A^-1 B w- the rates before the legs exchange.
    fn heel_strike_system(&self, q: &[f64; 2]) -> [f64; 24];

    /// The knee lock at the unlocked q: K (2 x 3) with w+ = K w-, then dK/dq_k
    /// (`[k][i][j]`).
    fn knee_lock(&self, q: &[f64; 3]) -> [f64; 24] {
        let mut out = [0.0; 24];
        impact_map(&self.knee_lock_system(q), 3, &[0, 1], &mut out);
        out
    }

    /// The heel strike at the locked q: G (3 x 2) with w+ = G w-, then dG/dq_k: the
    /// new stance leg is the old swing leg, the new swing thigh and shank turn at the
    /// old stance leg's rate.
    fn heel_strike(&self, q: &[f64; 2]) -> [f64; 18] {
        let mut out = [0.0; 18];
        impact_map(&self.heel_strike_system(q), 2, &[1, 0, 0], &mut out);
        out
    }

    /// Starting points on the section for the gait search ([`default_starts`]).
    fn gait_starts(&self) -> Vec<Vec<f64>> {
        let c = self.constants();
        default_starts(c.gravity, c.leg_length)
    }

    /// The machine's total mass (kg): hip, two legs, two feet.
    fn total_mass(&self) -> f64 {
        self.constants().total_mass
    }

    /// H of the unlocked machine at a full state (6) (J).
    fn unlocked_energy(&self, x: &[f64]) -> f64 {
        let [k, v] = self.unlocked_energies(&three(&x[..3]), &three(&x[3..6]));
        k + v
    }

    /// H of the locked machine at a locked state (theta1, theta2, omega1, omega2) (J).
    fn locked_energy(&self, x: &[f64]) -> f64 {
        let [k, v] = self.locked_energies(&two(&x[..2]), &two(&x[2..4]));
        k + v
    }

    /// The unlocked phase's accelerations at a full state (6).
    fn unlocked_accelerations(&self, x: &[f64]) -> [f64; 3] {
        let mut acc = [0.0; 3];
        Phase::unlocked(self).accelerations(&x[..3], &x[3..6], &mut acc);
        acc
    }

    /// The knee lock's velocity map K(q) (2 x 3) at q = (theta1, theta2, theta3).
    fn knee_lock_map(&self, q: &[f64]) -> [[f64; 3]; 2] {
        let out = self.knee_lock(&three(q));
        [0, 1].map(|i| [0, 1, 2].map(|j| out[i * 3 + j]))
    }

    /// One stride from a full post-strike state x0 (6), with every intermediate state
    /// and, when `jacobian`, d x+ / d x0 (6 x 6).
    fn stride(&self, x0: &[f64], jacobian: bool) -> Result<KneedStride, StrideError> {
        stride(self, x0, jacobian)
    }
}

/// An impact's velocity map K = E A^-1 B and its derivatives
/// dK/dq_k = E A^-1 (dB_k - dA_k A^-1 B) from its system `[A, B, (dA_k, dB_k) for each
/// k]` (A 2 x 2, B 2 x n, n coordinates), E the rows `rates_after`; into `out` as K
/// (rows x n), then dK/dq_k (`[k][i][j]`).
fn impact_map(system: &[f64], n: usize, rates_after: &[usize], out: &mut [f64]) {
    let block = 4 + 2 * n;
    let inverse = |a: &[f64]| {
        let det = a[0] * a[3] - a[1] * a[2];
        [a[3] / det, -a[1] / det, -a[2] / det, a[0] / det]
    };
    // A^-1 M for a 2 x n block M.
    let solve = |inv: &[f64; 4], m: &[f64], j: usize| {
        [
            inv[0] * m[j] + inv[1] * m[n + j],
            inv[2] * m[j] + inv[3] * m[n + j],
        ]
    };
    let inv = inverse(&system[..4]);
    let b = &system[4..block];
    let rows = rates_after.len();
    // V = A^-1 B (2 x n).
    let mut v = [0.0; 6];
    for j in 0..n {
        let c = solve(&inv, b, j);
        v[j] = c[0];
        v[n + j] = c[1];
    }
    for (i, &r) in rates_after.iter().enumerate() {
        out[i * n..(i + 1) * n].copy_from_slice(&v[r * n..(r + 1) * n]);
    }
    for k in 0..n {
        let d = &system[block * (1 + k)..block * (2 + k)];
        let (da, db) = (&d[..4], &d[4..]);
        // dB_k - dA_k V (2 x n).
        let mut rhs = [0.0; 6];
        for i in 0..2 {
            for j in 0..n {
                rhs[i * n + j] = db[i * n + j] - (da[i * 2] * v[j] + da[i * 2 + 1] * v[n + j]);
            }
        }
        let base = rows * n * (1 + k);
        for j in 0..n {
            let c = solve(&inv, &rhs, j);
            for (i, &r) in rates_after.iter().enumerate() {
                out[base + i * n + j] = c[r];
            }
        }
    }
}

fn three(x: &[f64]) -> [f64; 3] {
    [x[0], x[1], x[2]]
}

fn two(x: &[f64]) -> [f64; 2] {
    [x[0], x[1]]
}

/// M (n x n, row-major, n <= 3) factorised once by [`lu_factor`], for several solves;
/// a singular M makes every solution NaN, which the integrator reports.
struct Factored {
    n: usize,
    lu: [f64; 9],
    piv: [usize; 3],
    singular: bool,
}

impl Factored {
    fn new(n: usize, m: &[f64]) -> Factored {
        let mut lu = [0.0; 9];
        lu[..n * n].copy_from_slice(&m[..n * n]);
        let mut piv = [0; 3];
        let singular = lu_factor(&mut lu[..n * n], n, &mut piv[..n]).is_err();
        Factored {
            n,
            lu,
            piv,
            singular,
        }
    }

    /// b := M^-1 b.
    fn solve(&self, b: &mut [f64]) {
        let n = self.n;
        if self.singular {
            b[..n].fill(f64::NAN);
        } else {
            lu_solve(&self.lu[..n * n], n, &self.piv[..n], &mut b[..n]);
        }
    }

    /// Each of the `k` columns of the row-major n x k block `b` := M^-1 column.
    fn solve_columns(&self, b: &mut [f64], k: usize) {
        let mut column = [0.0; 3];
        for c in 0..k {
            for i in 0..self.n {
                column[i] = b[i * k + c];
            }
            self.solve(&mut column);
            for i in 0..self.n {
                b[i * k + c] = column[i];
            }
        }
    }
}

/// One phase of a walker's equations: M q'' = f and the parts of its Jacobian.
struct Phase<'a, E: ?Sized> {
    equations: &'a E,
    locked: bool,
}

impl<E: ?Sized> Clone for Phase<'_, E> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<E: ?Sized> Copy for Phase<'_, E> {}

impl<'a, E: KneedEquations + ?Sized> Phase<'a, E> {
    fn unlocked(equations: &'a E) -> Self {
        Phase {
            equations,
            locked: false,
        }
    }

    fn locked(equations: &'a E) -> Self {
        Phase {
            equations,
            locked: true,
        }
    }

    /// The number of coordinates.
    fn n(&self) -> usize {
        if self.locked {
            2
        } else {
            3
        }
    }

    /// M, f into `out` (n^2 + n).
    fn equations(&self, q: &[f64], w: &[f64], out: &mut [f64]) {
        if self.locked {
            out[..6].copy_from_slice(&self.equations.locked_equations(&two(q), &two(w)));
        } else {
            out[..12].copy_from_slice(&self.equations.unlocked_equations(&three(q), &three(w)));
        }
    }

    /// M, f, df/dq, df/dw, dM/dq into `out` (n^2 + n + 2 n^2 + n^3).
    fn parts(&self, q: &[f64], w: &[f64], out: &mut [f64]) {
        if self.locked {
            out[..22].copy_from_slice(&self.equations.locked_parts(&two(q), &two(w)));
        } else {
            out[..57].copy_from_slice(&self.equations.unlocked_parts(&three(q), &three(w)));
        }
    }

    /// q'' at (q, w).
    fn accelerations(&self, q: &[f64], w: &[f64], acc: &mut [f64]) {
        let n = self.n();
        let mut out = [0.0; 12];
        self.equations(q, w, &mut out);
        acc[..n].copy_from_slice(&out[n * n..n * n + n]);
        Factored::new(n, &out[..n * n]).solve(acc);
    }

    /// x' = (w, q'') and, when `jac` is given, its Jacobian (2n x 2n, row-major).
    fn field(&self, x: &[f64], dx: &mut [f64], jac: Option<&mut [f64]>) {
        let n = self.n();
        let (q, w) = (&x[..n], &x[n..2 * n]);
        let Some(jac) = jac else {
            dx[..n].copy_from_slice(w);
            self.accelerations(q, w, &mut dx[n..2 * n]);
            return;
        };
        // n^2 + n + 2 n^2 + n^3 <= 57 for n = 3.
        let mut out = [0.0; 57];
        self.parts(q, w, &mut out);
        let m = Factored::new(n, &out[..n * n]);
        let f = &out[n * n..n * n + n];
        let dfdq = &out[n * n + n..2 * n * n + n];
        let dfdw = &out[2 * n * n + n..3 * n * n + n];
        let dmdq = &out[3 * n * n + n..3 * n * n + n + n * n * n];
        // One factorisation of M for q'' and the 2n columns of d q''/d x:
        // d q''/d q_k = M^-1 (df/dq_k - dM/dq_k q''), d q''/d w_k = M^-1 df/dw_k,
        // so first q'', then the columns, which need it.
        let mut acc = [0.0; 3];
        acc[..n].copy_from_slice(f);
        m.solve(&mut acc);
        let k = 2 * n;
        let mut rhs = [0.0; 18];
        for i in 0..n {
            for c in 0..n {
                let dm_acc: f64 = (0..n).map(|j| dmdq[c * n * n + i * n + j] * acc[j]).sum();
                rhs[i * k + c] = dfdq[i * n + c] - dm_acc;
                rhs[i * k + n + c] = dfdw[i * n + c];
            }
        }
        m.solve_columns(&mut rhs[..n * k], k);
        dx[..n].copy_from_slice(w);
        dx[n..2 * n].copy_from_slice(&acc[..n]);
        jac[..k * k].fill(0.0);
        for i in 0..n {
            jac[i * k + n + i] = 1.0;
            for c in 0..k {
                jac[(n + i) * k + c] = rhs[i * k + c];
            }
        }
    }
}

/// A phase as an ODE, with its variational equations S' = J S when `sensitivity`
/// (state (x, S), S row-major 2n x 2n).
struct Flow<'a, E: ?Sized> {
    phase: Phase<'a, E>,
    sensitivity: bool,
}

impl<E: KneedEquations + ?Sized> OdeSystem for Flow<'_, E> {
    fn dim(&self) -> usize {
        let k = 2 * self.phase.n();
        if self.sensitivity {
            k + k * k
        } else {
            k
        }
    }

    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        let k = 2 * self.phase.n();
        if !self.sensitivity {
            self.phase.field(x, dx, None);
            return;
        }
        let mut jac = [0.0; 36];
        self.phase.field(x, dx, Some(&mut jac));
        let s = &x[k..];
        let ds = &mut dx[k..];
        for i in 0..k {
            for j in 0..k {
                ds[i * k + j] = (0..k).map(|l| jac[i * k + l] * s[l * k + j]).sum();
            }
        }
    }
}

/// One stride of a kneed walker with every intermediate state.
#[derive(Clone, Debug, PartialEq)]
pub struct KneedStride {
    /// The state it starts from (6).
    pub start: Vec<f64>,
    /// The unlocked state just before the knee lock (6).
    pub before_lock: Vec<f64>,
    /// The locked state just after it (theta1, theta2, omega1, omega2).
    pub after_lock: Vec<f64>,
    /// The time of the knee lock (s, or sqrt(L/g)).
    pub lock_time: f64,
    /// True when the knee locked before mid-stance.
    pub locked_before_mid_stance: bool,
    /// The locked state just before the heel strike (4).
    pub before_strike: Vec<f64>,
    /// The state just after it (6), the next stride's start.
    pub after_strike: Vec<f64>,
    /// The stride's duration (s, or sqrt(L/g)).
    pub time: f64,
    /// d after_strike / d start (6 x 6), when asked for.
    pub jacobian: Option<DMatrix<f64>>,
}

/// Which event ends a phase.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum End {
    KneeLock,
    HeelStrike,
}

/// Integrates `phase` from (t, y) until its ending event (`end`), handling mid-stance
/// and the falls; returns the time and the state there.
fn run_phase<E: KneedEquations + ?Sized>(
    phase: Phase<'_, E>,
    sensitivity: bool,
    mut t: f64,
    mut y: Vec<f64>,
    past_mid: &mut bool,
    end: End,
) -> Result<(f64, Vec<f64>), StrideError> {
    let c = phase.equations.constants();
    let flow = Flow { phase, sensitivity };
    let n = phase.n();
    let limit = 40.0 * (c.leg_length / c.gravity).sqrt();
    let options = Options::default();
    loop {
        // Events: 0 the phase's end, 1 falling forward, then (before mid-stance) 2
        // mid-stance and 3 falling back.
        let ending = match end {
            End::KneeLock => Event::when(|_, y: &[f64]| y[2] - y[1]).rising(),
            End::HeelStrike => Event::when(|_, y: &[f64]| y[0] + y[1]).falling(),
        };
        let mut events = vec![
            ending.terminal(),
            Event::when(|_, y: &[f64]| y[0] + FRAC_PI_2)
                .falling()
                .terminal(),
        ];
        if !*past_mid {
            events.push(Event::zero_of(0).falling().terminal());
            events.push(Event::zero_of(n).rising().terminal());
        }
        // The strike is armed only past mid-stance: before it, the phase runs to
        // mid-stance alone (a function that never crosses zero keeps the events'
        // indices).
        if end == End::HeelStrike && !*past_mid {
            events[0] = Event::when(|_, _: &[f64]| 1.0);
        }
        let mut detector = EventDetector::new(events);
        integrate(&flow, STRIDE_METHOD, t, &y, limit, &options, &mut detector)?;
        let Some(hit) = detector.hits().last() else {
            return Err(match end {
                End::KneeLock => StrideError::KneeNeverLocks(limit),
                End::HeelStrike => StrideError::NoStrike(limit),
            });
        };
        match hit.event {
            0 => return Ok((hit.t, hit.x.clone())),
            1 => return Err(StrideError::FellForward),
            2 => {
                *past_mid = true;
                t = hit.t;
                y = hit.x.clone();
            }
            _ => return Err(StrideError::FellBack),
        }
    }
}

/// One stride of `e` from a full post-strike state x0 (6) (the module docs'
/// steps 1 to 4), with d x+ / d x0 when `jacobian`.
pub fn stride<E: KneedEquations + ?Sized>(
    e: &E,
    x0: &[f64],
    jacobian: bool,
) -> Result<KneedStride, StrideError> {
    // The knee must flex as the swing starts: phi = 0, phi' = omega3 - omega2, and
    // with phi' = 0 the sign of phi''.
    let acc = e.unlocked_accelerations(x0);
    let phi_rate = x0[5] - x0[4];
    if x0[2] - x0[1] == 0.0 && (phi_rate > 0.0 || (phi_rate == 0.0 && acc[2] - acc[1] > 0.0)) {
        return Err(StrideError::KneeDoesNotFlex);
    }
    let with_identity = |x: &[f64], k: usize| {
        let mut y = x.to_vec();
        if jacobian {
            y.extend((0..k * k).map(|i| if i % (k + 1) == 0 { 1.0 } else { 0.0 }));
        }
        y
    };
    let mut past_mid = false;
    let (t_lock, y_lock) = run_phase(
        Phase::unlocked(e),
        jacobian,
        0.0,
        with_identity(x0, 6),
        &mut past_mid,
        End::KneeLock,
    )?;
    let locked_before_mid_stance = !past_mid;
    let before_lock = y_lock[..6].to_vec();
    // The knee lock.
    let k_out = e.knee_lock(&three(&before_lock[..3]));
    let w_minus = &before_lock[3..6];
    let w_lock: Vec<f64> = (0..2)
        .map(|i| (0..3).map(|j| k_out[i * 3 + j] * w_minus[j]).sum())
        .collect();
    let after_lock = vec![before_lock[0], before_lock[1], w_lock[0], w_lock[1]];
    if past_mid && after_lock[0] + after_lock[1] < 0.0 {
        return Err(StrideError::StrikeBeforeKneeLock);
    }
    let (t_strike, y_strike) = run_phase(
        Phase::locked(e),
        jacobian,
        t_lock,
        with_identity(&after_lock, 4),
        &mut past_mid,
        End::HeelStrike,
    )?;
    let before_strike = y_strike[..4].to_vec();
    let g_out = e.heel_strike(&two(&before_strike[..2]));
    let w_strike: Vec<f64> = (0..3)
        .map(|i| {
            (0..2)
                .map(|j| g_out[i * 2 + j] * before_strike[2 + j])
                .sum()
        })
        .collect();
    let after_strike = vec![
        before_strike[1],
        before_strike[0],
        before_strike[0],
        w_strike[0],
        w_strike[1],
        w_strike[2],
    ];
    let jacobian = jacobian.then(|| {
        stride_jacobian(
            e,
            &y_lock,
            &k_out,
            &after_lock,
            &y_strike,
            &g_out,
            &before_strike,
        )
    });
    Ok(KneedStride {
        start: x0.to_vec(),
        before_lock,
        after_lock,
        lock_time: t_lock,
        locked_before_mid_stance,
        before_strike,
        after_strike,
        time: t_strike,
        jacobian,
    })
}

/// dP/dx0 = dDelta_hs (I - f- dh/(dh f-)) S_locked Xi S_unlocked (module docs).
fn stride_jacobian<E: KneedEquations + ?Sized>(
    e: &E,
    y_lock: &[f64],
    k_out: &[f64],
    after_lock: &[f64],
    y_strike: &[f64],
    g_out: &[f64],
    before_strike: &[f64],
) -> DMatrix<f64> {
    let s1 = DMatrix::from_row_slice(6, 6, &y_lock[6..42]);
    let s2 = DMatrix::from_row_slice(4, 4, &y_strike[4..20]);
    let x_minus = &y_lock[..6];
    // The knee lock: Delta(x) = (theta1, theta2, K(q) w).
    let mut f_minus = [0.0; 6];
    Phase::unlocked(e).field(x_minus, &mut f_minus, None);
    let mut f_plus = [0.0; 4];
    Phase::locked(e).field(after_lock, &mut f_plus, None);
    let w = &x_minus[3..6];
    let mut d_lock = DMatrix::zeros(4, 6);
    d_lock[(0, 0)] = 1.0;
    d_lock[(1, 1)] = 1.0;
    for i in 0..2 {
        for k in 0..3 {
            // d(K w)_i / d q_k = sum_j dK_ij/dq_k w_j.
            d_lock[(2 + i, k)] = (0..3).map(|j| k_out[6 + k * 6 + i * 3 + j] * w[j]).sum();
            d_lock[(2 + i, 3 + k)] = k_out[i * 3 + k];
        }
    }
    let dh_lock = DMatrix::from_row_slice(1, 6, &[0.0, -1.0, 1.0, 0.0, 0.0, 0.0]);
    let dh_f: f64 = f_minus[2] - f_minus[1];
    let f_minus_v = DMatrix::from_column_slice(6, 1, &f_minus);
    let f_plus_v = DMatrix::from_column_slice(4, 1, &f_plus);
    let xi = &d_lock + (f_plus_v - &d_lock * f_minus_v) * &dh_lock / dh_f;
    // The heel strike: Delta(x) = (theta2, theta1, theta1, G(q) w).
    let mut f_s = [0.0; 4];
    Phase::locked(e).field(before_strike, &mut f_s, None);
    let ws = &before_strike[2..4];
    let mut d_strike = DMatrix::zeros(6, 4);
    d_strike[(0, 1)] = 1.0;
    d_strike[(1, 0)] = 1.0;
    d_strike[(2, 0)] = 1.0;
    for i in 0..3 {
        for k in 0..2 {
            d_strike[(3 + i, k)] = (0..2).map(|j| g_out[6 + k * 6 + i * 2 + j] * ws[j]).sum();
            d_strike[(3 + i, 2 + k)] = g_out[i * 2 + k];
        }
    }
    let dh_s = DMatrix::from_row_slice(1, 4, &[1.0, 1.0, 0.0, 0.0]);
    let dh_fs = f_s[0] + f_s[1];
    let f_s_v = DMatrix::from_column_slice(4, 1, &f_s);
    let timing = DMatrix::identity(4, 4) - f_s_v * &dh_s / dh_fs;
    d_strike * timing * s2 * xi * s1
}

/// Starting points on the section for the gait search: stance angles from 0.12 to
/// 0.36 rad, the stance rate -k theta1 sqrt(g/L) with k from 1.15 (the paper
/// walker's gaits) to 1.7 about Hsu Chen's 1.5 (2007: theta1 = 0.238,
/// omega1 = -1.10 rad/s, L = 1 m, g = 9.81), and the swing leg leaving at a fraction
/// of the stance rate (0.04 for Chen's light shanks, 0.5 for the paper's leg), in rows
/// of five per stance angle. `gravity` in m/s^2, `leg_length` in m.
pub fn default_starts(gravity: f64, leg_length: f64) -> Vec<Vec<f64>> {
    let rate = (gravity / leg_length).sqrt();
    let mut out = Vec::new();
    for k in [1.5, 1.15, 1.3, 1.7] {
        for theta in [0.24, 0.28, 0.2, 0.32, 0.16, 0.36, 0.12] {
            for swing in [0.04, 0.5, 0.25, 0.7, -0.1] {
                let omega1 = -k * theta * rate;
                out.push(vec![theta, omega1, swing * omega1]);
            }
        }
    }
    out
}

/// The names of the full state.
pub fn state_names() -> Vec<String> {
    ["theta1", "theta2", "theta3", "omega1", "omega2", "omega3"]
        .map(String::from)
        .to_vec()
}

/// x0 = (z0, -z0, -z0, z1, z2, z2) (module docs).
pub fn embed(z: &[f64]) -> Vec<f64> {
    vec![z[0], -z[0], -z[0], z[1], z[2], z[2]]
}

/// z = (theta1, omega1, omega2) of a full post-strike state.
pub fn reduce(x: &[f64]) -> Vec<f64> {
    vec![x[0], x[3], x[4]]
}

/// The stride map on the section, P_z(z) = R P(E z) with Jacobian R dP E (R keeps
/// theta1, omega1, omega2; E's columns are d x0/d z).
pub fn section_step<E: KneedEquations + ?Sized>(
    e: &E,
    z: &[f64],
    jacobian: bool,
) -> Result<SectionStep, StrideError> {
    let s = e.stride(&embed(z), jacobian)?;
    let rows = [0, 3, 4];
    let dp = s.jacobian.as_ref().map(|j| {
        DMatrix::from_fn(3, 3, |r, c| {
            let i = rows[r];
            match c {
                0 => j[(i, 0)] - j[(i, 1)] - j[(i, 2)],
                1 => j[(i, 3)],
                _ => j[(i, 4)] + j[(i, 5)],
            }
        })
    });
    let b = &s.before_strike;
    Ok(SectionStep {
        z: reduce(&s.after_strike),
        before: vec![b[0], b[1], b[1], b[2], b[3], b[3]],
        after: s.after_strike,
        time: s.time,
        jacobian: dp,
    })
}

/// (theta2- - theta1-)/2 at the strike that ends `step`.
pub fn half_interleg_angle(step: &SectionStep) -> f64 {
    0.5 * (step.before[1] - step.before[0])
}

/// 2 L sin of half the inter-leg angle at the strike (m, or L).
pub fn step_length(leg_length: f64, step: &SectionStep) -> f64 {
    2.0 * leg_length * half_interleg_angle(step).sin().abs()
}

/// Implements [`Walking`](crate::walk::Walking) for a type that implements
/// [`KneedEquations`](crate::walk::KneedEquations), through this module's stride map
/// (a blanket impl would overlap the one for straight walkers).
#[doc(hidden)]
#[macro_export]
macro_rules! __impl_kneed_walking {
    ($walker:ty) => {
        impl $crate::walk::Walking for $walker {
            fn name(&self) -> &str {
                $crate::walk::KneedEquations::walker_name(self)
            }
            fn slope(&self) -> f64 {
                $crate::walk::KneedEquations::constants(self).slope
            }
            fn leg_length(&self) -> f64 {
                $crate::walk::KneedEquations::constants(self).leg_length
            }
            fn gravity(&self) -> f64 {
                $crate::walk::KneedEquations::constants(self).gravity
            }
            fn dimensionless(&self) -> bool {
                $crate::walk::KneedEquations::constants(self).dimensionless
            }
            fn state_names(&self) -> ::std::vec::Vec<::std::string::String> {
                $crate::walk::kneed::state_names()
            }
            fn section_dim(&self) -> usize {
                3
            }
            fn embed(&self, z: &[f64]) -> ::std::vec::Vec<f64> {
                $crate::walk::kneed::embed(z)
            }
            fn reduce(&self, x: &[f64]) -> ::std::vec::Vec<f64> {
                $crate::walk::kneed::reduce(x)
            }
            fn step(
                &self,
                z: &[f64],
                jacobian: bool,
            ) -> ::core::result::Result<$crate::walk::SectionStep, $crate::walk::StrideError> {
                $crate::walk::kneed::section_step(self, z, jacobian)
            }
            fn starts(&self) -> ::std::vec::Vec<::std::vec::Vec<f64>> {
                $crate::walk::KneedEquations::gait_starts(self)
            }
            fn step_length(&self, step: &$crate::walk::SectionStep) -> f64 {
                let length = $crate::walk::KneedEquations::constants(self).leg_length;
                $crate::walk::kneed::step_length(length, step)
            }
            fn half_interleg_angle(&self, step: &$crate::walk::SectionStep) -> f64 {
                $crate::walk::kneed::half_interleg_angle(step)
            }
            fn energy(&self, x: &[f64]) -> f64 {
                $crate::walk::KneedEquations::unlocked_energy(self, x)
            }
        }
    };
}
