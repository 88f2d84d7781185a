//! Lagrangian mechanics of a planar open chain of rigid segments hanging from a fixed
//! pivot under gravity: the derivation of paper Sections 2-3 and 5.1, for any N >= 1.
//!
//! Angles theta_i are absolute, measured from the downward vertical, positive forward
//! (x forward, y up). Segment i has length L_i, mass m_i, centre of mass at C_i from its
//! proximal joint, and moment of inertia I_i about its proximal joint (paper Eq. 12), or
//! about its centre of mass if so declared (then I_joint = I_cm + m C^2, Steiner).
//!
//! The kinetic energy follows the paper's integral over each segment (Eq. 8-16): with
//! v_P the velocity of segment i's proximal joint and e_i = (cos theta_i, sin theta_i),
//! a point at distance s moves with v_P + s w_i e_i, so integrating over the mass gives
//! K_i = m_i |v_P|^2 / 2 + m_i C_i w_i (v_P . e_i) + I_i w_i^2 / 2. The dot products
//! are expanded and then simplified by the identities in [`crate::algebra::simplify`].
//!
//! A centre of mass may lie off the segment axis by D_i (`com_offset`, m, perpendicular
//! to the axis in the plane, positive forward): at C_i a_i + D_i e_i from the proximal
//! joint, with a_i = (sin theta_i, -cos theta_i) the axis and e_i = da_i/dtheta_i. Its
//! velocity is v_P + w_i (C_i e_i - D_i a_i), so K_i gains -m_i D_i w_i (v_P . a_i) with
//! v_P . a_i = sum_{j<i} L_j w_j sin(theta_i - theta_j), the moment about the joint is
//! I_cm + m_i (C_i^2 + D_i^2), and V_i gains g m_i D_i sin(theta_i). Each coupling term
//! m_i L_j (C_i cos(theta_i - theta_j) - D_i sin(theta_i - theta_j)) is
//! m_i L_j R_i cos(theta_i - theta_j + beta_i) with R_i = sqrt(C_i^2 + D_i^2) and
//! beta_i = atan2(D_i, C_i). A segment with D_i = 0 adds none of these terms, so its
//! equations are exactly those of a centre of mass on the axis.

use crate::algebra::calculus::{diff, split_quadratic, substitute};
use crate::algebra::expr::{Expr, Symbol, SymbolKind};
use crate::algebra::simplify::combine_trig;
use std::collections::HashMap;

/// Where a declared moment of inertia is taken about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InertiaReference {
    /// About the proximal joint (the paper's I_i, Eq. 12).
    ProximalJoint,
    /// About the segment's centre of mass.
    CentreOfMass,
}

/// One segment of a chain, each quantity a symbol or a literal (SI).
#[derive(Clone, Debug)]
pub struct SegmentSpec {
    /// Name, e.g. `thigh`.
    pub name: String,
    /// Length L (m).
    pub length: Expr,
    /// Mass m (kg).
    pub mass: Expr,
    /// Distance C of the centre of mass from the proximal joint (m), along the axis.
    pub com: Expr,
    /// Offset D of the centre of mass from the segment axis (m), perpendicular to it in
    /// the plane, positive forward; [`Expr::zero`] for a centre of mass on the axis.
    pub com_offset: Expr,
    /// Moment of inertia (kg m^2) about `inertia_reference`.
    pub inertia: Expr,
    /// Where `inertia` is taken about.
    pub inertia_reference: InertiaReference,
}

/// The elements at one joint. Joint j acts between segment j - 1 (the fixed pelvis for
/// j = 0) and segment j, on the relative angle phi_j = theta_j - theta_{j-1}
/// (theta_{-1} = 0), with the total torque
/// tau_j = u_j - c_j phi_j' - k_j (phi_j - r_j) (N m), positive in the sense of
/// increasing phi_j.
#[derive(Clone, Debug)]
pub struct JointSpec {
    /// Name, e.g. `knee`; its input is named `u_<name>`, its total torque `tau_<name>`.
    pub name: String,
    /// The segment j the joint drives (0-based).
    pub segment: usize,
    /// Whether the joint carries a torque input u_j (N m).
    pub torque: bool,
    /// Viscous damping c_j (N m s/rad), if any.
    pub damping: Option<Expr>,
    /// Spring stiffness k_j (N m/rad), if any.
    pub stiffness: Option<Expr>,
    /// The spring's rest angle r_j (rad); zero if not given.
    pub rest: Option<Expr>,
}

