//! `flbbinn-astar8`: A* on the 8-connected grid (the `pathfinding` crate's `astar`), the
//! goal-directed search a user would run for an 8-connected optimal path: octile
//! heuristic, stops at the goal, no corner cutting (a diagonal step needs both
//! orthogonal neighbours free), straight steps 1 and diagonal ones sqrt(2) (in integer
//! micro-cells, so the heuristic is the exact octile distance of the same costs).
//!
//! Protocol, as `flbbinn-polyanya`'s: first line `{"width": W, "height": H, "blocked":
//! [indices j * W + i]}`, answered `{"build_s": t, "free": n}`; then each line `[sx, sy,
//! gx, gy]` (cells) is answered `{"path": [[i, j], ...], "time_s": t}` or `{"path": null,
//! "time_s": t}`, the time measured here around the search alone.

use std::io::BufRead;
use std::time::Instant;

use flbbinn_bench::{read_map, reply, serve, MapLine};
use pathfinding::prelude::astar;
use serde_json::json;

const STRAIGHT: u64 = 1_000_000;
const DIAGONAL: u64 = 1_414_214;

fn octile(a: (usize, usize), b: (usize, usize)) -> u64 {
    let dx = a.0.abs_diff(b.0) as u64;
    let dy = a.1.abs_diff(b.1) as u64;
    let (lo, hi) = (dx.min(dy), dx.max(dy));
    DIAGONAL * lo + STRAIGHT * (hi - lo)
}

fn main() {
    let stdin = std::io::stdin();
    let mut lines = stdin.lock().lines();
    let mut out = std::io::stdout().lock();
    let Some(Ok(first)) = lines.next() else { return };
    let t = Instant::now();
    let MapLine {
        width: w,
        height: h,
        blocked,
        ..
    } = read_map(&first);
    let free = |i: i64, j: i64| {
        i >= 0 && j >= 0 && (i as usize) < w && (j as usize) < h && !blocked[j as usize * w + i as usize]
    };
    let free_count = blocked.iter().filter(|b| !**b).count();
    reply(
        &mut out,
        &json!({"build_s": t.elapsed().as_secs_f64(), "free": free_count}),
    );
    serve(lines, &mut out, |q| {
        let (s, g) = ((q[0] as usize, q[1] as usize), (q[2] as usize, q[3] as usize));
        let t = Instant::now();
        let found = astar(
            &s,
            |&(i, j)| {
                let (i, j) = (i as i64, j as i64);
                let mut next = Vec::with_capacity(8);
                for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)] {
                    let (x, y) = (i + dx, j + dy);
                    if !free(x, y) || (dx != 0 && dy != 0 && !(free(x, j) && free(i, y))) {
                        continue;
                    }
                    next.push((
                        (x as usize, y as usize),
                        if dx != 0 && dy != 0 { DIAGONAL } else { STRAIGHT },
                    ));
                }
                next
            },
            |&c| octile(c, g),
            |&c| c == g,
        );
        let dt = t.elapsed().as_secs_f64();
        match found {
            Some((path, _)) if free(s.0 as i64, s.1 as i64) => {
                json!({"path": path.iter().map(|&(i, j)| [i as f64, j as f64]).collect::<Vec<_>>(), "time_s": dt})
            }
            _ => json!({"path": null, "time_s": dt}),
        }
    });
}
