//! The walkers that ship, as specifications with numbers.

use model_symbolic::walker::{LegSpec, WalkerSpec};
use model_symbolic::{Expr, InertiaReference, SegmentSpec};

use super::kneed_runtime::KneedRuntimeWalker;
use super::runtime::{RuntimeWalker, RuntimeWalkerError};
use super::section::Walking;

/// The names `limb walk --model` accepts.
pub const BUILTIN_NAMES: [&str; 4] = ["simplest", "compass", "kneed", "paper"];

/// The foot mass ratio beta = m_foot / m_hip standing in for Garcia's limit beta -> 0.
/// The equations of motion and the strike differ from the limit by O(beta) (the
/// swing leg's equation is M22 theta2'' = f2 with M22, f2 both proportional to beta,
/// so their ratio keeps full relative precision), so 1e-9 moves the gait by about
/// 1e-9, far below the 1e-6 the published values are compared to; the walk tests
/// check this against beta = 1e-7.
pub const SIMPLEST_FOOT_MASS_RATIO: f64 = 1e-9;

/// A walker built for one slope, behind the stride-map interface.
pub type BoxedWalker = Box<dyn Walking + Send + Sync>;

fn straight(
    name: &str,
    g: f64,
    slope: f64,
    hip: f64,
    foot: f64,
    leg_mass: f64,
    com: f64,
) -> WalkerSpec {
    WalkerSpec {
        name: name.into(),
        gravity: Expr::float(g),
        slope: Expr::float(slope),
        hip_mass: Expr::float(hip),
        leg: LegSpec {
            segments: vec![SegmentSpec {
                name: "leg".into(),
                length: Expr::one(),
                mass: Expr::float(leg_mass),
                com: Expr::float(com),
                com_offset: Expr::zero(),
                inertia: Expr::zero(),
                inertia_reference: InertiaReference::CentreOfMass,
            }],
            foot_mass: Expr::float(foot),
        },
    }
}

/// Garcia, Chatterjee, Ruina & Coleman (1998), "The simplest walking model": hip mass 1,
/// massless legs of length 1, feet of mass beta (see [`SIMPLEST_FOOT_MASS_RATIO`]),
/// g = 1; dimensionless.
pub fn simplest_with_foot_ratio(
    slope: f64,
    beta: f64,
) -> Result<RuntimeWalker, RuntimeWalkerError> {
    RuntimeWalker::new(&straight("simplest", 1.0, slope, 1.0, beta, 0.0, 0.0), &[])
        .map(RuntimeWalker::into_dimensionless)
}

/// Goswami, Thuilot & Espiau (1998), the compass gait: point masses m = 5 kg on each
/// leg a = b = 0.5 m from either end, hip mass m_H = 10 kg, l = 1 m, g = 9.81 m/s^2.
pub fn compass(slope: f64) -> Result<RuntimeWalker, RuntimeWalkerError> {
    RuntimeWalker::new(&straight("compass", 9.81, slope, 10.0, 0.0, 5.0, 0.5), &[])
}

/// One leg segment: length (m), mass (kg), centre of mass from its proximal end (m) and
/// moment of inertia about the centre of mass (kg m^2).
fn segment(name: &str, length: f64, mass: f64, com: f64, inertia: f64) -> SegmentSpec {
    SegmentSpec {
        name: name.into(),
        length: Expr::float(length),
        mass: Expr::float(mass),
        com: Expr::float(com),
        com_offset: Expr::zero(),
        inertia: Expr::float(inertia),
        inertia_reference: InertiaReference::CentreOfMass,
    }
}

/// A kneed walker's specification: point feet of `foot` kg, a hip mass, g, the slope.
fn kneed_spec(
    name: &str,
    g: f64,
    slope: Expr,
    hip: f64,
    foot: f64,
    thigh: SegmentSpec,
    shank: SegmentSpec,
) -> WalkerSpec {
    WalkerSpec {
        name: name.into(),
        gravity: Expr::float(g),
        slope,
        hip_mass: Expr::float(hip),
        leg: LegSpec {
            segments: vec![thigh, shank],
            foot_mass: Expr::float(foot),
        },
    }
}

/// The slope (rad) of Hsu Chen's (2007) published kneed gait.
pub const KNEED_PUBLISHED_SLOPE: f64 = 0.0504;

/// Hsu Chen's (2007) published gait just after heel strike, in this crate's section
/// coordinates z = (theta1, omega1, omega2) (rad, rad/s); see [`kneed`].
pub const KNEED_PUBLISHED_START: [f64; 3] = [0.1877 + KNEED_PUBLISHED_SLOPE, -1.1014, -0.0399];