/// A chain: gravity, segments from the pivot outwards, and the joints with elements.
#[derive(Clone, Debug)]
pub struct ChainSpec {
    /// The model's name.
    pub name: String,
    /// Gravitational acceleration g (m/s^2).
    pub gravity: Expr,
    /// Segments, proximal first.
    pub segments: Vec<SegmentSpec>,
    /// Joints with elements, proximal first, at most one per segment; joints not listed
    /// are free hinges.
    pub joints: Vec<JointSpec>,
}

/// The explicit two-segment form of paper Eq. 30-31:
/// theta1'' = a1 - a2 w1^2 - a3 w2^2 + b1, theta2'' = a4 + a5 w1^2 + a6 w2^2 + b2,
/// with b = M^-1 Q the source terms of the joint elements (Section 8; zero without
/// elements).
#[derive(Clone, Debug)]
pub struct PaperForm {
    /// a1..a6 as printed in Eq. 31 (signs as in Eq. 30), in terms of Delta0.
    pub a: [Expr; 6],
    /// b1, b2 = (M^-1 Q)_i in terms of Delta0, if the model has joint elements.
    pub sources: Option<[Expr; 2]>,
}

/// Everything derived from a [`ChainSpec`].
#[derive(Clone, Debug)]
pub struct Mechanics {
    /// The specification it was derived from.
    pub spec: ChainSpec,
    /// Number of segments N.
    pub dof: usize,
    /// theta_i (rad).
    pub coordinates: Vec<Symbol>,
    /// omega_i (rad/s).
    pub velocities: Vec<Symbol>,
    /// theta_i'' (rad/s^2).
    pub accelerations: Vec<Symbol>,
    /// p_i (kg m^2/s).
    pub momenta: Vec<Symbol>,
    /// Moment of inertia of each segment about its proximal joint.
    pub joint_inertia: Vec<Expr>,
    /// Kinetic energy K (paper Eq. 16 for N = 2).
    pub kinetic: Expr,
    /// Potential energy V (Eq. 21).
    pub potential: Expr,
    /// Lagrangian L = K - V (Eq. 22).
    pub lagrangian: Expr,
    /// Energy K + V in the velocities (Eq. 23).
    pub energy: Expr,
    /// Momenta p_i = dL/dw_i (Eq. 26).
    pub momentum_defs: Vec<Expr>,
    /// Hamiltonian in the momenta (Eq. 25), for N <= 2 (explicit inverse of M).
    pub hamiltonian: Option<Expr>,
    /// Euler-Lagrange expressions d/dt dL/dw_i - dL/dtheta_i (= Q_i; Eq. 28-29).
    pub euler_lagrange: Vec<Expr>,
    /// The torque inputs u_k (N m), one per joint with `torque`, proximal first.
    pub inputs: Vec<Symbol>,
    /// The joint (= segment index) each input drives.
    pub input_joints: Vec<usize>,
    /// Each joint's total torque tau_j (N m), N entries (zero at a free hinge).
    pub joint_torques: Vec<Expr>,
    /// The generalised forces Q_i = tau_i - tau_{i+1} by virtual work (N m), the
    /// right-hand side of the Euler-Lagrange equations.
    pub generalised_forces: Vec<Expr>,
    /// Mass matrix M(q): M q'' = f (row-major, symmetric).
    pub mass_matrix: Vec<Vec<Expr>>,
    /// f(q, w, u) = f0(q) + sum_j F_j(q) w_j^2 + Q(q, w, u).
    pub forces: Vec<Expr>,
    /// f0(q): the gravity part of f.
    pub forces_gravity: Vec<Expr>,
    /// F_j(q) for each j: coefficients of w_j^2 in f (indexed `[i][j]`).
    pub forces_velocity_squared: Vec<Vec<Expr>>,
    /// det M for N = 2, the paper's Delta0 (Eq. 26/31): name and definition.
    pub delta0: Option<(Symbol, Expr)>,
    /// Explicit accelerations for N <= 2 (for N = 2 in terms of Delta0), None for
    /// N >= 3 (solved numerically from M q'' = f).
    pub explicit_accelerations: Option<Vec<Expr>>,
    /// The paper's a1..a6 (N = 2 only).
    pub paper_form: Option<PaperForm>,
    /// Jacobian block d theta''_i / d theta_k, d theta''_i / d w_k for N <= 2
    /// (rows i, columns (theta_1..theta_N, w_1..w_N)); the full Jacobian of the first-order
    /// system is `[[0, I], [this]]`.
    pub jacobian_explicit: Option<Vec<Vec<Expr>>>,
    /// For any N: d f / d theta_k (`[i][k]`), d f / d w_k (`[i][k]`) and d M / d theta_k
    /// (`[k][i][j]`), from which the Jacobian is dq''/dx = M^-1 (df/dx - dM/dx q'').
    pub dforces_dq: Vec<Vec<Expr>>,
    /// See [`Mechanics::dforces_dq`].
    pub dforces_dw: Vec<Vec<Expr>>,
    /// See [`Mechanics::dforces_dq`].
    pub dmass_dq: Vec<Vec<Vec<Expr>>>,
    /// d f_i / d u_k (`[i][k]`): the inputs' columns of the Jacobian are M^-1 df/du.
    pub dforces_du: Vec<Vec<Expr>>,
    /// For N <= 2, d theta''_i / d u_k (`[i][k]`), explicit.
    pub input_jacobian_explicit: Option<Vec<Vec<Expr>>>,
    /// Linearised mass matrix M(0) (Eq. 33-34).
    pub linear_mass: Vec<Vec<Expr>>,
    /// Linearised stiffness d^2 V / dq^2 at q = 0 (Eq. 33-34).
    pub linear_stiffness: Vec<Vec<Expr>>,
}

