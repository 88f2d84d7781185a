//! Torques from a file drive a run exactly as the same torque given as a constant, and
//! a file's linear interpolation is what the run sees.

use crate::elements_support;

use elements_support::{bulgarian_chain, Joint, WithJoints};
use model_core::data::torque::{TorqueSchedule, TorqueSeries, TorqueSource};
use model_core::model::leg::PaperLeg;
use model_core::simulate::{simulate_driven, SimulationOptions};

fn leg() -> WithJoints<PaperLeg> {
    let chain = PaperLeg::from_chain(&bulgarian_chain()).unwrap();
    WithJoints::new(
        chain,
        &[
            Joint::default(),
            Joint {
                c: 0.05,
                k: 0.0,
                r: 0.0,
            },
        ],
    )
}

#[test]
fn a_constant_file_gives_the_motion_of_the_constant_bit_for_bit() {
    let file = TorqueSeries::from_csv("t_s,torque_nm\n0,5\n1.5,5\n4,5\n", "hip.csv").unwrap();
    let from_file = TorqueSchedule {
        sources: vec![Some(TorqueSource::Series(file)), None],
    };
    let constant = TorqueSchedule {
        sources: vec![Some(TorqueSource::Constant(5.0)), None],
    };
    from_file.check_covers(0.0, 3.0).unwrap();
    let options = SimulationOptions::default().sample_every(0.01);
    let x0 = [0.1, 0.0, 0.0, 0.0];
    let a = simulate_driven(&leg(), &from_file, &x0, 3.0, &options).unwrap();
    let b = simulate_driven(&leg(), &constant, &x0, 3.0, &options).unwrap();
    assert_eq!(a.samples, b.samples);
    assert_eq!(a.final_state, b.final_state);
    let s = a.samples.as_ref().unwrap();
    assert!(s.torque[0].iter().all(|&tau| tau == 5.0));
}

#[test]
fn the_run_sees_the_interpolated_torque() {
    // A ramp 0 -> 4 N m over 2 s: the hip torque at each sample is 2 t N m.
    let file = TorqueSeries::from_csv("t_s,torque_nm\n0,0\n2,4\n", "ramp.csv").unwrap();
    let schedule = TorqueSchedule {
        sources: vec![Some(TorqueSource::Series(file)), None],
    };
    let options = SimulationOptions::default().sample_every(0.1);
    let run = simulate_driven(&leg(), &schedule, &[0.0; 4], 2.0, &options).unwrap();
    let s = run.samples.as_ref().unwrap();
    for k in 0..s.len() {
        assert!((s.torque[0][k] - 2.0 * s.t[k]).abs() < 1e-12);
    }
    // The hip's work is positive: the ramp pushes the thigh forward from rest.
    assert!(run.joints.unwrap().work_of("hip").unwrap() > 0.0);
}
