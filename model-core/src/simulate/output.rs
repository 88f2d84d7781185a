//! What a run hands out while it runs: sampled rows (to a [`SampleSink`], with bounded
//! memory, or collected into a [`SampledTrajectory`]) and [`Progress`] reports.

use std::time::{Duration, Instant};

use serde::ser::SerializeMap;
use serde::{Serialize, Serializer};

/// An error raised by a [`SampleSink`] (for example an I/O error while writing CSV).
/// It ends the run; [`simulate_with`](super::simulate_with) returns it as
/// [`SimulateError::Sink`](super::SimulateError::Sink).
pub type SinkError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// One sample of a trajectory, taken from the integrator's dense output at a grid time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleRow<'a> {
    /// Time (s).
    pub t: f64,
    /// Angles theta_1..theta_N (rad), absolute, from the downward vertical.
    pub q: &'a [f64],
    /// Angular velocities omega_1..omega_N (rad/s).
    pub w: &'a [f64],
    /// Energy H = K + V (J), zero level of V at the pivot.
    pub energy: f64,
    /// Each joint's total torque tau_j (N m) in a run with joint elements; empty
    /// otherwise.
    pub torque: &'a [f64],
    /// Each joint's work so far, W_j = integral of tau_j phi_j' dt (J), in a run with
    /// joint elements; empty otherwise.
    pub work: &'a [f64],
}

impl SampleRow<'_> {
    /// The values in the order of [`column_names`] (t, theta_1..N, omega_1..N, energy),
    /// then in a run with joint elements those of [`joint_column_names`] (the torques,
    /// then the work).
    pub fn values(&self) -> impl Iterator<Item = f64> + '_ {
        std::iter::once(self.t)
            .chain(self.q.iter().copied())
            .chain(self.w.iter().copied())
            .chain(std::iter::once(self.energy))
            .chain(self.torque.iter().copied())
            .chain(self.work.iter().copied())
    }

    /// Appends [`SampleRow::values`] to `out`, slice by slice (for writers that batch
    /// rows' numbers; the chained iterator is slower there).
    pub fn push_values(&self, out: &mut Vec<f64>) {
        out.push(self.t);
        out.extend_from_slice(self.q);
        out.extend_from_slice(self.w);
        out.push(self.energy);
        out.extend_from_slice(self.torque);
        out.extend_from_slice(self.work);
    }
}

/// Column names of a trajectory of an N-segment chain: `t`, `theta1`..`thetaN`,
/// `omega1`..`omegaN`, `energy` (units s, rad, rad/s, J), as in the JSON contract of
/// `limb simulate`.
pub fn column_names(dof: usize) -> Vec<String> {
    let mut names = vec!["t".to_string()];
    names.extend((1..=dof).map(|i| format!("theta{i}")));
    names.extend((1..=dof).map(|i| format!("omega{i}")));
    names.push("energy".to_string());
    names
}

/// The columns a run with joint elements adds, named with their unit as in the JSON
/// contract of `limb simulate`: `{joint}_torque_nm` for each joint (the total torque,
/// N m), then `{joint}_work_j` for each (the work so far, J); for the leg
/// `hip_torque_nm, knee_torque_nm, hip_work_j, knee_work_j`.
pub fn joint_column_names(joints: &[String]) -> Vec<String> {
    let torques = joints.iter().map(|j| format!("{j}_torque_nm"));
    torques
        .chain(joints.iter().map(|j| format!("{j}_work_j")))
        .collect()
}

/// The units of [`column_names`], in the same order.
pub fn column_units(dof: usize) -> Vec<&'static str> {
    let mut units = vec!["s"];
    units.extend((0..dof).map(|_| "rad"));
    units.extend((0..dof).map(|_| "rad/s"));
    units.push("J");
    units
}

