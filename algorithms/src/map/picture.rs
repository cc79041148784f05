//! The picture of the harmonic map that `map_<workspace>.svg` draws: a grid
//! over the workspace pushed through q into the unit disk, and the
//! punctures (DESIGN.md sections 2-3). The worker that built the map
//! computes it and sends it with its result; the journal writes it into
//! the output folder (`map/`), and the figure is drawn from there, so the
//! report reads only the folder and never rebuilds a map (issue 18).

use super::harmonic_map::{HarmonicMap, Vector2};
use hapf_proto::job::{Job, MapPicture};
use hapf_proto::workspace::Workspace;

/// Grid lines per direction, plus one: the lines are at k/16 of the
/// bounding box, k = 1..15.
pub const GRID_DIVISIONS: usize = 16;

/// Samples a line: the SVG backend rounds to whole pixels, so steps of a
/// pixel or two would show as jitter; 60 steps a line is smooth.
pub const LINE_STEPS: usize = 60;

/// Samples closer than this to an obstacle or the boundary [m] end a run:
/// q is only defined in the open free space.
pub const MIN_CLEARANCE: f64 = 1e-3;

/// The grid lines x = const and y = const at k/[`GRID_DIVISIONS`] of W's
/// bounding box, each split into runs of at least two samples with
/// clearance above [`MIN_CLEARANCE`], every sample with its image q(p), and
/// the punctures q(obstacle k).
pub fn picture(ws: &Workspace, map: &HarmonicMap) -> MapPicture {
    let b = ws.bbox();
    let mut lines = Vec::new();
    for k in 1..GRID_DIVISIONS {
        for vertical in [true, false] {
            let f = k as f64 / GRID_DIVISIONS as f64;
            let mut run: Vec<[f64; 4]> = Vec::new();
            for s in 0..=LINE_STEPS {
                let g = s as f64 / LINE_STEPS as f64;
                let p = if vertical {
                    [b[0] + f * (b[2] - b[0]), b[1] + g * (b[3] - b[1])]
                } else {
                    [b[0] + g * (b[2] - b[0]), b[1] + f * (b[3] - b[1])]
                };
                if ws.clearance(p) > MIN_CLEARANCE {
                    let q = map.q(Vector2::new(p[0], p[1]));
                    run.push([p[0], p[1], q.x, q.y]);
                } else if run.len() > 1 {
                    lines.push((vertical, std::mem::take(&mut run)));
                } else {
                    run.clear();
                }
            }
            if run.len() > 1 {
                lines.push((vertical, run));
            }
        }
    }
    MapPicture { lines, punctures: map.punctures().iter().map(|q| [q.x, q.y]).collect() }
}

/// The picture of `job`'s map, when the job builds one
/// ([`MapPicture::comes_with`]) and the build succeeded. The map is the one
/// the job used (`HarmonicMap::shared` keeps it), so nothing is rebuilt.
pub fn of_job(job: &Job) -> Option<MapPicture> {
    if !MapPicture::comes_with(job) {
        return None;
    }
    let map = HarmonicMap::shared(&job.workspace, &job.map).ok()?;
    Some(picture(&job.workspace, &map))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_sample_is_free_and_its_image_lies_in_the_unit_disk() {
        let ws = hapf_proto::fixtures::thesis_workspace();
        let map = HarmonicMap::build(&ws, &hapf_proto::job::MapParams::uniform(200)).unwrap();
        let pic = picture(&ws, &map);
        assert_eq!(pic.punctures.len(), ws.obstacles.len());
        assert!(pic.lines.iter().any(|l| l.0) && pic.lines.iter().any(|l| !l.0), "both directions");
        let samples: usize = pic.lines.iter().map(|l| l.1.len()).sum();
        assert!(samples > (GRID_DIVISIONS - 1) * LINE_STEPS, "{samples} samples");
        for (_, run) in &pic.lines {
            assert!(run.len() >= 2);
            for s in run {
                assert!(ws.clearance([s[0], s[1]]) > MIN_CLEARANCE);
                assert!(s[2].hypot(s[3]) < 1.0, "q({}, {}) = ({}, {})", s[0], s[1], s[2], s[3]);
                assert_eq!([s[2], s[3]], { let q = map.q(Vector2::new(s[0], s[1])); [q.x, q.y] });
            }
        }
    }
}
