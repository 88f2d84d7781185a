use model_core::limb_model;

limb_model! {
    pub Leg {
        gravity: g;
        segment thigh { length: -0.5, mass: 10.0, com: c1, inertia: i1 }
    }
}

fn main() {}
