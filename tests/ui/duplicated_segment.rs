use model_core::limb_model;

limb_model! {
    pub Leg {
        gravity: g;
        segment thigh { length: l1, mass: m1, com: c1, inertia: i1 }
        segment thigh { length: l2, mass: m2, com: c2, inertia: i2 }
    }
}

fn main() {}
