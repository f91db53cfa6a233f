//! What a sports scientist reads off one drop jump: `summary.json` of every run and the
//! columns of `sensitivity.csv`. Everything is computed from the recorded communication
//! points (`Table`), so a summary is the same whichever command made the run.

use super::table::Table;

/// The summary's fields, in the order of `summary.json` and of `sensitivity.csv`.
pub const FIELDS: [&str; 11] = [
    "contact_time_s",
    "rebound_height_m",
    "peak_F_MT_N",
    "peak_tendon_strain",
    "lowest_foot_deg",
    "lowest_ankle_deg",
    "final_foot_deg",
    "final_ankle_deg",
    "positive_work_J",
    "elastic_share",
    "stopped",
];

#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Ground contact until lift-off [s]; `None` when the leg did not lift off.
    pub contact_time_s: Option<f64>,
    /// How high the centre of mass rises after lift-off [m] (the leg's `rebound_height`);
    /// `None` without lift-off.
    pub rebound_height_m: Option<f64>,
    /// Largest force of one unit [N].
    pub peak_f_mt_n: f64,
    pub peak_tendon_strain: f64,
    /// The lowest foot angle and the ankle angle at that instant [°].
    pub lowest_foot_deg: f64,
    pub lowest_ankle_deg: f64,
    /// At the last recorded point [°].
    pub final_foot_deg: f64,
    pub final_ankle_deg: f64,
    /// Positive work one unit does on the leg, ∫ max(0, −F_MT · v_MT) dt [J].
    pub positive_work_j: f64,
    /// The share of that positive work its elastic elements returned: over the intervals in
    /// which the unit does positive work, the decrease of E_T + E_SE + E_PE divided by the
    /// work done there; `None` below [`MIN_POSITIVE_WORK_J`] of positive work. Above 1 where
    /// the CE is stretched while the unit shortens: the elastic energy then goes into the
    /// leg and into the CE (negative CE work), so the elastic elements return more than the
    /// leg receives.
    pub elastic_share: Option<f64>,
    /// Why the run ended early, if it did.
    pub stopped: Option<String>,
}

/// Below this positive work [J] the elastic share is a ratio of two small numbers (a run
/// whose unit barely pushes: 0.4 mJ gives 19) and is left empty: 1 J is 2–4 % of the drop
/// jumps' positive work (28 J in the thesis scenario, 45 J in the physical one).
pub const MIN_POSITIVE_WORK_J: f64 = 1.0;

/// A field's name for a chart's axis: what it is and its unit.
pub fn label(field: &str) -> &str {
    match field {
        "contact_time_s" => "contact time [s]",
        "rebound_height_m" => "rebound height [m]",
        "peak_F_MT_N" => "peak F_MT [N]",
        "peak_tendon_strain" => "peak tendon strain [1]",
        "lowest_foot_deg" => "lowest foot angle [°]",
        "lowest_ankle_deg" => "ankle angle at the lowest point [°]",
        "final_foot_deg" => "final foot angle [°]",
        "final_ankle_deg" => "final ankle angle [°]",
        "positive_work_J" => "positive work [J]",
        "elastic_share" => "elastic share of the positive work [1]",
        other => other,
    }
}

fn column(table: &Table, name: &str) -> Result<Vec<f64>, String> {
    table
        .column(name)
        .ok_or_else(|| format!("summary: the record has no column {name}"))
}

/// The unit's work up to each recorded point [J], by trapezoids of the power it delivers,
/// −F_MT · v_MT: `positive`, its positive part; `push_off`, the work in the intervals where
/// that power is positive at both ends; `returned`, the decrease of E_T + E_SE + E_PE in
/// those intervals (what the elastic elements gave back).
pub struct WorkHistory {
    pub positive: Vec<f64>,
    pub push_off: Vec<f64>,
    pub returned: Vec<f64>,
}

impl WorkHistory {
    pub fn of(table: &Table) -> Result<WorkHistory, String> {
        let t = column(table, "time")?;
        let force = column(table, "F_MT")?;
        let v_mt = column(table, "v_MT")?;
        let (e_t, e_se, e_pe) = (
            column(table, "E_T")?,
            column(table, "E_SE")?,
            column(table, "E_PE")?,
        );
        let elastic = |i: usize| e_t[i] + e_se[i] + e_pe[i];
        let power = |i: usize| -force[i] * v_mt[i];
        let mut h = WorkHistory {
            positive: vec![0.0],
            push_off: vec![0.0],
            returned: vec![0.0],
        };
        for i in 0..t.len().saturating_sub(1) {
            let dt = t[i + 1] - t[i];
            let (p0, p1) = (power(i), power(i + 1));
            let (mut w, mut push, mut back) = (h.positive[i], h.push_off[i], h.returned[i]);
            w += 0.5 * dt * (p0.max(0.0) + p1.max(0.0));
            if p0 > 0.0 && p1 > 0.0 {
                push += 0.5 * dt * (p0 + p1);
                back += elastic(i) - elastic(i + 1);
            }
            h.positive.push(w);
            h.push_off.push(push);
            h.returned.push(back);
        }
        Ok(h)
    }
}