impl ChainSpec {
    /// An N-segment chain with symbolic parameters g, L1..LN, m1..mN, C1..CN and
    /// I1..IN (moments about the proximal joints), segments named `segment1`...
    pub fn generic(n: usize) -> ChainSpec {
        let p = |s: String| Expr::sym(Symbol::param(&s));
        ChainSpec {
            name: format!("Chain{n}"),
            gravity: p("g".into()),
            segments: (1..=n)
                .map(|i| SegmentSpec {
                    name: format!("segment{i}"),
                    length: p(format!("L{i}")),
                    mass: p(format!("m{i}")),
                    com: p(format!("C{i}")),
                    com_offset: Expr::zero(),
                    inertia: p(format!("I{i}")),
                    inertia_reference: InertiaReference::ProximalJoint,
                })
                .collect(),
            joints: Vec::new(),
        }
    }
}

impl ChainSpec {
    /// The same chain with a torque input at the joints of `segments` (0 = the hip),
    /// each added (named `hip`, `knee`, or `joint<i>` beyond) where the chain declares
    /// no joint there, its dampers and springs kept: what a controller that chooses
    /// those torques (`limb control`) needs of a passive model.
    pub fn with_torque_inputs_at(mut self, segments: &[usize]) -> ChainSpec {
        for &segment in segments {
            match self.joints.iter_mut().find(|j| j.segment == segment) {
                Some(joint) => joint.torque = true,
                None => {
                    let at = self.joints.partition_point(|j| j.segment < segment);
                    let name = match segment {
                        0 => "hip".to_string(),
                        1 => "knee".to_string(),
                        _ => format!("joint{}", segment + 1),
                    };
                    self.joints.insert(
                        at,
                        JointSpec {
                            name,
                            segment,
                            torque: true,
                            damping: None,
                            stiffness: None,
                            rest: None,
                        },
                    );
                }
            }
        }
        self
    }

    /// The same chain with a torque input, a damper and a spring at every joint, joint
    /// i (1-based) named `joint<i>` with parameters `c_joint<i>` (N m s/rad),
    /// `k_joint<i>` (N m/rad) and `r_joint<i>` (rad).
    pub fn with_elements_at_every_joint(mut self) -> ChainSpec {
        let p = |s: String| Expr::sym(Symbol::param(&s));
        self.joints = (0..self.segments.len())
            .map(|j| {
                let name = format!("joint{}", j + 1);
                JointSpec {
                    damping: Some(p(format!("c_{name}"))),
                    stiffness: Some(p(format!("k_{name}"))),
                    rest: Some(p(format!("r_{name}"))),
                    name,
                    segment: j,
                    torque: true,
                }
            })
            .collect();
        self
    }
}

