//! The x86-64 micro-kernels of [`super::matmul`] and [`super::transpose`], written
//! with intrinsics so that the register blocking is what the code says.
//!
//! A register block is `R ≤ 6` rows by 16 columns: twelve 8-lane accumulators (the
//! `c` block, started from the bias row or zero), two vectors of one row of `B` and
//! one broadcast of `A`, 15 of the 16 `ymm` registers. Per step `k` of the chains it
//! loads two vectors of `B`, broadcasts `R` values of `A` and issues `2R` fused
//! multiply-adds: twelve independent chains cover the four-cycle latency of the two
//! FMA units (eight would be the minimum). Columns past the last multiple of 16 run
//! in one masked 8-lane vector at a time (`maskload`/`maskstore`: the masked lanes
//! compute on zeros and are never written). `B` needs no packing at these sizes: a
//! layer's weights (at most ~100×64 `f32`) stay in L1 across the row blocks, and a
//! block reads one contiguous 64-byte run of a row of `B` per `k`.
//!
//! Every output is still one FMA chain over `k = 0 … K-1` from its initial value,
//! the order of the portable `body` and of the naive loop, so the numbers are the
//! same on every path. The AVX-512 entry runs the same 256-bit code (compiled with
//! the wider feature set): on the development machine (AMD Zen 4) a 512-bit FMA is
//! issued as two 256-bit halves, so 512-bit vectors add no arithmetic throughput,
//! and the 512-bit intrinsics are newer than the workspace's minimum Rust (1.85).

use std::arch::x86_64::*;

use super::{Epilogue, Init, Operands};

/// Rows of a register block.
const MR: usize = 6;

/// [`super::matmul`] on a CPU with AVX-512F (and so AVX2 and FMA).
#[target_feature(enable = "avx512f,avx2,fma")]
pub(super) unsafe fn matmul_avx512(c: &mut [f32], p: &Operands<'_>, sums: Option<&mut [f32]>) {
    blocks(c, p, sums);
}

/// [`super::matmul`] on a CPU with AVX2 and FMA.
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn matmul_avx2(c: &mut [f32], p: &Operands<'_>, sums: Option<&mut [f32]>) {
    blocks(c, p, sums);
}

/// All row blocks of `c`: full blocks of [`MR`] rows, then one of the remaining
/// rows; the column sums, when asked for, into `sums` (`n` long, zeroed by the
/// caller).
#[inline(always)]
unsafe fn blocks(c: &mut [f32], p: &Operands<'_>, sums: Option<&mut [f32]>) {
    debug_assert!(c.len() >= p.m * p.n);
    debug_assert!(sums.as_ref().is_none_or(|s| s.len() >= p.n));
    let s = sums.map(|s| s.as_mut_ptr());
    let mut i = 0;
    while i + MR <= p.m {
        rows::<MR>(c, p, i, s);
        i += MR;
    }
    match p.m - i {
        0 => {}
        1 => rows::<1>(c, p, i, s),
        2 => rows::<2>(c, p, i, s),
        3 => rows::<3>(c, p, i, s),
        4 => rows::<4>(c, p, i, s),
        _ => rows::<5>(c, p, i, s),
    }
}

/// `v`, the outputs `at .. at+8` of `c` (`mask`ed lanes only for a tail),
/// finished by the epilogue: ReLU as `max(v, 0)`, which returns its second
/// operand (`+0.0`) unless `v > 0`, the `x.max(0.0)` of the portable code and
/// of the compiled [`crate::nn`] loops for every input (NaN and `-0.0` give
/// `+0.0`); its backward pass as `v & (y > 0)`, ordered (as
/// [`super::relu_backward`]).
///
/// SAFETY: for `ReluBackward(y)`, `y` is `m × n` like `c` (checked by the
/// caller) and `at .. at+8` are outputs of `c` (or the mask's lanes are).
#[inline(always)]
unsafe fn finish(epi: Epilogue<'_>, v: __m256, at: usize, mask: Option<__m256i>) -> __m256 {
    match epi {
        Epilogue::None => v,
        Epilogue::Relu => _mm256_max_ps(v, _mm256_setzero_ps()),
        Epilogue::ReluBackward(y) => {
            let yp = y.as_ptr().add(at);
            let yv = match mask {
                None => _mm256_loadu_ps(yp),
                Some(m) => _mm256_maskload_ps(yp, m),
            };
            _mm256_and_ps(v, _mm256_cmp_ps::<_CMP_GT_OQ>(yv, _mm256_setzero_ps()))
        }
    }
}