impl Summary {
    pub fn of(table: &Table, stopped: Option<&str>) -> Result<Summary, String> {
        if table.rows.is_empty() {
            return Err("summary: the record has no rows".into());
        }
        let t = column(table, "time")?;
        let foot = column(table, "footAngle")?;
        let ankle = column(table, "ankleAngle")?;
        let force = column(table, "F_MT")?;
        let strain = column(table, "epsilon_T")?;
        let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let low = (0..t.len())
            .min_by(|&a, &b| foot[a].total_cmp(&foot[b]))
            .expect("rows");
        let last = t.len() - 1;
        let work = WorkHistory::of(table)?;
        let (positive, positive_in_push_off, returned) = (
            work.positive[last],
            work.push_off[last],
            work.returned[last],
        );
        let lift_off = table
            .column("liftOff")
            .is_some_and(|l| l[last] > 0.5)
            .then_some(t[last]);
        let rebound = lift_off.and_then(|_| table.column("rebound_height").map(|r| r[last]));
        Ok(Summary {
            contact_time_s: lift_off,
            rebound_height_m: rebound,
            peak_f_mt_n: max(&force),
            peak_tendon_strain: max(&strain),
            lowest_foot_deg: foot[low].to_degrees(),
            lowest_ankle_deg: ankle[low].to_degrees(),
            final_foot_deg: foot[last].to_degrees(),
            final_ankle_deg: ankle[last].to_degrees(),
            positive_work_j: positive,
            elastic_share: (positive >= MIN_POSITIVE_WORK_J && positive_in_push_off > 0.0)
                .then(|| returned / positive_in_push_off),
            stopped: stopped.map(String::from),
        })
    }

    /// The fields as text, in `FIELDS` order: numbers exactly (shortest round trip), "" for
    /// a missing value.
    pub fn cells(&self) -> [String; 11] {
        let num = |x: f64| format!("{x}");
        let opt = |x: Option<f64>| x.map(num).unwrap_or_default();
        [
            opt(self.contact_time_s),
            opt(self.rebound_height_m),
            num(self.peak_f_mt_n),
            num(self.peak_tendon_strain),
            num(self.lowest_foot_deg),
            num(self.lowest_ankle_deg),
            num(self.final_foot_deg),
            num(self.final_ankle_deg),
            num(self.positive_work_j),
            opt(self.elastic_share),
            self.stopped.clone().unwrap_or_default(),
        ]
    }

    /// `summary.json`: one object, numbers exactly, `null` for a missing value.
    pub fn to_json(&self) -> String {
        let cells = self.cells();
        let mut out = String::from("{\n");
        for (i, (name, cell)) in FIELDS.iter().zip(&cells).enumerate() {
            let value = match (*name, cell.as_str()) {
                (_, "") => "null".to_string(),
                ("stopped", s) => json_string(s),
                // A non-finite number is no JSON number: written as a string, never as NaN.
                (_, s) if !s.parse::<f64>().is_ok_and(f64::is_finite) => json_string(s),
                (_, s) => s.to_string(),
            };
            let comma = if i + 1 < FIELDS.len() { "," } else { "" };
            out += &format!("  \"{name}\": {value}{comma}\n");
        }
        out + "}\n"
    }
}

fn json_string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out += "\\\"",
            '\\' => out += "\\\\",
            c if (c as u32) < 0x20 => out += &format!("\\u{:04x}", c as u32),
            c => out.push(c),
        }
    }
    out + "\""
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit that stores 2 J in its tendon while it is stretched at 1 kN, then returns
    /// 1.5 J of it while it shortens at 1 kN: positive work 1 kN · 2 mm/s · 1 s = 2 J, of
    /// which 1.5 J came from the elastic elements.
    fn stretch_shorten() -> Table {
        let columns = [
            "time",
            "footAngle",
            "ankleAngle",
            "F_MT",
            "v_MT",
            "epsilon_T",
            "E_T",
            "E_SE",
            "E_PE",
        ];
        let mut t = Table::new(columns.iter().map(|c| c.to_string()).collect());
        let rows = [
            // time, foot, ankle, F, v, ε, E_T, E_SE, E_PE
            [0.0, 0.3, 0.1, 1000.0, 0.002, 0.01, 0.0, 0.0, 0.0],
            [1.0, 0.1, -0.1, 1000.0, 0.002, 0.03, 1.5, 0.5, 0.0],
            [1.0 + 1e-9, 0.1, -0.1, 1000.0, -0.002, 0.03, 1.5, 0.5, 0.0],
            [2.0, 0.2, 0.05, 1000.0, -0.002, 0.02, 0.3, 0.2, 0.0],
        ];
        t.rows = rows.iter().map(|r| r.to_vec()).collect();
        t
    }

    #[test]
    fn positive_work_and_the_elastic_share_of_a_stretch_shortening_cycle() {
        let s = Summary::of(&stretch_shorten(), None).unwrap();
        assert!(
            (s.positive_work_j - 2.0).abs() < 1e-6,
            "{}",
            s.positive_work_j
        );
        assert!((s.elastic_share.unwrap() - 0.75).abs() < 1e-6);
        assert_eq!(s.peak_f_mt_n, 1000.0);
        assert_eq!(s.peak_tendon_strain, 0.03);
        assert_eq!(
            (s.lowest_foot_deg, s.final_foot_deg),
            (0.1f64.to_degrees(), 0.2f64.to_degrees())
        );
        assert_eq!(s.lowest_ankle_deg, (-0.1f64).to_degrees());
        assert_eq!((s.contact_time_s, s.rebound_height_m), (None, None));
    }

    #[test]
    fn json_has_every_field_exact_numbers_and_nulls() {
        let s = Summary::of(&stretch_shorten(), Some("stopped at t = 1 s: \"x\"")).unwrap();
        let json = s.to_json();
        for f in FIELDS {
            assert!(json.contains(&format!("\"{f}\": ")), "{f}: {json}");
        }
        assert!(json.contains("\"contact_time_s\": null"));
        assert!(json.contains(&format!("\"lowest_foot_deg\": {},", 0.1f64.to_degrees())));
        assert!(
            json.contains(r#""stopped": "stopped at t = 1 s: \"x\"""#),
            "{json}"
        );
    }
}
