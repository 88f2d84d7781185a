//! A planar passive walker with knees: each leg a thigh (from the hip) and a shank (from
//! the knee) with point feet, after McGeer (1990), "Passive walking with knees", in the
//! point-foot form of Hsu Chen (2007), "Passive dynamic walking with knees: a point foot
//! model" (MIT thesis). Its step has two phases and two impacts:
//!
//! 1. **unlocked** (3 DOF): the stance leg is rigid (its knee held straight), the swing
//!    thigh and shank swing freely: theta1 (stance leg), theta2 (swing thigh), theta3
//!    (swing shank);
//! 2. **knee lock** (an impact): the swing knee straightens, theta3 - theta2 rising
//!    through zero, and the stop is plastic: after it the thigh and shank turn at one
//!    rate;
//! 3. **locked** (2 DOF): the straight walker of [`crate::mechanics::walker`] with the thigh and
//!    shank as one rigid leg;
//! 4. **heel strike** (an impact): the swing foot reaches the slope (armed only after
//!    mid-stance), plastic and without slip; the legs exchange, and the new swing leg
//!    leaves the ground with its knee free but thigh and shank at one angle and rate.
//!
//! # Frame, angles, knee sign
//!
//! The frame and the angles are those of [`crate::mechanics::walker`]: x along the slope downhill,
//! y along the slope normal; every angle is measured from the slope normal, positive
//! when the segment's distal end is downhill of its proximal end. The swing knee's
//! relative angle is phi = theta3 - theta2: **phi < 0 is flexion** (the shank trails the
//! thigh) and phi > 0 would be hyperextension, which the knee stop forbids. The knee
//! locks when phi rises through zero.
//!
//! # Impacts in full coordinates
//!
//! Both impacts are solved as in [`crate::mechanics::walker`]: the unlocked machine in full
//! coordinates q = (x, y, theta1, theta2, theta3), (x, y) the stance foot, has the mass
//! matrix M_full (5 x 5); an impact is M_full (w+ - w-) = J^T P with the constraint
//! Jacobian J of the contacts and stops that hold after it, and J w+ = 0. With T a basis
//! of the null space of J, w+ = T v and (T^T M T) v = T^T M w-.
//!
//! - **Knee lock.** J has the stance foot's rows (x, y) and the knee's row
//!   d(theta3 - theta2)/dq. T = (theta1 alone; theta2 and theta3 together), so the two
//!   rows of T^T M (w+ - w-) = 0 are the conservation of the momentum conjugate to
//!   theta1 and of the swing leg's angular momentum about the hip; their sum is the whole
//!   machine's angular momentum about the stance foot. The impulses are the rows x, y
//!   (the foot, N s) and theta3 (the knee stop, N m s) of M_full (w+ - w-).
//! - **Heel strike.** The locked machine in q = (x, y, theta1, theta2), with
//!   M_locked = L^T M_full L (L sets theta3 = theta2), and the swing foot's Jacobian
//!   J_c = [I, B]: exactly [`crate::mechanics::walker`]'s strike (angular momentum of the whole
//!   machine about the new contact, and of the old stance leg about the hip), then the
//!   exchange of legs.

use crate::algebra::calculus::{diff, substitute};
use crate::algebra::expr::{Expr, Symbol, SymbolKind};
use crate::algebra::simplify::combine_trig;
use crate::mechanics::walker::{
    heel_strike_of, matmul, rate, solve2, strike_system, transpose, Symbols,
};
use crate::mechanics::walker::{WalkerError, WalkerSpec};
use crate::mechanics::{InertiaReference, SegmentSpec};
use std::collections::HashMap;
use std::fmt::Write as _;

/// The equations of one phase with the stance foot pinned: M(q) q'' = f(q, w).
#[derive(Clone, Debug)]
pub struct KneedPhase {
    /// The coordinates (rad): theta1, theta2 (and theta3 when unlocked).
    pub coordinates: Vec<Symbol>,
    /// Their rates (rad/s).
    pub velocities: Vec<Symbol>,
    /// Kinetic energy K (J).
    pub kinetic: Expr,
    /// Potential energy V on the slope, zero at the stance foot's height (J).
    pub potential: Expr,
    /// H = K + V (J).
    pub energy: Expr,
    /// M(q), symmetric (n x n).
    pub mass_matrix: Vec<Vec<Expr>>,
    /// f(q, w) (N m): the generalised gravity and velocity forces, so that
    /// q'' = M^-1 f (solved numerically at run time).
    pub forces: Vec<Expr>,
}

