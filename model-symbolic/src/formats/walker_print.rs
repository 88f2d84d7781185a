//! A derived walker ([`crate::mechanics::walker::Walker`]) as canonical text, the form
//! `limb equations` prints for a walker and the snapshot tests pin: its coordinates and
//! their convention, K, V, M(q), f, the full coordinates of the heel strike with M_full,
//! the swing foot and the contact Jacobian, the strike's event function, and the heel
//! strike's maps (coordinates after, velocity map G, impulse map).
//!
//! Groups start with `# name` as in [`crate::mechanics::equations::render_text`]; matrices are
//! printed entry by entry, `M11 = ..` with 1-based row and column.

use crate::algebra::print::text;
use crate::mechanics::walker::Walker;
use crate::Expr;

/// The walker's derivation as text, every expression canonical.
pub fn print_walker(w: &Walker) -> String {
    let mut out = String::new();
    let leg = &w.spec.leg;
    let segments: Vec<&str> = leg.segments.iter().map(|s| s.name.as_str()).collect();
    out.push_str(&format!(
        "# walker {}: two identical legs of {} segment{} ({}) joined at a hip, on a slope gamma\n",
        w.spec.name,
        segments.len(),
        if segments.len() == 1 { "" } else { "s" },
        segments.join(", ")
    ));
    out.push_str(&header());
    out.push_str(&format!(
        "#   g = {}, slope = {}, hip mass = {}, foot mass = {}\n",
        text(&w.spec.gravity),
        text(&w.spec.slope),
        text(&w.spec.hip_mass),
        text(&leg.foot_mass)
    ));
    for s in &leg.segments {
        out.push_str(&format!(
            "#   segment {}: length = {}, mass = {}, com = {} (from its proximal end), inertia = {} ({})\n",
            s.name,
            text(&s.length),
            text(&s.mass),
            text(&s.com),
            text(&s.inertia),
            match s.inertia_reference {
                crate::InertiaReference::ProximalJoint => "about its proximal end",
                crate::InertiaReference::CentreOfMass => "about its centre of mass",
            }
        ));
    }

    group(&mut out, "energy (stance foot pinned)");
    line(&mut out, "K", &w.kinetic);
    line(&mut out, "V", &w.potential);
    group(&mut out, "mass_matrix (M q'' = f)");
    matrix(&mut out, "M", &w.mass_matrix);
    group(&mut out, "forces");
    for (i, f) in w.forces.iter().enumerate() {
        line(&mut out, &format!("f{}", i + 1), f);
    }
    group(
        &mut out,
        "full_mass_matrix (q_full = (x, y, theta1, theta2))",
    );
    matrix(&mut out, "M_full", &w.full_mass_matrix);
    group(&mut out, "swing_foot (F2 in the full coordinates)");
    line(&mut out, "F2_x", &w.swing_foot[0]);
    line(&mut out, "F2_y", &w.swing_foot[1]);
    group(&mut out, "contact_jacobian (J_c = dF2/dq_full)");
    matrix(&mut out, "J_c", &w.contact_jacobian);
    group(
        &mut out,
        "strike_event (zero at heel strike, armed after mid-stance)",
    );
    line(&mut out, "h", &w.strike_height);
    line(&mut out, "phi - 2 theta", &w.interleg_condition);
    group(
        &mut out,
        "heel_strike (of the pre-impact theta1, theta2; legs exchanged)",
    );
    for (i, q) in w.strike.coordinates_after.iter().enumerate() {
        line(&mut out, &format!("theta{}+", i + 1), q);
    }
    out.push_str("# velocity map G: omega+ = G omega-\n");
    matrix(&mut out, "G", &w.strike.velocity_map);
    out.push_str("# impulse map Pi: P = Pi omega- (N s; rows x, y of the slope frame)\n");
    matrix(&mut out, "Pi", &w.strike.impulse_map);
    out
}

/// The convention lines every walker shares.
fn header() -> String {
    [
        "# frame: the slope's; x along it, downhill (the direction of walking), y along its normal, up",
        "# coordinates: theta1 (stance leg), theta2 (swing leg), each from the slope normal, positive with its foot downhill of the hip (rad); omega_i = theta_i' (rad/s)",
        "# Garcia et al. (1998): theta = theta1, phi = theta1 - theta2",
        "# heel strike: plastic, no slip at the new contact, the old stance foot leaving the ground without impulse; then the legs exchange labels",
        "# parameters:",
    ]
    .iter()
    .map(|l| format!("{l}\n"))
    .collect()
}

fn group(out: &mut String, name: &str) {
    out.push_str(&format!("\n# {name}\n"));
}

fn line(out: &mut String, name: &str, e: &Expr) {
    out.push_str(&format!("{name} = {}\n", text(e)));
}

fn matrix(out: &mut String, name: &str, m: &[Vec<Expr>]) {
    for (i, row) in m.iter().enumerate() {
        for (j, e) in row.iter().enumerate() {
            line(out, &format!("{name}{}{}", i + 1, j + 1), e);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanics::walker::{derive_walker, WalkerSpec};

    #[test]
    fn every_group_and_entry_is_printed_once() {
        let w = derive_walker(&WalkerSpec::straight_legged("walker")).unwrap();
        let s = print_walker(&w);
        for name in [
            "K", "V", "M11", "M12", "M21", "M22", "f1", "f2", "M_full44", "F2_x", "F2_y", "J_c24",
            "h", "theta1+", "theta2+", "G11", "G22", "Pi21",
        ] {
            let count = s
                .lines()
                .filter(|l| l.starts_with(&format!("{name} = ")))
                .count();
            assert_eq!(count, 1, "{name} in\n{s}");
        }
        assert!(s.contains("theta1+ = theta2\n"), "{s}");
        assert!(s.contains("slope = gamma"), "{s}");
    }
}
