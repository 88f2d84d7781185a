//! Figure 5 (the Bulgarian leg, paper inertia, theta1 = theta2 = 25 deg, omega1 =
//! omega2 = 0.1 rad/s, 20 s) with DOP853 at rtol = atol = 1e-10: limb's bare
//! `integrate`; ode_solvers 0.6's `Dop853` on the equations written by hand with the
//! platform's sine and cosine (what a user of that crate writes) and on limb's
//! generated right-hand side (the integrators alone compared); and the generated
//! right-hand side alone for as many evaluations as limb makes (independent, the
//! throughput-bound figure, and chained, each waiting for the last, as the stages of
//! a step do). They are timed in turn, round after round, so that they see the same
//! load; the fastest round of each is reported, with the ratios. Only the agreement
//! of the hand-written and generated equations is asserted: this is a measurement.
//!
//! Run with `cargo run --release --manifest-path benches/peers/Cargo.toml [ROUNDS]`.

use std::hint::black_box;
use std::time::Instant;

use model_core::integrate::{integrate, Method, Options};
use model_core::model::leg::PaperLeg;
use model_core::{Dynamics, FirstOrder, OdeSystem};
use ode_solvers::dop_shared::OutputType;
use ode_solvers::{Dop853, System, Vector4};

const X0: [f64; 4] = [
    5.0 * std::f64::consts::PI / 36.0,
    5.0 * std::f64::consts::PI / 36.0,
    0.1,
    0.1,
];
const T_END: f64 = 20.0;
const TOL: f64 = 1e-10;

/// The generated leg behind ode_solvers' `System`.
struct Peer<'a>(&'a PaperLeg);

impl System<f64, Vector4<f64>> for Peer<'_> {
    fn system(&self, _t: f64, y: &Vector4<f64>, dy: &mut Vector4<f64>) {
        let (q, w) = ([y[0], y[1]], [y[2], y[3]]);
        let mut acc = [0.0; 2];
        self.0.accelerations(&q, &w, &mut acc);
        dy[0] = w[0];
        dy[1] = w[1];
        dy[2] = acc[0];
        dy[3] = acc[1];
    }
}

/// The paper leg's equations written by hand, as a user of ode_solvers would (Eq.
/// 28-29 solved for the accelerations, with the platform's `sin` and `sin_cos`): the
/// `rhs` bench's, shared by path. This bench uses only `new` and `accelerations`.
#[allow(dead_code)]
#[path = "../../../model-core/benches/support/hand_leg.rs"]
mod hand_leg;
use hand_leg::HandLeg;

impl System<f64, Vector4<f64>> for &HandLeg {
    fn system(&self, _t: f64, y: &Vector4<f64>, dy: &mut Vector4<f64>) {
        let acc = self.accelerations(&[y[0], y[1]], &[y[2], y[3]]);
        dy[0] = y[2];
        dy[1] = y[3];
        dy[2] = acc[0];
        dy[3] = acc[1];
    }
}

/// ode_solvers' DOP853 with its defaults (Hairer's: safety 0.9, beta 0, step ratio
/// within [0.333, 6]) and output at the steps only (`Sparse`): its `Dense` output at
/// an interval equal to the whole run returned a wrong end state (1e14 rad) here.
fn peer_solver<S: System<f64, Vector4<f64>>>(
    system: S,
    x0: [f64; 4],
) -> Dop853<f64, Vector4<f64>, S> {
    Dop853::from_param(
        system,
        0.0,
        T_END,
        T_END,
        Vector4::from(x0),
        TOL,
        TOL,
        0.9,
        0.0,
        0.333,
        6.0,
        T_END,
        0.0,
        100_000,
        1000,
        OutputType::Sparse,
    )
}

fn ms(start: Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}