/// An impact as maps of the pre-impact state (q-, w-).
#[derive(Clone, Debug)]
pub struct KneedImpact {
    /// q+ as expressions of q-.
    pub coordinates_after: Vec<Expr>,
    /// K(q-) with w+ = K w- (`[i][j]`: rows the phase after, columns the phase before).
    pub velocity_map: Vec<Vec<Expr>>,
    /// Pi(q-) with the impulses P = Pi w- (`[i][j]`; see the fields of [`KneedWalker`]
    /// for the rows).
    pub impulse_map: Vec<Vec<Expr>>,
    /// The linear system behind the velocity map: A(q-) v = B(q-) w-, A (2 x 2,
    /// symmetric positive definite) the mass matrix on the rates the impact leaves free,
    /// B (2 x n) their momenta before it; K = E A^-1 B. Solved numerically at run time,
    /// it is far smaller code than K's symbolic entries (divisions by det A and their
    /// derivatives).
    pub system_matrix: Vec<Vec<Expr>>,
    /// B of [`Self::system_matrix`].
    pub system_rhs: Vec<Vec<Expr>>,
    /// E as indices: `w+_i = v[rates_after[i]]`.
    pub rates_after: Vec<usize>,
}

/// Everything derived from a [`WalkerSpec`] with two-segment legs.
#[derive(Clone, Debug)]
pub struct KneedWalker {
    /// The specification it was derived from.
    pub spec: WalkerSpec,
    /// The unlocked phase: theta1 (stance leg), theta2 (swing thigh), theta3 (swing
    /// shank).
    pub unlocked: KneedPhase,
    /// The locked phase: theta1 (stance leg), theta2 (swing leg, knee locked).
    pub locked: KneedPhase,
    /// The full coordinates of the unlocked machine: x, y (stance foot, m), theta1,
    /// theta2, theta3.
    pub full_coordinates: Vec<Symbol>,
    /// Their rates.
    pub full_velocities: Vec<Symbol>,
    /// M_full (5 x 5, symmetric).
    pub full_mass_matrix: Vec<Vec<Expr>>,
    /// The swing foot (x, y) of the unlocked machine in the full coordinates (m).
    pub swing_foot: Vec<Expr>,
    /// The knee's relative angle phi = theta3 - theta2 (rad): negative when flexed; the
    /// knee locks when it rises through zero.
    pub knee_angle: Expr,
    /// The swing foot's height above the slope in the locked phase (m): zero at the
    /// heel strike.
    pub strike_height: Expr,
    /// The strike condition of the locked machine, -(theta1 + theta2) (rad): the feet at
    /// one height when the legs (of equal length) make equal angles with the normal.
    pub interleg_condition: Expr,
    /// Unlocked -> locked: q+ = (theta1, theta2), w+ (2) = K w- (3); impulse rows: the
    /// stance foot's x and y (N s), the knee stop's (N m s).
    pub knee_lock: KneedImpact,
    /// Locked -> unlocked, legs exchanged: q+ = (theta2-, theta1-, theta1-), w+ (3) =
    /// G w- (2) with omega2+ = omega3+; impulse rows: x and y at the new contact (N s).
    pub heel_strike: KneedImpact,
}

/// A body of the machine: mass, position in full coordinates, and spin (its central
/// inertia and the index of its angle's rate; None for a point mass).
type Body = (Expr, [Expr; 2], Option<(Expr, usize)>);

fn symbol(name: &str, kind: SymbolKind, index: usize) -> Symbol {
    Symbol::new(name, kind, index)
}

/// The unlocked machine's symbols: theta1..3 and omega1..3 at indices 0..2, the stance
/// foot's x, y at 3, 4.
fn unlocked_symbols() -> Symbols {
    let q: Vec<Symbol> = (0..3)
        .map(|i| symbol(&format!("theta{}", i + 1), SymbolKind::Coordinate, i))
        .collect();
    let w: Vec<Symbol> = (0..3)
        .map(|i| symbol(&format!("omega{}", i + 1), SymbolKind::Velocity, i))
        .collect();
    let acc = (0..3)
        .map(|i| symbol(&format!("theta{}", i + 1), SymbolKind::Acceleration, i))
        .collect();
    let full_q = [
        symbol("x", SymbolKind::Coordinate, 3),
        symbol("y", SymbolKind::Coordinate, 4),
    ]
    .into_iter()
    .chain(q.iter().cloned())
    .collect();
    let full_w = [
        symbol("v_x", SymbolKind::Velocity, 3),
        symbol("v_y", SymbolKind::Velocity, 4),
    ]
    .into_iter()
    .chain(w.iter().cloned())
    .collect();
    Symbols {
        q,
        w,
        acc,
        full_q,
        full_w,
    }
}

/// The locked machine's symbols: the unlocked ones without theta3.
fn locked_symbols(u: &Symbols) -> Symbols {
    let keep = |v: &[Symbol]| v.iter().filter(|s| s.index != 2).cloned().collect();
    Symbols {
        q: u.q[..2].to_vec(),
        w: u.w[..2].to_vec(),
        acc: u.acc[..2].to_vec(),
        full_q: keep(&u.full_q),
        full_w: keep(&u.full_w),
    }
}