/// Derives the mechanics of a chain. N = spec.segments.len() must be >= 1.
///
/// The steps of the Lagrangian mechanics, in order: the state symbols; the moments of
/// inertia about the joints; K and V (Eq. 16, 21); L = K - V (Eq. 22) and E = K + V
/// (Eq. 23); the momenta (Eq. 26); the Euler-Lagrange equations (Eq. 28-29); M(q) and
/// f with f split into its gravity and velocity-squared parts; the parts of the
/// Jacobian; the linearisation (Eq. 33-34); and for N <= 2 the explicit forms
/// (Eq. 25, 30-31).
pub fn derive(spec: &ChainSpec) -> Mechanics {
    let n = spec.segments.len();
    assert!(n >= 1, "a chain needs at least one segment");
    let state = StateSymbols::new(n);
    let joint_inertia = joint_inertias(spec);
    let (kinetic, potential) = energies(spec, &joint_inertia, &state);
    let lagrangian = &kinetic - &potential; // Eq. 22
    let energy = &kinetic + &potential; // Eq. 23
    let momentum_defs = momentum_definitions(&lagrangian, &state);
    let euler_lagrange = euler_lagrange(&lagrangian, &momentum_defs, &state);
    let (mass_matrix, passive_forces) = mass_matrix_and_forces(&euler_lagrange, &state);
    let (forces_gravity, forces_velocity_squared) = split_forces(&passive_forces, &state);
    let joints = JointForces::derive(spec, &state);
    let forces: Vec<Expr> = passive_forces
        .iter()
        .zip(&joints.generalised_forces)
        .map(|(f, q)| f + q)
        .collect();
    let JacobianParts {
        dforces_dq,
        dforces_dw,
        dmass_dq,
    } = jacobian_parts(&mass_matrix, &forces, &state);
    let dforces_du = forces
        .iter()
        .map(|f| joints.inputs.iter().map(|u| diff(f, u)).collect())
        .collect();
    let (linear_mass, linear_stiffness) = linearisation(&mass_matrix, &potential, &state);
    let StateSymbols {
        coordinates,
        velocities,
        accelerations,
        momenta,
    } = state;

    let mut mech = Mechanics {
        spec: spec.clone(),
        dof: n,
        coordinates,
        velocities,
        accelerations,
        momenta,
        joint_inertia,
        kinetic,
        potential,
        lagrangian,
        energy,
        momentum_defs,
        hamiltonian: None,
        euler_lagrange,
        inputs: joints.inputs,
        input_joints: joints.input_joints,
        joint_torques: joints.joint_torques,
        generalised_forces: joints.generalised_forces,
        mass_matrix,
        forces,
        forces_gravity,
        forces_velocity_squared,
        delta0: None,
        explicit_accelerations: None,
        paper_form: None,
        jacobian_explicit: None,
        dforces_dq,
        dforces_dw,
        dmass_dq,
        dforces_du,
        input_jacobian_explicit: None,
        linear_mass,
        linear_stiffness,
    };
    match n {
        1 => derive_one_segment_forms(&mut mech),
        2 => derive_two_segment_forms(&mut mech, &passive_forces),
        _ => {}
    }
    mech
}

/// The torque inputs, the joints' torques and the generalised forces of a chain's
/// joint elements.
struct JointForces {
    inputs: Vec<Symbol>,
    input_joints: Vec<usize>,
    joint_torques: Vec<Expr>,
    generalised_forces: Vec<Expr>,
}

impl JointForces {
    /// tau_j = u_j - c_j phi_j' - k_j (phi_j - r_j) at each joint with elements, with
    /// phi_j = theta_j - theta_{j-1}; then, by virtual work
    /// (delta W = sum_j tau_j delta phi_j = sum_i (tau_i - tau_{i+1}) delta theta_i),
    /// Q_i = tau_i - tau_{i+1} (Section 8's source terms of Eq. 28-29).
    fn derive(spec: &ChainSpec, state: &StateSymbols) -> JointForces {
        let n = spec.segments.len();
        let th = |i: usize| Expr::sym(state.coordinates[i].clone());
        let w = |i: usize| Expr::sym(state.velocities[i].clone());
        let mut inputs = Vec::new();
        let mut input_joints = Vec::new();
        let mut joint_torques = vec![Expr::zero(); n];
        for joint in &spec.joints {
            let j = joint.segment;
            let (phi, rate) = if j == 0 {
                (th(0), w(0))
            } else {
                (&th(j) - &th(j - 1), &w(j) - &w(j - 1))
            };
            let mut parts = Vec::new();
            if joint.torque {
                let u = Symbol::new(
                    &format!("u_{}", joint.name),
                    SymbolKind::Input,
                    inputs.len(),
                );
                parts.push(Expr::sym(u.clone()));
                inputs.push(u);
                input_joints.push(j);
            }
            if let Some(c) = &joint.damping {
                parts.push((c * &rate).neg());
            }
            if let Some(k) = &joint.stiffness {
                let stretch = match &joint.rest {
                    Some(r) => &phi - r,
                    None => phi.clone(),
                };
                parts.push((k * &stretch).neg());
            }
            joint_torques[j] = Expr::add_all(parts);
        }
        let generalised_forces = (0..n)
            .map(|i| match joint_torques.get(i + 1) {
                Some(next) => &joint_torques[i] - next,
                None => joint_torques[i].clone(),
            })
            .collect();
        JointForces {
            inputs,
            input_joints,
            joint_torques,
            generalised_forces,
        }
    }
}

