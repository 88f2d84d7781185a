//! Issue 12's question about the 17 % rejected steps of DOP853 on Figure 5: would other
//! controller constants (Hairer's safety factor 0.9 and beta = 0, a smaller safety
//! factor, a stronger PI term, a lower growth limit) do the same run with less work?
//!
//! For each tolerance (rtol = atol = 1e-8, 1e-10, 1e-12) and each set of constants it
//! prints the accepted and rejected steps, the right-hand-side evaluations and the
//! global error of the final state against a run at 1e-13 (rad, rad/s). Fewer
//! rejections are bought with more accepted steps: with beta = 0.08 the run at 1e-10
//! rejects 22 steps but takes 1020, 12 484 evaluations against the default's 11 799.
//!
//! Run with `cargo run --release -p model-core --example controller_sweep`.

use model_core::integrate::{integrate, Method, Options, Outcome};
use model_core::model::leg::PaperLeg;
use model_core::FirstOrder;

fn main() {
    let leg = PaperLeg::bulgarian();
    let angle = 5.0 * std::f64::consts::PI / 36.0;
    let x0 = [angle, angle, 0.1, 0.1];
    let run = |tol: f64, options: &Options| -> Outcome {
        let method = Method::Dop853 {
            rtol: tol,
            atol: tol,
        };
        integrate(&FirstOrder(&leg), method, 0.0, &x0, 20.0, options, ()).expect("Figure 5 runs")
    };
    let reference = run(1e-13, &Options::default());
    println!("tol\tsafety\tbeta\tmax_factor\taccepted\trejected\trhs_evaluations\tglobal_error");
    for tol in [1e-8, 1e-10, 1e-12] {
        let mut best: Option<(u64, String)> = None;
        for safety in [0.9, 0.85, 0.8] {
            for beta in [0.0, 0.04, 0.08, 0.12] {
                for max_factor in [6.0, 3.0, 2.0] {
                    let options = Options {
                        safety,
                        beta: Some(beta),
                        max_factor: Some(max_factor),
                        ..Options::default()
                    };
                    let r = run(tol, &options);
                    let error =
                        r.x.iter()
                            .zip(&reference.x)
                            .map(|(p, q)| (p - q).abs())
                            .fold(0.0, f64::max);
                    let row = format!(
                        "{tol:e}\t{safety}\t{beta}\t{max_factor}\t{}\t{}\t{}\t{error:.2e}",
                        r.stats.accepted_steps, r.stats.rejected_steps, r.stats.rhs_evaluations
                    );
                    println!("{row}");
                    if best
                        .as_ref()
                        .is_none_or(|(e, _)| r.stats.rhs_evaluations < *e)
                    {
                        best = Some((r.stats.rhs_evaluations, row));
                    }
                }
            }
        }
        if let Some((_, row)) = best {
            println!("# least work at {tol:e}: {row}");
        }
    }
}