/// A segment's moment of inertia about its own centre of mass.
fn central_inertia(s: &SegmentSpec) -> Expr {
    match s.inertia_reference {
        InertiaReference::CentreOfMass => s.inertia.clone(),
        InertiaReference::ProximalJoint => &s.inertia - &(&s.mass * &s.com.powi(2)),
    }
}

/// f_i = dL/dq_i - sum_j d(dL/dw_i)/dq_j w_j, so that the Euler-Lagrange equations read
/// M q'' = f.
fn lagrange_forces(kinetic: &Expr, potential: &Expr, q: &[Symbol], w: &[Symbol]) -> Vec<Expr> {
    let lagrangian = kinetic - potential;
    (0..q.len())
        .map(|i| {
            let p = diff(&lagrangian, &w[i]);
            let mut parts = vec![diff(&lagrangian, &q[i])];
            for j in 0..q.len() {
                parts.push((&diff(&p, &q[j]) * &Expr::sym(w[j].clone())).neg());
            }
            combine_trig(&Expr::add_all(parts))
        })
        .collect()
}

/// The Hessian of K in the velocities `w`.
fn hessian(kinetic: &Expr, w: &[Symbol]) -> Vec<Vec<Expr>> {
    w.iter()
        .map(|a| {
            let da = diff(kinetic, a);
            w.iter().map(|b| combine_trig(&diff(&da, b))).collect()
        })
        .collect()
}

fn phase(kinetic: Expr, potential: Expr, q: &[Symbol], w: &[Symbol]) -> KneedPhase {
    let mass_matrix = hessian(&kinetic, w);
    let forces = lagrange_forces(&kinetic, &potential, q, w);
    KneedPhase {
        coordinates: q.to_vec(),
        velocities: w.to_vec(),
        energy: &kinetic + &potential,
        kinetic,
        potential,
        mass_matrix,
        forces,
    }
}

/// A matrix of 0/1 entries as expressions.
fn selection(rows: usize, cols: usize, one: impl Fn(usize, usize) -> bool) -> Vec<Vec<Expr>> {
    (0..rows)
        .map(|r| {
            (0..cols)
                .map(|c| if one(r, c) { Expr::one() } else { Expr::zero() })
                .collect()
        })
        .collect()
}

fn subtract(a: &[Vec<Expr>], b: &[Vec<Expr>]) -> Vec<Vec<Expr>> {
    a.iter()
        .zip(b)
        .map(|(ra, rb)| ra.iter().zip(rb).map(|(x, y)| x - y).collect())
        .collect()
}

