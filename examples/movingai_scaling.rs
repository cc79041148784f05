//! Issue 30 (MovingAI at scale): generates a 512 x 512 MovingAI map and
//! 1,000 scenarios (deterministic, seeded; no downloaded maps), imports
//! them with `coordinator import movingai`'s library function, then builds
//! the visibility graph once and answers every query exactly.
//!
//!     cargo run --release --example movingai_scaling -- [KIND] [SIDE] [QUERIES] [DIR]
//!
//! KIND is `blocks` (random rectangles of 1-6 cells, a fifth of the map,
//! the default), `rooms` (32-cell rooms, 1-cell walls with doors) or
//! `random` (single cells blocked at 10 %, like MovingAI's random512-10);
//! SIDE defaults to 512, QUERIES to 1000, DIR to /tmp/movingai_scaling.
//! The files are left in DIR (DIR/KIND.map, DIR/KIND.scen) for timing the
//! binary: `coordinator import movingai DIR/KIND.map --scen DIR/KIND.scen --out OUT`.

use hapf_algorithms::baselines::visibility::VisibilityGraph;
use hapf_proto::sweep::Sweep;
use std::path::PathBuf;
use std::time::Instant;

#[path = "../tests/common/splitmix.rs"]
mod splitmix;
use splitmix::Rng;

/// Row-major blocked cells of a `side` x `side` map of the given kind.
fn generate(kind: &str, side: usize, seed: u64) -> Vec<bool> {
    let mut rng = Rng(seed);
    let mut b = vec![false; side * side];
    match kind {
        "blocks" => {
            let mut filled = 0;
            while filled < side * side / 5 {
                let (w, h) = (1 + rng.below(6), 1 + rng.below(6));
                let (x, y) = (rng.below(side - w + 1), rng.below(side - h + 1));
                for r in y..y + h {
                    for c in x..x + w {
                        filled += !b[r * side + c] as usize;
                        b[r * side + c] = true;
                    }
                }
            }
        }
        "rooms" => {
            let room = 32;
            for r in 0..side {
                for c in 0..side {
                    if r % room == room - 1 || c % room == room - 1 {
                        b[r * side + c] = true;
                    }
                }
            }
            // Each wall between two rooms gets one or two doors of 2-6 cells.
            for k in 0..side / room {
                for l in 0..side / room {
                    for vertical in [false, true] {
                        for _ in 0..1 + rng.below(2) {
                            let (len, at) = (2 + rng.below(5), rng.below(room - 8));
                            for i in at..at + len {
                                let (r, c) = if vertical { (k * room + i, l * room + room - 1) } else { (k * room + room - 1, l * room + i) };
                                if r < side && c < side {
                                    b[r * side + c] = false;
                                }
                            }
                        }
                    }
                }
            }
        }
        "random" => {
            for x in b.iter_mut() {
                *x = rng.below(10) == 0;
            }
        }
        _ => panic!("unknown kind `{kind}`: blocks, rooms or random"),
    }
    b
}

/// The largest 4-connected free component's cells.
fn largest_component(b: &[bool], side: usize) -> Vec<usize> {
    let mut label = vec![usize::MAX; b.len()];
    let mut best: Vec<usize> = Vec::new();
    for first in 0..b.len() {
        if b[first] || label[first] != usize::MAX {
            continue;
        }
        let mut cells = vec![first];
        label[first] = first;
        let mut i = 0;
        while i < cells.len() {
            let k = cells[i];
            i += 1;
            let (c, r) = (k % side, k / side);
            for (ok, j) in [(c > 0, k.wrapping_sub(1)), (c + 1 < side, k + 1), (r > 0, k.wrapping_sub(side)), (r + 1 < side, k + side)] {
                if ok && !b[j] && label[j] == usize::MAX {
                    label[j] = first;
                    cells.push(j);
                }
            }
        }
        if cells.len() > best.len() {
            best = cells;
        }
    }
    best
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let kind = args.first().map_or("blocks", String::as_str);
    let side: usize = args.get(1).map_or(512, |s| s.parse().expect("SIDE"));
    let queries: usize = args.get(2).map_or(1000, |s| s.parse().expect("QUERIES"));
    let dir = PathBuf::from(args.get(3).map_or("/tmp/movingai_scaling", String::as_str));
    std::fs::create_dir_all(&dir).unwrap();

    let b = generate(kind, side, 30);
    let mut map = format!("type octile\nheight {side}\nwidth {side}\nmap\n");
    for r in 0..side {
        map.extend((0..side).map(|c| if b[r * side + c] { '@' } else { '.' }));
        map.push('\n');
    }
    let comp = largest_component(&b, side);
    let mut rng = Rng(31);
    // The octile distance ignoring obstacles stands in for MovingAI's
    // optimal length (the importer only carries it into a comment).
    let mut scen = String::from("version 1\n");
    for i in 0..queries {
        let (s, t) = (comp[rng.below(comp.len())], comp[rng.below(comp.len())]);
        let (dx, dy) = ((s % side).abs_diff(t % side) as f64, (s / side).abs_diff(t / side) as f64);
        let octile = dx.max(dy) + (2f64.sqrt() - 1.0) * dx.min(dy);
        scen.push_str(&format!("{}\t{kind}.map\t{side}\t{side}\t{}\t{}\t{}\t{}\t{octile:.8}\n", i / 10, s % side, s / side, t % side, t / side));
    }
    let (mfile, sfile) = (dir.join(format!("{kind}.map")), dir.join(format!("{kind}.scen")));
    std::fs::write(&mfile, map).unwrap();
    std::fs::write(&sfile, scen).unwrap();
    let blocked = b.iter().filter(|x| **x).count();
    println!("{kind} {side}x{side}: {blocked} blocked cells ({:.1} %), largest free component {} cells, {queries} queries", 100.0 * blocked as f64 / b.len() as f64, comp.len());

    let out = dir.join(format!("{kind}_import"));
    let _ = std::fs::remove_dir_all(&out);
    let t = Instant::now();
    let folders = hapf_coordinator::import::movingai::import(&mfile, Some(&sfile), &out, 1.0).unwrap();
    println!("import (library, parse + trace + write + Sweep::load): {:.3} s, {} folder(s)", t.elapsed().as_secs_f64(), folders.len());
    let t = Instant::now();
    let sweep = Sweep::load(&folders[0].join("sweep.toml")).unwrap();
    let load = t.elapsed().as_secs_f64();
    let ws = &sweep.workspace;
    let vertices: usize = ws.boundary.len()
        + ws.obstacles.iter().map(|o| if let hapf_proto::workspace::Obstacle::Polygon { vertices } = o { vertices.len() } else { 0 }).sum::<usize>();
    println!("Sweep::load: {load:.3} s; workspace: {} obstacles, {vertices} polygon vertices (boundary {})", ws.obstacles.len(), ws.boundary.len());

    let t = Instant::now();
    let graph = VisibilityGraph::build(ws).unwrap();
    let build = t.elapsed().as_secs_f64();
    let (nodes, edges) = graph.size();
    println!("build: {build:.3} s, {nodes} nodes, {edges} directed edges");
    let t = Instant::now();
    let mut total = 0.0;
    for q in &sweep.queries {
        total += graph.shortest(ws, q.start, q.goal).unwrap().expect("a path").length;
    }
    let solve = t.elapsed().as_secs_f64();
    println!(
        "{} queries: {solve:.3} s ({:.2} ms each, mean length {:.2} m); build + queries {:.3} s",
        sweep.queries.len(),
        1e3 * solve / sweep.queries.len() as f64,
        total / sweep.queries.len() as f64,
        build + solve
    );
}
