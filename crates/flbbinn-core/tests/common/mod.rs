//! Helpers shared by the integration tests.
#![allow(dead_code)]

use flbbinn_core::field::FieldParams;
use flbbinn_core::grid::Grid;
use flbbinn_core::sim::{ComputeModel, RobotSpec, SimConfig, TimeModel};

/// A robot of radius 0.3 m at 1 m/s.
pub fn robot(x: f64, y: f64) -> RobotSpec {
    RobotSpec {
        start_m: (x, y),
        speed_mps: 1.0,
        radius_m: 0.3,
        fail_at_s: None,
    }
}

/// The paper's parameters with the given A, 20 updates a second, 0.1 s periods.
pub fn config(a: f64, max_time_s: f64) -> SimConfig {
    SimConfig {
        field: FieldParams {
            a,
            ..FieldParams::default()
        },
        time: TimeModel {
            control_period_s: 0.1,
            compute: ComputeModel::UpdatesPerSecond(20.0),
            max_time_s,
        },
        ..SimConfig::default()
    }
}

/// A `w` x `h` map of 1 m cells with a wall around it.
pub fn walled(w: usize, h: usize) -> Grid {
    let mut g = Grid::new(w, h, 1.0, (0.0, 0.0)).unwrap();
    for i in 0..w {
        g.set_blocked((i, 0), true);
        g.set_blocked((i, h - 1), true);
    }
    for j in 0..h {
        g.set_blocked((0, j), true);
        g.set_blocked((w - 1, j), true);
    }
    g
}