/// Derives a kneed walker's two phases and two impacts (see the module docs). The legs
/// must have two segments: thigh (from the hip) and shank (from the knee), each `com`
/// from its proximal end.
pub fn derive_kneed_walker(spec: &WalkerSpec) -> Result<KneedWalker, WalkerError> {
    let (thigh, shank) = match spec.leg.segments.as_slice() {
        [] => return Err(WalkerError::NoSegments(spec.name.clone())),
        [thigh, shank] => (thigh, shank),
        other => {
            return Err(WalkerError::NotThighAndShank {
                name: spec.name.clone(),
                segments: other.len(),
            })
        }
    };
    let s = unlocked_symbols();
    let fq: Vec<Expr> = s.full_q.iter().cloned().map(Expr::sym).collect();
    let (x, y, t1, t2, t3) = (&fq[0], &fq[1], &fq[2], &fq[3], &fq[4]);
    // Unit vectors from a segment's proximal end towards its distal end.
    let down = |t: &Expr| [t.sin(), t.cos().neg()];
    let (d1, d2, d3) = (down(t1), down(t2), down(t3));
    let along = |from: &[Expr; 2], d: &[Expr; 2], k: &Expr| -> [Expr; 2] {
        [&from[0] + &(k * &d[0]), &from[1] + &(k * &d[1])]
    };
    let leg_length = &thigh.length + &shank.length;
    let stance_foot = [x.clone(), y.clone()];
    let hip = along(&stance_foot, &d1, &leg_length.neg());
    let stance_knee = along(&hip, &d1, &thigh.length);
    let swing_knee = along(&hip, &d2, &thigh.length);
    let swing_foot = along(&swing_knee, &d3, &shank.length);
    let (i_thigh, i_shank) = (central_inertia(thigh), central_inertia(shank));
    let bodies: Vec<Body> = vec![
        (spec.leg.foot_mass.clone(), stance_foot.clone(), None),
        (
            shank.mass.clone(),
            along(&stance_knee, &d1, &shank.com),
            Some((i_shank.clone(), 0)),
        ),
        (
            thigh.mass.clone(),
            along(&hip, &d1, &thigh.com),
            Some((i_thigh.clone(), 0)),
        ),
        (spec.hip_mass.clone(), hip.clone(), None),
        (
            thigh.mass.clone(),
            along(&hip, &d2, &thigh.com),
            Some((i_thigh, 1)),
        ),
        (
            shank.mass.clone(),
            along(&swing_knee, &d3, &shank.com),
            Some((i_shank, 2)),
        ),
        (spec.leg.foot_mass.clone(), swing_foot.clone(), None),
    ];
    let (sin_g, cos_g) = (spec.slope.sin(), spec.slope.cos());
    let mut kinetic_parts = Vec::new();
    let mut potential_parts = Vec::new();
    for (mass, position, spin) in &bodies {
        let v = [rate(&position[0], &s), rate(&position[1], &s)];
        let speed2 = combine_trig(&(&v[0].powi(2) + &v[1].powi(2)));
        kinetic_parts.push(Expr::mul_all([Expr::rat(1, 2), mass.clone(), speed2]));
        if let Some((i_cm, k)) = spin {
            kinetic_parts.push(Expr::mul_all([
                Expr::rat(1, 2),
                i_cm.clone(),
                Expr::sym(s.w[*k].clone()).powi(2),
            ]));
        }
        let height = &(&position[1] * &cos_g) - &(&position[0] * &sin_g);
        potential_parts.push(Expr::mul_all([spec.gravity.clone(), mass.clone(), height]));
    }
    let full_kinetic = combine_trig(&Expr::add_all(kinetic_parts));
    let full_potential = Expr::add_all(potential_parts);
    let full_mass_matrix = hessian(&full_kinetic, &s.full_w);

    // The pinned machine: x = y = 0, v_x = v_y = 0.
    let pin: HashMap<Symbol, Expr> = s.full_q[..2]
        .iter()
        .chain(&s.full_w[..2])
        .map(|v| (v.clone(), Expr::zero()))
        .collect();
    let kinetic = combine_trig(&substitute(&full_kinetic, &pin));
    let potential = substitute(&full_potential, &pin);
    let unlocked = phase(kinetic.clone(), potential.clone(), &s.q, &s.w);

    // Locked: theta3 = theta2, omega3 = omega2.
    let lock: HashMap<Symbol, Expr> = [
        (s.q[2].clone(), Expr::sym(s.q[1].clone())),
        (s.w[2].clone(), Expr::sym(s.w[1].clone())),
    ]
    .into_iter()
    .collect();
    let ls = locked_symbols(&s);
    let locked = phase(
        combine_trig(&substitute(&kinetic, &lock)),
        substitute(&potential, &lock),
        &ls.q,
        &ls.w,
    );

    let knee_lock = knee_lock(&full_mass_matrix, &s);

    // The heel strike of the locked machine: M_locked = L^T M_full L, L (5 x 4) the
    // locked rates (v_x, v_y, omega1, omega2) -> (v_x, v_y, omega1, omega2, omega2).
    let l = selection(5, 4, |r, c| r == c || (r == 4 && c == 3));
    let m_locked: Vec<Vec<Expr>> = matmul(&transpose(&l), &matmul(&full_mass_matrix, &l))
        .iter()
        .map(|row| row.iter().map(|e| substitute(e, &lock)).collect())
        .collect();
    let locked_foot: Vec<Expr> = swing_foot.iter().map(|e| substitute(e, &lock)).collect();
    let contact_jacobian: Vec<Vec<Expr>> = locked_foot
        .iter()
        .map(|p| ls.full_q.iter().map(|q| diff(p, q)).collect())
        .collect();
    let system = strike_system(&m_locked, &contact_jacobian);
    let straight = heel_strike_of(&system, &m_locked, &ls);
    // New swing leg: thigh and shank at the old stance leg's angle and rate.
    let g = &straight.velocity_map;
    let heel_strike = KneedImpact {
        coordinates_after: vec![
            Expr::sym(s.q[1].clone()),
            Expr::sym(s.q[0].clone()),
            Expr::sym(s.q[0].clone()),
        ],
        velocity_map: vec![g[0].clone(), g[1].clone(), g[1].clone()],
        impulse_map: straight.impulse_map,
        // Before the exchange v = (old stance, old swing); after it the old swing leg
        // stands and the old stance leg swings as thigh and shank together.
        system_matrix: system.a,
        system_rhs: system.b,
        rates_after: vec![1, 0, 0],
    };
    let strike_height = combine_trig(&substitute(&locked_foot[1], &pin));

    Ok(KneedWalker {
        spec: spec.clone(),
        unlocked,
        locked,
        full_coordinates: s.full_q.clone(),
        full_velocities: s.full_w.clone(),
        full_mass_matrix,
        swing_foot: swing_foot.to_vec(),
        knee_angle: t3 - t2,
        strike_height,
        interleg_condition: (t1 + t2).neg(),
        knee_lock,
        heel_strike,
    })
}

