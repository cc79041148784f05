//! `coordinator import ros YAML --out DIR`: a ROS map_server map (the YAML
//! file and the PGM or PNG image it names) as a hapf workspace and a sweep
//! ([`super::occupancy`]).
//!
//! The YAML file is flat `key: value` lines (`#` starts a comment), read
//! here by hand so that each error names its line:
//! - `image`: the image's path, relative to the YAML file's folder;
//! - `resolution`: the cell size R [m], > 0;
//! - `origin: [x, y, yaw]`: where the image's lower-left pixel corner lies
//!   [m]; yaw must be 0 (hapf imports axis-aligned maps only);
//! - `negate` (0 or 1), `occupied_thresh` and `free_thresh`, with
//!   0 <= free_thresh < occupied_thresh <= 1;
//! - `mode` (optional): only `trinary`, the default, is supported.
//!
//! map_server's trinary rule, per pixel of value v (the mean of its colour
//! channels, alpha left out, in 0..=255): p = (255 - v)/255, or v/255 with
//! `negate: 1`; occupied if p > occupied_thresh, free if p < free_thresh,
//! unknown otherwise. Unknown cells are blocked. Pixel row 0 is the
//! image's top; the cell of pixel (c, r) of a W x H image is
//! [c, c+1] x [H - r - 1, H - r], times R, plus the origin.
//!
//! A map_server map has no queries: the sweep draws random starts in the
//! largest free region, towards the centre of its deepest cell.

use super::occupancy::{self, Grid};
use super::{name_of, read};
use hapf_proto::InputError;
use std::path::{Path, PathBuf};

/// The YAML file's keys, in map_server's order.
const KEYS: &[&str] = &["image", "mode", "resolution", "origin", "negate", "occupied_thresh", "free_thresh"];

/// The map's YAML description, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct MapYaml {
    /// As written, and its line.
    pub image: (String, usize),
    pub resolution: f64,
    pub origin: [f64; 2],
    pub negate: bool,
    pub occupied_thresh: f64,
    pub free_thresh: f64,
}

/// Parses the YAML text (`file` names it).
pub fn parse_yaml(text: &str, file: &str) -> Result<MapYaml, InputError> {
    // Each key's value and line.
    let mut seen: Vec<(&str, String, usize)> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let n = i + 1;
        let l = raw.split('#').next().unwrap_or("").trim();
        if l.is_empty() {
            continue;
        }
        let Some((key, value)) = l.split_once(':') else {
            return Err(InputError::new(file, format!("line {n}"), format!("`{l}` is not a `key: value` line")));
        };
        let key = key.trim();
        let Some(&key) = KEYS.iter().find(|k| **k == key) else {
            return Err(InputError::new(file, format!("line {n}"), format!("`{key}` is not a map_server key (those are {})", KEYS.join(", "))));
        };
        if let Some((_, _, m)) = seen.iter().find(|s| s.0 == key) {
            return Err(InputError::new(file, format!("line {n}: {key}"), format!("is given twice (line {m} first)")));
        }
        let v = value.trim();
        let v = v.strip_prefix('"').and_then(|v| v.strip_suffix('"')).or_else(|| v.strip_prefix('\'').and_then(|v| v.strip_suffix('\''))).unwrap_or(v);
        seen.push((key, v.to_string(), n));
    }
    let get = |key: &str| -> Result<(String, usize), InputError> {
        seen.iter()
            .find(|s| s.0 == key)
            .map(|s| (s.1.clone(), s.2))
            .ok_or_else(|| InputError::new(file, key, "is missing (a map_server YAML file gives image, resolution, origin, negate, occupied_thresh and free_thresh)"))
    };
    let num = |key: &str| -> Result<(f64, usize), InputError> {
        let (v, n) = get(key)?;
        match v.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok((x, n)),
            _ => Err(InputError::new(file, format!("line {n}: {key}"), format!("`{v}` is not a finite number"))),
        }
    };
    if let Ok((mode, n)) = get("mode") {
        if mode.as_str() != "trinary" {
            return Err(InputError::new(file, format!("line {n}: mode"), format!("`{mode}`: only `trinary` (the default) is supported")));
        }
    }
    let (image, image_line) = get("image")?;
    if image.is_empty() {
        return Err(InputError::new(file, format!("line {image_line}: image"), "is empty: give the image's path"));
    }
    let (resolution, n) = num("resolution")?;
    if resolution <= 0.0 {
        return Err(InputError::new(file, format!("line {n}: resolution"), format!("must be a cell size > 0 in metres, got {resolution}")));
    }
    let (origin, n) = get("origin")?;
    let bad_origin = || InputError::new(file, format!("line {n}: origin"), format!("`{origin}` is not `[x, y, yaw]` (three finite numbers)"));
    let inner = origin.strip_prefix('[').and_then(|o| o.strip_suffix(']')).ok_or_else(bad_origin)?;
    let o: Vec<f64> = inner.split(',').map(|s| s.trim().parse::<f64>().ok().filter(|x| x.is_finite())).collect::<Option<Vec<f64>>>().ok_or_else(bad_origin)?;
    if o.len() != 3 {
        return Err(bad_origin());
    }
    if o[2] != 0.0 {
        return Err(InputError::new(file, format!("line {n}: origin"), format!("yaw {} is not supported: hapf imports axis-aligned maps only (give yaw 0)", o[2])));
    }
    let (negate, n) = get("negate")?;
    let negate = match negate.as_str() {
        "0" => false,
        "1" => true,
        v => return Err(InputError::new(file, format!("line {n}: negate"), format!("`{v}` is neither 0 nor 1"))),
    };
    let (occ, occ_line) = num("occupied_thresh")?;
    let (free, free_line) = num("free_thresh")?;
    if !(0.0 <= free && free < occ && occ <= 1.0) {
        return Err(InputError::new(
            file,
            format!("line {free_line}: free_thresh"),
            format!("thresholds out of order: free_thresh {free} and occupied_thresh {occ} (line {occ_line}) need 0 <= free_thresh < occupied_thresh <= 1"),
        ));
    }
    Ok(MapYaml { image: (image, image_line), resolution, origin: [o[0], o[1]], negate, occupied_thresh: occ, free_thresh: free })
}