/// Receives the sampled rows of a run, in time order, one at a time: memory does not
/// grow with the run. Implemented for closures `FnMut(&SampleRow) -> Result<(), E>`
/// (E converts into [`SinkError`], e.g. `std::io::Error`) and for
/// [`SampledTrajectory`] (collects).
pub trait SampleSink {
    /// Takes one row; an error ends the run.
    fn sample(&mut self, row: &SampleRow<'_>) -> Result<(), SinkError>;
}

impl<F, E> SampleSink for F
where
    F: FnMut(&SampleRow<'_>) -> Result<(), E>,
    E: Into<SinkError>,
{
    fn sample(&mut self, row: &SampleRow<'_>) -> Result<(), SinkError> {
        self(row).map_err(Into::into)
    }
}

/// A sampled trajectory kept in memory, column by column (for short runs and plots).
///
/// Serialises as the `limb simulate` JSON contract: `{"t": [...], "theta1": [...], ...,
/// "omega1": [...], ..., "energy": [...]}` in s, rad, rad/s and J, and with joint
/// elements also the [`joint_column_names`] (`"hip_torque_nm": [...], ...,
/// "hip_work_j": [...], ...`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SampledTrajectory {
    /// Times (s).
    pub t: Vec<f64>,
    /// `theta[i][k]`: angle of segment i + 1 at sample k (rad).
    pub theta: Vec<Vec<f64>>,
    /// `omega[i][k]`: angular velocity of segment i + 1 at sample k (rad/s).
    pub omega: Vec<Vec<f64>>,
    /// Energy H at each sample (J).
    pub energy: Vec<f64>,
    /// The joints of a run with joint elements (`hip`, `knee`); empty otherwise.
    pub joints: Vec<String>,
    /// `torque[j][k]`: total torque of joint j at sample k (N m).
    pub torque: Vec<Vec<f64>>,
    /// `work[j][k]`: work joint j has done up to sample k (J).
    pub work: Vec<Vec<f64>>,
}

impl SampledTrajectory {
    /// An empty trajectory of an N-segment chain.
    pub fn new(dof: usize) -> Self {
        SampledTrajectory::with_joints(dof, &[])
    }

    /// An empty trajectory of an N-segment chain with joint elements at `joints` (one
    /// name per joint), which keeps their torques and work.
    pub fn with_joints(dof: usize, joints: &[String]) -> Self {
        SampledTrajectory {
            t: Vec::new(),
            theta: vec![Vec::new(); dof],
            omega: vec![Vec::new(); dof],
            energy: Vec::new(),
            joints: joints.to_vec(),
            torque: vec![Vec::new(); joints.len()],
            work: vec![Vec::new(); joints.len()],
        }
    }

    /// Number of segments N.
    pub fn dof(&self) -> usize {
        self.theta.len()
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// No samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The state (q, w) at sample k, or `None` past the end.
    pub fn state(&self, k: usize) -> Option<Vec<f64>> {
        (k < self.len()).then(|| {
            self.theta
                .iter()
                .chain(&self.omega)
                .map(|column| column[k])
                .collect()
        })
    }
}

impl SampleSink for SampledTrajectory {
    fn sample(&mut self, row: &SampleRow<'_>) -> Result<(), SinkError> {
        if row.q.len() != self.dof() || row.w.len() != self.dof() {
            return Err(format!(
                "a row of {} angles does not fit a trajectory of {} segments",
                row.q.len(),
                self.dof()
            )
            .into());
        }
        let joints = self.joints.len();
        if row.torque.len() != joints || row.work.len() != joints {
            return Err(format!(
                "a row with {} joint torques does not fit a trajectory of {joints} joints",
                row.torque.len()
            )
            .into());
        }
        self.t.push(row.t);
        for (column, &v) in self.theta.iter_mut().zip(row.q) {
            column.push(v);
        }
        for (column, &v) in self.omega.iter_mut().zip(row.w) {
            column.push(v);
        }
        self.energy.push(row.energy);
        for (column, &v) in self.torque.iter_mut().zip(row.torque) {
            column.push(v);
        }
        for (column, &v) in self.work.iter_mut().zip(row.work) {
            column.push(v);
        }
        Ok(())
    }
}

impl Serialize for SampledTrajectory {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let n = self.dof();
        let joints = self.joints.len();
        let mut map = serializer.serialize_map(Some(2 * n + 2 + 2 * joints))?;
        map.serialize_entry("t", &self.t)?;
        for (i, column) in self.theta.iter().enumerate() {
            map.serialize_entry(&format!("theta{}", i + 1), column)?;
        }
        for (i, column) in self.omega.iter().enumerate() {
            map.serialize_entry(&format!("omega{}", i + 1), column)?;
        }
        map.serialize_entry("energy", &self.energy)?;
        let names = joint_column_names(&self.joints);
        for (name, column) in names.iter().zip(self.torque.iter().chain(&self.work)) {
            map.serialize_entry(name, column)?;
        }
        map.end()
    }
}

/// A progress report of a long run (see
/// [`SimulationOptions::progress_delay`](super::SimulationOptions::progress_delay)).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Progress {
    /// Simulated time reached (s).
    pub t_s: f64,
    /// Requested end time (s).
    pub t_end_s: f64,
    /// t_s / t_end_s, in [0, 1].
    pub fraction: f64,
    /// Wall time since the run started (s).
    pub elapsed_s: f64,
    /// Accepted integration steps so far.
    pub accepted_steps: u64,
    /// True for the last report, sent once when the run ends (only if an earlier report
    /// was sent), so that a terminal display can finish its line.
    pub finished: bool,
}

