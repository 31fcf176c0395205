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
    ln_a: f64,
    pub(crate) safety: bool,
    /// Diagonals across a blocked corner are not connected ([`FieldParams::seal_corners`]).
    pub(crate) seal: bool,
    /// The widest row pass this CPU runs, detected once.
    simd: Simd,
}

/// Instruction sets the vectorised row pass is compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
enum Simd {
    Avx512,
    Avx2,
    Baseline,
}

fn detect_simd() -> Simd {
    #[cfg(target_arch = "x86_64")]
    {
        let fma = std::is_x86_feature_detected!("fma");
        if fma
            && std::is_x86_feature_detected!("avx512f")
            && std::is_x86_feature_detected!("avx512dq")
            && std::is_x86_feature_detected!("avx512vl")
            && std::is_x86_feature_detected!("avx512bw")
        {
            return Simd::Avx512;
        }
        if fma && std::is_x86_feature_detected!("avx2") {
            return Simd::Avx2;
        }
    }
    Simd::Baseline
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
            ln_a: p.a.ln(),
            safety: p.beta > 0.0,
            seal: p.seal_corners,
            simd: detect_simd(),
        }
    }
}

/// Padded indices of the eight neighbours of `k` (row stride `pw`): the four
/// orthogonal ones (weight mu), then the four diagonal ones (mu / sqrt 2).
#[inline(always)]
pub(crate) fn neighbours8(k: usize, pw: usize) -> [usize; 8] {
    [
        k + 1,
        k - 1,
        k + pw,
        k - pw,
        k + pw + 1,
        k + pw - 1,
        k - pw + 1,
        k - pw - 1,
    ]
}

/// The neighbours of `k` as the kernel reads them, in [`neighbours8`] order: with
/// `seal`, a diagonal one across a blocked corner (either orthogonal cell between them
/// inhibited) is replaced by padding index 0, which never holds activity.
#[inline(always)]
pub(crate) fn kernel_neighbours(seal: bool, input: &[i8], k: usize, pw: usize) -> [usize; 8] {
    let mut nb = neighbours8(k, pw);
    if seal {
        let blocked = |i: usize| input[i] == INPUT_INHIBIT;
        for (slot, closed) in sealed(blocked(k + 1), blocked(k - 1), blocked(k + pw), blocked(k - pw)) {
            if closed {
                nb[slot] = 0;
            }
        }
    }
    nb
}

/// Whether neuron `k` has lateral inhibition now: with the safety term (beta > 0), a
/// neighbour below sigma. Its activity is then a difference `B S_e - D S_i` that
/// cancels near zero, so only an absolute change measures it; any other positive
/// activity is a product of ratios with full relative precision.
#[inline(always)]
pub(crate) fn inhibited(c: &Consts, z: &[f64], inputs: &[i8], k: usize, pw: usize) -> bool {
    c.safety
        && kernel_neighbours(c.seal, inputs, k, pw)
            .iter()
            .any(|&nb| z[nb] < c.sigma)
}

