//! Planar passive walkers: a stance leg pinned at its ground contact, a hip, a swing leg,
//! on a slope of angle gamma; their equations of motion between strikes and the heel
//! strike, a plastic no-slip impact that exchanges the legs.
//!
//! # Frame and coordinates
//!
//! The frame is the slope's: x along the slope, positive downhill (the direction of
//! walking), y along the slope normal, positive up. Gravity is tilted by gamma:
//! g_vec = g (sin gamma, -cos gamma), so a point at (x, y) has height
//! -x sin gamma + y cos gamma.
//!
//! Both legs are straight lines through the hip, and each leg's angle is measured the
//! same way: **theta_i is the angle of leg i from the slope normal, positive when the
//! leg's foot is ahead of (downhill from) the hip.** With the stance foot F1 at the
//! origin the hip is at H = L (-sin theta1, cos theta1) and the swing foot at
//! F2 = H + L (sin theta2, -cos theta2).
//!
//! Relation to Garcia, Chatterjee, Ruina & Coleman (1998), "The simplest walking
//! model": their stance angle is theta = theta1 and their inter-leg angle is
//! phi = theta1 - theta2; their heel-strike condition phi = 2 theta reads
//! theta1 + theta2 = 0 here. A step starts with theta1 > 0 (the hip behind the foot)
//! and theta1 decreasing.
//!
//! # Heel strike
//!
//! At the strike the machine is described in full coordinates q_full = (x, y, theta1,
//! theta2), (x, y) the stance foot, with the full mass matrix M_full and the swing
//! foot's Jacobian J_c = dF2/dq_full = [I, B], B = d(F2 - F1)/d(theta1, theta2). The
//! impact is plastic and without slip at the new contact F2, and the old stance foot
//! leaves the ground without impulse:
//!
//! [M_full, -J_c^T; J_c, 0] [w+; P] = [M_full w-; 0],  w- = (0, 0, omega1, omega2).
//!
//! Its solution lies in the null space of J_c, spanned by the columns of T = [-B; I]
//! (the full velocities with F2 at rest, parametrised by the two leg rates), so
//! w+ = T v and, projecting the first block row on T (T^T J_c^T = 0):
//! (T^T M_full T) v = T^T M_full T0 omega-, T0 = [0; I]. These two rows are the
//! conservation of angular momentum of the whole machine about the new contact point
//! and of the old stance leg (with its foot) about the hip. The impulse is
//! P = rows 1-2 of M_full (w+ - w-), because J_c^T = [I; B^T]. Then the legs exchange
//! labels: theta+ = (theta2-, theta1-), omega+ = (v2, v1).
//!
//! A leg of two segments (thigh and shank, a knee that locks) is derived by
//! [`crate::mechanics::kneed::derive_kneed_walker`]; [`derive_walker`] refuses it with
//! [`WalkerError::LegHasAKnee`], which points there.

use crate::algebra::calculus::{diff, substitute};
use crate::algebra::expr::{Expr, Symbol, SymbolKind};
use crate::algebra::simplify::combine_trig;
use crate::mechanics::{InertiaReference, SegmentSpec};
use std::collections::HashMap;

/// One leg (both legs are the same): its segments from the hip down and a point mass at
/// its foot.
#[derive(Clone, Debug)]
pub struct LegSpec {
    /// Segments from the hip down; each segment's `com` is measured from its proximal
    /// end (the hip for the first) and `inertia` is about `inertia_reference` (the
    /// proximal end or the centre of mass). One segment: a straight leg.
    pub segments: Vec<SegmentSpec>,
    /// A point mass at the foot (kg); zero for none.
    pub foot_mass: Expr,
}

/// A planar walker: two identical legs joined at a hip, on a slope.
#[derive(Clone, Debug)]
pub struct WalkerSpec {
    /// The model's name.
    pub name: String,
    /// Gravitational acceleration g (m/s^2).
    pub gravity: Expr,
    /// The slope angle gamma (rad), positive downhill in the direction of walking.
    pub slope: Expr,
    /// A point mass at the hip (kg); zero for none.
    pub hip_mass: Expr,
    /// Each leg.
    pub leg: LegSpec,
}

/// Why a walker cannot be derived.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum WalkerError {
    /// A leg needs at least one segment, and so a foot to stand on.
    #[error("walker `{0}`: a leg needs at least one segment (no contact point)")]
    NoSegments(String),
    /// A straight-legged derivation ([`derive_walker`]) given legs with a knee.
    #[error("walker `{name}`: legs of {segments} segments have a knee, which `derive_walker` (straight legs, one segment) does not derive; two segments (thigh, shank) are derived by `kneed::derive_kneed_walker`")]
    LegHasAKnee {
        /// The walker.
        name: String,
        /// The number of segments declared.
        segments: usize,
    },
    /// The kneed derivation ([`crate::mechanics::kneed::derive_kneed_walker`]) given legs that are
    /// not a thigh and a shank.
    #[error("walker `{name}`: a kneed walker's legs have two segments (thigh from the hip, shank from the knee), not {segments}")]
    NotThighAndShank {
        /// The walker.
        name: String,
        /// The number of segments declared.
        segments: usize,
    },
}

