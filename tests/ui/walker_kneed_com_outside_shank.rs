use model_core::limb_model;

limb_model! {
    pub walker Kneed {
        gravity: 9.81;
        hip_mass: 10.0;
        segment thigh { length: 0.5, mass: 5.0, com: 0.25, inertia_cm: 0.1 }
        segment shank { length: 0.5, mass: 3.0, com: 0.75, inertia_cm: 0.06 }
    }
}

fn main() {
    // The stand-in keeps a kneed walker's shape: no follow-on errors here.
    let w = Kneed::at_slope(0.05);
    let _ = model_core::walk::KneedEquations::stride(&w, &[0.2, -0.2, -0.2, -1.0, -0.1, -0.1], true);
    let _ = model_core::walk::Walking::step(&w, &[0.2, -1.0, -0.1], false);
}
