use model_core::limb_model;

limb_model! {
    pub Leg {
        segment thigh { length: l1, mass: m1, com: c1, inertia: i1 }
    }
}

fn main() {}
