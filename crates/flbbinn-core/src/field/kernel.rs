//! The per-neuron exact step of equation (7), in mixed linear / log arithmetic.
//!
//! Activity is kept in two arrays. `z` holds the activity as a plain f64. For a
//! positive activity below [`TINY`] the authoritative value is its logarithm, kept in
//! `lz`; `z` then holds `exp(lz)`, which may have underflowed to 0. Every cell with
//! `z < TINY` has a valid `lz` (`-inf` when the activity is <= 0); for larger `z` the
//! `lz` entry is not read. The fast path works on `z` alone and is taken whenever the
//! excitatory sum is large enough to be exact in f64; only the far tail of a decaying
//! field (activity < 1e-250, which plain f64 would flush to zero) takes the log path.
//! Activity ordering is therefore exact down to `exp(-1e300)`.

use super::params::FieldParams;

/// Positive activity below this lives in the log domain.
pub const TINY: f64 = 1e-250;
/// Excitatory sums at least this large are computed linearly.
const SE_FAST: f64 = 1e-280;

/// Input codes per neuron.
pub const INPUT_FREE: i8 = 0;
pub const INPUT_TARGET: i8 = 1;
pub const INPUT_INHIBIT: i8 = -1;

/// Kernel constants derived once from the parameters.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Consts {
    a: f64,
    b: f64,
    d: f64,
    e: f64,
    sigma: f64,
    wo: f64,
    wd: f64,
    vo: f64,
    vd: f64,
    ln_wo: f64,
    ln_wd: f64,
    ln_b: f64,
    safety: bool,
}

impl Consts {
    pub(crate) fn new(p: &FieldParams) -> Self {
        let wo = p.mu;
        let wd = p.mu * std::f64::consts::FRAC_1_SQRT_2;
        Self {
            a: p.a,
            b: p.b,
            d: p.d,
            e: p.e,
            sigma: p.sigma,
            wo,
            wd,
            vo: p.beta * wo,
            vd: p.beta * wd,
            ln_wo: wo.ln(),
            ln_wd: wd.ln(),
            ln_b: p.b.ln(),
            safety: p.beta > 0.0,
        }
    }
}

/// Natural log of the positive part of the activity stored at `k`.
#[inline(always)]
pub(crate) fn ln_pos(z: &[f64], lz: &[f64], k: usize) -> f64 {
    let v = z[k];
    if v >= TINY {
        v.ln()
    } else {
        lz[k]
    }
}

#[inline(always)]
fn pos(v: f64) -> f64 {
    if v > 0.0 {
        v
    } else {
        0.0
    }
}

/// New state of neuron `k` (padded index, row stride `pw`) after a step of `dt`
/// seconds (`f64::INFINITY` gives the steady-state value zeta*). Returns the new `z`
/// and, when the new activity is below [`TINY`], its log positive part to store.
#[inline(always)]
pub(crate) fn update(
    c: &Consts,
    z: &[f64],
    lz: &[f64],
    k: usize,
    pw: usize,
    input: i8,
    dt: f64,
) -> (f64, Option<f64>) {
    let (n, s) = (k + pw, k - pw);
    let zo = [z[k + 1], z[k - 1], z[n], z[s]];
    let zd = [z[n + 1], z[n - 1], z[s + 1], z[s - 1]];
    let mut se = c.wo * (pos(zo[0]) + pos(zo[1]) + pos(zo[2]) + pos(zo[3]))
        + c.wd * (pos(zd[0]) + pos(zd[1]) + pos(zd[2]) + pos(zd[3]));
    if input == INPUT_TARGET {
        se += c.e;
    }
    let mut si = 0.0;
    if c.safety {
        let g = |v: f64| pos(c.sigma - v);
        si = c.vo * (g(zo[0]) + g(zo[1]) + g(zo[2]) + g(zo[3]))
            + c.vd * (g(zd[0]) + g(zd[1]) + g(zd[2]) + g(zd[3]));
    }
    if input == INPUT_INHIBIT {
        si += c.e;
    }
    let z_old = z[k];
    if se >= SE_FAST || si > 0.0 {
        let rate = c.a + se + si;
        let zs = (c.b * se - c.d * si) / rate;
        let zn = zs + (z_old - zs) * (-rate * dt).exp();
        let l = if zn < TINY {
            Some(if zn > 0.0 { zn.ln() } else { f64::NEG_INFINITY })
        } else {
            None
        };
        return (zn, l);
    }
    // Log path: no inhibition and an excitatory sum too small for plain f64.
    let terms = [
        c.ln_wo + ln_pos(z, lz, k + 1),
        c.ln_wo + ln_pos(z, lz, k - 1),
        c.ln_wo + ln_pos(z, lz, n),
        c.ln_wo + ln_pos(z, lz, s),
        c.ln_wd + ln_pos(z, lz, n + 1),
        c.ln_wd + ln_pos(z, lz, n - 1),
        c.ln_wd + ln_pos(z, lz, s + 1),
        c.ln_wd + ln_pos(z, lz, s - 1),
    ];
    let ls = log_sum_exp(&terms);
    let se = ls.exp();
    let rate = c.a + se;
    let lzs = c.ln_b + ls - rate.ln();
    if z_old < 0.0 {
        // A neuron that was inhibited and no longer is: relax linearly.
        let zs = lzs.exp();
        let zn = zs + (z_old - zs) * (-rate * dt).exp();
        let l = if zn > 0.0 { zn.ln() } else { f64::NEG_INFINITY };
        return (zn, Some(l));
    }
    let decay = -rate * dt;
    let l_old = ln_pos(z, lz, k) + decay;
    let l_new = if dt.is_infinite() {
        lzs
    } else {
        log_add_exp(lzs + ln_one_minus_exp(decay), l_old)
    };
    (l_new.exp(), Some(l_new))
}

/// ln(1 - e^x) for x <= 0.
#[inline]
fn ln_one_minus_exp(x: f64) -> f64 {
    if x > -std::f64::consts::LN_2 {
        (-x.exp_m1()).ln()
    } else {
        (-x.exp()).ln_1p()
    }
}

#[inline]
pub(crate) fn log_add_exp(a: f64, b: f64) -> f64 {
    let m = a.max(b);
    if m == f64::NEG_INFINITY {
        return m;
    }
    m + ((a - m).exp() + (b - m).exp()).ln()
}

#[inline]
pub(crate) fn log_sum_exp(xs: &[f64]) -> f64 {
    let m = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if m == f64::NEG_INFINITY {
        return m;
    }
    m + xs.iter().map(|x| (x - m).exp()).sum::<f64>().ln()
}
