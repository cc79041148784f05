//! Errors in user input: a file, a field in it, and what is wrong.

use std::fmt;

/// A problem with something the user gave us. It is shown as
/// `FILE: FIELD: PROBLEM` and makes the program exit with status 2.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InputError {
    /// The file (or command-line option) the problem is in.
    pub file: String,
    /// The field, as a path such as `[hapf].overlap` or `obstacle[2].radius`.
    /// Empty when the problem concerns the file as a whole.
    pub field: String,
    /// What is wrong, in words a user can act on.
    pub problem: String,
}

impl InputError {
    pub fn new(file: impl Into<String>, field: impl Into<String>, problem: impl Into<String>) -> Self {
        Self { file: file.into(), field: field.into(), problem: problem.into() }
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.field.is_empty() {
            write!(f, "{}: {}", self.file, self.problem)
        } else {
            write!(f, "{}: {}: {}", self.file, self.field, self.problem)
        }
    }
}

impl std::error::Error for InputError {}

/// Checks of user values; each failure is an [`InputError`] for `file`.
#[derive(Clone, Copy)]
pub struct Checker<'a> {
    pub file: &'a str,
}

impl Checker<'_> {
    pub fn err(&self, field: &str, problem: impl Into<String>) -> InputError {
        InputError::new(self.file, field, problem)
    }

    pub fn nonempty<T>(&self, field: &str, v: &[T]) -> Result<(), InputError> {
        if v.is_empty() {
            return Err(self.err(field, "must list at least one value"));
        }
        Ok(())
    }

    pub fn positive(&self, field: &str, x: f64) -> Result<f64, InputError> {
        if !x.is_finite() || x <= 0.0 {
            return Err(self.err(field, format!("must be a positive finite number, got {x}")));
        }
        Ok(x)
    }

    pub fn positives(&self, field: &str, v: &[f64]) -> Result<Vec<f64>, InputError> {
        self.nonempty(field, v)?;
        v.iter().map(|x| self.positive(field, *x)).collect()
    }

    pub fn count(&self, field: &str, x: i64) -> Result<usize, InputError> {
        if x <= 0 {
            return Err(self.err(field, format!("must be a positive whole number, got {x}")));
        }
        Ok(x as usize)
    }

    pub fn counts(&self, field: &str, v: &[i64]) -> Result<Vec<usize>, InputError> {
        self.nonempty(field, v)?;
        v.iter().map(|x| self.count(field, *x)).collect()
    }

    pub fn nonnegative(&self, field: &str, x: f64) -> Result<f64, InputError> {
        if !x.is_finite() || x < 0.0 {
            return Err(self.err(field, format!("must be a finite number >= 0, got {x}")));
        }
        Ok(x)
    }
}


/// Turns a `toml` parse error into an [`InputError`], keeping the line and
/// column and the key toml names.
pub fn from_toml(file: &str, err: &toml::de::Error) -> InputError {
    let msg = err.message().to_string();
    let place = match err.span() {
        Some(_) => {
            // toml's Display carries "TOML parse error at line L, column C".
            let full = err.to_string();
            full.lines().next().unwrap_or("").trim_start_matches("TOML parse error ").to_string()
        }
        None => String::new(),
    };
    InputError::new(file, place, msg)
}
