//! `flbbinn-polyanya`: Polyanya (Cui, Harabor & Grastien 2017; the `polyanya` crate) as a
//! peer of `flbbinn bench`, kept out of the core so that nothing else depends on it.
//!
//! Protocol, one JSON value a line. First line: `{"width": W, "height": H, "blocked":
//! [indices j * W + i], "margin": m}`; the navigation mesh is then built from the free
//! space: the map's rectangle with every maximal run of blocked cells in a row as a
//! rectangular obstacle, grown by `margin` cells (so that optimal paths, which bend at
//! obstacle corners, keep off the blocked squares they would otherwise touch), by a
//! constrained Delaunay triangulation with merged polygons, baked. Answer: `{"build_s":
//! t, "polygons": n}`. Then each line `[sx, sy, gx, gy]` (cells; the centre of cell
//! (i, j) is (i, j) in the answer's frame) is answered `{"path": [[x, y], ...],
//! "time_s": t}` or `{"path": null, "time_s": t}`.

use std::io::BufRead;
use std::time::Instant;

use flbbinn_bench::{read_map, reply, serve, MapLine};
use glam::{vec2, Vec2};
use polyanya::Triangulation;
use serde_json::json;

fn main() {
    let stdin = std::io::stdin();
    let mut lines = stdin.lock().lines();
    let mut out = std::io::stdout().lock();
    let Some(Ok(first)) = lines.next() else { return };
    let MapLine {
        width: w,
        height: h,
        blocked,
        spec,
    } = read_map(&first);
    let margin = spec["margin"].as_f64().unwrap_or(0.01) as f32;
    let t = Instant::now();
    // the mesh's frame: cell (i, j) spans [i, i + 1] x [j, j + 1]
    let mut tri = Triangulation::from_outer_edges(&[
        vec2(0.0, 0.0),
        vec2(w as f32, 0.0),
        vec2(w as f32, h as f32),
        vec2(0.0, h as f32),
    ]);
    let mut obstacles: Vec<Vec<Vec2>> = Vec::new();
    for j in 0..h {
        let mut i = 0;
        while i < w {
            if !blocked[j * w + i] {
                i += 1;
                continue;
            }
            let start = i;
            while i < w && blocked[j * w + i] {
                i += 1;
            }
            let (x0, x1) = (start as f32 - margin, i as f32 + margin);
            let (y0, y1) = (j as f32 - margin, (j + 1) as f32 + margin);
            obstacles.push(vec![vec2(x0, y0), vec2(x1, y0), vec2(x1, y1), vec2(x0, y1)]);
        }
    }
    tri.add_obstacles(obstacles);
    let mut mesh = tri.as_navmesh();
    for _ in 0..3 {
        if !mesh.merge_polygons() {
            break;
        }
    }
    mesh.bake();
    let polygons: usize = mesh.layers.iter().map(|l| l.polygons.len()).sum();
    reply(
        &mut out,
        &json!({"build_s": t.elapsed().as_secs_f64(), "polygons": polygons}),
    );
    serve(lines, &mut out, |q| {
        let (from, to) = (
            vec2(q[0] as f32 + 0.5, q[1] as f32 + 0.5),
            vec2(q[2] as f32 + 0.5, q[3] as f32 + 0.5),
        );
        let t = Instant::now();
        let path = mesh.path(from, to);
        let dt = t.elapsed().as_secs_f64();
        match path {
            Some(p) => {
                let mut pts = vec![[q[0], q[1]]];
                pts.extend(p.path.iter().map(|v| [v.x as f64 - 0.5, v.y as f64 - 0.5]));
                if let Some(last) = pts.last_mut() {
                    // the goal exactly (f32 rounding)
                    if ((last[0] - q[2]).powi(2) + (last[1] - q[3]).powi(2)).sqrt() < 1e-3 {
                        *last = [q[2], q[3]];
                    }
                }
                json!({"path": pts, "time_s": dt})
            }
            None => json!({"path": null, "time_s": dt}),
        }
    });
}