/// Lanes `0 .. w` of an 8-lane mask (`w ≤ 8`).
#[inline(always)]
unsafe fn tail_mask(w: usize) -> __m256i {
    _mm256_cmpgt_epi32(
        _mm256_set1_epi32(w as i32),
        _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7),
    )
}

/// Rows `i0 .. i0+R` of `c`, in column blocks of 16, then masked blocks of up to 8.
///
/// SAFETY (of every access): the caller checked `c`, `a` and `b` (and the
/// epilogue's `y`, and `sums`: `n` long) against `(m, k, n)`; `A(i, kk)` is `a[i·rs + kk·cs]` with `i < m` and `kk < k`, inside
/// `a` for both layouts; `B(kk, j)` is `b[kk·n + j]` with `j < n`; `c` is `m × n`.
#[inline(always)]
unsafe fn rows<const R: usize>(c: &mut [f32], p: &Operands<'_>, i0: usize, sums: Option<*mut f32>) {
    let (k, n, rs, cs) = (p.k, p.n, p.rs, p.cs);
    let a = p.a.as_ptr().add(i0 * rs);
    let b = p.b.as_ptr();
    let cp = c.as_mut_ptr().add(i0 * n);
    let init = match p.init {
        Init::Row(r) => Some(r.as_ptr()),
        Init::Zero => None,
    };
    let mut j0 = 0;
    while j0 + 16 <= n {
        let mut lo = [_mm256_setzero_ps(); R];
        let mut hi = [_mm256_setzero_ps(); R];
        if let Some(row) = init {
            let (r0, r1) = (
                _mm256_loadu_ps(row.add(j0)),
                _mm256_loadu_ps(row.add(j0 + 8)),
            );
            lo = [r0; R];
            hi = [r1; R];
        }
        let mut ap = a;
        let mut bp = b.add(j0);
        for _ in 0..k {
            let b0 = _mm256_loadu_ps(bp);
            let b1 = _mm256_loadu_ps(bp.add(8));
            for r in 0..R {
                let av = _mm256_broadcast_ss(&*ap.add(r * rs));
                lo[r] = _mm256_fmadd_ps(av, b0, lo[r]);
                hi[r] = _mm256_fmadd_ps(av, b1, hi[r]);
            }
            ap = ap.add(cs);
            bp = bp.add(n);
        }
        for r in 0..R {
            let at = (i0 + r) * n + j0;
            let (lo, hi) = (
                finish(p.epi, lo[r], at, None),
                finish(p.epi, hi[r], at + 8, None),
            );
            _mm256_storeu_ps(cp.add(r * n + j0), lo);
            _mm256_storeu_ps(cp.add(r * n + j0 + 8), hi);
            if let Some(s) = sums {
                // rows in order: r ascending here, the row blocks ascending
                let s = s.add(j0);
                _mm256_storeu_ps(s, _mm256_add_ps(_mm256_loadu_ps(s), lo));
                _mm256_storeu_ps(s.add(8), _mm256_add_ps(_mm256_loadu_ps(s.add(8)), hi));
            }
        }
        j0 += 16;
    }
    while j0 < n {
        let mask = tail_mask((n - j0).min(8));
        let mut acc = [_mm256_setzero_ps(); R];
        if let Some(row) = init {
            acc = [_mm256_maskload_ps(row.add(j0), mask); R];
        }
        let mut ap = a;
        let mut bp = b.add(j0);
        for _ in 0..k {
            let b0 = _mm256_maskload_ps(bp, mask);
            for (r, acc) in acc.iter_mut().enumerate() {
                let av = _mm256_broadcast_ss(&*ap.add(r * rs));
                *acc = _mm256_fmadd_ps(av, b0, *acc);
            }
            ap = ap.add(cs);
            bp = bp.add(n);
        }
        for (r, acc) in acc.iter().enumerate() {
            let v = finish(p.epi, *acc, (i0 + r) * n + j0, Some(mask));
            _mm256_maskstore_ps(cp.add(r * n + j0), mask, v);
            if let Some(s) = sums {
                let s = s.add(j0);
                let sum = _mm256_add_ps(_mm256_maskload_ps(s, mask), v);
                _mm256_maskstore_ps(s, mask, sum);
            }
        }
        j0 += 8;
    }
}