/// The knee lock (see the module docs): T (5 x 2) keeps theta1 and turns theta2, theta3
/// together; T0 (5 x 3) embeds the pinned rates. v = (T^T M T)^-1 T^T M T0 omega-, and
/// the impulses are rows x, y and theta3 of M (T v - T0 omega-).
fn knee_lock(m_full: &[Vec<Expr>], s: &Symbols) -> KneedImpact {
    let t = selection(5, 2, |r, c| (r == 2 && c == 0) || (r >= 3 && c == 1));
    let t0 = selection(5, 3, |r, c| r >= 2 && r - 2 == c);
    let tt = transpose(&t);
    let a = matmul(&tt, &matmul(m_full, &t));
    let b = matmul(&tt, &matmul(m_full, &t0));
    let cols: Vec<Vec<Expr>> = (0..3)
        .map(|c| solve2(&a, &[b[0][c].clone(), b[1][c].clone()]))
        .collect();
    let velocity_map: Vec<Vec<Expr>> = (0..2)
        .map(|r| (0..3).map(|c| cols[c][r].clone()).collect())
        .collect();
    let jump = subtract(&matmul(&t, &velocity_map), &t0);
    let rows: Vec<Vec<Expr>> = [0, 1, 4].iter().map(|&r| m_full[r].clone()).collect();
    KneedImpact {
        coordinates_after: vec![Expr::sym(s.q[0].clone()), Expr::sym(s.q[1].clone())],
        velocity_map,
        impulse_map: matmul(&rows, &jump),
        system_matrix: a,
        system_rhs: b,
        rates_after: vec![0, 1],
    }
}

/// A readable listing of a kneed walker's phases and impact maps (for `limb equations`).
pub fn print_kneed_walker(w: &KneedWalker) -> String {
    use crate::algebra::print::{symbol_text, text};
    let mut out = String::new();
    let names = |v: &[Symbol]| v.iter().map(symbol_text).collect::<Vec<_>>().join(", ");
    let _ = writeln!(
        out,
        "kneed walker `{}`: angles from the slope normal, positive with the distal end downhill",
        w.spec.name
    );
    let _ = writeln!(
        out,
        "knee angle phi = {} (negative when flexed; the knee locks when it rises through 0)",
        text(&w.knee_angle)
    );
    for (title, p) in [
        (
            "phase unlocked (stance leg rigid, swing knee free)",
            &w.unlocked,
        ),
        ("phase locked (both knees locked)", &w.locked),
    ] {
        let _ = writeln!(out, "\n{title}: q = ({})", names(&p.coordinates));
        let _ = writeln!(out, "  K = {}", text(&p.kinetic));
        let _ = writeln!(out, "  V = {}", text(&p.potential));
        let _ = writeln!(out, "  M q'' = f with");
        for (i, row) in p.mass_matrix.iter().enumerate() {
            for (j, e) in row.iter().enumerate().skip(i) {
                let _ = writeln!(out, "    M{}{} = {}", i + 1, j + 1, text(e));
            }
        }
        for (i, e) in p.forces.iter().enumerate() {
            let _ = writeln!(out, "    f{} = {}", i + 1, text(e));
        }
    }
    let impact = |out: &mut String, title: &str, i: &KneedImpact, rows: &[&str]| {
        let _ = writeln!(out, "\n{title}");
        for (k, e) in i.coordinates_after.iter().enumerate() {
            let _ = writeln!(out, "  theta{}+ = {}", k + 1, text(e));
        }
        for (r, row) in i.velocity_map.iter().enumerate() {
            let terms: Vec<String> = row
                .iter()
                .enumerate()
                .map(|(c, e)| format!("({}) omega{}-", text(e), c + 1))
                .collect();
            let _ = writeln!(out, "  omega{}+ = {}", r + 1, terms.join(" + "));
        }
        for (r, row) in i.impulse_map.iter().enumerate() {
            let terms: Vec<String> = row
                .iter()
                .enumerate()
                .map(|(c, e)| format!("({}) omega{}-", text(e), c + 1))
                .collect();
            let _ = writeln!(out, "  {} = {}", rows[r], terms.join(" + "));
        }
    };
    impact(
        &mut out,
        "impact knee lock (unlocked -> locked, phi rising through 0; plastic)",
        &w.knee_lock,
        &["P_x (N s)", "P_y (N s)", "P_knee (N m s)"],
    );
    let _ = writeln!(
        out,
        "\nheel strike when {} = 0 (swing foot height {}), armed after mid-stance",
        text(&w.interleg_condition),
        text(&w.strike_height)
    );
    impact(
        &mut out,
        "impact heel strike (locked -> unlocked, plastic, no slip, legs exchanged)",
        &w.heel_strike,
        &["P_x (N s)", "P_y (N s)"],
    );
    out
}

