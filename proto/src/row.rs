//! One row of runs.csv, and its one schema.
//!
//! The row's fields and their column names are written once, in the
//! [`run_row!`] invocation below; the header, the writer and the reader
//! are generated from it. Between the fixed head and tail stand the
//! setting columns, collected from the methods' modules
//! ([`crate::methods::setting_columns`]): a method's own axes are named
//! columns, so adding a method adds its columns without renumbering any.
//!
//! runs.csv is read by header name, not by position: a file written by an
//! earlier version (other setting columns, another order) still reads, and
//! a column this version does not know is ignored. Every line ends in the
//! fixed `_end` column, so a line torn by a crash is recognised.
//!
//! Numbers are written in Rust's shortest round-trip form, so a file read
//! back and written again is byte-identical; NaN is an empty cell.

use crate::error::InputError;
use crate::methods::{setting_columns, Method};
use crate::objective::Objective;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The state of a row.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Status {
    Ok,
    /// A numerical failure (singular solve, NaN, no convergence): see `reason`.
    Failed,
    /// The job exceeded its time limit on every retry.
    Timeout,
}

impl Status {
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Failed => "failed",
            Status::Timeout => "timeout",
        }
    }
    pub fn parse(s: &str) -> Option<Status> {
        [Status::Ok, Status::Failed, Status::Timeout].into_iter().find(|x| x.name() == s)
    }
}

/// Formats a float losslessly; NaN is the empty string.
pub fn fmt_f64(x: f64) -> String {
    if x.is_nan() {
        String::new()
    } else if x.is_infinite() {
        if x > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        format!("{x}")
    }
}

/// Parses what [`fmt_f64`] writes.
pub fn parse_f64(s: &str) -> Result<f64, String> {
    match s {
        "" => Ok(f64::NAN),
        "inf" => Ok(f64::INFINITY),
        "-inf" => Ok(f64::NEG_INFINITY),
        _ => s.parse::<f64>().map_err(|_| format!("`{s}` is not a number")),
    }
}

/// A value in one cell of runs.csv.
pub trait Cell: Sized {
    fn to_cell(&self) -> String;
    fn from_cell(s: &str) -> Result<Self, String>;
}

impl Cell for String {
    fn to_cell(&self) -> String {
        self.clone()
    }
    fn from_cell(s: &str) -> Result<Self, String> {
        Ok(s.to_string())
    }
}

impl Cell for f64 {
    fn to_cell(&self) -> String {
        fmt_f64(*self)
    }
    fn from_cell(s: &str) -> Result<Self, String> {
        parse_f64(s)
    }
}

impl Cell for u64 {
    fn to_cell(&self) -> String {
        self.to_string()
    }
    fn from_cell(s: &str) -> Result<Self, String> {
        s.parse().map_err(|_| format!("`{s}` is not a whole number"))
    }
}

impl Cell for usize {
    fn to_cell(&self) -> String {
        self.to_string()
    }
    fn from_cell(s: &str) -> Result<Self, String> {
        s.parse().map_err(|_| format!("`{s}` is not a whole number"))
    }
}

impl Cell for bool {
    fn to_cell(&self) -> String {
        if *self { "1" } else { "0" }.into()
    }
    fn from_cell(s: &str) -> Result<Self, String> {
        match s {
            "1" => Ok(true),
            "0" => Ok(false),
            _ => Err(format!("`{s}` is not 0 or 1")),
        }
    }
}

impl Cell for Method {
    fn to_cell(&self) -> String {
        self.name().into()
    }
    fn from_cell(s: &str) -> Result<Self, String> {
        Method::parse(s).ok_or_else(|| format!("unknown method `{s}`"))
    }
}

impl Cell for Objective {
    fn to_cell(&self) -> String {
        self.name().into()
    }
    fn from_cell(s: &str) -> Result<Self, String> {
        if s.is_empty() {
            return Ok(Objective::Quadratic);
        }
        Objective::parse(s).ok_or_else(|| format!("unknown objective `{s}`; known: {}", Objective::known_names()))
    }
}

impl Cell for Status {
    fn to_cell(&self) -> String {
        self.name().into()
    }
    fn from_cell(s: &str) -> Result<Self, String> {
        Status::parse(s).ok_or_else(|| format!("unknown status `{s}`"))
    }
}

/// The end marker of every line.
const END: &str = "_end";

