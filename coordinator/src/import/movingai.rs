//! `coordinator import movingai MAP [--scen SCEN] --out DIR [--resolution R]`:
//! a grid map of the MovingAI benchmarks (Sturtevant, "Benchmarks for
//! Grid-Based Pathfinding", movingai.com) and optionally its scenarios, as
//! hapf workspaces and sweeps (one pair for each free region planned in:
//! [`super::occupancy`]).
//!
//! The formats:
//! - `.map`: the header lines `type octile`, `height H`, `width W` and
//!   `map`, then H rows of W characters. `.`, `G` and `S` are free; `@`,
//!   `O`, `T` and `W` are blocked (water is blocked here, as for a ground
//!   robot). Cell (c, r), column c, row r counted from the top, both
//!   0-based, is the square [c, c+1] x [H - r - 1, H - r], times R (1 m by
//!   default), the map's lower-left corner at the origin.
//! - `.scen`: the line `version 1` (or `version 1.0`), then one scenario a
//!   line, 9 fields separated by tabs or spaces: `bucket map width height
//!   sx sy gx gy optimal_length`. (x, y) is a cell's column and row; the
//!   query runs between the cells' centres ((x + 0.5)·R, (H - y - 0.5)·R).
//!   The width and height must be the map's, both cells free and in the
//!   same free region; `optimal_length` (MovingAI's octile distance, in
//!   cells) goes into the sweep as a comment.
//!
//! Without a scenario file the sweep has no queries: it draws random starts
//! in the largest free region ([`super::occupancy::render`]). Every error
//! names the file, the line and the field (and the column for a map
//! character); nothing is written then.

use super::occupancy::{self, Grid, GridQuery};
use super::{lines, name_of, number, read, whole};
use hapf_proto::InputError;
use std::path::{Path, PathBuf};

/// The default cell size [m].
pub const DEFAULT_RESOLUTION: f64 = 1.0;

/// Whether a map character is blocked; `None` for a character that is no terrain.
fn blocked(ch: char) -> Option<bool> {
    match ch {
        '.' | 'G' | 'S' => Some(false),
        '@' | 'O' | 'T' | 'W' => Some(true),
        _ => None,
    }
}

/// Parses a `.map` file's text (`file` names it) into a grid of cells of size `r`.
pub fn parse_map(text: &str, file: &str, r: f64) -> Result<Grid, InputError> {
    let header = "a MovingAI map begins with the lines `type octile`, `height H`, `width W` and `map`";
    let mut rows = text.lines().enumerate().map(|(i, l)| (i + 1, l.trim_end_matches('\r')));
    let (mut height, mut width, mut typed) = (None, None, false);
    let map_line = loop {
        let Some((n, l)) = rows.next() else {
            return Err(InputError::new(file, "", format!("ends before its `map` line: {header}")));
        };
        let f: Vec<&str> = l.split_whitespace().collect();
        match f.as_slice() {
            [] => continue,
            ["type", "octile"] => typed = true,
            ["type", t] => return Err(InputError::new(file, format!("line {n}: type"), format!("`{t}`: only `octile` maps are supported"))),
            ["height", h] => height = Some(whole(file, n, "height", h)?),
            ["width", w] => width = Some(whole(file, n, "width", w)?),
            ["map"] => {
                let missing: Vec<&str> = [("type", typed), ("height", height.is_some()), ("width", width.is_some())].iter().filter(|x| !x.1).map(|x| x.0).collect();
                if !missing.is_empty() {
                    return Err(InputError::new(file, format!("line {n}"), format!("`map` comes before `{}`: {header}", missing.join("`, `"))));
                }
                break n;
            }
            _ => return Err(InputError::new(file, format!("line {n}"), format!("`{l}` is not a header line: {header}"))),
        }
    };
    let (h, w) = (height.unwrap() as usize, width.unwrap() as usize);
    if h == 0 || w == 0 {
        return Err(InputError::new(file, "", format!("has a {w} x {h} grid: the width and the height must be at least 1")));
    }
    // Not preallocated from the header: its sizes are the user's, and the
    // rows read bound the grid (a `height 99999999999` used to abort here).
    let mut cells = Vec::new();
    let mut last = map_line;
    for (row, (n, l)) in rows.by_ref().take(h).enumerate() {
        last = n;
        let len = l.chars().count();
        if len != w {
            return Err(InputError::new(file, format!("line {n}"), format!("row {row} has {len} characters, expected the width {w}")));
        }
        for (c, ch) in l.chars().enumerate() {
            let b = blocked(ch).ok_or_else(|| {
                InputError::new(
                    file,
                    format!("line {n}, column {}", c + 1),
                    format!("`{ch}` (cell x = {c}, y = {row}) is no MovingAI terrain: free are `.`, `G`, `S`; blocked `@`, `O`, `T`, `W`"),
                )
            })?;
            cells.push(b);
        }
    }
    if cells.len() < w.saturating_mul(h) {
        let rows_read = cells.len() / w;
        return Err(InputError::new(file, format!("line {}", last + 1), format!("the file ends after {rows_read} rows, expected the height {h}")));
    }
    if let Some((n, _)) = rows.find(|(_, l)| !l.trim().is_empty()) {
        return Err(InputError::new(file, format!("line {n}"), format!("is more than the height {h} rows")));
    }
    Ok(Grid { width: w, height: h, blocked: cells, resolution: r, origin: [0.0, 0.0] })
}