impl WalkerSpec {
    /// A kneed walker with symbolic parameters: gravity `g`, slope `gamma`, hip mass
    /// `m_hip`, foot mass `m_foot`; the thigh's length `L_t`, mass `m_t`, centre `C_t`
    /// from the hip and inertia `I_t` about its centre of mass; the shank's `L_s`, `m_s`,
    /// `C_s` (from the knee), `I_s`.
    pub fn kneed(name: &str) -> WalkerSpec {
        let p = |n: &str| Expr::sym(Symbol::param(n));
        let segment = |name: &str, k: &str| SegmentSpec {
            name: name.into(),
            length: p(&format!("L_{k}")),
            mass: p(&format!("m_{k}")),
            com: p(&format!("C_{k}")),
            com_offset: Expr::zero(),
            inertia: p(&format!("I_{k}")),
            inertia_reference: InertiaReference::CentreOfMass,
        };
        let mut spec = WalkerSpec::straight_legged(name);
        spec.leg.segments = vec![segment("thigh", "t"), segment("shank", "s")];
        spec
    }
}

#[cfg(test)]
// The checks index matrices and states in parallel.
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;
    use crate::algebra::calculus::evaluate;

    /// A small deterministic generator of uniform numbers in [lo, hi).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self, lo: f64, hi: f64) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
        }
    }

    /// Every parameter of [`WalkerSpec::kneed`], with a foot mass and inertias.
    const VALUES: [(&str, f64); 13] = [
        ("g", 9.81),
        ("gamma", 0.04),
        ("m_hip", 6.0),
        ("m_foot", 0.7),
        ("L_t", 0.45),
        ("m_t", 4.0),
        ("C_t", 0.2),
        ("I_t", 0.08),
        ("L_s", 0.42),
        ("m_s", 2.5),
        ("C_s", 0.18),
        ("I_s", 0.03),
        ("unused", 0.0),
    ];

    fn value(name: &str) -> f64 {
        VALUES.iter().find(|(n, _)| *n == name).unwrap().1
    }

    fn eval(e: &Expr, q: &[f64], w: &[f64]) -> f64 {
        evaluate(e, &|s| match s.kind {
            SymbolKind::Param => Some(value(&s.name)),
            SymbolKind::Coordinate if s.index < 3 => q.get(s.index).copied(),
            SymbolKind::Velocity if s.index < 3 => w.get(s.index).copied(),
            SymbolKind::Coordinate | SymbolKind::Velocity => Some(0.0),
            _ => None,
        })
        .expect("every symbol bound")
    }

    fn matrix(m: &[Vec<Expr>], q: &[f64]) -> Vec<Vec<f64>> {
        m.iter()
            .map(|r| r.iter().map(|e| eval(e, q, &[0.0; 3])).collect())
            .collect()
    }

    fn apply(m: &[Vec<f64>], v: &[f64]) -> Vec<f64> {
        m.iter()
            .map(|r| r.iter().zip(v).map(|(a, b)| a * b).sum())
            .collect()
    }

    /// The general walker, derived once for all the tests.
    fn walker() -> &'static KneedWalker {
        static WALKER: std::sync::OnceLock<KneedWalker> = std::sync::OnceLock::new();
        WALKER.get_or_init(|| derive_kneed_walker(&WalkerSpec::kneed("general")).unwrap())
    }

    /// The machine's rigid bodies from the geometry, independent of the derivation:
    /// (mass, centre, its velocity, central inertia, spin rate, in stance leg?) with
    /// the stance foot at `base` and angles q = (stance, swing thigh, swing shank).
    type Point = (f64, [f64; 2], [f64; 2], f64, f64, bool);
    fn bodies(base: [f64; 2], q: [f64; 3], w: [f64; 3]) -> Vec<Point> {
        let (lt, ls) = (value("L_t"), value("L_s"));
        let (ct, cs) = (value("C_t"), value("C_s"));
        let d = |t: f64| [t.sin(), -t.cos()];
        let dd = |t: f64, r: f64| [t.cos() * r, t.sin() * r];
        let at = |p: [f64; 2], v: [f64; 2], t: f64, r: f64, k: f64| {
            let (u, du) = (d(t), dd(t, r));
            (
                [p[0] + k * u[0], p[1] + k * u[1]],
                [v[0] + k * du[0], v[1] + k * du[1]],
            )
        };
        let (hip, vhip) = at(base, [0.0, 0.0], q[0], w[0], -(lt + ls));
        let (sk, vsk) = at(base, [0.0, 0.0], q[0], w[0], -ls);
        let (kn, vkn) = at(hip, vhip, q[1], w[1], lt);
        let (foot, vfoot) = at(kn, vkn, q[2], w[2], ls);
        let (ms, mt) = (value("m_s"), value("m_t"));
        let (is, it) = (value("I_s"), value("I_t"));
        let c_shank = at(sk, vsk, q[0], w[0], cs);
        let c_thigh = at(hip, vhip, q[0], w[0], ct);
        let s_thigh = at(hip, vhip, q[1], w[1], ct);
        let s_shank = at(kn, vkn, q[2], w[2], cs);
        vec![
            (value("m_foot"), base, [0.0, 0.0], 0.0, 0.0, true),
            (ms, c_shank.0, c_shank.1, is, w[0], true),
            (mt, c_thigh.0, c_thigh.1, it, w[0], true),
            (value("m_hip"), hip, vhip, 0.0, 0.0, false),
            (mt, s_thigh.0, s_thigh.1, it, w[1], false),
            (ms, s_shank.0, s_shank.1, is, w[2], false),
            (value("m_foot"), foot, vfoot, 0.0, 0.0, false),
        ]
    }

    /// Angular momentum about `o` of the bodies `keep` selects (kg m^2/s).
    fn momentum(b: &[Point], o: [f64; 2], keep: impl Fn(usize, &Point) -> bool) -> f64 {
        b.iter()
            .enumerate()
            .filter(|(i, p)| keep(*i, p))
            .map(|(_, (m, r, v, i, om, _))| {
                m * ((r[0] - o[0]) * v[1] - (r[1] - o[1]) * v[0]) + i * om
            })
            .sum()
    }

    #[test]
    fn both_phases_conserve_energy_and_have_a_positive_definite_mass_matrix() {
        let w = walker();
        let mut rng = Lcg(7);
        for p in [&w.unlocked, &w.locked] {
            let n = p.coordinates.len();
            for _ in 0..20 {
                let q: Vec<f64> = (0..n).map(|_| rng.next(-0.8, 0.8)).collect();
                let om: Vec<f64> = (0..n).map(|_| rng.next(-3.0, 3.0)).collect();
                let m = matrix(&p.mass_matrix, &q);
                let f: Vec<f64> = p.forces.iter().map(|e| eval(e, &q, &om)).collect();
                // q'' = M^-1 f by Cramer (n <= 3).
                let acc = solve(&m, &f);
                for i in 0..n {
                    for j in 0..n {
                        assert_eq!(m[i][j], m[j][i]);
                    }
                    // Leading minors positive.
                    assert!(
                        det(&m[..=i].iter().map(|r| r[..=i].to_vec()).collect::<Vec<_>>()) > 0.0
                    );
                }
                let dh: f64 = (0..n)
                    .map(|i| {
                        eval(&diff(&p.energy, &p.coordinates[i]), &q, &om) * om[i]
                            + eval(&diff(&p.energy, &p.velocities[i]), &q, &om) * acc[i]
                    })
                    .sum();
                assert!(dh.abs() < 1e-11 * (1.0 + eval(&p.kinetic, &q, &om)), "{dh}");
            }
        }
    }

    fn det(m: &[Vec<f64>]) -> f64 {
        match m.len() {
            1 => m[0][0],
            2 => m[0][0] * m[1][1] - m[0][1] * m[1][0],
            _ => {
                m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
                    - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                    + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
            }
        }
    }

    fn solve(m: &[Vec<f64>], b: &[f64]) -> Vec<f64> {
        let d = det(m);
        (0..m.len())
            .map(|k| {
                let mk: Vec<Vec<f64>> = m
                    .iter()
                    .zip(b)
                    .map(|(r, bi)| {
                        let mut r = r.clone();
                        r[k] = *bi;
                        r
                    })
                    .collect();
                det(&mk) / d
            })
            .collect()
    }

    #[test]
    fn the_locked_phase_is_the_unlocked_one_with_the_knee_held_straight() {
        let w = walker();
        let mut rng = Lcg(8);
        for _ in 0..10 {
            let q = [rng.next(-0.5, 0.5), rng.next(-0.5, 0.5)];
            let om = [rng.next(-2.0, 2.0), rng.next(-2.0, 2.0)];
            let (q3, w3) = ([q[0], q[1], q[1]], [om[0], om[1], om[1]]);
            let e_locked = eval(&w.locked.energy, &q, &om);
            let e_unlocked = eval(&w.unlocked.energy, &q3, &w3);
            assert!((e_locked - e_unlocked).abs() < 1e-12 * e_locked.abs().max(1.0));
            // The geometry's kinetic energy, from the bodies directly.
            let k: f64 = bodies([0.0, 0.0], q3, w3)
                .iter()
                .map(|(m, _, v, i, s, _)| 0.5 * m * (v[0] * v[0] + v[1] * v[1]) + 0.5 * i * s * s)
                .sum();
            let k_derived = eval(&w.locked.kinetic, &q, &om);
            assert!(
                (k - k_derived).abs() < 1e-12 * k.max(1.0),
                "{k} vs {k_derived}"
            );
        }
    }

    #[test]
    fn knee_lock_conserves_the_swing_legs_momentum_about_the_hip_and_the_machines_about_the_foot() {
        let w = walker();
        let mut rng = Lcg(9);
        for _ in 0..30 {
            let t2 = rng.next(-0.4, 0.5);
            let q = [rng.next(-0.4, 0.4), t2, t2];
            let om = [rng.next(-2.0, 0.0), rng.next(-1.0, 3.0), rng.next(1.0, 6.0)];
            let k = matrix(&w.knee_lock.velocity_map, &q);
            let after = apply(&k, &om);
            let before_b = bodies([0.0, 0.0], q, om);
            let after_b = bodies([0.0, 0.0], q, [after[0], after[1], after[1]]);
            let hip = before_b[3].1;
            let swing = |i: usize, _: &Point| i >= 4;
            let all = |_: usize, _: &Point| true;
            for (name, o, keep) in [
                (
                    "swing leg about the hip",
                    hip,
                    &swing as &dyn Fn(usize, &Point) -> bool,
                ),
                ("machine about the stance foot", [0.0, 0.0], &all),
            ] {
                let (lb, la) = (momentum(&before_b, o, keep), momentum(&after_b, o, keep));
                assert!(
                    (lb - la).abs() < 1e-12 * lb.abs().max(1.0),
                    "{name}: {lb} vs {la}"
                );
            }
            // The stop pushes the shank back (a negative knee impulse on theta3: it
            // was extending, omega3 > omega2) and the ground pushes up on the foot.
            let p = apply(&matrix(&w.knee_lock.impulse_map, &q), &om);
            if om[2] > om[1] {
                assert!(p[2] < 0.0, "knee impulse {}", p[2]);
            }
            // The coordinates stay.
            for (c, e) in w.knee_lock.coordinates_after.iter().enumerate() {
                assert_eq!(eval(e, &q, &om), q[c]);
            }
        }
    }

    #[test]
    fn heel_strike_conserves_momentum_about_the_new_contact_and_exchanges_the_legs() {
        let w = walker();
        let leg = value("L_t") + value("L_s");
        let mut rng = Lcg(10);
        for _ in 0..30 {
            let th = rng.next(-0.5, -0.05);
            let (q, om) = ([th, -th], [rng.next(-2.0, -0.2), rng.next(-2.0, 2.0)]);
            assert!(eval(&w.strike_height, &q, &om).abs() < 1e-15);
            assert_eq!(eval(&w.interleg_condition, &q, &om), 0.0);
            let g = matrix(&w.heel_strike.velocity_map, &q);
            let after = apply(&g, &om);
            assert_eq!(after[1], after[2], "thigh and shank leave at one rate");
            let q_after: Vec<f64> = w
                .heel_strike
                .coordinates_after
                .iter()
                .map(|e| eval(e, &q, &om))
                .collect();
            assert_eq!(q_after, vec![q[1], q[0], q[0]]);
            let contact = [
                leg * (q[1].sin() - q[0].sin()),
                leg * (q[0].cos() - q[1].cos()),
            ];
            let before_b = bodies([0.0, 0.0], [q[0], q[1], q[1]], [om[0], om[1], om[1]]);
            let after_b = bodies(
                contact,
                [q_after[0], q_after[1], q_after[2]],
                [after[0], after[1], after[2]],
            );
            let all = |_: usize, _: &Point| true;
            let (lb, la) = (
                momentum(&before_b, contact, all),
                momentum(&after_b, contact, all),
            );
            assert!((lb - la).abs() < 1e-12 * lb.abs().max(1.0), "{lb} vs {la}");
            // The old stance leg (with its foot) about the hip: the new swing leg.
            let hip = before_b[3].1;
            let old = momentum(&before_b, hip, |_, p| p.5);
            let new = momentum(&after_b, hip, |i, _| i >= 4);
            assert!(
                (old - new).abs() < 1e-12 * old.abs().max(1.0),
                "{old} vs {new}"
            );
            let p = apply(&matrix(&w.heel_strike.impulse_map, &q), &om);
            assert!(p[1] > 0.0, "the ground pushes: {}", p[1]);
        }
    }

    #[test]
    fn a_leg_that_is_not_a_thigh_and_a_shank_is_refused() {
        let mut spec = WalkerSpec::kneed("k");
        spec.leg.segments.truncate(1);
        assert_eq!(
            derive_kneed_walker(&spec).unwrap_err(),
            WalkerError::NotThighAndShank {
                name: "k".into(),
                segments: 1
            }
        );
        spec.leg.segments.clear();
        assert_eq!(
            derive_kneed_walker(&spec).unwrap_err(),
            WalkerError::NoSegments("k".into())
        );
        // And the straight derivation points at this one.
        let message = crate::mechanics::walker::derive_walker(&WalkerSpec::kneed("k"))
            .unwrap_err()
            .to_string();
        assert!(message.contains("derive_kneed_walker"), "{message}");
    }

    #[test]
    fn the_listing_names_both_phases_and_both_impacts() {
        let text = print_kneed_walker(walker());
        for needle in [
            "phase unlocked",
            "phase locked",
            "impact knee lock",
            "impact heel strike",
            "P_knee",
            "omega3+",
        ] {
            assert!(text.contains(needle), "{needle}");
        }
    }
}