/// The symbols of an N-segment chain's state and of its derivatives, 1-based in names.
struct StateSymbols {
    /// theta_i (rad).
    coordinates: Vec<Symbol>,
    /// omega_i (rad/s).
    velocities: Vec<Symbol>,
    /// theta_i'' (rad/s^2).
    accelerations: Vec<Symbol>,
    /// p_i (kg m^2/s).
    momenta: Vec<Symbol>,
}

impl StateSymbols {
    fn new(n: usize) -> StateSymbols {
        let named = |stem: &str, kind: SymbolKind| -> Vec<Symbol> {
            (0..n)
                .map(|i| Symbol::new(&format!("{stem}{}", i + 1), kind, i))
                .collect()
        };
        StateSymbols {
            coordinates: named("theta", SymbolKind::Coordinate),
            velocities: named("omega", SymbolKind::Velocity),
            accelerations: named("theta", SymbolKind::Acceleration),
            momenta: named("p", SymbolKind::Momentum),
        }
    }
}

/// Each segment's moment of inertia about its proximal joint: as declared, or by
/// Steiner's theorem I_joint = I_cm + m (C^2 + D^2), the D^2 term only for a centre of
/// mass off the axis.
fn joint_inertias(spec: &ChainSpec) -> Vec<Expr> {
    spec.segments
        .iter()
        .map(|s| match s.inertia_reference {
            InertiaReference::ProximalJoint => s.inertia.clone(),
            InertiaReference::CentreOfMass if s.com_offset.is_zero() => {
                &s.inertia + &(&s.mass * &s.com.powi(2))
            }
            InertiaReference::CentreOfMass => {
                &s.inertia + &(&s.mass * &(&s.com.powi(2) + &s.com_offset.powi(2)))
            }
        })
        .collect()
}

/// The kinetic energy K (Eq. 8-16, simplified) and the potential energy V (Eq. 21).
///
/// Walks the chain from the pivot at the origin outwards, keeping the velocity (x, y)
/// and height of each segment's proximal joint: segment i adds
/// K_i = m_i |v_P|^2 / 2 + m_i C_i w_i (v_P . e_i) + I_i w_i^2 / 2 and
/// V_i = g m_i y_com, y_com = y_P - C_i cos(theta_i) (y up); a centre of mass off the
/// axis (D_i != 0) adds -m_i D_i w_i (v_P . a_i) to K_i and g m_i D_i sin(theta_i) to
/// V_i (the module documentation).
fn energies(spec: &ChainSpec, joint_inertia: &[Expr], state: &StateSymbols) -> (Expr, Expr) {
    let th: Vec<Expr> = state.coordinates.iter().cloned().map(Expr::sym).collect();
    let w: Vec<Expr> = state.velocities.iter().cloned().map(Expr::sym).collect();
    let g = spec.gravity.clone();
    let mut kinetic_parts = Vec::new();
    let mut potential_parts = Vec::new();
    let mut joint_vx: Vec<Expr> = Vec::new();
    let mut joint_vy: Vec<Expr> = Vec::new();
    let mut joint_y: Vec<Expr> = Vec::new();
    for (i, seg) in spec.segments.iter().enumerate() {
        let vx = Expr::add_all(joint_vx.iter().cloned());
        let vy = Expr::add_all(joint_vy.iter().cloned());
        let y = Expr::add_all(joint_y.iter().cloned());
        let (ci, si) = (th[i].cos(), th[i].sin());
        // |v_P|^2 and v_P . e_i, simplified.
        let vp2 = combine_trig(&(&vx.powi(2) + &vy.powi(2)));
        let vp_dot_e = combine_trig(&(&(&vx * &ci) + &(&vy * &si)));
        kinetic_parts.push(Expr::mul_all([Expr::rat(1, 2), seg.mass.clone(), vp2]));
        kinetic_parts.push(Expr::mul_all([
            seg.mass.clone(),
            seg.com.clone(),
            w[i].clone(),
            vp_dot_e,
        ]));
        kinetic_parts.push(Expr::mul_all([
            Expr::rat(1, 2),
            joint_inertia[i].clone(),
            w[i].powi(2),
        ]));
        let mut y_com = &y - &(&seg.com * &ci);
        if !seg.com_offset.is_zero() {
            // v_P . a_i = sum_{j<i} L_j w_j sin(theta_i - theta_j), built in that form.
            let vp_dot_a = Expr::add_all(spec.segments[..i].iter().enumerate().map(|(j, s)| {
                Expr::mul_all([s.length.clone(), w[j].clone(), (&th[i] - &th[j]).sin()])
            }));
            kinetic_parts.push(
                Expr::mul_all([
                    seg.mass.clone(),
                    seg.com_offset.clone(),
                    w[i].clone(),
                    vp_dot_a,
                ])
                .neg(),
            );
            y_com = &y_com + &(&seg.com_offset * &si);
        }
        potential_parts.push(Expr::mul_all([g.clone(), seg.mass.clone(), y_com]));
        // The next joint: distal end of this segment.
        joint_vx.push(Expr::mul_all([
            seg.length.clone(),
            ci.clone(),
            w[i].clone(),
        ]));
        joint_vy.push(Expr::mul_all([
            seg.length.clone(),
            si.clone(),
            w[i].clone(),
        ]));
        joint_y.push((&seg.length * &ci).neg());
    }
    let kinetic = combine_trig(&Expr::add_all(kinetic_parts));
    let potential = Expr::add_all(potential_parts);
    (kinetic, potential)
}