/// Parses a `.scen` file's text (`file` names it) for `grid`, whose map is `map_file`.
pub fn parse_scen(text: &str, file: &str, grid: &Grid, map_file: &str) -> Result<Vec<GridQuery>, InputError> {
    let mut it = lines(text);
    match it.next() {
        Some((_, f)) if f == ["version", "1"] || f == ["version", "1.0"] => {}
        Some((n, _)) => return Err(InputError::new(file, format!("line {n}"), "a MovingAI scenario file begins with the line `version 1`")),
        None => return Err(InputError::new(file, "", "is empty; a MovingAI scenario file begins with the line `version 1`")),
    }
    let (w, h) = (grid.width, grid.height);
    let mut out = Vec::new();
    for (n, f) in it {
        if f.len() != 9 {
            return Err(InputError::new(file, format!("line {n}"), format!("has {} fields, expected 9: `bucket map width height sx sy gx gy optimal_length`", f.len())));
        }
        whole(file, n, "bucket", f[0])?;
        let (sw, sh) = (whole(file, n, "width", f[2])?, whole(file, n, "height", f[3])?);
        if (sw, sh) != (w as u64, h as u64) {
            let field = if sw != w as u64 { "width" } else { "height" };
            return Err(InputError::new(
                file,
                format!("line {n}: {field}"),
                format!("a scenario for another map: its map `{}` is {sw} x {sh}, {map_file} is {w} x {h}", f[1]),
            ));
        }
        let cell = |what: &str, fx: usize| -> Result<(usize, usize), InputError> {
            let names = if what == "start" { ["sx", "sy"] } else { ["gx", "gy"] };
            let (x, y) = (whole(file, n, names[0], f[fx])?, whole(file, n, names[1], f[fx + 1])?);
            if x >= w as u64 || y >= h as u64 {
                let field = if x >= w as u64 { names[0] } else { names[1] };
                return Err(InputError::new(file, format!("line {n}: {field}"), format!("the {what} cell ({x}, {y}) is off the map: x must be below {w}, y below {h}")));
            }
            let c = (x as usize, y as usize);
            if grid.is_blocked(c) {
                return Err(InputError::new(file, format!("line {n}: {}", names[0]), format!("the {what} cell ({x}, {y}) is blocked in {map_file}")));
            }
            Ok(c)
        };
        let (start, goal) = (cell("start", 4)?, cell("goal", 6)?);
        number(file, n, "optimal_length", f[8])?;
        out.push(GridQuery { start, goal, line: n, note: format!("scen line {n}, bucket {}, MovingAI optimal length {} cells (octile)", f[0], f[8]) });
    }
    if out.is_empty() {
        return Err(InputError::new(file, "", "holds no scenario after its `version 1` line"));
    }
    Ok(out)
}