/// The grid of the image at `path` under `y`'s rule (`file` names the YAML file).
pub fn read_image(path: &Path, y: &MapYaml, file: &str) -> Result<Grid, InputError> {
    let err = |e: String| InputError::new(file, format!("line {}: image", y.image.1), format!("cannot read the image {}: {e}", path.display()));
    if path.is_dir() {
        return Err(err("is a folder".into()));
    }
    let img = image::ImageReader::open(path).map_err(|e| err(e.to_string()))?.with_guessed_format().map_err(|e| err(e.to_string()))?;
    let img = img.decode().map_err(|e| err(e.to_string()))?.to_rgb8();
    let (w, h) = (img.width() as usize, img.height() as usize);
    let blocked = img
        .pixels()
        .map(|p| {
            let v = (p.0[0] as u32 + p.0[1] as u32 + p.0[2] as u32) / 3;
            let p = if y.negate { v as f64 / 255.0 } else { (255 - v) as f64 / 255.0 };
            // Occupied (p > occupied_thresh) and unknown are both blocked.
            !(p < y.free_thresh)
        })
        .collect();
    Ok(Grid { width: w, height: h, blocked, resolution: y.resolution, origin: y.origin })
}

/// The command: reads the YAML file and its image, writes DIR and returns
/// the folder written.
pub fn import(yaml: &Path, out: &Path) -> Result<Vec<PathBuf>, hapf_proto::Error> {
    let file = yaml.display().to_string();
    let y = parse_yaml(&read(yaml)?, &file)?;
    let image = yaml.parent().unwrap_or(Path::new("")).join(&y.image.0);
    let grid = read_image(&image, &y, &file)?;
    let from = format!(
        "# Imported by `coordinator import ros` (a ROS map_server map: trinary, unknown cells blocked, cells of {} m) from\n#   {file}\n#   {}\n",
        y.resolution,
        image.display()
    );
    let parts = occupancy::render(&grid, &[], &file, &name_of(out), &from)?;
    super::write_folders(out, &parts)?;
    Ok(parts.iter().map(|(sub, _)| out.join(sub)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    const YAML: &str = "image: map.pgm\nresolution: 0.05  # metres\norigin: [-1.0, 2.5, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";

    #[test]
    fn the_yaml_reads_and_bad_fields_name_their_line() {
        let y = parse_yaml(YAML, "m.yaml").unwrap();
        assert_eq!((y.image.0.as_str(), y.resolution, y.origin, y.negate, y.occupied_thresh, y.free_thresh), ("map.pgm", 0.05, [-1.0, 2.5], false, 0.65, 0.196));
        for (from, to, want) in [
            ("resolution: 0.05  # metres\n", "", "m.yaml: resolution: is missing"),
            ("free_thresh: 0.196", "free_thresh: 0.7", "m.yaml: line 6: free_thresh: thresholds out of order"),
            ("0.0]", "0.5]", "m.yaml: line 3: origin: yaw 0.5 is not supported"),
            ("[-1.0, 2.5, 0.0]", "[-1.0, 2.5]", "m.yaml: line 3: origin: `[-1.0, 2.5]` is not `[x, y, yaw]`"),
            ("negate: 0", "negate: 2", "m.yaml: line 4: negate: `2` is neither 0 nor 1"),
            ("image: map.pgm", "image: map.pgm\nmode: scale", "m.yaml: line 2: mode: `scale`: only `trinary`"),
            ("image: map.pgm", "imag: map.pgm", "m.yaml: line 1: `imag` is not a map_server key"),
        ] {
            let text = YAML.replace(from, to);
            let e = parse_yaml(&text, "m.yaml").unwrap_err().to_string();
            assert!(e.contains(want), "{text:?}: {e}");
        }
    }

    #[test]
    fn pixels_follow_map_servers_trinary_rule() {
        let dir = std::env::temp_dir().join(format!("hapf-ros-unit-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // 3 x 2: white, black, mid grey / 230, 100, 20 (p = 0.098, 0.608, 0.922).
        std::fs::write(dir.join("m.pgm"), b"P5\n3 2\n255\n\xff\x00\x80\xe6\x64\x14").unwrap();
        let y = parse_yaml(&YAML.replace("map.pgm", "m.pgm"), "m.yaml").unwrap();
        let g = read_image(&dir.join("m.pgm"), &y, "m.yaml").unwrap();
        assert_eq!((g.width, g.height), (3, 2));
        assert_eq!(g.blocked, [false, true, true, false, true, true]);
        // Negated, p = v/255: 255, 230 occupied; 128, 100 unknown (blocked); 0, 20 free.
        let n = MapYaml { negate: true, ..y.clone() };
        assert_eq!(read_image(&dir.join("m.pgm"), &n, "m.yaml").unwrap().blocked, [true, false, true, true, true, false]);
        // Pixel (0, 1) is the bottom-left cell: its centre is the origin plus half a cell.
        assert_eq!(g.centre((0, 1)), [-1.0 + 0.025, 2.5 + 0.025]);
        let e = read_image(&dir.join("none.png"), &y, "m.yaml").unwrap_err().to_string();
        assert!(e.contains("m.yaml: line 1: image: cannot read the image") && e.contains("none.png"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