/// The momenta p_i = dL/dw_i (Eq. 26).
fn momentum_definitions(lagrangian: &Expr, state: &StateSymbols) -> Vec<Expr> {
    state
        .velocities
        .iter()
        .map(|v| diff(lagrangian, v))
        .collect()
}

/// The Euler-Lagrange expressions d/dt (dL/dw_i) - dL/dtheta_i (= 0; Eq. 28-29), the
/// time derivative by the chain rule: d/dt p_i = sum_j dp_i/dtheta_j w_j +
/// dp_i/dw_j theta_j''.
fn euler_lagrange(lagrangian: &Expr, momentum_defs: &[Expr], state: &StateSymbols) -> Vec<Expr> {
    let n = momentum_defs.len();
    let w: Vec<Expr> = state.velocities.iter().cloned().map(Expr::sym).collect();
    (0..n)
        .map(|i| {
            let p = &momentum_defs[i];
            let mut parts = Vec::new();
            for (j, wj) in w.iter().enumerate() {
                parts.push(&diff(p, &state.coordinates[j]) * wj);
                parts.push(
                    &diff(p, &state.velocities[j]) * &Expr::sym(state.accelerations[j].clone()),
                );
            }
            parts.push(diff(lagrangian, &state.coordinates[i]).neg());
            combine_trig(&Expr::add_all(parts))
        })
        .collect()
}

/// The Euler-Lagrange equations as M(q) q'' = f(q, w): M_ij is the coefficient of
/// theta_j'' in equation i, f_i minus the rest.
fn mass_matrix_and_forces(
    euler_lagrange: &[Expr],
    state: &StateSymbols,
) -> (Vec<Vec<Expr>>, Vec<Expr>) {
    let no_acc: HashMap<Symbol, Expr> = state
        .accelerations
        .iter()
        .map(|a| (a.clone(), Expr::zero()))
        .collect();
    let mass_matrix = euler_lagrange
        .iter()
        .map(|el| state.accelerations.iter().map(|a| diff(el, a)).collect())
        .collect();
    let forces = euler_lagrange
        .iter()
        .map(|el| substitute(el, &no_acc).neg())
        .collect();
    (mass_matrix, forces)
}

/// f = f0(q) + sum_j F_j(q) w_j^2: the gravity part f0 and the coefficients F[i][j] of
/// w_j^2 (f has no terms linear in the velocities and no cross terms).
fn split_forces(forces: &[Expr], state: &StateSymbols) -> (Vec<Expr>, Vec<Vec<Expr>>) {
    let mut forces_gravity = Vec::new();
    let mut forces_velocity_squared = Vec::new();
    for f in forces {
        let split = split_quadratic(f, &state.velocities);
        debug_assert!(split.linear.iter().all(Expr::is_zero) && split.cross.is_empty());
        forces_gravity.push(split.constant);
        forces_velocity_squared.push(split.square);
    }
    (forces_gravity, forces_velocity_squared)
}

