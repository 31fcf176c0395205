//! What the bench-only peers share: the line protocol `flbbinn bench` drives them by.
//! First line: `{"width": W, "height": H, "blocked": [indices j * W + i], ...}` (a peer
//! may read more fields from it); then one `[sx, sy, gx, gy]` query a line (cells),
//! each answered by one JSON line.

use std::io::Write;

use serde_json::Value;

/// The map line: its size, the blocked cells (`j * width + i`) and the whole value.
pub struct MapLine {
    pub width: usize,
    pub height: usize,
    pub blocked: Vec<bool>,
    pub spec: Value,
}

/// Reads the first line of the protocol.
pub fn read_map(first: &str) -> MapLine {
    let spec: Value = serde_json::from_str(first).expect("a map line");
    let width = spec["width"].as_u64().expect("width") as usize;
    let height = spec["height"].as_u64().expect("height") as usize;
    let mut blocked = vec![false; width * height];
    for k in spec["blocked"].as_array().expect("blocked") {
        blocked[k.as_u64().expect("index") as usize] = true;
    }
    MapLine {
        width,
        height,
        blocked,
        spec,
    }
}

/// Writes one answer line and flushes it (the caller waits for it).
pub fn reply(out: &mut impl Write, value: &Value) {
    writeln!(out, "{value}").unwrap();
    out.flush().unwrap();
}

/// Answers every query line that follows by `answer`, until the input ends.
pub fn serve(
    lines: impl Iterator<Item = std::io::Result<String>>,
    out: &mut impl Write,
    mut answer: impl FnMut([f64; 4]) -> Value,
) {
    for line in lines {
        let Ok(line) = line else { break };
        let q: Vec<f64> = serde_json::from_str(&line).expect("[sx, sy, gx, gy]");
        reply(out, &answer([q[0], q[1], q[2], q[3]]));
    }
}
