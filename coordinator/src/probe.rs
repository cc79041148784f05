//! `coordinator probe WORKSPACE.toml --points IN.csv [--punctures FILE]`:
//! the harmonic map seen from outside (DESIGN.md section 10, issue 2).
//!
//! For each input row `x,y` it writes `x,y,inside,qx,qy,j11,j12,j21,j22`,
//! where j is J_q (j12 = ∂q_x/∂y) and inside is 1 for points of the open
//! free space W; points outside W get inside = 0 and empty q and j columns.
//! The punctures go one per obstacle as `k,Qx,Qy` (k from 0, in file order)
//! to `err` or to the punctures file. Numbers are written in Rust's
//! shortest round-trip form, so the output is exact and the same on every
//! run.
//!
//! The map is built by the worker crate, which the coordinator does not
//! depend on (it holds the algorithms; issue 18): the root binary passes a
//! [`MapBuilder`] in (`coordinator/main.rs`).

use hapf_proto::job::MapParams;
use hapf_proto::workspace::Workspace;
use hapf_proto::InputError;
use std::io::Write;
use std::path::Path;

/// The harmonic map q: W -> unit disk as `probe` reads it.
pub trait ProbeMap {
    /// q(p) and J_q(p) as rows, `[[∂q_x/∂x, ∂q_x/∂y], [∂q_y/∂x, ∂q_y/∂y]]`,
    /// at a point p of the open free space W.
    fn eval(&self, p: [f64; 2]) -> ([f64; 2], [[f64; 2]; 2]);
    /// The punctures Q_k = q(obstacle k), in file order.
    fn punctures(&self) -> Vec<[f64; 2]>;
}

/// Builds the harmonic map of a workspace; an error is the build's message.
pub type MapBuilder = fn(&Workspace, &MapParams) -> Result<Box<dyn ProbeMap>, String>;

/// The CSV header of probe's output.
pub const HEADER: &str = "x,y,inside,qx,qy,j11,j12,j21,j22";

/// Runs the probe. Bad input (the workspace, a row of the points file, an
/// unwritable punctures file) is an [`InputError`] naming the file and the
/// line or field.
/// The map is built by `build` at `[map]`'s defaults ([`MapParams::DEFAULT`]).
pub fn probe(
    workspace_path: &Path,
    points_csv: &Path,
    punctures_out: Option<&Path>,
    build: MapBuilder,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<(), InputError> {
    let ws = Workspace::load(workspace_path)?;
    let points = read_points(points_csv)?;
    let map = build(&ws, &MapParams::DEFAULT).map_err(|e| InputError::new(workspace_path.display().to_string(), "", e))?;
    write_rows(&ws, map.as_ref(), &points, out).map_err(|e| write_error("stdout", &e))?;
    let punctures = puncture_lines(map.as_ref());
    match punctures_out {
        Some(path) => {
            let name = path.display().to_string();
            std::fs::write(path, punctures).map_err(|e| write_error(&name, &e))
        }
        None => err.write_all(punctures.as_bytes()).map_err(|e| write_error("stderr", &e)),
    }
}

fn write_error(file: &str, e: &std::io::Error) -> InputError {
    InputError::new(file, "", format!("cannot write: {e}"))
}

/// Reads `x,y` rows. Blank lines are skipped; the first line may be a
/// header (two fields, neither a number). Anything else that is not two
/// finite numbers is an error naming the file and the line.
pub fn read_points(path: &Path) -> Result<Vec<[f64; 2]>, InputError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| InputError::new(&file, "", format!("cannot read: {e}")))?;
    parse_points(&text, &file)
}

/// [`read_points`] on text already read; `file` names it in errors.
pub fn parse_points(text: &str, file: &str) -> Result<Vec<[f64; 2]>, InputError> {
    let mut points = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let field = format!("line {}", i + 1);
        let cols: Vec<&str> = line.split(',').map(str::trim).collect();
        if cols.len() != 2 {
            return Err(InputError::new(file, field, format!("expected 2 columns `x,y`, found {}", cols.len())));
        }
        let parsed: Vec<Option<f64>> = cols.iter().map(|c| c.parse::<f64>().ok()).collect();
        if i == 0 && parsed.iter().all(Option::is_none) {
            continue; // a header
        }
        let mut xy = [0.0; 2];
        for (k, (c, v)) in cols.iter().zip(parsed).enumerate() {
            match v {
                Some(v) if v.is_finite() => xy[k] = v,
                _ => {
                    let name = ["x", "y"][k];
                    return Err(InputError::new(file, field, format!("{name} = `{c}` is not a finite number")));
                }
            }
        }
        points.push(xy);
    }
    Ok(points)
}

fn write_rows(ws: &Workspace, map: &dyn ProbeMap, points: &[[f64; 2]], out: &mut dyn Write) -> std::io::Result<()> {
    let mut buf = String::with_capacity(64 * (points.len() + 1));
    buf.push_str(HEADER);
    buf.push('\n');
    for &[x, y] in points {
        if ws.is_free([x, y]) {
            let (q, j) = map.eval([x, y]);
            buf.push_str(&format!("{x},{y},1,{},{},{},{},{},{}\n", q[0], q[1], j[0][0], j[0][1], j[1][0], j[1][1]));
        } else {
            buf.push_str(&format!("{x},{y},0,,,,,,\n"));
        }
    }
    out.write_all(buf.as_bytes())?;
    out.flush()
}

/// One line `k,Qx,Qy` per obstacle.
fn puncture_lines(map: &dyn ProbeMap) -> String {
    map.punctures().iter().enumerate().map(|(k, q)| format!("{k},{},{}\n", q[0], q[1])).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_and_blank_lines_are_skipped() {
        let pts = parse_points("x,y\n1,2\n\n 3.5 , -4e-1 \r\n", "p.csv").unwrap();
        assert_eq!(pts, vec![[1.0, 2.0], [3.5, -0.4]]);
        assert_eq!(parse_points("0,0\n", "p.csv").unwrap(), vec![[0.0, 0.0]]);
    }

    #[test]
    fn bad_rows_name_the_file_and_the_line() {
        let e = parse_points("x,y\n1,2\n1,2,3\n", "p.csv").unwrap_err();
        assert_eq!((e.file.as_str(), e.field.as_str()), ("p.csv", "line 3"));
        assert!(e.problem.contains("2 columns"), "{e}");
        let e = parse_points("1,2\n1,abc\n", "p.csv").unwrap_err();
        assert_eq!(e.field, "line 2");
        assert!(e.problem.contains("`abc`"), "{e}");
        let e = parse_points("1,nan\n", "p.csv").unwrap_err();
        assert_eq!(e.field, "line 1");
        // A header is only allowed on the first line.
        let e = parse_points("1,2\nx,y\n", "p.csv").unwrap_err();
        assert_eq!(e.field, "line 2");
        let e = parse_points("5\n", "p.csv").unwrap_err();
        assert!(e.problem.contains("found 1"), "{e}");
    }
}
