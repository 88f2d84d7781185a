//! A loop of Figure 5 runs for a sampling profiler: the Bulgarian leg (paper inertia)
//! from theta1 = theta2 = 25 deg, omega1 = omega2 = 0.1 rad/s over 20 s with DOP853 at
//! rtol = atol = 1e-10, bare (`bare`, the default) or as a full simulation with events
//! and energy checks (`simulate`), or that simulation sampled every 10 ms into memory
//! (`sampled`), RUNS times (default 3000).
//!
//! ```text
//! CARGO_PROFILE_RELEASE_DEBUG=true cargo build --release -p model-core --example profile_figure5
//! perf record -g target/release/examples/profile_figure5 simulate
//! perf report --no-children
//! ```
//!
//! Measured this way (2026-12-24, final code, `--call-graph dwarf`): bare, the
//! right-hand side takes 59 % of the time (its sines and cosines, `model_symbolic::trig`
//! inlined, 41 %), the stage sums and error norm 27 %, the controller's two powf 7 %,
//! the driver 2 %. The simulation adds the event detector's work per step, the energy
//! check at each step end, dense output and root finding, each 2-5 % of its time.

use model_core::integrate::{integrate, Method, Options};
use model_core::model::leg::PaperLeg;
use model_core::simulate::{simulate, SimulationOptions};
use model_core::FirstOrder;

fn main() {
    let mut args = std::env::args().skip(1);
    let mode = args.next().unwrap_or_else(|| "bare".into());
    let runs: usize = match args.next().map(|a| a.parse()) {
        None => 3000,
        Some(Ok(n)) => n,
        Some(Err(e)) => {
            eprintln!("RUNS must be a whole number: {e}");
            std::process::exit(2);
        }
    };
    let leg = PaperLeg::bulgarian();
    let angle = 5.0 * std::f64::consts::PI / 36.0;
    let x0 = [angle, angle, 0.1, 0.1];
    let method = Method::Dop853 {
        rtol: 1e-10,
        atol: 1e-10,
    };
    let mut checksum = 0.0;
    match mode.as_str() {
        "bare" => {
            for _ in 0..runs {
                let r = integrate(
                    &FirstOrder(&leg),
                    method,
                    0.0,
                    &x0,
                    20.0,
                    &Options::default(),
                    (),
                )
                .expect("Figure 5 integrates");
                checksum += r.x[0];
            }
        }
        "simulate" => {
            let options = SimulationOptions::default().with_method(method);
            for _ in 0..runs {
                let r = simulate(&leg, &x0, 20.0, &options).expect("Figure 5 simulates");
                checksum += r.turning_points.len() as f64;
            }
        }
        "sampled" => {
            let options = SimulationOptions::default()
                .with_method(method)
                .sample_every(0.01);
            for _ in 0..runs {
                let r = simulate(&leg, &x0, 20.0, &options).expect("Figure 5 simulates");
                checksum += r.turning_points.len() as f64;
            }
        }
        other => {
            eprintln!("mode must be `bare`, `simulate` or `sampled`, got `{other}`");
            std::process::exit(2);
        }
    }
    println!("{checksum}");
}
