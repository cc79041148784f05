//! Errors in user input: a file, a field in it, and what is wrong; and
//! [`Error`], the one error a command stops with: bad input (exit 2) or a
//! failure while running (exit 1).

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

/// Why a command (`plan`, `run`, `merge`, `probe`, the reports, opening the
/// journal) stopped. There are exactly two kinds, because the exit status
/// is all a script or a scheduler sees (ARCHITECTURE.md, invariants):
/// - [`Error::Input`]: bad input, exit status 2; nothing on disk was
///   changed, so the user fixes the file and runs again;
/// - [`Error::Runtime`]: a failure while running, exit status 1: a write
///   that failed (the message names the path), IPC, workers that cannot
///   start, a signal. What was journalled stays, so `--resume` continues.
///
/// It lives beside [`InputError`] so that every crate that reports an input
/// error can also return it; its messages are the user's, shown as they are
/// after `error: `.
#[derive(Debug)]
pub enum Error {
    Input(InputError),
    Runtime(String),
}

impl Error {
    /// The exit status: 2 for bad input, 1 for a failure while running.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Input(_) => 2,
            Error::Runtime(_) => 1,
        }
    }

    /// A failed write of `path`: `PATH: cannot write: ERROR`.
    pub fn write(path: &std::path::Path, error: impl fmt::Display) -> Error {
        Error::Runtime(format!("{}: cannot write: {error}", path.display()))
    }

    /// A failure while running, `WHAT: ERROR`, as a `map_err` argument.
    pub fn runtime<E: fmt::Display>(what: impl fmt::Display) -> impl FnOnce(E) -> Error {
        move |e| Error::Runtime(format!("{what}: {e}"))
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Input(e) => write!(f, "{e}"),
            Error::Runtime(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for Error {}

impl From<InputError> for Error {
    fn from(e: InputError) -> Self {
        Error::Input(e)
    }
}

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