/// The heel strike of a walker as maps of the pre-impact state (theta-, omega-).
#[derive(Clone, Debug)]
pub struct HeelStrike {
    /// q+ = the relabelled q-: (theta2-, theta1-).
    pub coordinates_after: Vec<Expr>,
    /// G(q-) with omega+ = G omega- (`[i][j]`, 2 x 2), legs already exchanged.
    pub velocity_map: Vec<Vec<Expr>>,
    /// Pi(q-) with the impulse at the new contact P = Pi omega- (N s; `[i][j]`, rows
    /// x and y in the slope frame).
    pub impulse_map: Vec<Vec<Expr>>,
}

/// Everything derived from a [`WalkerSpec`].
#[derive(Clone, Debug)]
pub struct Walker {
    /// The specification it was derived from.
    pub spec: WalkerSpec,
    /// theta1 (stance), theta2 (swing) (rad).
    pub coordinates: Vec<Symbol>,
    /// omega1, omega2 (rad/s).
    pub velocities: Vec<Symbol>,
    /// theta1'', theta2'' (rad/s^2).
    pub accelerations: Vec<Symbol>,
    /// Kinetic energy K with the stance foot pinned (J).
    pub kinetic: Expr,
    /// Potential energy V on the slope, zero at the stance foot's height (J).
    pub potential: Expr,
    /// H = K + V (J).
    pub energy: Expr,
    /// M(q): M q'' = f (2 x 2, symmetric).
    pub mass_matrix: Vec<Vec<Expr>>,
    /// f(q, w) (N m).
    pub forces: Vec<Expr>,
    /// q'' = M^-1 f, by Cramer's rule.
    pub explicit_accelerations: Vec<Expr>,
    /// The full coordinates x, y (stance foot, m), theta1, theta2.
    pub full_coordinates: Vec<Symbol>,
    /// Their rates v_x, v_y, omega1, omega2.
    pub full_velocities: Vec<Symbol>,
    /// M_full (4 x 4, symmetric) in the full coordinates.
    pub full_mass_matrix: Vec<Vec<Expr>>,
    /// The swing foot's position F2 (x, y) in the full coordinates (m).
    pub swing_foot: Vec<Expr>,
    /// J_c = dF2/dq_full (2 x 4).
    pub contact_jacobian: Vec<Vec<Expr>>,
    /// The swing foot's height above the slope, F2_y - F1_y (m): the strike event's
    /// function (zero at the strike; the caller arms it after mid-stance).
    pub strike_height: Expr,
    /// Garcia's geometric strike condition phi - 2 theta = -(theta1 + theta2) (rad),
    /// zero at the strike of a straight-legged walker.
    pub interleg_condition: Expr,
    /// The heel strike.
    pub strike: HeelStrike,
}

/// The four full coordinates and their rates, and the state symbols of the pinned
/// machine (indices 0, 1 for the legs as in [`crate::mechanics`]).
pub(crate) struct Symbols {
    pub(crate) q: Vec<Symbol>,
    pub(crate) w: Vec<Symbol>,
    pub(crate) acc: Vec<Symbol>,
    pub(crate) full_q: Vec<Symbol>,
    pub(crate) full_w: Vec<Symbol>,
}