/// The derivatives the Jacobian dq''/dx = M^-1 (df/dx - dM/dx q'') is built from, for
/// any N.
struct JacobianParts {
    /// df_i/dtheta_k ([i][k]).
    dforces_dq: Vec<Vec<Expr>>,
    /// df_i/dw_k ([i][k]).
    dforces_dw: Vec<Vec<Expr>>,
    /// dM_ij/dtheta_k ([k][i][j]).
    dmass_dq: Vec<Vec<Vec<Expr>>>,
}

fn jacobian_parts(
    mass_matrix: &[Vec<Expr>],
    forces: &[Expr],
    state: &StateSymbols,
) -> JacobianParts {
    let dforces_dq = forces
        .iter()
        .map(|f| state.coordinates.iter().map(|c| diff(f, c)).collect())
        .collect();
    let dforces_dw = forces
        .iter()
        .map(|f| state.velocities.iter().map(|v| diff(f, v)).collect())
        .collect();
    let dmass_dq = state
        .coordinates
        .iter()
        .map(|c| {
            mass_matrix
                .iter()
                .map(|row| row.iter().map(|m| diff(m, c)).collect())
                .collect()
        })
        .collect();
    JacobianParts {
        dforces_dq,
        dforces_dw,
        dmass_dq,
    }
}

/// The linearisation about the hanging rest position q = 0, w = 0 (Eq. 33-34): the mass
/// matrix M(0) and the stiffness d^2 V / dq^2 at q = 0.
fn linearisation(
    mass_matrix: &[Vec<Expr>],
    potential: &Expr,
    state: &StateSymbols,
) -> (Vec<Vec<Expr>>, Vec<Vec<Expr>>) {
    let at_rest: HashMap<Symbol, Expr> = state
        .coordinates
        .iter()
        .map(|c| (c.clone(), Expr::zero()))
        .collect();
    let linear_mass = mass_matrix
        .iter()
        .map(|row| row.iter().map(|m| substitute(m, &at_rest)).collect())
        .collect();
    let linear_stiffness = state
        .coordinates
        .iter()
        .map(|ci| {
            let dv = diff(potential, ci);
            state
                .coordinates
                .iter()
                .map(|cj| substitute(&diff(&dv, cj), &at_rest))
                .collect()
        })
        .collect();
    (linear_mass, linear_stiffness)
}

/// The explicit acceleration f/M, H(q, p) = p^2/(2M) + V and the Jacobian for N = 1.
fn derive_one_segment_forms(mech: &mut Mechanics) {
    let inv_m = mech.mass_matrix[0][0].powi(-1);
    let acc = &mech.forces[0] * &inv_m;
    let p = Expr::sym(mech.momenta[0].clone());
    let hamiltonian = &Expr::mul_all([Expr::rat(1, 2), p.powi(2), inv_m]) + &mech.potential;
    let state: Vec<Symbol> = mech
        .coordinates
        .iter()
        .chain(&mech.velocities)
        .cloned()
        .collect();
    let jac = vec![state.iter().map(|x| diff(&acc, x)).collect()];
    mech.input_jacobian_explicit = Some(vec![mech.inputs.iter().map(|u| diff(&acc, u)).collect()]);
    mech.explicit_accelerations = Some(vec![acc]);
    mech.hamiltonian = Some(hamiltonian);
    mech.jacobian_explicit = Some(jac);
}

