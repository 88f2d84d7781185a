//! The Newton-Euler recursion of inverse dynamics for a planar open chain, from the
//! distal segment up: each segment's Newton and Euler equations give the force and
//! moment its proximal joint must supply, given those of the joint below and any
//! external load (Winter, *Biomechanics and Motor Control of Human Movement*, 4th ed.,
//! 2009, Section 5.1, "link-segment model"; the free-body equations of each segment).
//!
//! Frame: the sagittal plane, x forward (direction of progression), y up, in m.
//! Segment i has the absolute angle phi_i from the downward vertical, positive forward
//! (counter-clockwise in this frame), as `docs/conventions.md` "Angles" has it; its
//! unit vector from the proximal to the distal joint is e_i = (sin phi_i, -cos phi_i).
//! A segment's kinematics follow from the hip's and the angles', so the chain is rigid
//! with constant lengths, as the Lagrangian model is.

/// One segment's inertial parameters (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Link {
    /// Length L from the proximal to the distal joint (m).
    pub length_m: f64,
    /// Mass m (kg).
    pub mass_kg: f64,
    /// Distance C of the centre of mass from the proximal joint, along the segment (m).
    pub com_m: f64,
    /// Moment of inertia about the transverse axis through the centre of mass (kg m^2).
    pub inertia_cm_kgm2: f64,
}

/// A force applied to the most distal segment (the foot on a force plate), in the
/// sagittal frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Load {
    /// Force on the segment (N), x forward, y up.
    pub force_n: [f64; 2],
    /// Point of application, relative to the hip (m).
    pub point_m: [f64; 2],
    /// Free moment about the transverse axis, counter-clockwise positive (N m).
    pub free_moment_nm: f64,
}

/// The chain's motion at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Instant<'a> {
    /// Hip acceleration (m/s^2), x forward, y up; zero for a fixed hip.
    pub hip_acceleration: [f64; 2],
    /// Absolute segment angles phi_i (rad).
    pub angles: &'a [f64],
    /// Their rates (rad/s).
    pub rates: &'a [f64],
    /// Their accelerations (rad/s^2).
    pub accelerations: &'a [f64],
}

fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// The moment each joint applies to the segment distal to it (N m, counter-clockwise
/// positive; joint 0 is the hip, acting on segment 0), written into `moments`.
///
/// `gravity` is g > 0 (m/s^2), acting along -y. `load`, if any, acts on the last
/// segment. All slices have the chain's length.
pub fn joint_moments(
    links: &[Link],
    gravity: f64,
    at: &Instant<'_>,
    load: Option<&Load>,
    moments: &mut [f64],
) {
    let n = links.len();
    // Forward pass: joint positions (relative to the hip) and accelerations.
    let mut joint_pos = [0.0f64; 2];
    let mut joint_acc = at.hip_acceleration;
    // Per segment: proximal position, centre of mass, distal position, com acceleration.
    let mut geometry = Vec::with_capacity(n);
    for (i, link) in links.iter().enumerate() {
        let (s, c) = at.angles[i].sin_cos();
        let e = [s, -c];
        let perp = [c, s];
        let (w, al) = (at.rates[i], at.accelerations[i]);
        let rel = [al * perp[0] - w * w * e[0], al * perp[1] - w * w * e[1]];
        let com = [
            joint_pos[0] + link.com_m * e[0],
            joint_pos[1] + link.com_m * e[1],
        ];
        let com_acc = [
            joint_acc[0] + link.com_m * rel[0],
            joint_acc[1] + link.com_m * rel[1],
        ];
        let distal = [
            joint_pos[0] + link.length_m * e[0],
            joint_pos[1] + link.length_m * e[1],
        ];
        geometry.push((joint_pos, com, distal, com_acc));
        joint_pos = distal;
        joint_acc = [
            joint_acc[0] + link.length_m * rel[0],
            joint_acc[1] + link.length_m * rel[1],
        ];
    }
    // Backward pass: force and moment of the joint below (on the segment below).
    let mut f_below = [0.0f64; 2];
    let mut m_below = 0.0f64;
    for i in (0..n).rev() {
        let link = &links[i];
        let (prox, com, distal, com_acc) = geometry[i];
        let m = link.mass_kg;
        // Newton: F_i - F_below + m g_vec + F_ext = m a_c.
        let mut f = [
            m * com_acc[0] + f_below[0],
            m * com_acc[1] + m * gravity + f_below[1],
        ];
        let r_prox = [prox[0] - com[0], prox[1] - com[1]];
        let r_dist = [distal[0] - com[0], distal[1] - com[1]];
        // Euler about the centre of mass:
        // M_i - M_below + r_prox x F_i - r_dist x F_below + ext = I alpha.
        let mut ext = 0.0;
        if i == n - 1 {
            if let Some(l) = load {
                f[0] -= l.force_n[0];
                f[1] -= l.force_n[1];
                let r = [l.point_m[0] - com[0], l.point_m[1] - com[1]];
                ext = cross(r, l.force_n) + l.free_moment_nm;
            }
        }
        let mi = link.inertia_cm_kgm2 * at.accelerations[i] + m_below - cross(r_prox, f)
            + cross(r_dist, f_below)
            - ext;
        moments[i] = mi;
        f_below = f;
        m_below = mi;
    }
}