/// [`super::transpose`] with AVX: 8×8 tiles transposed in registers (unpack,
/// shuffle, lane permute: data movement only), the edges element by element.
#[target_feature(enable = "avx")]
pub(super) unsafe fn transpose_avx(s: &[f32], (m, n): (usize, usize), t: &mut [f32]) {
    assert!(s.len() >= m * n && t.len() >= m * n);
    let (sp, tp) = (s.as_ptr(), t.as_mut_ptr());
    let (m8, n8) = (m / 8 * 8, n / 8 * 8);
    for i in (0..m8).step_by(8) {
        for j in (0..n8).step_by(8) {
            // SAFETY: rows i..i+8 < m and columns j..j+8 ≤ n of `s`, and the
            // transposed tile in `t` (n × m), are in bounds.
            let r: [__m256; 8] = std::array::from_fn(|q| _mm256_loadu_ps(sp.add((i + q) * n + j)));
            let t0 = _mm256_unpacklo_ps(r[0], r[1]);
            let t1 = _mm256_unpackhi_ps(r[0], r[1]);
            let t2 = _mm256_unpacklo_ps(r[2], r[3]);
            let t3 = _mm256_unpackhi_ps(r[2], r[3]);
            let t4 = _mm256_unpacklo_ps(r[4], r[5]);
            let t5 = _mm256_unpackhi_ps(r[4], r[5]);
            let t6 = _mm256_unpacklo_ps(r[6], r[7]);
            let t7 = _mm256_unpackhi_ps(r[6], r[7]);
            let u0 = _mm256_shuffle_ps::<0x44>(t0, t2);
            let u1 = _mm256_shuffle_ps::<0xEE>(t0, t2);
            let u2 = _mm256_shuffle_ps::<0x44>(t1, t3);
            let u3 = _mm256_shuffle_ps::<0xEE>(t1, t3);
            let u4 = _mm256_shuffle_ps::<0x44>(t4, t6);
            let u5 = _mm256_shuffle_ps::<0xEE>(t4, t6);
            let u6 = _mm256_shuffle_ps::<0x44>(t5, t7);
            let u7 = _mm256_shuffle_ps::<0xEE>(t5, t7);
            let out = [
                _mm256_permute2f128_ps::<0x20>(u0, u4),
                _mm256_permute2f128_ps::<0x20>(u1, u5),
                _mm256_permute2f128_ps::<0x20>(u2, u6),
                _mm256_permute2f128_ps::<0x20>(u3, u7),
                _mm256_permute2f128_ps::<0x31>(u0, u4),
                _mm256_permute2f128_ps::<0x31>(u1, u5),
                _mm256_permute2f128_ps::<0x31>(u2, u6),
                _mm256_permute2f128_ps::<0x31>(u3, u7),
            ];
            for (q, v) in out.iter().enumerate() {
                _mm256_storeu_ps(tp.add((j + q) * m + i), *v);
            }
        }
    }
    for i in 0..m {
        let first = if i < m8 { n8 } else { 0 };
        for j in first..n {
            t[j * m + i] = s[i * n + j];
        }
    }
}

/// [`super::relu_backward`] with AVX: per 8 lanes, `d & (y > 0)` (ordered
/// comparison: a NaN `y` clears `d`, as the portable `if y > 0.0`) stored whole,
/// and added to the bias gradient; the columns past the last multiple of 8 one
/// by one with the portable expression.
#[target_feature(enable = "avx")]
pub(super) unsafe fn relu_backward_avx(
    y: &[f32],
    d: &mut [f32],
    n: usize,
    bias_grad: Option<&mut [f32]>,
) {
    let n8 = n / 8 * 8;
    let zero = _mm256_setzero_ps();
    let mut g = bias_grad.map(|g| {
        g[..n].fill(0.0);
        g.as_mut_ptr()
    });
    for (dr, yr) in d.chunks_exact_mut(n).zip(y.chunks_exact(n)) {
        let (dp, yp) = (dr.as_mut_ptr(), yr.as_ptr());
        for j in (0..n8).step_by(8) {
            // SAFETY: j + 8 ≤ n, the length of the rows `dr` and `yr` and of
            // the bias gradient behind `g` (the caller checked `g.len() ≥ n`).
            let keep = _mm256_cmp_ps::<_CMP_GT_OQ>(_mm256_loadu_ps(yp.add(j)), zero);
            let v = _mm256_and_ps(_mm256_loadu_ps(dp.add(j)), keep);
            _mm256_storeu_ps(dp.add(j), v);
            if let Some(g) = g.as_mut() {
                _mm256_storeu_ps(g.add(j), _mm256_add_ps(_mm256_loadu_ps(g.add(j)), v));
            }
        }
        for j in n8..n {
            let v = if yr[j] > 0.0 { dr[j] } else { 0.0 };
            dr[j] = v;
            if let Some(g) = g.as_mut() {
                // SAFETY: j < n ≤ the bias gradient's length.
                *g.add(j) += v;
            }
        }
    }
}