/// Delta0, the explicit accelerations by Cramer's rule, a1..a6 (from the passive
/// forces) and the source terms b1, b2 (from Q), H(q, p) and the Jacobians, for N = 2
/// (paper Eq. 25, 30-31).
fn derive_two_segment_forms(mech: &mut Mechanics, passive_forces: &[Expr]) {
    let m = &mech.mass_matrix;
    let delta_def = &(&m[0][0] * &m[1][1]) - &(&m[0][1] * &m[1][0]);
    let delta_sym = Symbol::new("Delta0", SymbolKind::Derived, 0);
    let inv_delta = Expr::sym(delta_sym.clone()).powi(-1);
    // M^-1 f for any right-hand side f, by Cramer's rule with det M = Delta0.
    let solve = |f: &[Expr]| -> [Expr; 2] {
        [
            &(&(&m[1][1] * &f[0]) - &(&m[0][1] * &f[1])) * &inv_delta,
            &(&(&m[0][0] * &f[1]) - &(&m[1][0] * &f[0])) * &inv_delta,
        ]
    };
    let accs = solve(&mech.forces).to_vec();
    let passive = solve(passive_forces);
    let sources = (!mech.inputs.is_empty()
        || mech
            .spec
            .joints
            .iter()
            .any(|j| j.damping.is_some() || j.stiffness.is_some()))
    .then(|| solve(&mech.generalised_forces));

    let s1 = split_quadratic(&passive[0], &mech.velocities);
    let s2 = split_quadratic(&passive[1], &mech.velocities);
    let a = [
        s1.constant.clone(),
        s1.square[0].neg(),
        s1.square[1].neg(),
        s2.constant.clone(),
        s2.square[0].clone(),
        s2.square[1].clone(),
    ];

    // H = (M22 p1^2 - 2 M12 p1 p2 + M11 p2^2) / (2 Delta0) + V   (Eq. 25)
    let p: Vec<Expr> = mech.momenta.iter().cloned().map(Expr::sym).collect();
    let quad = Expr::add_all([
        &m[1][1] * &p[0].powi(2),
        Expr::mul_all([Expr::int(-2), m[0][1].clone(), p[0].clone(), p[1].clone()]),
        &m[0][0] * &p[1].powi(2),
    ]);
    let hamiltonian = &Expr::mul_all([Expr::rat(1, 2), quad, inv_delta.clone()]) + &mech.potential;

    // Jacobian through Delta0: d/dx e = de/dx + de/dDelta0 * dDelta0/dx.
    let state: Vec<Symbol> = mech
        .coordinates
        .iter()
        .chain(&mech.velocities)
        .cloned()
        .collect();
    let jac: Vec<Vec<Expr>> = accs
        .iter()
        .map(|acc| {
            let d_by_delta = diff(acc, &delta_sym);
            state
                .iter()
                .map(|x| &diff(acc, x) + &(&d_by_delta * &diff(&delta_def, x)))
                .collect()
        })
        .collect();

    let input_jac = accs
        .iter()
        .map(|acc| mech.inputs.iter().map(|u| diff(acc, u)).collect())
        .collect();

    mech.delta0 = Some((delta_sym, delta_def));
    mech.explicit_accelerations = Some(accs);
    mech.input_jacobian_explicit = Some(input_jac);
    mech.paper_form = Some(PaperForm { a, sources });
    mech.hamiltonian = Some(hamiltonian);
    mech.jacobian_explicit = Some(jac);
}

impl Mechanics {
    /// All parameter symbols that appear in the specification, sorted canonically.
    pub fn parameters(&self) -> Vec<Symbol> {
        let mut out: Vec<Symbol> = Vec::new();
        let mut add = |e: &Expr| {
            e.any_symbol(&mut |s| {
                if s.kind == SymbolKind::Param && !out.contains(s) {
                    out.push(s.clone());
                }
                false
            });
        };
        add(&self.spec.gravity);
        for s in &self.spec.segments {
            add(&s.length);
            add(&s.mass);
            add(&s.com);
            add(&s.com_offset);
            add(&s.inertia);
        }
        for j in &self.spec.joints {
            for e in [&j.damping, &j.stiffness, &j.rest].into_iter().flatten() {
                add(e);
            }
        }
        out
    }

    /// Definitions of derived symbols (Delta0), for evaluation and lowering.
    pub fn definitions(&self) -> HashMap<Symbol, Expr> {
        self.delta0.iter().cloned().collect()
    }
}

#[cfg(test)]
mod torque_input_tests {
    use super::*;

    /// A passive chain gains inputs where asked; a declared joint keeps its elements and
    /// gains the input; joints stay ordered by segment.
    #[test]
    fn torque_inputs_are_added_or_switched_on() {
        let mut spec = ChainSpec::generic(3);
        spec.joints.push(JointSpec {
            name: "ankle".into(),
            segment: 2,
            torque: false,
            damping: Some(Expr::sym(Symbol::param("c_ankle"))),
            stiffness: None,
            rest: None,
        });
        let spec = spec.with_torque_inputs_at(&[1, 0, 2]);
        let names: Vec<&str> = spec.joints.iter().map(|j| j.name.as_str()).collect();
        assert_eq!(names, ["hip", "knee", "ankle"]);
        assert!(spec.joints.iter().all(|j| j.torque));
        assert!(spec.joints[2].damping.is_some());
        let mech = derive(&spec);
        assert_eq!(mech.inputs.len(), 3);
        assert_eq!(mech.input_joints, [0, 1, 2]);
    }
}
