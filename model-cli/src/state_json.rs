//! A chain's state (q, w) as the JSON of `fit` and `control` writes it: the contract's
//! keys `theta1_rad`, `theta2_rad`, `omega1_rad_s`, `omega2_rad_s`, then, for a longer
//! chain, `theta3_rad`, `omega3_rad_s`, .. (rad, rad/s). One type, so the two commands
//! cannot name a state differently.

use serde::Serialize;
use std::collections::BTreeMap;

/// The state of an N-segment chain, angles then rates.
#[derive(Serialize)]
pub struct StateJson {
    theta1_rad: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    theta2_rad: Option<f64>,
    omega1_rad_s: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    omega2_rad_s: Option<f64>,
    /// theta3_rad, omega3_rad_s, .. of a longer chain.
    #[serde(flatten)]
    more: BTreeMap<String, f64>,
}

impl StateJson {
    /// The state x = (theta_1..N, omega_1..N) in rad and rad/s.
    pub fn of(x: &[f64]) -> Self {
        let dof = x.len() / 2;
        let mut more = BTreeMap::new();
        for i in 2..dof {
            more.insert(format!("theta{}_rad", i + 1), x[i]);
            more.insert(format!("omega{}_rad_s", i + 1), x[dof + i]);
        }
        StateJson {
            theta1_rad: x[0],
            theta2_rad: (dof > 1).then(|| x[1]),
            omega1_rad_s: x[dof],
            omega2_rad_s: (dof > 1).then(|| x[dof + 1]),
            more,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_two_segment_state_has_the_contracts_keys_in_order() {
        let text = serde_json::to_string(&StateJson::of(&[0.1, 0.2, 0.3, 0.4])).unwrap();
        assert_eq!(
            text,
            r#"{"theta1_rad":0.1,"theta2_rad":0.2,"omega1_rad_s":0.3,"omega2_rad_s":0.4}"#
        );
        let three = serde_json::to_value(StateJson::of(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0])).unwrap();
        assert_eq!(three["theta3_rad"], 3.0);
        assert_eq!(three["omega1_rad_s"], 4.0);
        assert_eq!(three["omega3_rad_s"], 6.0);
    }
}
