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