/// A progress callback.
pub type ProgressHook<'a> = &'a mut dyn FnMut(&Progress);

/// Calls the hook after `delay` of wall time, then every `interval`; checks the clock
/// every few steps only.
pub(crate) struct ProgressTracker<'a> {
    hook: Option<ProgressHook<'a>>,
    start: Instant,
    next: Duration,
    interval: Duration,
    reported: bool,
    pub steps: u64,
}

impl<'a> ProgressTracker<'a> {
    /// Steps between looks at the clock (a power of two).
    const CHECK_EVERY: u64 = 32;

    pub fn new(hook: Option<ProgressHook<'a>>, delay: Duration, interval: Duration) -> Self {
        ProgressTracker {
            hook,
            start: Instant::now(),
            next: delay,
            interval,
            reported: false,
            steps: 0,
        }
    }

    /// One more accepted step, ending at `t` (s).
    pub fn step(&mut self, t: f64, t_end: f64) {
        self.steps += 1;
        if self.hook.is_none() || (self.steps & (Self::CHECK_EVERY - 1)) != 0 {
            return;
        }
        let elapsed = self.start.elapsed();
        if elapsed >= self.next {
            self.next = elapsed + self.interval;
            self.report(t, t_end, elapsed, false);
        }
    }

    /// The end of the run at `t` (s).
    pub fn finish(&mut self, t: f64, t_end: f64) {
        if self.reported {
            let elapsed = self.start.elapsed();
            self.report(t, t_end, elapsed, true);
        }
    }

    fn report(&mut self, t: f64, t_end: f64, elapsed: Duration, finished: bool) {
        if let Some(hook) = self.hook.as_mut() {
            self.reported = true;
            hook(&Progress {
                t_s: t,
                t_end_s: t_end,
                fraction: (t / t_end).clamp(0.0, 1.0),
                elapsed_s: elapsed.as_secs_f64(),
                accepted_steps: self.steps,
                finished,
            });
        }
    }
}

/// The CSV header of a trajectory of an N-segment chain, one column per
/// [`column_names`] with its unit as suffix (`/` as `_`, lower case), ending in a
/// newline: `t_s,theta1_rad,theta2_rad,omega1_rad_s,omega2_rad_s,energy_j` for the leg.
pub fn csv_header(dof: usize) -> String {
    let columns: Vec<String> = column_names(dof)
        .iter()
        .zip(column_units(dof))
        .map(|(name, unit)| format!("{name}_{}", unit.replace('/', "_").to_lowercase()))
        .collect();
    columns.join(",") + "\n"
}