/// The rows of [`super::matmul_dot`] in blocks of four, when `k` is a multiple
/// of the 16 chains (otherwise none); returns the rows done, the rest are the
/// caller's. Measured reason: compiled from the portable loop, the pairwise sum
/// of the 16 chains of every output was a series of scalar adds, extracts and
/// stack spills, most of the dot kernel's 1.7 % of a driving step.
///
/// The same arithmetic in the same order: per row, the 16 chains are two
/// 8-lane accumulators (lanes `l` and `8 + l`) of FMAs over `k` in order; the
/// pairwise sum adds them (`acc[l] + acc[l+8]`), then the 128-bit halves
/// (`+ acc[l+4]`), then neighbours twice (`+ acc[l+2]`, `+ acc[l+1]`), four
/// rows side by side in the lanes (shuffles only move values); then the
/// initial value plus `acc[0]`.
///
/// SAFETY: the caller checked `c` (`m × n`), `a` (`m × k`) and `bt` (`n × k`).
#[inline(always)]
pub(super) unsafe fn dot_blocks(
    c: &mut [f32],
    a: &[f32],
    bt: &[f32],
    (m, k, n): (usize, usize, usize),
    init: Init<'_>,
) -> usize {
    if k % 16 != 0 || k == 0 {
        return 0;
    }
    let (ap, bp, cp) = (a.as_ptr(), bt.as_ptr(), c.as_mut_ptr());
    let mut i = 0;
    while i + 4 <= m {
        for j in 0..n {
            let b = bp.add(j * k);
            let mut lo = [_mm256_setzero_ps(); 4];
            let mut hi = [_mm256_setzero_ps(); 4];
            for kk in (0..k).step_by(16) {
                let (b0, b1) = (_mm256_loadu_ps(b.add(kk)), _mm256_loadu_ps(b.add(kk + 8)));
                for r in 0..4 {
                    let ar = ap.add((i + r) * k + kk);
                    lo[r] = _mm256_fmadd_ps(_mm256_loadu_ps(ar), b0, lo[r]);
                    hi[r] = _mm256_fmadd_ps(_mm256_loadu_ps(ar.add(8)), b1, hi[r]);
                }
            }
            // w = 8: lanes l + (l + 8)
            let v: [__m256; 4] = std::array::from_fn(|r| _mm256_add_ps(lo[r], hi[r]));
            // w = 4: l + (l + 4), the low halves of rows r and r+1 against their
            // high halves: [row 0 | row 1], [row 2 | row 3]
            let s01 = _mm256_add_ps(
                _mm256_permute2f128_ps::<0x20>(v[0], v[1]),
                _mm256_permute2f128_ps::<0x31>(v[0], v[1]),
            );
            let s23 = _mm256_add_ps(
                _mm256_permute2f128_ps::<0x20>(v[2], v[3]),
                _mm256_permute2f128_ps::<0x31>(v[2], v[3]),
            );
            // w = 2: l + (l + 2) in each half: [r0: 2, r2: 2 | r1: 2, r3: 2]
            let u = _mm256_add_ps(
                _mm256_shuffle_ps::<0b01_00_01_00>(s01, s23),
                _mm256_shuffle_ps::<0b11_10_11_10>(s01, s23),
            );
            // w = 1: l + (l + 1): [r0, r2, r0, r2 | r1, r3, r1, r3]
            let q = _mm256_add_ps(
                _mm256_shuffle_ps::<0b10_00_10_00>(u, u),
                _mm256_shuffle_ps::<0b11_01_11_01>(u, u),
            );
            let mut out = [0f32; 8];
            _mm256_storeu_ps(out.as_mut_ptr(), q);
            let start = match init {
                Init::Zero => 0.0,
                Init::Row(r) => r[j],
            };
            for (r, x) in [out[0], out[4], out[1], out[5]].into_iter().enumerate() {
                *cp.add((i + r) * n + j) = start + x;
            }
        }
        i += 4;
    }
    i
}