/// The kneed walker of V. F. Hsu Chen (2007), "Passive dynamic walking with knees: a
/// point foot model" (MIT thesis), after McGeer (1990), "Passive walking with knees":
/// point masses, no inertia, point feet of no mass. Hip m_H = 0.5 kg; thigh m_t = 0.5 kg
/// at b2 = 0.325 m from the hip (a2 = 0.175 m from the knee), l_t = 0.5 m; shank
/// m_s = 0.05 kg at b1 = 0.125 m from the knee (a1 = 0.375 m from the foot),
/// l_s = 0.5 m; g = 9.81 m/s^2. The thesis's gait on a slope of 0.0504 rad starts after
/// heel strike at q = (0.1877, -0.2884, -0.2884) rad, q' = (-1.1014, -0.0399, -0.0399)
/// rad/s with angles from the vertical; from the slope normal (this crate's frame)
/// theta = q + gamma: theta1 = 0.2381 = -theta2 = -theta3, as a fixed point of the
/// stride map must have ([`KNEED_PUBLISHED_START`]).
pub fn kneed(slope: f64) -> Result<KneedRuntimeWalker, RuntimeWalkerError> {
    let spec = kneed_walker_spec(Expr::float(slope));
    Ok(
        KneedRuntimeWalker::new(&spec, &[])?
            .with_starts_first(vec![KNEED_PUBLISHED_START.to_vec()]),
    )
}

/// The specification of [`kneed`] with the slope `slope` (a number, or the symbol
/// `gamma` for printing the equations).
pub fn kneed_walker_spec(slope: Expr) -> WalkerSpec {
    kneed_spec(
        "kneed",
        9.81,
        slope,
        0.5,
        0.0,
        segment("thigh", 0.5, 0.5, 0.325, 0.0),
        segment("shank", 0.5, 0.05, 0.125, 0.0),
    )
}

/// The Table 1 population whose leg the `paper` walker is built from: the paper's own
/// Bulgarian males (Nikolova and Toshev), the population of `PaperLeg` and
/// `limb reproduce`.
pub const PAPER_POPULATION: &str = "bulgarian";

/// The `paper` walker's hip mass (kg): the body mass of Table 1's Bulgarian males
/// (77.7 kg) minus their two legs as the model has them (thigh 11.0 kg and shank 3.3 kg
/// each), 49.1 kg, the head, arms and trunk (and the feet, which Table 1 does not list)
/// carried at the hip. So the walker weighs what the population weighs, and its ratio
/// of hip to leg mass is the body's own rather than a choice made to help it walk.
pub fn paper_hip_mass(population: &crate::data::population::Population) -> Option<f64> {
    let legs: f64 = population.segments.iter().map(|s| s.mass).sum();
    population.body_mass.map(|m| m - 2.0 * legs)
}

/// The paper's leg as a passive walker: both legs the thigh and shank of Table 1's
/// Bulgarian males (Dantchev, Nikolov & Nikolova 2026; lengths 0.51 and 0.372 m, masses
/// 11.0 and 3.3 kg, centres 41.4 % and 44.6 % of the length from the hip and the knee,
/// central moments by the paper's Eq. 32, (Ixx + Iyy - Izz)/2, as `PaperLeg`), point
/// feet of no mass, the hip mass of [`paper_hip_mass`] (49.1 kg) and the table's
/// g = 9.8 m/s^2.
pub fn paper(slope: f64) -> Result<KneedRuntimeWalker, RuntimeWalkerError> {
    KneedRuntimeWalker::new(&paper_walker_spec(Expr::float(slope)), &[])
}

/// The specification of [`paper`] with the slope `slope` (a number, or the symbol
/// `gamma` for printing the equations).
pub fn paper_walker_spec(slope: Expr) -> WalkerSpec {
    use crate::data::population::{InertiaConvention, PopulationTable};
    // Parsed once: a sweep builds the walker at every slope.
    static TABLE: std::sync::OnceLock<PopulationTable> = std::sync::OnceLock::new();
    let table = TABLE.get_or_init(|| {
        PopulationTable::embedded()
            .expect("the embedded Table 1 parses (fixtures/populations.toml, checked by its tests)")
    });
    let population = table
        .get(PAPER_POPULATION)
        .expect("Table 1 has the Bulgarian males");
    let part = |i: usize, name: &str| {
        let s = &population.segments[i];
        segment(
            name,
            s.length,
            s.mass,
            s.com_distance(),
            InertiaConvention::Paper.central_moment(s.moments),
        )
    };
    let hip = paper_hip_mass(population).expect("Table 1 gives the Bulgarian body mass");
    kneed_spec(
        "paper",
        population.gravity,
        slope,
        hip,
        0.0,
        part(0, "thigh"),
        part(1, "shank"),
    )
}

/// A shipped walker by name at `slope` (rad); None for an unknown name.
pub fn builtin_walker(name: &str, slope: f64) -> Option<Result<BoxedWalker, RuntimeWalkerError>> {
    let boxed = |w: RuntimeWalker| -> BoxedWalker { Box::new(w) };
    Some(match name {
        "simplest" => simplest_with_foot_ratio(slope, SIMPLEST_FOOT_MASS_RATIO).map(boxed),
        "compass" => compass(slope).map(boxed),
        "kneed" => kneed(slope).map(|w| -> BoxedWalker { Box::new(w) }),
        "paper" => paper(slope).map(|w| -> BoxedWalker { Box::new(w) }),
        _ => return None,
    })
}
