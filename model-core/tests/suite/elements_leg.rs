//! The shipped DrivenLeg in runs with joint elements: its energy balance with a torque,
//! a damper and a spring together, and its motion against the hand-written leg with
//! elements (M q'' = f + Q solved directly), an independent route to the same physics.

use crate::elements_support;

use elements_support::{bulgarian_chain, Joint, Sines, WithJoints};
use model_core::model::leg::{DrivenLeg, PaperLeg};
use model_core::simulate::{simulate_driven, KneePolicy, SimulationOptions};
use model_core::JointParameters;

fn joints() -> (Joint, Joint) {
    (
        Joint {
            c: 0.3,
            k: 2.0,
            r: 0.1,
        },
        Joint {
            c: 0.05,
            k: 1.0,
            r: -0.2,
        },
    )
}

fn driven_leg(hip: Joint, knee: Joint) -> DrivenLeg {
    let p = |name: &str, j: Joint| JointParameters {
        name: name.into(),
        damping: j.c,
        stiffness: j.k,
        rest: j.r,
    };
    DrivenLeg::from_chain_and_joints(&bulgarian_chain(), &[p("hip", hip), p("knee", knee)]).unwrap()
}

#[test]
fn the_driven_leg_balances_energy_and_work_to_1e_8() {
    let (hip, knee) = joints();
    let leg = driven_leg(hip, knee);
    let torque = Sines {
        amplitude: vec![4.0, 1.0],
        offset: vec![0.5, -0.5],
        omega: 5.0,
    };
    let x0 = [25f64.to_radians(), 25f64.to_radians(), 0.0, 0.0];
    for knee_policy in [KneePolicy::Ignore, KneePolicy::Lock] {
        let options = SimulationOptions::default()
            .with_knee(knee_policy)
            .sample_every(0.01);
        let run = simulate_driven(&leg, &torque, &x0, 5.0, &options).unwrap();
        assert!(
            run.energy.max_drift < 1e-8,
            "{knee_policy}: {:e}",
            run.energy.max_drift
        );
        let s = run.samples.as_ref().unwrap();
        assert_eq!(s.joints, ["hip", "knee"]);
        if knee_policy == KneePolicy::Ignore {
            for k in 0..s.len() {
                let w = s.work[0][k] + s.work[1][k];
                let e = (s.energy[k] - s.energy[0] - w).abs() / run.energy.scale_j;
                assert!(e < 1e-8, "t = {}: {e:e}", s.t[k]);
            }
        }
    }
}

#[test]
fn the_driven_leg_moves_as_the_hand_written_leg_with_elements() {
    let (hip, knee) = joints();
    let leg = driven_leg(hip, knee);
    let reference = WithJoints::new(
        PaperLeg::from_chain(&bulgarian_chain()).unwrap(),
        &[hip, knee],
    );
    let torque = Sines {
        amplitude: vec![4.0, 1.0],
        offset: vec![0.5, -0.5],
        omega: 5.0,
    };
    let x0 = [0.3, 0.1, 0.2, -0.1];
    let options = SimulationOptions::default().sample_every(0.05);
    let a = simulate_driven(&leg, &torque, &x0, 3.0, &options).unwrap();
    let b = simulate_driven(&reference, &torque, &x0, 3.0, &options).unwrap();
    let (sa, sb) = (a.samples.unwrap(), b.samples.unwrap());
    for k in 0..sa.len() {
        for i in 0..2 {
            assert!((sa.theta[i][k] - sb.theta[i][k]).abs() < 1e-8);
            assert!((sa.torque[i][k] - sb.torque[i][k]).abs() < 1e-7);
            assert!((sa.work[i][k] - sb.work[i][k]).abs() < 1e-8);
        }
    }
}