macro_rules! run_row {
    (head { $($(#[$hm:meta])* $h:ident : $ht:ty,)* } tail { $($(#[$tm:meta])* $t:ident : $tt:ty,)* }) => {
        /// One row of runs.csv: one (job, start, method, seed). Fields that
        /// do not apply to a method are NaN (written as empty cells).
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        pub struct RunRow {
            $($(#[$hm])* pub $h: $ht,)*
            /// The method's setting columns (its axes: grid, k_cap, ...),
            /// by column name; a column the method does not write is absent.
            pub settings: BTreeMap<String, f64>,
            $($(#[$tm])* pub $t: $tt,)*
        }

        /// The fixed columns before the setting columns.
        pub const HEAD_COLUMNS: &[&str] = &[$(stringify!($h)),*];
        /// The fixed columns after them (`_end` follows).
        pub const TAIL_COLUMNS: &[&str] = &[$(stringify!($t)),*];

        impl RunRow {
            /// The cells of this row, in [`header`] order.
            pub fn record(&self) -> Vec<String> {
                let mut out = vec![$(self.$h.to_cell()),*];
                out.extend(setting_columns().iter().map(|c| self.settings.get(c.name).map_or(String::new(), |v| fmt_f64(*v))));
                out.extend([$(self.$t.to_cell()),*]);
                out.push("end".into());
                out
            }
        }

        impl Schema {
            /// Parses one record of the file whose header this schema was
            /// made from. `place` names the file and line for errors.
            pub fn parse(&self, rec: &csv::StringRecord, place: &str) -> Result<RunRow, InputError> {
                if rec.len() != self.width || rec.get(self.width - 1) != Some("end") {
                    return Err(InputError::new(place, "", format!("has {} fields, expected {} ending in `end` (a torn or foreign line)", rec.len(), self.width)));
                }
                let mut i = 0;
                $(let $h: $ht = {
                    let cell = rec.get(self.head[i]).unwrap_or("");
                    i += 1;
                    Cell::from_cell(cell).map_err(|p| InputError::new(place, stringify!($h), p))?
                };)*
                let _ = i;
                let mut i = 0;
                $(let $t: $tt = {
                    let cell = rec.get(self.tail[i]).unwrap_or("");
                    i += 1;
                    Cell::from_cell(cell).map_err(|p| InputError::new(place, stringify!($t), p))?
                };)*
                let _ = i;
                let mut settings = BTreeMap::new();
                for (name, at) in &self.settings {
                    let v = parse_f64(rec.get(*at).unwrap_or("")).map_err(|p| InputError::new(place, name.as_str(), p))?;
                    if !v.is_nan() {
                        settings.insert(name.clone(), v);
                    }
                }
                Ok(RunRow { $($h,)* settings, $($t,)* })
            }
        }
    };
}

run_row! {
    head {
        job: String,
        config: String,
        workspace: String,
        method: Method,
        seed: u64,
        /// The cost functional's β, ρ and ū (DESIGN.md section 8).
        beta: f64,
        rho: f64,
        u_max: f64,
        /// What `cost` is (DESIGN.md section 16): `quadratic` (J) or
        /// `length` (metres); empty in files written before it, read as
        /// `quadratic`.
        objective: Objective,
    }
    tail {
        start_index: usize,
        start_x: f64,
        start_y: f64,
        goal_x: f64,
        goal_y: f64,
        status: Status,
        /// Why a row failed, or why a rollout did not reach the goal (and where).
        reason: String,
        reached: bool,
        /// J_path of the produced path (DESIGN.md section 8): the ranking column.
        cost: f64,
        /// J with the controller's own u(t) (HAPF only).
        cost_flown: f64,
        /// ∫ (Q + W) dt, the thesis's functional (HAPF only); `optimal`'s
        /// J* (T(start), or the exact length).
        cost_native: f64,
        /// `optimal`'s estimate of the error of its J* (`cost_native`):
        /// |T_h − T_2h| for fast marching with `extrapolate` (the fine
        /// grid's error, which bounds the extrapolated value's), 0 for the
        /// exact solver, empty otherwise and in files written before it.
        grid_error: f64,
        path_length: f64,
        min_clearance: f64,
        final_distance: f64,
        max_speed: f64,
        /// Simulated time to the goal or to the stop [s] (HAPF only).
        sim_time: f64,
        /// Training iterations (offline), RRT* iterations, or FMM grid size.
        iterations: u64,
        train_s: f64,
        plan_s: f64,
    }
}

impl RunRow {
    /// The value of setting column `name` (NaN where the row has none).
    pub fn setting(&self, name: &str) -> f64 {
        self.settings.get(name).copied().unwrap_or(f64::NAN)
    }

    /// Marks the row failed with a reason, clearing nothing else.
    pub fn failed(mut self, reason: impl Into<String>) -> RunRow {
        self.status = Status::Failed;
        self.reason = reason.into();
        self.reached = false;
        self
    }
}

/// The runs.csv header this version writes: the head, the setting columns
/// of every method, the tail and `_end`.
pub fn header() -> Vec<String> {
    let mut out: Vec<String> = HEAD_COLUMNS.iter().map(|s| s.to_string()).collect();
    out.extend(setting_columns().iter().map(|c| c.name.to_string()));
    out.extend(TAIL_COLUMNS.iter().map(|s| s.to_string()));
    out.push(END.into());
    out
}

/// Where each column is in a file's header: made once per file, so that
/// reading is by name.
#[derive(Debug, Clone)]
pub struct Schema {
    head: Vec<usize>,
    tail: Vec<usize>,
    settings: Vec<(String, usize)>,
    width: usize,
}

/// Fixed columns added after runs.csv files were first written: a file
/// without one reads it as an empty cell (`objective`: quadratic, the only
/// objective before it; `grid_error`: NaN, not estimated).
const ADDED_LATER: &[&str] = &["objective", "grid_error"];

impl Schema {
    /// The schema of a header: every fixed column must be there (in any
    /// order) and `_end` last; the setting columns this version knows are
    /// read, any other column is ignored.
    pub fn of(header: &csv::StringRecord, file: &str) -> Result<Schema, InputError> {
        let at = |name: &str| header.iter().position(|h| h == name);
        let fixed = |names: &[&str]| -> Result<Vec<usize>, InputError> {
            names
                .iter()
                .map(|n| match at(n) {
                    Some(i) => Ok(i),
                    // Read as an empty cell: the column's value in files
                    // written before it.
                    None if ADDED_LATER.contains(n) => Ok(usize::MAX),
                    None => Err(InputError::new(file, "header", format!("is not a hapf runs.csv header: it has no `{n}` column"))),
                })
                .collect()
        };
        if header.iter().last() != Some(END) {
            return Err(InputError::new(file, "header", format!("is not a hapf runs.csv header: it does not end in `{END}`")));
        }
        let settings = setting_columns().iter().filter_map(|c| at(c.name).map(|i| (c.name.to_string(), i))).collect();
        Ok(Schema { head: fixed(HEAD_COLUMNS)?, tail: fixed(TAIL_COLUMNS)?, settings, width: header.len() })
    }

    /// Whether this is the header this version writes (a journal may
    /// append to it).
    pub fn is_current(header: &csv::StringRecord) -> bool {
        header.iter().eq(self::header().iter().map(|s| s.as_str()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_record_reads_back_equal_by_header_name() {
        let job = crate::fixtures::unit_square_job("j", "c", vec![Method::Ceiling]);
        let mut r = RunRow::template(&job, &job.methods[0], 0);
        r.cost = 1.25;
        r.reason = "a, \"quoted\" reason".into();
        let h = csv::StringRecord::from(header());
        let s = Schema::of(&h, "f").unwrap();
        let back = s.parse(&csv::StringRecord::from(r.record()), "f line 2").unwrap();
        assert_eq!(back.settings, r.settings);
        assert_eq!(back.record(), r.record());
        assert_eq!(back.setting("k_cap"), crate::job::CeilingParams::DEFAULT.k_cap);
        assert!(back.setting("grid").is_nan());
    }

    #[test]
    fn columns_are_found_by_name_in_any_order_and_unknown_ones_are_ignored() {
        let job = crate::fixtures::unit_square_job("j", "c", vec![Method::Offline]);
        let r = RunRow::template(&job, &job.methods[0], 0);
        let (mut h, mut rec) = (header(), r.record());
        // Swap two columns and add a foreign one before `_end`.
        h.swap(0, 3);
        rec.swap(0, 3);
        h.insert(h.len() - 1, "from_the_future".into());
        rec.insert(rec.len() - 1, "7".into());
        let s = Schema::of(&csv::StringRecord::from(h), "f").unwrap();
        let back = s.parse(&csv::StringRecord::from(rec), "f").unwrap();
        assert_eq!(back.record(), r.record());
        assert_eq!(back.setting("grid"), 15.0);
    }

    #[test]
    fn a_torn_line_and_a_foreign_header_are_refused() {
        let h = csv::StringRecord::from(header());
        let s = Schema::of(&h, "f").unwrap();
        let job = crate::fixtures::unit_square_job("j", "c", vec![Method::RrtStar]);
        let mut rec = RunRow::template(&job, &job.methods[0], 0).record();
        rec.truncate(rec.len() - 3);
        assert!(s.parse(&csv::StringRecord::from(rec), "f").unwrap_err().problem.contains("torn"));
        let e = Schema::of(&csv::StringRecord::from(vec!["a", "b", "_end"]), "f").unwrap_err();
        assert!(e.problem.contains("no `job` column"), "{e}");
    }
}