impl Symbols {
    fn new() -> Symbols {
        let q: Vec<Symbol> = (0..2)
            .map(|i| Symbol::new(&format!("theta{}", i + 1), SymbolKind::Coordinate, i))
            .collect();
        let w: Vec<Symbol> = (0..2)
            .map(|i| Symbol::new(&format!("omega{}", i + 1), SymbolKind::Velocity, i))
            .collect();
        let acc = (0..2)
            .map(|i| Symbol::new(&format!("theta{}", i + 1), SymbolKind::Acceleration, i))
            .collect();
        let full_q = [
            Symbol::new("x", SymbolKind::Coordinate, 2),
            Symbol::new("y", SymbolKind::Coordinate, 3),
        ]
        .into_iter()
        .chain(q.iter().cloned())
        .collect();
        let full_w = [
            Symbol::new("v_x", SymbolKind::Velocity, 2),
            Symbol::new("v_y", SymbolKind::Velocity, 3),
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
}

/// A point of the machine: its mass, position in full coordinates, and moment of
/// inertia about its own centre with the angle it turns with (None for a point mass).
struct Body {
    mass: Expr,
    position: [Expr; 2],
    spin: Option<(Expr, usize)>,
}

/// The time derivative of an expression in the full coordinates (no accelerations).
pub(crate) fn rate(e: &Expr, s: &Symbols) -> Expr {
    Expr::add_all(
        s.full_q
            .iter()
            .zip(&s.full_w)
            .map(|(q, w)| &diff(e, q) * &Expr::sym(w.clone())),
    )
}

/// Derives a walker's mechanics and heel strike.
pub fn derive_walker(spec: &WalkerSpec) -> Result<Walker, WalkerError> {
    let segment = match spec.leg.segments.as_slice() {
        [] => return Err(WalkerError::NoSegments(spec.name.clone())),
        [one] => one,
        more => {
            return Err(WalkerError::LegHasAKnee {
                name: spec.name.clone(),
                segments: more.len(),
            })
        }
    };
    let s = Symbols::new();
    let fq: Vec<Expr> = s.full_q.iter().cloned().map(Expr::sym).collect();
    let (x, y, t1, t2) = (&fq[0], &fq[1], &fq[2], &fq[3]);
    let len = &segment.length;
    let com = &segment.com;
    let inertia_cm = match segment.inertia_reference {
        InertiaReference::CentreOfMass => segment.inertia.clone(),
        InertiaReference::ProximalJoint => &segment.inertia - &(&segment.mass * &com.powi(2)),
    };
    // Unit vectors from the hip towards each foot.
    let down1 = [t1.sin(), t1.cos().neg()];
    let down2 = [t2.sin(), t2.cos().neg()];
    let hip = [x - &(len * &down1[0]), y - &(len * &down1[1])];
    let along = |from: &[Expr; 2], d: &[Expr; 2], k: &Expr| -> [Expr; 2] {
        [&from[0] + &(k * &d[0]), &from[1] + &(k * &d[1])]
    };
    let swing_foot = along(&hip, &down2, len);
    let bodies = [
        Body {
            mass: spec.leg.foot_mass.clone(),
            position: [x.clone(), y.clone()],
            spin: None,
        },
        Body {
            mass: segment.mass.clone(),
            position: along(&hip, &down1, com),
            spin: Some((inertia_cm.clone(), 0)),
        },
        Body {
            mass: spec.hip_mass.clone(),
            position: hip.clone(),
            spin: None,
        },
        Body {
            mass: segment.mass.clone(),
            position: along(&hip, &down2, com),
            spin: Some((inertia_cm, 1)),
        },
        Body {
            mass: spec.leg.foot_mass.clone(),
            position: swing_foot.clone(),
            spin: None,
        },
    ];

    // K and V in full coordinates: sum of m |v|^2 / 2 + I_cm w^2 / 2 and of g m height.
    let (sin_g, cos_g) = (spec.slope.sin(), spec.slope.cos());
    let mut kinetic_parts = Vec::new();
    let mut potential_parts = Vec::new();
    for b in &bodies {
        let v = [rate(&b.position[0], &s), rate(&b.position[1], &s)];
        let speed2 = combine_trig(&(&v[0].powi(2) + &v[1].powi(2)));
        kinetic_parts.push(Expr::mul_all([Expr::rat(1, 2), b.mass.clone(), speed2]));
        if let Some((i_cm, leg)) = &b.spin {
            kinetic_parts.push(Expr::mul_all([
                Expr::rat(1, 2),
                i_cm.clone(),
                Expr::sym(s.w[*leg].clone()).powi(2),
            ]));
        }
        let height = &(&b.position[1] * &cos_g) - &(&b.position[0] * &sin_g);
        potential_parts.push(Expr::mul_all([
            spec.gravity.clone(),
            b.mass.clone(),
            height,
        ]));
    }
    let full_kinetic = combine_trig(&Expr::add_all(kinetic_parts));
    let full_potential = Expr::add_all(potential_parts);
    let full_mass_matrix: Vec<Vec<Expr>> = s
        .full_w
        .iter()
        .map(|a| {
            let da = diff(&full_kinetic, a);
            s.full_w
                .iter()
                .map(|b| combine_trig(&diff(&da, b)))
                .collect()
        })
        .collect();

    // The pinned machine: x = y = 0, v_x = v_y = 0.
    let pin: HashMap<Symbol, Expr> = s.full_q[..2]
        .iter()
        .chain(&s.full_w[..2])
        .map(|v| (v.clone(), Expr::zero()))
        .collect();
    let kinetic = combine_trig(&substitute(&full_kinetic, &pin));
    let potential = substitute(&full_potential, &pin);
    let energy = &kinetic + &potential;
    let mass_matrix: Vec<Vec<Expr>> = (2..4)
        .map(|i| (2..4).map(|j| full_mass_matrix[i][j].clone()).collect())
        .collect();
    let forces = pinned_forces(&kinetic, &potential, &s);
    let explicit_accelerations = solve2(&mass_matrix, &forces);

    // The contact: J_c = [I, B] and the null space T = [-B; I].
    let contact_jacobian: Vec<Vec<Expr>> = swing_foot
        .iter()
        .map(|p| s.full_q.iter().map(|q| diff(p, q)).collect())
        .collect();
    let strike = heel_strike(&full_mass_matrix, &contact_jacobian, &s);
    let strike_height = combine_trig(&substitute(&swing_foot[1], &pin));
    let interleg_condition = (t1 + t2).neg();

    Ok(Walker {
        spec: spec.clone(),
        coordinates: s.q.clone(),
        velocities: s.w.clone(),
        accelerations: s.acc.clone(),
        kinetic,
        potential,
        energy,
        mass_matrix,
        forces,
        explicit_accelerations,
        full_coordinates: s.full_q.clone(),
        full_velocities: s.full_w.clone(),
        full_mass_matrix,
        swing_foot: swing_foot.to_vec(),
        contact_jacobian,
        strike_height,
        interleg_condition,
        strike,
    })
}

/// f_i = dL/dtheta_i - sum_j dp_i/dtheta_j w_j, so that the Euler-Lagrange equations
/// d/dt dL/dw_i - dL/dtheta_i = 0 read M q'' = f.
fn pinned_forces(kinetic: &Expr, potential: &Expr, s: &Symbols) -> Vec<Expr> {
    let lagrangian = kinetic - potential;
    (0..2)
        .map(|i| {
            let p = diff(&lagrangian, &s.w[i]);
            let mut parts = vec![diff(&lagrangian, &s.q[i])];
            for j in 0..2 {
                parts.push((&diff(&p, &s.q[j]) * &Expr::sym(s.w[j].clone())).neg());
            }
            combine_trig(&Expr::add_all(parts))
        })
        .collect()
}

/// A^-1 b for a 2 x 2 matrix, by Cramer's rule.
pub(crate) fn solve2(a: &[Vec<Expr>], b: &[Expr]) -> Vec<Expr> {
    let inv_det = (&(&a[0][0] * &a[1][1]) - &(&a[0][1] * &a[1][0])).powi(-1);
    vec![
        &(&(&a[1][1] * &b[0]) - &(&a[0][1] * &b[1])) * &inv_det,
        &(&(&a[0][0] * &b[1]) - &(&a[1][0] * &b[0])) * &inv_det,
    ]
}

/// The product of matrices given as rows.
pub(crate) fn matmul(a: &[Vec<Expr>], b: &[Vec<Expr>]) -> Vec<Vec<Expr>> {
    a.iter()
        .map(|row| {
            (0..b[0].len())
                .map(|j| combine_trig(&Expr::add_all(row.iter().zip(b).map(|(x, r)| x * &r[j]))))
                .collect()
        })
        .collect()
}

pub(crate) fn transpose(a: &[Vec<Expr>]) -> Vec<Vec<Expr>> {
    (0..a[0].len())
        .map(|j| a.iter().map(|row| row[j].clone()).collect())
        .collect()
}

/// The heel strike's linear system before the exchange of legs: with the contact
/// Jacobian J_c = [I, B_c] of the swing foot, T = [-B_c; I] spans the rates that keep it
/// on the ground and T0 = [0; I] embeds the pinned rates; the post-strike rates v solve
/// A v = B omega- with A = T^T M T and B = T^T M T0 (both 2 x 2).
pub(crate) struct StrikeSystem {
    pub t: Vec<Vec<Expr>>,
    pub t0: Vec<Vec<Expr>>,
    pub a: Vec<Vec<Expr>>,
    pub b: Vec<Vec<Expr>>,
}

/// See [`StrikeSystem`].
pub(crate) fn strike_system(m_full: &[Vec<Expr>], j_c: &[Vec<Expr>]) -> StrikeSystem {
    // T = [-B; I], T0 = [0; I] (4 x 2).
    let t: Vec<Vec<Expr>> = (0..4)
        .map(|r| {
            (0..2)
                .map(|c| match r {
                    0 | 1 => j_c[r][2 + c].neg(),
                    _ if r - 2 == c => Expr::one(),
                    _ => Expr::zero(),
                })
                .collect()
        })
        .collect();
    let t0: Vec<Vec<Expr>> = (0..4)
        .map(|r| {
            (0..2)
                .map(|c| {
                    if r >= 2 && r - 2 == c {
                        Expr::one()
                    } else {
                        Expr::zero()
                    }
                })
                .collect()
        })
        .collect();
    let tt = transpose(&t);
    let a = matmul(&tt, &matmul(m_full, &t));
    let b = matmul(&tt, &matmul(m_full, &t0));
    StrikeSystem { t, t0, a, b }
}

/// The heel strike (see the module docs): v = (T^T M T)^-1 T^T M T0 omega-, then the
/// exchange of legs; the impulse from the first two rows of M (w+ - w-).
pub(crate) fn heel_strike(m_full: &[Vec<Expr>], j_c: &[Vec<Expr>], s: &Symbols) -> HeelStrike {
    heel_strike_of(&strike_system(m_full, j_c), m_full, s)
}

/// [`heel_strike`] from its system, already built.
pub(crate) fn heel_strike_of(
    system: &StrikeSystem,
    m_full: &[Vec<Expr>],
    s: &Symbols,
) -> HeelStrike {
    let StrikeSystem { t, t0, a, b } = system;
    // (A^-1 B) column by column.
    let cols: Vec<Vec<Expr>> = (0..2)
        .map(|c| solve2(a, &[b[0][c].clone(), b[1][c].clone()]))
        .collect();
    let before_exchange: Vec<Vec<Expr>> = (0..2)
        .map(|r| (0..2).map(|c| cols[c][r].clone()).collect())
        .collect();
    let velocity_map = vec![before_exchange[1].clone(), before_exchange[0].clone()];
    // M (T A^-1 B - T0), first two rows.
    let jump: Vec<Vec<Expr>> = matmul(t, &before_exchange)
        .iter()
        .zip(t0)
        .map(|(r, r0)| r.iter().zip(r0).map(|(p, q)| p - q).collect())
        .collect();
    let impulse_map = matmul(&m_full[..2], &jump);
    HeelStrike {
        coordinates_after: vec![Expr::sym(s.q[1].clone()), Expr::sym(s.q[0].clone())],
        velocity_map,
        impulse_map,
    }
}

impl WalkerSpec {
    /// The walker's constants as expressions of its parameters: the leg length hip to
    /// foot (m), g (m/s^2), the slope (rad) and the total mass (kg: hip, two legs, two
    /// feet).
    pub fn constants(&self) -> [Expr; 4] {
        let leg_length = Expr::add_all(self.leg.segments.iter().map(|s| s.length.clone()));
        let leg_mass = Expr::add_all(
            self.leg
                .segments
                .iter()
                .map(|s| s.mass.clone())
                .chain([self.leg.foot_mass.clone()]),
        );
        let total_mass = &self.hip_mass + &(&Expr::int(2) * &leg_mass);
        [
            leg_length,
            self.gravity.clone(),
            self.slope.clone(),
            total_mass,
        ]
    }

    /// A straight-legged walker with symbolic parameters: gravity `g`, slope `gamma`,
    /// hip mass `m_hip`, foot mass `m_foot`, and each leg's length `L`, mass `m`,
    /// centre `C` from the hip and inertia `I` about its centre of mass.
    pub fn straight_legged(name: &str) -> WalkerSpec {
        let p = |n: &str| Expr::sym(Symbol::param(n));
        WalkerSpec {
            name: name.into(),
            gravity: p("g"),
            slope: p("gamma"),
            hip_mass: p("m_hip"),
            leg: LegSpec {
                segments: vec![SegmentSpec {
                    name: "leg".into(),
                    length: p("L"),
                    mass: p("m"),
                    com: p("C"),
                    com_offset: Expr::zero(),
                    inertia: p("I"),
                    inertia_reference: InertiaReference::CentreOfMass,
                }],
                foot_mass: p("m_foot"),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algebra::calculus::evaluate;

    /// Values of symbols, looked up by symbol.
    struct Values(HashMap<Symbol, f64>);

    impl Values {
        fn new(w: &Walker, params: &[(&str, f64)], q: [f64; 2], v: [f64; 2]) -> Values {
            let mut map: HashMap<Symbol, f64> =
                params.iter().map(|(n, x)| (Symbol::param(n), *x)).collect();
            for i in 0..2 {
                map.insert(w.coordinates[i].clone(), q[i]);
                map.insert(w.velocities[i].clone(), v[i]);
            }
            map.insert(w.full_coordinates[0].clone(), 0.0);
            map.insert(w.full_coordinates[1].clone(), 0.0);
            map.insert(w.full_velocities[0].clone(), 0.0);
            map.insert(w.full_velocities[1].clone(), 0.0);
            Values(map)
        }
        fn of(&self, e: &Expr) -> f64 {
            evaluate(e, &|s| self.0.get(s).copied()).expect("every symbol bound")
        }
        fn matrix(&self, m: &[Vec<Expr>]) -> Vec<Vec<f64>> {
            m.iter()
                .map(|r| r.iter().map(|e| self.of(e)).collect())
                .collect()
        }
    }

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

    fn p(n: &str) -> Expr {
        Expr::sym(Symbol::param(n))
    }

    fn straight(name: &str, g: Expr, hip: Expr, foot: Expr, seg: SegmentSpec) -> WalkerSpec {
        WalkerSpec {
            name: name.into(),
            gravity: g,
            slope: p("gamma"),
            hip_mass: hip,
            leg: LegSpec {
                segments: vec![seg],
                foot_mass: foot,
            },
        }
    }

    /// Garcia et al. 1998: hip mass M = 1, foot masses mu, massless legs of length 1,
    /// g = 1; the foot mass is the parameter `mu`.
    fn simplest() -> Walker {
        let seg = SegmentSpec {
            name: "leg".into(),
            length: Expr::one(),
            mass: Expr::zero(),
            com: Expr::zero(),
            com_offset: Expr::zero(),
            inertia: Expr::zero(),
            inertia_reference: InertiaReference::CentreOfMass,
        };
        derive_walker(&straight(
            "simplest",
            Expr::one(),
            Expr::one(),
            p("mu"),
            seg,
        ))
        .unwrap()
    }

    /// Goswami, Thuilot & Espiau 1998: m = 5 kg at a = b = 0.5 m, m_H = 10 kg, l = 1 m.
    fn compass() -> Walker {
        let seg = SegmentSpec {
            name: "leg".into(),
            length: Expr::one(),
            mass: Expr::int(5),
            com: Expr::rat(1, 2),
            com_offset: Expr::zero(),
            inertia: Expr::zero(),
            inertia_reference: InertiaReference::CentreOfMass,
        };
        derive_walker(&straight(
            "compass",
            Expr::float(9.81),
            Expr::int(10),
            Expr::zero(),
            seg,
        ))
        .unwrap()
    }

    /// A walker with everything: distributed leg mass with inertia about the hip, a
    /// foot mass and a hip mass, all symbolic.
    fn general() -> (Walker, Vec<(&'static str, f64)>) {
        let mut spec = WalkerSpec::straight_legged("general");
        spec.leg.segments[0].inertia_reference = InertiaReference::ProximalJoint;
        let values = vec![
            ("g", 9.81),
            ("m_hip", 7.0),
            ("m_foot", 0.8),
            ("L", 0.9),
            ("m", 3.5),
            ("C", 0.35),
            ("I", 0.6),
        ];
        (derive_walker(&spec).unwrap(), values)
    }

    #[test]
    fn simplest_walker_equations_of_motion_are_garcias_eq_3_in_the_limit() {
        // Garcia's theta = theta1, phi = theta1 - theta2.
        let w = simplest();
        let mut rng = Lcg(1);
        for _ in 0..20 {
            let (th, ph) = (rng.next(-0.4, 0.4), rng.next(-0.8, 0.8));
            let (dth, dph) = (rng.next(-1.0, 1.0), rng.next(-2.0, 2.0));
            let gamma = rng.next(0.0, 0.05);
            let garcia_th = (th - gamma).sin();
            let garcia_ph = ph.sin() * (dth * dth - (th - gamma).cos()) + (th - gamma).sin();
            for (mu, tol) in [(1e-6, 1e-5), (1e-9, 1e-8)] {
                let v = Values::new(
                    &w,
                    &[("mu", mu), ("gamma", gamma)],
                    [th, th - ph],
                    [dth, dth - dph],
                );
                let acc1 = v.of(&w.explicit_accelerations[0]);
                let acc2 = v.of(&w.explicit_accelerations[1]);
                assert!(
                    (acc1 - garcia_th).abs() < tol,
                    "theta'': {acc1} vs {garcia_th}"
                );
                assert!(
                    (acc1 - acc2 - garcia_ph).abs() < tol,
                    "phi'': {} vs {garcia_ph}",
                    acc1 - acc2
                );
            }
        }
    }

    #[test]
    fn simplest_walker_heel_strike_is_garcias_eq_4_in_the_limit() {
        let w = simplest();
        let mut rng = Lcg(2);
        for _ in 0..20 {
            // At the strike theta- < 0 and phi- = 2 theta-, i.e. theta2- = -theta1-.
            let th = rng.next(-0.5, -0.05);
            let (dth, dph) = (rng.next(-1.5, -0.1), rng.next(-2.0, 2.0));
            let c = (2.0 * th).cos();
            for (mu, tol) in [(1e-6, 1e-5), (1e-9, 1e-8)] {
                let v = Values::new(
                    &w,
                    &[("mu", mu), ("gamma", 0.009)],
                    [th, -th],
                    [dth, dth - dph],
                );
                assert!(v.of(&w.strike_height).abs() < 1e-15);
                assert!(v.of(&w.interleg_condition).abs() < 1e-15);
                let q_after: Vec<f64> =
                    w.strike.coordinates_after.iter().map(|e| v.of(e)).collect();
                let g = v.matrix(&w.strike.velocity_map);
                let w_after: Vec<f64> = g.iter().map(|r| r[0] * dth + r[1] * (dth - dph)).collect();
                assert_eq!(q_after[0], -th, "theta+ = -theta-");
                assert!(
                    (q_after[0] - q_after[1] - (-2.0 * th)).abs() < 1e-15,
                    "phi+ = -2 theta-"
                );
                assert!(
                    (w_after[0] - c * dth).abs() < tol,
                    "theta'+: {} vs {}",
                    w_after[0],
                    c * dth
                );
                let dph_after = w_after[0] - w_after[1];
                let garcia = c * (1.0 - c) * dth;
                assert!(
                    (dph_after - garcia).abs() < tol,
                    "phi'+: {dph_after} vs {garcia}"
                );
            }
        }
    }

    /// Positions and velocities of the compass gait's masses with the given foot as
    /// base, computed directly from the geometry (not from M): (mass, r, v).
    fn compass_points(
        base: [f64; 2],
        q: [f64; 2],
        w: [f64; 2],
    ) -> Vec<(f64, [f64; 2], [f64; 2], bool)> {
        let (l, a, b) = (1.0, 0.5, 0.5);
        let (s1, c1, s2, c2) = (q[0].sin(), q[0].cos(), q[1].sin(), q[1].cos());
        // Stance leg (foot to hip: (-sin, cos)); swing leg (hip to foot: (sin, -cos)).
        let point = |ka: f64, kb: f64| {
            (
                [base[0] - ka * s1 + kb * s2, base[1] + ka * c1 - kb * c2],
                [
                    -ka * c1 * w[0] + kb * c2 * w[1],
                    -ka * s1 * w[0] + kb * s2 * w[1],
                ],
            )
        };
        let (r1, v1) = point(a, 0.0);
        let (rh, vh) = point(l, 0.0);
        let (r2, v2) = point(l, b);
        // The flag marks the points of the leg that is the stance leg in this labelling.
        vec![
            (5.0, r1, v1, true),
            (10.0, rh, vh, false),
            (5.0, r2, v2, false),
        ]
    }

    fn cross(r: [f64; 2], o: [f64; 2], v: [f64; 2]) -> f64 {
        (r[0] - o[0]) * v[1] - (r[1] - o[1]) * v[0]
    }

    #[test]
    fn compass_gait_strike_conserves_the_two_angular_momenta() {
        let w = compass();
        let mut rng = Lcg(3);
        for _ in 0..50 {
            let th = rng.next(-0.6, -0.05);
            let q = [th, -th];
            let om = [rng.next(-3.0, 0.0), rng.next(-4.0, 4.0)];
            let v = Values::new(&w, &[("gamma", 0.05)], q, om);
            let g = v.matrix(&w.strike.velocity_map);
            let om_after = [
                g[0][0] * om[0] + g[0][1] * om[1],
                g[1][0] * om[0] + g[1][1] * om[1],
            ];
            let q_after = [q[1], q[0]];
            let new_contact = [(q[1].sin() - q[0].sin()), q[0].cos() - q[1].cos()];
            let before = compass_points([0.0, 0.0], q, om);
            let after = compass_points(new_contact, q_after, om_after);
            // The whole machine about the new contact point.
            let total = |pts: &[(f64, [f64; 2], [f64; 2], bool)]| -> f64 {
                pts.iter()
                    .map(|(m, r, vv, _)| m * cross(*r, new_contact, *vv))
                    .sum()
            };
            let (lb, la) = (total(&before), total(&after));
            assert!(
                (lb - la).abs() < 1e-12 * lb.abs().max(1.0),
                "about the contact: {lb} vs {la}"
            );
            // The old stance leg (the new swing leg) about the hip.
            let hip = before[1].1;
            let old_stance_before: f64 = before
                .iter()
                .filter(|p| p.3)
                .map(|(m, r, vv, _)| m * cross(*r, hip, *vv))
                .sum();
            let old_stance_after: f64 = after
                .iter()
                .filter(|p| !p.3 && p.0 == 5.0)
                .map(|(m, r, vv, _)| m * cross(*r, hip, *vv))
                .sum();
            assert!(
                (old_stance_before - old_stance_after).abs()
                    < 1e-12 * old_stance_before.abs().max(1.0),
                "about the hip: {old_stance_before} vs {old_stance_after}"
            );
            // The new stance foot is at rest after the strike, and its impulse pushes
            // the machine up (the ground does not pull).
            let p = v.matrix(&w.strike.impulse_map);
            let py = p[1][0] * om[0] + p[1][1] * om[1];
            assert!(py > 0.0, "normal impulse {py}");
        }
    }

    /// Solves the strike's block system [M, -J^T; J, 0] [w+; P] = [M w-; 0] numerically
    /// by Gaussian elimination with partial pivoting.
    fn kkt_solve(m: &[Vec<f64>], j: &[Vec<f64>], w_minus: &[f64]) -> Vec<f64> {
        let n = 6;
        let mut a = vec![vec![0.0; n + 1]; n];
        for r in 0..4 {
            for c in 0..4 {
                a[r][c] = m[r][c];
                a[r][n] += m[r][c] * w_minus[c];
            }
            for k in 0..2 {
                a[r][4 + k] = -j[k][r];
                a[4 + k][r] = j[k][r];
            }
        }
        for col in 0..n {
            let piv = (col..n)
                .max_by(|x, y| a[*x][col].abs().total_cmp(&a[*y][col].abs()))
                .unwrap();
            a.swap(col, piv);
            let pivot_row = a[col].clone();
            for (r, row) in a.iter_mut().enumerate() {
                if r != col {
                    let f = row[col] / pivot_row[col];
                    for (x, p) in row.iter_mut().zip(&pivot_row).skip(col) {
                        *x -= f * p;
                    }
                }
            }
        }
        (0..n).map(|r| a[r][n] / a[r][r]).collect()
    }

    #[test]
    fn strike_solves_the_block_system_in_full_coordinates() {
        let (w, values) = general();
        let mut rng = Lcg(4);
        for _ in 0..20 {
            let th = rng.next(-0.6, -0.05);
            let q = [th, -th];
            let om = [rng.next(-3.0, 0.0), rng.next(-4.0, 4.0)];
            let mut params = values.clone();
            params.push(("gamma", 0.02));
            let v = Values::new(&w, &params, q, om);
            let sol = kkt_solve(
                &v.matrix(&w.full_mass_matrix),
                &v.matrix(&w.contact_jacobian),
                &[0.0, 0.0, om[0], om[1]],
            );
            let g = v.matrix(&w.strike.velocity_map);
            let pi = v.matrix(&w.strike.impulse_map);
            // Legs exchanged: the new stance rate is the old swing leg's.
            let expect = [sol[3], sol[2]];
            for i in 0..2 {
                let got = g[i][0] * om[0] + g[i][1] * om[1];
                assert!(
                    (got - expect[i]).abs() < 1e-12,
                    "omega{}+: {got} vs {}",
                    i + 1,
                    expect[i]
                );
                let imp = pi[i][0] * om[0] + pi[i][1] * om[1];
                assert!(
                    (imp - sol[4 + i]).abs() < 1e-11,
                    "P{i}: {imp} vs {}",
                    sol[4 + i]
                );
            }
            // The full post-impact velocity keeps the new contact at rest.
            let jc = v.matrix(&w.contact_jacobian);
            for row in &jc {
                let vel: f64 = row.iter().zip(&sol[..4]).map(|(a, b)| a * b).sum();
                assert!(vel.abs() < 1e-12);
            }
        }
    }

    #[test]
    fn mass_matrix_is_symmetric_positive_definite_and_energy_is_conserved() {
        let (general, values) = general();
        let compass = compass();
        let mut rng = Lcg(5);
        for (w, vals) in [(&general, values), (&compass, vec![])] {
            for i in 0..4 {
                for j in 0..4 {
                    assert_eq!(w.full_mass_matrix[i][j], w.full_mass_matrix[j][i]);
                }
            }
            for _ in 0..30 {
                let q = [rng.next(-1.0, 1.0), rng.next(-1.5, 1.5)];
                let om = [rng.next(-3.0, 3.0), rng.next(-5.0, 5.0)];
                let mut params = vals.clone();
                params.push(("gamma", rng.next(0.0, 0.1)));
                let v = Values::new(w, &params, q, om);
                let m = v.matrix(&w.mass_matrix);
                assert!(m[0][0] > 0.0 && m[0][0] * m[1][1] - m[0][1] * m[1][0] > 0.0);
                assert_eq!(m[0][1], m[1][0]);
                // dH/dt = sum_i dH/dtheta_i w_i + dH/dw_i theta_i''.
                let acc: Vec<f64> = w.explicit_accelerations.iter().map(|e| v.of(e)).collect();
                let dh: f64 = (0..2)
                    .map(|i| {
                        v.of(&diff(&w.energy, &w.coordinates[i])) * om[i]
                            + v.of(&diff(&w.energy, &w.velocities[i])) * acc[i]
                    })
                    .sum();
                let scale = v.of(&w.kinetic).abs().max(1.0) * 10.0;
                assert!(dh.abs() < 1e-12 * scale, "dH/dt = {dh}");
            }
        }
    }

    #[test]
    fn the_strike_maps_print_at_a_readable_size() {
        // The compass gait's G entries are short rational functions of
        // cos(theta1 - theta2) (under 80 characters each today): the derivation must not
        // leave unsimplified trigonometry behind for `limb equations` to print.
        let w = compass();
        for row in &w.strike.velocity_map {
            for e in row {
                let text = crate::algebra::print::text(e);
                assert!(text.len() < 200, "{} characters: {text}", text.len());
            }
        }
    }

    #[test]
    fn a_walker_without_a_leg_or_with_a_knee_is_refused() {
        let mut spec = WalkerSpec::straight_legged("w");
        let seg = spec.leg.segments[0].clone();
        spec.leg.segments.clear();
        assert_eq!(
            derive_walker(&spec).unwrap_err(),
            WalkerError::NoSegments("w".into())
        );
        spec.leg.segments = vec![seg.clone(), seg];
        assert!(matches!(
            derive_walker(&spec),
            Err(WalkerError::LegHasAKnee { segments: 2, .. })
        ));
    }
}