/// The command: reads the map (and the scenarios), writes DIR and returns
/// the folders written (DIR itself, or one DIR/<name>_c<k> a free region).
pub fn import(map: &Path, scen: Option<&Path>, out: &Path, r: f64) -> Result<Vec<PathBuf>, hapf_proto::Error> {
    if !(r.is_finite() && r > 0.0) {
        return Err(InputError::new("command line", "--resolution", format!("must be a cell size > 0 in metres, got {r}")).into());
    }
    let mfile = map.display().to_string();
    let grid = parse_map(&read(map)?, &mfile, r)?;
    let (queries, sfile) = match scen {
        Some(s) => {
            let sfile = s.display().to_string();
            (parse_scen(&read(s)?, &sfile, &grid, &mfile)?, sfile)
        }
        None => (Vec::new(), mfile.clone()),
    };
    let mut from = format!("# Imported by `coordinator import movingai` (a MovingAI grid map, cells of {r} m) from\n#   {mfile}\n");
    if scen.is_some() {
        from.push_str(&format!("#   {sfile}\n"));
    }
    let parts = occupancy::render(&grid, &queries, &sfile, &name_of(out), &from)?;
    super::write_folders(out, &parts)?;
    Ok(parts.iter().map(|(sub, _)| out.join(sub)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    const MAP: &str = "type octile\nheight 3\nwidth 4\nmap\n..@.\nG.TS\n....\n";

    #[test]
    fn the_map_reads_and_bad_maps_name_line_and_column() {
        let g = parse_map(MAP, "m.map", 2.0).unwrap();
        assert_eq!((g.width, g.height), (4, 3));
        assert_eq!(g.blocked, [false, false, true, false, false, false, true, false, false, false, false, false]);
        for (text, want) in [
            ("type octile\nheight 2\nwidth 2\nmap\n..\n.x\n", "m.map: line 6, column 2: `x` (cell x = 1, y = 1) is no MovingAI terrain"),
            ("type octile\nheight 2\nwidth 2\nmap\n..\n...\n", "m.map: line 6: row 1 has 3 characters, expected the width 2"),
            ("type octile\nheight 3\nwidth 2\nmap\n..\n..\n", "m.map: line 7: the file ends after 2 rows, expected the height 3"),
            ("type octile\nheight 1\nwidth 2\nmap\n..\n..\n", "m.map: line 6: is more than the height 1 rows"),
            ("type octile\nwidth 2\nmap\n..\n", "m.map: line 3: `map` comes before `height`"),
            ("type hex\n", "m.map: line 1: type: `hex`: only `octile`"),
            ("type octile\nheight two\n", "m.map: line 2: height: `two` is not a whole number"),
        ] {
            let e = parse_map(text, "m.map", 1.0).unwrap_err().to_string();
            assert!(e.contains(want), "{text:?}: {e}");
        }
    }

    #[test]
    fn scenarios_are_cell_centres_and_bad_ones_name_line_and_field() {
        let g = parse_map(MAP, "m.map", 2.0).unwrap();
        let q = parse_scen("version 1\n0\tm.map\t4\t3\t0\t0\t3\t2\t3.41421356\n", "s.scen", &g, "m.map").unwrap();
        assert_eq!((q[0].start, q[0].goal, q[0].line), ((0, 0), (3, 2), 2));
        // (x + 0.5)·R, (H - y - 0.5)·R.
        assert_eq!((g.centre(q[0].start), g.centre(q[0].goal)), ([1.0, 5.0], [7.0, 1.0]));
        for (text, want) in [
            ("version 1\n0 m.map 4 3 0 0 3 2\n", "s.scen: line 2: has 8 fields, expected 9"),
            ("version 1\n0 m.map 5 3 0 0 3 2 1\n", "s.scen: line 2: width: a scenario for another map: its map `m.map` is 5 x 3, m.map is 4 x 3"),
            ("version 1\n0 m.map 4 3 0 0 2 0 1\n", "s.scen: line 2: gx: the goal cell (2, 0) is blocked in m.map"),
            ("version 1\n0 m.map 4 3 0 3 1 0 1\n", "s.scen: line 2: sy: the start cell (0, 3) is off the map"),
            ("version 2\n", "s.scen: line 1: a MovingAI scenario file begins with the line `version 1`"),
            ("version 1\n", "holds no scenario"),
        ] {
            let e = parse_scen(text, "s.scen", &g, "m.map").unwrap_err().to_string();
            assert!(e.contains(want), "{text:?}: {e}");
        }
    }
}
