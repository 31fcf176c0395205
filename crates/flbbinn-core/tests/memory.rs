//! What a steady solve allocates, counted by a global allocator of this test binary.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use flbbinn_core::field::{Field, FieldParams, SteadyField};
use flbbinn_core::grid::Grid;

struct Counting;

static NOW: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(l) };
        if !p.is_null() {
            let now = NOW.fetch_add(l.size(), Ordering::SeqCst) + l.size();
            PEAK.fetch_max(now, Ordering::SeqCst);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) };
        NOW.fetch_sub(l.size(), Ordering::SeqCst);
    }
}

#[global_allocator]
static A: Counting = Counting;

/// The steady solve holds no more than its estimate beside the field (and not far
/// below it: the estimate is what a run's memory check uses), on maps of rectangles and
/// on an open room (every neuron reached).
#[test]
fn a_steady_solve_holds_what_its_estimate_says() {
    for (n, rects) in [(300, 300), (257, 0), (411, 500)] {
        let mut g = Grid::new(n, n, 1.0, (0.0, 0.0)).unwrap();
        let mut s: u64 = 7;
        for _ in 0..rects {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let (x, y, side) = (
                (s % n as u64) as usize,
                ((s >> 20) % n as u64) as usize,
                2 + ((s >> 40) % 12) as usize,
            );
            for j in y..(y + side).min(n) {
                for i in x..(x + side).min(n) {
                    g.set_blocked((i, j), true);
                }
            }
        }
        g.set_blocked((5, 5), false);
        let p = FieldParams {
            a: 10.0,
            seal_corners: true,
            ..FieldParams::default()
        };
        let mut f = Field::new(&g, p).unwrap();
        f.set_targets(&[(5, 5)]).unwrap();
        let estimate = Field::steady_solve_memory_estimate(n, n) as usize;
        let held = holds(|| assert!(f.solve_steady(1e-12, 100_000).unwrap().converged));
        eprintln!("{n} x {n}, {rects} rectangles: the solve held {held} bytes at most, estimate {estimate}");
        assert!(held <= estimate, "{held} > {estimate}");
        assert!(2 * held >= estimate, "{held} is far below {estimate}");
        // the sparse solve after a change (a block freed) the simulator falls back to
        let prior = SteadyField::of(&f);
        let changed: Vec<_> = (40..44).flat_map(|j| (40..44).map(move |i| (i, j))).collect();
        for &c in &changed {
            g.set_blocked(c, !g.is_blocked(c));
        }
        let mut f = Field::new(&g, p).unwrap();
        f.set_targets(&[(5, 5)]).unwrap();
        let held = holds(|| {
            assert!(
                f.solve_steady_after(&prior, &changed, 1e-12, 100_000)
                    .unwrap()
                    .converged
            )
        });
        eprintln!("  the sparse solve after a change held {held}");
        assert!(held <= estimate, "{held} > {estimate}");
    }
}

/// The most `f` held at once beyond what was held before it.
fn holds(f: impl FnOnce()) -> usize {
    let before = NOW.load(Ordering::SeqCst);
    PEAK.store(before, Ordering::SeqCst);
    f();
    PEAK.load(Ordering::SeqCst) - before
}
