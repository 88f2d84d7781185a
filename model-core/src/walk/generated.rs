//! Walkers declared with `limb_model!` and derived at compile time. The compass gait of
//! Goswami, Thuilot & Espiau (1998), the same machine as the shipped run-time walker
//! [`super::builtin::compass`], with its parameters symbolic (their defaults the
//! paper's numbers) so that the generated code serves any compass-like walker; and Hsu
//! Chen's kneed walker, the machine of [`super::builtin::kneed`], whose knee lock and
//! heel strike are derived by the macro as the run-time walker derives them.

use crate::limb_model;

limb_model! {
    /// The compass gait (Goswami, Thuilot & Espiau 1998): two straight legs of length
    /// l = a + b = 1 m, each with a point mass m = 5 kg at b = 0.5 m from the hip, a hip
    /// mass m_H = 10 kg, g = 9.81 m/s^2, on a slope given at construction
    /// (`CompassWalker::at_slope(gamma)`). A point mass has no moment of inertia about
    /// its centre, hence `I1 = 0.0`; with `I1` above zero the legs are rods or bodies.
    pub walker CompassWalker {
        gravity: g = 9.81;
        hip_mass: m_hip = 10.0;
        foot_mass: m_foot = 0.0;
        segment leg { length: L1 = 1.0, mass: m1 = 5.0, com: C1 = 0.5, inertia_cm: I1 = 0.0 }
    }
}

limb_model! {
    /// Hsu Chen's (2007) point-foot kneed walker, after McGeer (1990): the machine of
    /// the shipped run-time walker [`super::builtin::kneed`], derived at compile time.
    /// Point masses without moments of inertia, point feet without mass: hip
    /// m_H = 0.5 kg; thigh L_t = 0.5 m with m_t = 0.5 kg at C_t = 0.325 m from the hip;
    /// shank L_s = 0.5 m with m_s = 0.05 kg at C_s = 0.125 m from the knee;
    /// g = 9.81 m/s^2. Her gait is on a slope of 0.0504 rad
    /// (`KneedWalker::at_slope(0.0504)`).
    pub walker KneedWalker {
        gravity: g = 9.81;
        hip_mass: m_hip = 0.5;
        foot_mass: m_foot = 0.0;
        segment thigh { length: L_t = 0.5, mass: m_t = 0.5, com: C_t = 0.325, inertia_cm: I_t = 0.0 }
        segment shank { length: L_s = 0.5, mass: m_s = 0.05, com: C_s = 0.125, inertia_cm: I_s = 0.0 }
    }
}