/// The CSV header of a run of an N-segment chain with joint elements at `joints`: the
/// columns of [`csv_header`], then the [`joint_column_names`]; [`csv_header`] itself
/// when `joints` is empty.
pub fn csv_header_with_joints(dof: usize, joints: &[String]) -> String {
    let mut header = csv_header(dof);
    if !joints.is_empty() {
        header.pop();
        for name in joint_column_names(joints) {
            header.push(',');
            header.push_str(&name);
        }
        header.push('\n');
    }
    header
}

/// Writes one row in the columns of [`csv_header`] (or [`csv_header_with_joints`]),
/// shortest round-trip decimals.
pub fn write_csv_row(w: &mut dyn std::io::Write, row: &SampleRow<'_>) -> std::io::Result<()> {
    let mut line = Vec::with_capacity(160);
    push_csv_row(&mut line, row.values());
    w.write_all(&line)
}

/// Appends one CSV line of `values` to `out` (comma-separated shortest round-trip
/// decimals, then a newline): [`write_csv_row`]'s text, for writers that batch rows.
pub fn push_csv_row(out: &mut Vec<u8>, values: impl IntoIterator<Item = f64>) {
    for (k, v) in values.into_iter().enumerate() {
        if k > 0 {
            out.push(b',');
        }
        super::decimal::push_shortest(out, v);
    }
    out.push(b'\n');
}

#[cfg(test)]
mod csv_tests {
    use super::*;

    #[test]
    fn the_leg_header_names_every_column_with_its_unit() {
        assert_eq!(
            csv_header(2),
            "t_s,theta1_rad,theta2_rad,omega1_rad_s,omega2_rad_s,energy_j\n"
        );
    }

    #[test]
    fn a_row_has_the_columns_of_the_header() {
        let mut out = Vec::new();
        let row = SampleRow {
            t: 0.01,
            q: &[0.1, -0.2],
            w: &[1.5, 0.0],
            energy: -12.25,
            torque: &[],
            work: &[],
        };
        write_csv_row(&mut out, &row).unwrap();
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "0.01,0.1,-0.2,1.5,0,-12.25\n"
        );
    }

    #[test]
    fn pushed_values_are_the_values_in_order() {
        let row = SampleRow {
            t: 0.5,
            q: &[0.1, -0.2, 0.3],
            w: &[1.5, 0.0, -2.0],
            energy: -12.25,
            torque: &[0.25, -3.5],
            work: &[1e-3, 2.0e5],
        };
        let mut pushed = vec![7.0];
        row.push_values(&mut pushed);
        let expected: Vec<f64> = std::iter::once(7.0).chain(row.values()).collect();
        assert_eq!(pushed, expected);
        assert_eq!(pushed.len(), 1 + 1 + 3 + 3 + 1 + 2 + 2);
    }

    #[test]
    fn joint_columns_follow_the_chain_columns() {
        let joints = ["hip".to_string(), "knee".to_string()];
        assert_eq!(
            csv_header_with_joints(2, &joints),
            "t_s,theta1_rad,theta2_rad,omega1_rad_s,omega2_rad_s,energy_j,hip_torque_nm,knee_torque_nm,hip_work_j,knee_work_j\n"
        );
        assert_eq!(csv_header_with_joints(2, &[]), csv_header(2));
        let mut out = Vec::new();
        let row = SampleRow {
            t: 0.5,
            q: &[0.1, -0.2],
            w: &[1.5, 0.0],
            energy: -12.25,
            torque: &[5.0, -0.5],
            work: &[0.25, -0.125],
        };
        write_csv_row(&mut out, &row).unwrap();
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "0.5,0.1,-0.2,1.5,0,-12.25,5,-0.5,0.25,-0.125\n"
        );
        let mut kept = SampledTrajectory::with_joints(2, &joints);
        kept.sample(&row).unwrap();
        let json = serde_json::to_value(&kept).unwrap();
        assert_eq!(json["hip_torque_nm"][0], 5.0);
        assert_eq!(json["knee_work_j"][0], -0.125);
        assert!(SampledTrajectory::new(2).sample(&row).is_err());
    }
}
