//! Models that ship with limb, declared with `limb_model!`.

use crate::limb_model;

limb_model! {
    /// The paper's swing leg (Dantchev, Nikolov, Nikolova 2026, Section 2): a planar double
    /// pendulum, the thigh hanging from the hip and the shank from the knee, each with
    /// its length, mass, centre of mass and moment of inertia about its proximal joint.
    pub PaperLeg {
        gravity: g;
        segment thigh { length: L1, mass: m1, com: C1, inertia: I1 }
        segment shank { length: L2, mass: m2, com: C2, inertia: I2 }
    }
}