/// The seal rule: the diagonal slots of [`neighbours8`] order (4 north-east, 5
/// north-west, 6 south-east, 7 south-west) and whether each is closed, given which of
/// the east, west, north and south neighbours are blocked.
#[inline(always)]
pub(crate) fn sealed(e: bool, w: bool, n: bool, s: bool) -> [(usize, bool); 4] {
    [(4, n || e), (5, n || w), (6, s || e), (7, s || w)]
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

/// New state of neuron `k` (padded index, row stride `pw`, inputs `inputs`) after a
/// step of `dt` seconds (`f64::INFINITY` gives the steady-state value zeta*). Returns
/// the new `z` and, when the new activity is below [`TINY`], its log positive part to
/// store.
#[inline(always)]
pub(crate) fn update(
    c: &Consts,
    z: &[f64],
    lz: &[f64],
    inputs: &[i8],
    k: usize,
    pw: usize,
    dt: f64,
) -> (f64, Option<f64>) {
    let input = inputs[k];
    let nb = kernel_neighbours(c.seal, inputs, k, pw);
    let zo = [z[nb[0]], z[nb[1]], z[nb[2]], z[nb[3]]];
    let zd = [z[nb[4]], z[nb[5]], z[nb[6]], z[nb[7]]];
    let mut se = c.wo * (pos(zo[0]) + pos(zo[1]) + pos(zo[2]) + pos(zo[3]))
        + c.wd * (pos(zd[0]) + pos(zd[1]) + pos(zd[2]) + pos(zd[3]));
    if input == INPUT_TARGET {
        se += c.e;
    }
    let mut si = 0.0;
    if c.safety {
        let g = |v: f64| pos(c.sigma - v);
        si = c.vo * (g(zo[0]) + g(zo[1]) + g(zo[2]) + g(zo[3])) + c.vd * (g(zd[0]) + g(zd[1]) + g(zd[2]) + g(zd[3]));
    }
    if input == INPUT_INHIBIT {
        si += c.e;
    }
    let z_old = z[k];
    if se >= SE_FAST || si > 0.0 {
        let rate = c.a + se + si;
        let zs = (c.b * se - c.d * si) / rate;
        // the steady value itself for dt = inf (exp(-inf) = 0 exactly: the same value)
        let zn = if dt == f64::INFINITY {
            zs
        } else {
            zs + (z_old - zs) * (-rate * dt).exp()
        };
        let l = if zn < TINY {
            Some(if zn > 0.0 { zn.ln() } else { f64::NEG_INFINITY })
        } else {
            None
        };
        return (zn, l);
    }
    // Log path: no inhibition and an excitatory sum too small for plain f64.
    let terms = [
        c.ln_wo + ln_pos(z, lz, nb[0]),
        c.ln_wo + ln_pos(z, lz, nb[1]),
        c.ln_wo + ln_pos(z, lz, nb[2]),
        c.ln_wo + ln_pos(z, lz, nb[3]),
        c.ln_wd + ln_pos(z, lz, nb[4]),
        c.ln_wd + ln_pos(z, lz, nb[5]),
        c.ln_wd + ln_pos(z, lz, nb[6]),
        c.ln_wd + ln_pos(z, lz, nb[7]),
    ];
    let ls = log_sum_exp(&terms);
    // far below A the sum does not change A + se in f64: no exp and log needed
    let (se, ln_rate) = if ls < c.ln_a - 40.0 {
        (0.0, c.ln_a)
    } else {
        let se = ls.exp();
        (se, (c.a + se).ln())
    };
    let rate = c.a + se;
    let lzs = c.ln_b + ls - ln_rate;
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
    // exp underflows to 0 below -745.2
    (if l_new < -746.0 { 0.0 } else { l_new.exp() }, Some(l_new))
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

/// `exp(x)` for `x <= 0`, branch-free so that rows vectorise: range reduction by ln 2
/// and a degree-11 polynomial (interpolating exp at the Chebyshev nodes of
/// [-ln2/2, ln2/2]) in fused multiply-adds (correctly rounded, so the
/// result is the same bit for bit with or without FMA hardware), relative error below
/// 4e-16 against `f64::exp` (tested). Arguments below -708 are clamped (the result, < 3.4e-308, only ever
/// multiplies a difference of activities).
#[inline(always)]
pub(crate) fn exp_neg(x: f64) -> f64 {
    const MAGIC: f64 = 6755399441055744.0; // 2^52 + 2^51: adding it rounds to an integer
    const LN2_HI: f64 = 0.693_147_180_369_123_8;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    let x = x.max(-708.0);
    let t = x.mul_add(std::f64::consts::LOG2_E, MAGIC);
    let k = t - MAGIC;
    let r = (-k).mul_add(LN2_LO, (-k).mul_add(LN2_HI, x));
    let mut p: f64 = 2.5110037605963777e-08;
    p = p.mul_add(r, 2.763263963904103e-07);
    p = p.mul_add(r, 2.755724091857897e-06);
    p = p.mul_add(r, 2.4801485482328494e-05);
    p = p.mul_add(r, 0.00019841269890047113);
    p = p.mul_add(r, 0.0013888888952314775);
    p = p.mul_add(r, 0.008333333333319601);
    p = p.mul_add(r, 0.0416666666664881);
    p = p.mul_add(r, 0.1666666666666668);
    p = p.mul_add(r, 0.5000000000000019);
    p = p.mul_add(r, 1.0);
    p = p.mul_add(r, 1.0);
    let ki = t.to_bits().wrapping_sub(MAGIC.to_bits());
    p * f64::from_bits(ki.wrapping_add(1023) << 52)
}

/// Marks a neuron the vectorised row pass leaves to the exact scalar [`update`].
const SLOW: f64 = f64::NAN;

/// The input rows around an output row: below, the row itself, above.
type InputRows<'a> = (&'a [i8], &'a [i8], &'a [i8]);

/// One row of a synchronous step, written branch-free so that it vectorises. Fused
/// multiply-adds are correctly rounded, so results are the same bit for bit on machines
/// with and without FMA hardware (only slower on the latter). `up`,
/// `mid`, `dn` are the padded rows around the output row, `inp` their inputs, `out` the
/// padded output row. Neurons whose excitatory sum is too small for plain f64 get
/// [`SLOW`] and are finished by the caller with [`update`]. With `SEAL` a diagonal
/// neighbour across a blocked corner reads as 0, as [`kernel_neighbours`] has it.
#[inline(always)]
fn row_pass<const SAFETY: bool, const SEAL: bool>(
    c: &Consts,
    up: &[f64],
    mid: &[f64],
    dn: &[f64],
    inp: InputRows<'_>,
    out: &mut [f64],
    dt: f64,
) {
    let n = out.len() - 2;
    let (l, cc, r) = (&mid[..n], &mid[1..n + 1], &mid[2..n + 2]);
    let (ul, u, ur) = (&up[..n], &up[1..n + 1], &up[2..n + 2]);
    let (dl, d, dr) = (&dn[..n], &dn[1..n + 1], &dn[2..n + 2]);
    let (iu, im, id) = inp;
    let (iu, il, ir, id) = (&iu[1..n + 1], &im[..n], &im[2..n + 2], &id[1..n + 1]);
    let inp = &im[1..n + 1];
    let out = &mut out[1..n + 1];
    for i in 0..n {
        let (ul, ur, dl, dr) = if SEAL {
            let open = |a: i8, b: i8, v: f64| {
                if a != INPUT_INHIBIT && b != INPUT_INHIBIT {
                    v
                } else {
                    0.0
                }
            };
            (
                open(iu[i], il[i], ul[i]),
                open(iu[i], ir[i], ur[i]),
                open(id[i], il[i], dl[i]),
                open(id[i], ir[i], dr[i]),
            )
        } else {
            (ul[i], ur[i], dl[i], dr[i])
        };
        let po = l[i].max(0.0) + r[i].max(0.0) + u[i].max(0.0) + d[i].max(0.0);
        let pd = ul.max(0.0) + ur.max(0.0) + dl.max(0.0) + dr.max(0.0);
        let code = inp[i];
        let se = c.wo.mul_add(po, c.wd * pd) + if code == INPUT_TARGET { c.e } else { 0.0 };
        let mut si = if code == INPUT_INHIBIT { c.e } else { 0.0 };
        if SAFETY {
            let g = |v: f64| (c.sigma - v).max(0.0);
            si += c.vo * (g(l[i]) + g(r[i]) + g(u[i]) + g(d[i])) + c.vd * (g(ul) + g(ur) + g(dl) + g(dr));
        }
        let rate = c.a + se + si;
        let zs = c.b.mul_add(se, -c.d * si) / rate;
        let zn = (cc[i] - zs).mul_add(exp_neg(-rate * dt), zs);
        out[i] = if se < SE_FAST && si <= 0.0 { SLOW } else { zn };
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx512bw,fma")]
unsafe fn row_pass_avx512<const SAFETY: bool, const SEAL: bool>(
    c: &Consts,
    up: &[f64],
    mid: &[f64],
    dn: &[f64],
    inp: InputRows<'_>,
    out: &mut [f64],
    dt: f64,
) {
    row_pass::<SAFETY, SEAL>(c, up, mid, dn, inp, out, dt)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn row_pass_avx2<const SAFETY: bool, const SEAL: bool>(
    c: &Consts,
    up: &[f64],
    mid: &[f64],
    dn: &[f64],
    inp: InputRows<'_>,
    out: &mut [f64],
    dt: f64,
) {
    row_pass::<SAFETY, SEAL>(c, up, mid, dn, inp, out, dt)
}

/// The row pass for this CPU.
fn pass<const SAFETY: bool, const SEAL: bool>(
    c: &Consts,
    up: &[f64],
    mid: &[f64],
    dn: &[f64],
    inp: InputRows<'_>,
    out: &mut [f64],
    dt: f64,
) {
    match c.simd {
        // SAFETY: `detect_simd` found these features on this CPU.
        #[cfg(target_arch = "x86_64")]
        Simd::Avx512 => unsafe { row_pass_avx512::<SAFETY, SEAL>(c, up, mid, dn, inp, out, dt) },
        // SAFETY: as above, AVX2 and FMA.
        #[cfg(target_arch = "x86_64")]
        Simd::Avx2 => unsafe { row_pass_avx2::<SAFETY, SEAL>(c, up, mid, dn, inp, out, dt) },
        _ => row_pass::<SAFETY, SEAL>(c, up, mid, dn, inp, out, dt),
    }
}

/// Computes padded row `row` of the next state: the vectorised pass, then the exact
/// scalar path for the few neurons it left, and the log part of tiny activity.
#[allow(clippy::too_many_arguments)]
pub(crate) fn step_row(
    c: &Consts,
    z: &[f64],
    lz: &[f64],
    input: &[i8],
    pw: usize,
    row: usize,
    out: &mut [f64],
    lout: &mut [f64],
    dt: f64,
) {
    let base = row * pw;
    let (up, mid, dn) = (&z[base - pw..base], &z[base..base + pw], &z[base + pw..base + 2 * pw]);
    let inp = (
        &input[base - pw..base],
        &input[base..base + pw],
        &input[base + pw..base + 2 * pw],
    );
    match (c.safety, c.seal) {
        (true, true) => pass::<true, true>(c, up, mid, dn, inp, out, dt),
        (true, false) => pass::<true, false>(c, up, mid, dn, inp, out, dt),
        (false, true) => pass::<false, true>(c, up, mid, dn, inp, out, dt),
        (false, false) => pass::<false, false>(c, up, mid, dn, inp, out, dt),
    }
    // A vectorised look first: most rows need no second pass at all. `!(v >= TINY)`
    // is one unordered compare that is true both for SLOW (NaN) and below TINY.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    let needed = out[1..pw - 1].iter().fold(false, |any, &v| any | !(v >= TINY));
    if !needed {
        return;
    }
    for i in 1..pw - 1 {
        let v = out[i];
        if v.is_nan() {
            let (zn, l) = update(c, z, lz, input, base + i, pw, dt);
            out[i] = zn;
            if let Some(l) = l {
                lout[i] = l;
            }
        } else if v < TINY {
            lout[i] = if v > 0.0 { v.ln() } else { f64::NEG_INFINITY };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_exp_matches_std() {
        let mut worst: f64 = 0.0;
        let mut x = 0.0;
        while x > -708.0 {
            let (a, b) = (exp_neg(x), x.exp());
            worst = worst.max(((a - b) / b).abs());
            x -= 0.0137;
        }
        assert!(worst < 4e-16, "relative error {worst}");
        assert_eq!(exp_neg(0.0), 1.0);
        assert!(exp_neg(f64::NEG_INFINITY) < 1e-307);
    }
}
