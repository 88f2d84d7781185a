use model_core::limb_model;

limb_model! {
    pub Leg {
        gravity: g;
        segment thigh { length: l1, mass: m1, com: c1, inertia: i1, density: rho }
    }
}

fn main() {}