fn main() {
    let rounds: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(400);
    let leg = PaperLeg::bulgarian();
    let hand = HandLeg::new(leg.params());
    // The hand-written equations are the generated ones (to rounding).
    for k in 0..100 {
        let phase = k as f64 * 0.37;
        let (q, w) = (
            [phase.sin(), (1.7 * phase).cos()],
            [2.0 * phase.cos(), -phase.sin()],
        );
        let mut acc = [0.0; 2];
        leg.accelerations(&q, &w, &mut acc);
        let by_hand = hand.accelerations(&q, &w);
        for i in 0..2 {
            assert!(
                (acc[i] - by_hand[i]).abs() <= 1e-12 * acc[i].abs().max(1.0),
                "the hand-written accelerations differ from the generated ones: {acc:?} against {by_hand:?}"
            );
        }
    }
    let system = FirstOrder(&leg);
    let method = Method::Dop853 {
        rtol: TOL,
        atol: TOL,
    };
    let options = Options::default();

    let ours = integrate(&system, method, 0.0, &X0, T_END, &options, ()).expect("limb");
    let mut peer = peer_solver(Peer(&leg), X0);
    let peer_stats = peer.integrate().expect("ode_solvers");
    let mut by_hand = peer_solver(&hand, X0);
    let hand_stats = by_hand.integrate().expect("ode_solvers, hand-written");
    let hand_end = *by_hand.y_out().last().expect("an end state");
    let (peer_t, peer_y) = (peer.x_out(), peer.y_out());
    let peer_end = *peer_y.last().expect("an end state");
    assert_eq!(
        peer_t.last().copied(),
        Some(T_END),
        "ode_solvers ends at t_end"
    );
    let difference = (0..4)
        .map(|i| (peer_end[i] - ours.x[i]).abs())
        .fold(0.0, f64::max);
    // Each end state against a much tighter run (limb at 1e-13): the accuracy each
    // solver buys with its evaluations.
    let tight = Method::Dop853 {
        rtol: 1e-13,
        atol: 1e-13,
    };
    let reference = integrate(&system, tight, 0.0, &X0, T_END, &options, ()).expect("limb, 1e-13");
    let error_of = |x: &dyn Fn(usize) -> f64| {
        (0..4)
            .map(|i| (x(i) - reference.x[i]).abs())
            .fold(0.0, f64::max)
    };
    let (our_error, peer_error) = (error_of(&|i| ours.x[i]), error_of(&|i| peer_end[i]));
    let hand_error = error_of(&|i| hand_end[i]);
    println!(
        "end-state error against limb at 1e-13 (max over components): limb {our_error:.2e}, ode_solvers {peer_error:.2e}, ode_solvers hand-written {hand_error:.2e} ({} rhs evaluations)",
        hand_stats.num_eval
    );
    let evaluations = ours.stats.rhs_evaluations as usize;
    println!(
        "limb: {} rhs evaluations ({} accepted, {} rejected steps); ode_solvers: {} ({} accepted, {} rejected); end states differ by {difference:.2e} (max over components)",
        evaluations,
        ours.stats.accepted_steps,
        ours.stats.rejected_steps,
        peer_stats.num_eval,
        peer_stats.accepted_steps,
        peer_stats.rejected_steps,
    );

    let states: Vec<[f64; 4]> = (0..evaluations)
        .map(|k| {
            let phase = k as f64 * 1e-3;
            [
                X0[0] * phase.cos(),
                X0[1] * (1.3 * phase).cos(),
                0.8 * phase.sin(),
                -1.1 * phase.sin(),
            ]
        })
        .collect();
    let (mut best_ours, mut best_peer, mut best_rhs, mut best_chained) =
        (f64::INFINITY, f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let mut best_hand = f64::INFINITY;
    let mut dx = [0.0; 4];
    for _ in 0..rounds {
        let start = Instant::now();
        let _ = black_box(
            integrate(&system, method, 0.0, black_box(&X0), T_END, &options, ()).map(|o| o.t),
        );
        best_ours = best_ours.min(ms(start));

        let start = Instant::now();
        let mut peer = peer_solver(Peer(&leg), black_box(X0));
        let _ = black_box(peer.integrate().map(|s| s.num_eval));
        best_peer = best_peer.min(ms(start));

        let start = Instant::now();
        let mut peer = peer_solver(&hand, black_box(X0));
        let _ = black_box(peer.integrate().map(|s| s.num_eval));
        best_hand = best_hand.min(ms(start));

        // The right-hand side alone, at as many states as limb evaluates it, each
        // independent of the last (so this is the faster, throughput-bound figure).
        let start = Instant::now();
        for x in &states {
            system.rhs(0.0, black_box(x), &mut dx);
            black_box(&dx);
        }
        best_rhs = best_rhs.min(ms(start));

        // The same evaluations, each waiting for the last: the next state carries 0.0
        // times the last rate, which the compiler may not drop (0.0 * inf is NaN), so
        // the latency of the right-hand side is exposed as it is between the stages of
        // a Runge-Kutta step.
        let start = Instant::now();
        let mut last = 0.0;
        for x in &states {
            let x = [x[0] + 0.0 * last, x[1], x[2], x[3]];
            system.rhs(0.0, black_box(&x), &mut dx);
            last = dx[3];
        }
        black_box(last);
        best_chained = best_chained.min(ms(start));
    }
    println!(
        "fastest of {rounds} interleaved rounds: limb {best_ours:.3} ms; ode_solvers {best_hand:.3} ms with the hand-written rhs (limb {:.2} x faster), {best_peer:.3} ms with limb's generated rhs (limb {:.2} x faster); the {evaluations} rhs evaluations alone {best_rhs:.3} ms (limb = {:.2} x its rhs); chained, each waiting for the last, {best_chained:.3} ms (limb = {:.2} x)",
        best_hand / best_ours,
        best_peer / best_ours,
        best_ours / best_rhs,
        best_ours / best_chained,
    );
}
