// A wrong declaration reports its own error and nothing else: the stand-in of the
// declared types lets code that names the model, its parameters and its trait type-check.
use model_core::{limb_model, Dynamics};

limb_model! {
    pub Leg {
        gravity: g;
        segment thigh { length: l1, com: c1, inertia: i1 }
    }
}

fn swing(leg: &impl Dynamics) -> f64 {
    leg.potential_energy(&[0.1])
}

fn main() {
    let leg = Leg::new(LegParams { g: 9.81, l1: 0.4, c1: 0.2, i1: 0.1 });
    let _ = (Leg::DOF, Leg::SEGMENTS, leg.accelerations_fixed(&[0.0], &[0.0]));
    let _ = swing(&leg) + leg.params().l1;
    let _ = Leg::equations();
}
