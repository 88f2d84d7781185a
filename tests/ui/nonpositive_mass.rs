use model_core::limb_model;

limb_model! {
    pub Leg {
        gravity: g;
        segment thigh { length: 0.5, mass: 0.0, com: 0.2, inertia: 0.3 }
    }
}

fn main() {}
