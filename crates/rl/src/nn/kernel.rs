//! The one dense kernel of the networks: `C = init + A·B` on row-major `f32` slices,
//! register-blocked, in three versions (AVX-512, AVX2+FMA, portable) chosen at run
//! time by CPU feature detection; and a dot-product kernel for narrow outputs.
//!
//! Every output element is one fused multiply-add chain over `k = 0, 1, …, K-1`
//! starting from its initial value (bias or zero). The blocking only decides which
//! chains run side by side, never the order within a chain, so all three versions
//! give bit-identical results (`f32::mul_add` and `_mm256_fmadd_ps` are the same
//! exact fused multiply-add; the portable one is slow only on CPUs without FMA).
//!
//! # Design: the update at the machine's limit
//!
//! A driving option's DDPG update is ~10 MFLOP of products of 64-wide layers on
//! batches of 64 (82 or 84 inputs), so every operand fits in L1/L2 and the cost is
//! in how well the FMA units are kept busy:
//!
//! - the x86 micro-kernel (`x86`) holds a 6×16 block of `C` in twelve `ymm`
//!   accumulators, started from the bias row (the bias is fused: no pass over the
//!   output), and per `k` loads two vectors of a row of `B`, broadcasts six values
//!   of `A` and issues twelve FMAs, more independent chains than the FMA latency
//!   × units (4 × 2) needs; column tails are masked 8-lane vectors. `A` may lie
//!   transposed (`Xᵀ·dZ` for a weight gradient) without a copy. No packing: a
//!   layer's weights stay in L1 across the row blocks. It runs at ~90-95 % of the
//!   core's FMA peak on the update's shapes (`wisemove_rl::speed::kernel_vs_peak`,
//!   `wisemove bench driving`; an auto-vectorised 4×16 block reaches ~50-70 %);
//! - [`transpose`] (`dZ·Wᵀ` needs `Wᵀ`) moves 8×8 tiles through registers;
//!   element by element it was 6 % of a driving step (strided stores);
//! - the AVX-512 entry runs the 256-bit micro-kernel: on the development machine
//!   (AMD Zen 4) 512-bit FMAs issue as two halves, and the 512-bit intrinsics are
//!   newer than the workspace's minimum Rust;
//! - outputs narrower than 8 columns (a critic's one, an actor's two) use
//!   [`matmul_dot`], with its own fixed order (16 interleaved chains, summed
//!   pairwise), not the block kernel's, because changing it would change every
//!   trained network; on x86 four rows run side by side, the pairwise sums in
//!   vector lanes;
//! - [`matmul_then`] finishes the outputs in registers before the store (ReLU,
//!   or ReLU's backward pass from the layer's outputs, with the bias gradient's
//!   column sums), so that no pass over the activations follows the products
//!   (as separate passes they cost 8 % of a driving step, mostly masked stores).
//!
//! The callers avoid work the kernel cannot: DDPG's actor step asks the critic
//! for the input gradient of the action columns only
//! (`Mlp::backward_input_cols`), and critic inputs are written straight onto the
//! tape (`Mlp::forward_input`).

/// How the left operand `A` (`M×K`) lies in its slice.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Layout {
    /// `A(i, k) = a[i·K + k]`.
    RowMajor,
    /// `A(i, k) = a[k·M + i]`: the slice holds `Aᵀ` row-major (as `Xᵀ` for a
    /// weight gradient `Xᵀ·dZ`).
    Transposed,
}

/// The initial value of every output row.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Init<'a> {
    /// Zero.
    Zero,
    /// This row vector (length `N`), e.g. a layer's bias.
    Row(&'a [f32]),
}

/// Rows of a register block of the portable path.
const MR: usize = 4;

#[cfg(target_arch = "x86_64")]
mod x86;

/// `c[M×N] = init + A·b`, `A` `M×K` laid out as `layout`, `b` `K×N` row-major.
pub(crate) fn matmul(
    c: &mut [f32],
    a: &[f32],
    layout: Layout,
    b: &[f32],
    shape: (usize, usize, usize),
    init: Init<'_>,
) {
    matmul_then(c, a, layout, b, shape, init, Epilogue::None, None);
}

/// What [`matmul_then`] does to each output before it stores it.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Epilogue<'a> {
    /// Nothing.
    None,
    /// ReLU, `x.max(0.0)` (a layer's forward pass).
    Relu,
    /// ReLU's backward pass: the output where this matrix (`M×N`, the layer's
    /// forward outputs `y`) is `> 0`, `+0.0` elsewhere, as [`relu_backward`].
    ReluBackward(&'a [f32]),
}

/// [`matmul`], each output finished by `epi` in registers before it is stored
/// (saving a pass over `c`), and when `col_sums` is given, each column of the
/// result summed into it from zero, rows in order (a bias gradient, as
/// [`relu_backward`] sums it). The numbers are those of [`matmul`] followed by
/// the separate pass: the epilogue is elementwise, and the kernels store the
/// rows of a column in increasing order.
#[allow(clippy::too_many_arguments)]
pub(crate) fn matmul_then(
    c: &mut [f32],
    a: &[f32],
    layout: Layout,
    b: &[f32],
    (m, k, n): (usize, usize, usize),
    init: Init<'_>,
    epi: Epilogue<'_>,
    col_sums: Option<&mut [f32]>,
) {
    assert!(c.len() >= m * n && a.len() >= m * k && b.len() >= k * n);
    if let Init::Row(r) = init {
        assert!(r.len() >= n);
    }
    if let Epilogue::ReluBackward(y) = epi {
        assert!(y.len() >= m * n);
    }
    let sums = col_sums.map(|s| {
        let s = &mut s[..n];
        s.fill(0.0);
        s
    });
    let (rs, cs) = match layout {
        Layout::RowMajor => (k, 1),
        Layout::Transposed => (1, m),
    };
    let p = Operands {
        a,
        rs,
        cs,
        b,
        m,
        k,
        n,
        init,
        epi,
    };
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU supports the features the function is compiled for.
            return unsafe { x86::matmul_avx512(c, &p, sums) };
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: as above.
            return unsafe { x86::matmul_avx2(c, &p, sums) };
        }
    }
    body::<16>(c, &p, sums);
}

/// The operands of one product.
struct Operands<'a> {
    a: &'a [f32],
    /// Row and column strides of `A` in `a`.
    rs: usize,
    cs: usize,
    b: &'a [f32],
    m: usize,
    k: usize,
    n: usize,
    init: Init<'a>,
    /// Applied to every output before it is stored.
    epi: Epilogue<'a>,
}

/// `x` finished by `epi`, as output `at` of `c` (the portable path).
#[inline(always)]
fn finish(epi: Epilogue<'_>, x: f32, at: usize) -> f32 {
    match epi {
        Epilogue::None => x,
        Epilogue::Relu => x.max(0.0),
        Epilogue::ReluBackward(y) => {
            if y[at] > 0.0 {
                x
            } else {
                0.0
            }
        }
    }
}

#[inline(always)]
fn body<const NR: usize>(c: &mut [f32], p: &Operands<'_>, mut sums: Option<&mut [f32]>) {
    let mut i = 0;
    while i + MR <= p.m {
        rows::<MR, NR>(c, p, i, sums.as_deref_mut());
        i += MR;
    }
    while i < p.m {
        rows::<1, NR>(c, p, i, sums.as_deref_mut());
        i += 1;
    }
}

/// Rows `i0 .. i0+R` of `c`, in column blocks of `NR` (the last one narrower).
#[inline(always)]
fn rows<const R: usize, const NR: usize>(
    c: &mut [f32],
    p: &Operands<'_>,
    i0: usize,
    mut sums: Option<&mut [f32]>,
) {
    let n = p.n;
    // the finished row block, columns `j0 .. j0 + w`, stored row by row
    let mut store = |acc: &[[f32; NR]; R], j0: usize, w: usize| {
        for (r, acc) in acc.iter().enumerate() {
            let at = (i0 + r) * n + j0;
            for (j, &x) in acc[..w].iter().enumerate() {
                let x = finish(p.epi, x, at + j);
                c[at + j] = x;
                if let Some(s) = sums.as_deref_mut() {
                    s[j0 + j] += x;
                }
            }
        }
    };
    let mut j0 = 0;
    while j0 + NR <= n {
        let mut acc = [[0f32; NR]; R];
        if let Init::Row(row) = p.init {
            let row: &[f32; NR] = row[j0..j0 + NR].try_into().expect("NR wide");
            acc.iter_mut().for_each(|a| *a = *row);
        }
        for kk in 0..p.k {
            let brow: &[f32; NR] = p.b[kk * n + j0..kk * n + j0 + NR]
                .try_into()
                .expect("NR wide");
            for (r, acc) in acc.iter_mut().enumerate() {
                let av = p.a[(i0 + r) * p.rs + kk * p.cs];
                for (x, &w) in acc.iter_mut().zip(brow) {
                    *x = av.mul_add(w, *x);
                }
            }
        }
        store(&acc, j0, NR);
        j0 += NR;
    }
    if j0 < n {
        let w = n - j0;
        let mut acc = [[0f32; NR]; R];
        if let Init::Row(row) = p.init {
            acc.iter_mut()
                .for_each(|a| a[..w].copy_from_slice(&row[j0..n]));
        }
        for kk in 0..p.k {
            let brow = &p.b[kk * n + j0..kk * n + n];
            for (r, acc) in acc.iter_mut().enumerate() {
                let av = p.a[(i0 + r) * p.rs + kk * p.cs];
                for (x, &bw) in acc[..w].iter_mut().zip(brow) {
                    *x = av.mul_add(bw, *x);
                }
            }
        }
        store(&acc, j0, w);
    }
}

/// Partial sums of [`matmul_dot`]: `k` is split into this many interleaved chains.
const LANES: usize = 16;

/// `c[M×N] = init + A·btᵀ` with `A` `M×K` and `bt` `N×K`, both row-major: every
/// output is a dot product of two contiguous rows. For narrow outputs (`N` of 1 to
/// a few, where [`matmul`]'s column blocks would be mostly empty). Each dot product
/// runs as [`LANES`] interleaved fused chains (`k ≡ l mod LANES`), summed pairwise
/// in a fixed order, then added to the initial value: the same numbers on every path.
pub(crate) fn matmul_dot(
    c: &mut [f32],
    a: &[f32],
    bt: &[f32],
    (m, k, n): (usize, usize, usize),
    init: Init<'_>,
) {
    assert!(c.len() >= m * n && a.len() >= m * k && bt.len() >= k * n);
    if let Init::Row(r) = init {
        assert!(r.len() >= n);
    }
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU supports the features the function is compiled for.
            return unsafe { dot_avx512(c, a, bt, (m, k, n), init) };
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: as above.
            return unsafe { dot_avx2(c, a, bt, (m, k, n), init) };
        }
    }
    dot_body(c, a, bt, (m, k, n), init);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
unsafe fn dot_avx512(c: &mut [f32], a: &[f32], bt: &[f32], s: (usize, usize, usize), i: Init<'_>) {
    dot_x86(c, a, bt, s, i);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn dot_avx2(c: &mut [f32], a: &[f32], bt: &[f32], s: (usize, usize, usize), i: Init<'_>) {
    dot_x86(c, a, bt, s, i);
}

/// Blocks of four rows in registers ([`x86::dot_blocks`]), the rest portable.
///
/// SAFETY: the CPU has AVX2 and FMA; the caller checked the slices' lengths.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn dot_x86(
    c: &mut [f32],
    a: &[f32],
    bt: &[f32],
    (m, k, n): (usize, usize, usize),
    init: Init<'_>,
) {
    let done = x86::dot_blocks(c, a, bt, (m, k, n), init);
    if done < m {
        dot_body(
            &mut c[done * n..],
            &a[done * k..],
            bt,
            (m - done, k, n),
            init,
        );
    }
}

#[inline(always)]
fn dot_body(
    c: &mut [f32],
    a: &[f32],
    bt: &[f32],
    (m, k, n): (usize, usize, usize),
    init: Init<'_>,
) {
    let full = k / LANES * LANES;
    for i in 0..m {
        let ar = &a[i * k..(i + 1) * k];
        for j in 0..n {
            let br = &bt[j * k..(j + 1) * k];
            let mut acc = [0f32; LANES];
            for (ac, bc) in ar[..full]
                .chunks_exact(LANES)
                .zip(br[..full].chunks_exact(LANES))
            {
                for l in 0..LANES {
                    acc[l] = ac[l].mul_add(bc[l], acc[l]);
                }
            }
            for (l, (x, y)) in ar[full..].iter().zip(&br[full..]).enumerate() {
                acc[l] = x.mul_add(*y, acc[l]);
            }
            let mut w = LANES;
            while w > 1 {
                w /= 2;
                for l in 0..w {
                    acc[l] += acc[l + w];
                }
            }
            let start = match init {
                Init::Zero => 0.0,
                Init::Row(r) => r[j],
            };
            c[i * n + j] = start + acc[0];
        }
    }
}

/// `t[N×M] = sᵀ` for `s` `M×N` row-major.
pub(crate) fn transpose(s: &[f32], (m, n): (usize, usize), t: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX.
            return unsafe { x86::transpose_avx(s, (m, n), t) };
        }
    }
    transpose_portable(s, (m, n), t);
}

/// [`transpose`] element by element.
fn transpose_portable(s: &[f32], (m, n): (usize, usize), t: &mut [f32]) {
    for i in 0..m {
        for j in 0..n {
            t[j * m + i] = s[i * n + j];
        }
    }
}

/// The backward pass of ReLU on a batch, in place: `d` (`rows × n` row-major, the
/// gradient with respect to the outputs `y`) keeps its value where `y > 0` and
/// becomes `+0.0` elsewhere; when `bias_grad` is given, each column of the result
/// is summed into it, rows in order from zero (a layer's bias gradient), in the
/// same pass.
///
/// Hand-written for x86: auto-vectorised, the select (and the equivalent bitwise
/// AND with a comparison mask) compiled to masked stores of zero (`vmaskmovps`,
/// `vpmaskmovd`), which are slow on the development machine's Zen 4 core: 7-8 %
/// of the cycles of a driving step went to this loop (`perf annotate`). The AVX
/// code ANDs with the comparison and stores whole vectors. Both paths give the
/// same bits (the kept value or `+0.0`; the same additions in the same order).
pub(crate) fn relu_backward(y: &[f32], d: &mut [f32], n: usize, bias_grad: Option<&mut [f32]>) {
    assert_eq!(y.len(), d.len());
    assert!(n > 0 && d.len() % n == 0);
    if let Some(g) = &bias_grad {
        assert!(g.len() >= n);
    }
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX.
            return unsafe { x86::relu_backward_avx(y, d, n, bias_grad) };
        }
    }
    relu_backward_portable(y, d, n, bias_grad);
}

/// [`relu_backward`] element by element.
fn relu_backward_portable(y: &[f32], d: &mut [f32], n: usize, bias_grad: Option<&mut [f32]>) {
    let relu = |d: &mut f32, y: f32| *d = if y > 0.0 { *d } else { 0.0 };
    match bias_grad {
        None => d.iter_mut().zip(y).for_each(|(d, &y)| relu(d, y)),
        Some(g) => {
            let g = &mut g[..n];
            g.fill(0.0);
            for (dr, yr) in d.chunks_exact_mut(n).zip(y.chunks_exact(n)) {
                for ((d, &y), g) in dr.iter_mut().zip(yr).zip(g.iter_mut()) {
                    relu(d, y);
                    *g += *d;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn naive(
        a: &[f32],
        layout: Layout,
        b: &[f32],
        (m, k, n): (usize, usize, usize),
        init: Option<&[f32]>,
    ) -> Vec<f32> {
        let mut c = vec![0f32; m * n];
        for i in 0..m {
            for j in 0..n {
                let mut x = init.map_or(0.0, |r| r[j]);
                for kk in 0..k {
                    let av = match layout {
                        Layout::RowMajor => a[i * k + kk],
                        Layout::Transposed => a[kk * m + i],
                    };
                    x = av.mul_add(b[kk * n + j], x);
                }
                c[i * n + j] = x;
            }
        }
        c
    }

    #[test]
    fn every_shape_and_path_equals_the_naive_chain_bit_for_bit() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for &(m, k, n) in &[
            (1, 1, 1),
            (3, 5, 2),
            (4, 64, 64),
            (64, 64, 1),
            (7, 3, 70),
            (64, 4, 64),
            (5, 82, 33),
            (9, 64, 17),
            (64, 84, 64),
            (84, 64, 64),
            (82, 64, 64),
            (64, 64, 84),
            (64, 64, 2),
            (2, 64, 84),
            (13, 37, 21),
            (37, 13, 21),
            (6, 7, 16),
            (11, 9, 31),
            (12, 1, 48),
            (1, 82, 64),
            (2, 64, 64),
            (1, 64, 100),
            (2, 7, 40),
            (8, 84, 64),
        ] {
            let a: Vec<f32> = (0..m * k).map(|_| rng.random_range(-1.0..1.0)).collect();
            let b: Vec<f32> = (0..k * n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let bias: Vec<f32> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
            for layout in [Layout::RowMajor, Layout::Transposed] {
                for init in [None, Some(&bias[..])] {
                    let want = naive(&a, layout, &b, (m, k, n), init);
                    let mut got = vec![f32::NAN; m * n];
                    let i = init.map_or(Init::Zero, Init::Row);
                    matmul(&mut got, &a, layout, &b, (m, k, n), i);
                    assert_eq!(got, want, "{m}x{k}x{n} {layout:?}");
                    let mut portable = vec![f32::NAN; m * n];
                    let (rs, cs) = match layout {
                        Layout::RowMajor => (k, 1),
                        Layout::Transposed => (1, m),
                    };
                    let p = Operands {
                        a: &a,
                        rs,
                        cs,
                        b: &b,
                        m,
                        k,
                        n,
                        init: i,
                        epi: Epilogue::None,
                    };
                    body::<8>(&mut portable, &p, None);
                    assert_eq!(portable, want);
                    for (path, got) in every_path(&p) {
                        assert_eq!(got, want, "{path} {m}x{k}x{n} {layout:?}");
                    }
                }
            }
        }
    }

    /// The product of `p` by every path this CPU can run, each named.
    fn every_path(p: &Operands<'_>) -> Vec<(&'static str, Vec<f32>)> {
        every_path_with_sums(p, false)
            .into_iter()
            .map(|(name, c, _)| (name, c))
            .collect()
    }

    /// Every path's `c` and, when `sums`, its column sums.
    #[allow(clippy::type_complexity)]
    fn every_path_with_sums(
        p: &Operands<'_>,
        sums: bool,
    ) -> Vec<(&'static str, Vec<f32>, Vec<f32>)> {
        let mut out = Vec::new();
        let fresh = || (vec![f32::NAN; p.m * p.n], vec![0f32; p.n]);
        let (mut c, mut s) = fresh();
        body::<16>(&mut c, p, sums.then_some(&mut s[..]));
        out.push(("portable", c, s));
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::is_x86_feature_detected as has;
            if has!("avx2") && has!("fma") {
                let (mut c, mut s) = fresh();
                // SAFETY: the CPU has the features.
                unsafe { x86::matmul_avx2(&mut c, p, sums.then_some(&mut s[..])) };
                out.push(("avx2", c, s));
            }
            if has!("avx512f") {
                let (mut c, mut s) = fresh();
                // SAFETY: as above.
                unsafe { x86::matmul_avx512(&mut c, p, sums.then_some(&mut s[..])) };
                out.push(("avx512", c, s));
            }
        }
        out
    }

    #[test]
    fn every_epilogue_and_path_equals_the_product_then_the_separate_pass() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for &(m, k, n) in &[
            (64, 64, 64),
            (7, 3, 70),
            (13, 37, 21),
            (6, 1, 16),
            (64, 1, 64),
            (1, 5, 64),
            (2, 9, 40),
            (8, 3, 100),
        ] {
            let mut a: Vec<f32> = (0..m * k).map(|_| rng.random_range(-1.0..1.0)).collect();
            let b: Vec<f32> = (0..k * n).map(|_| rng.random_range(-1.0..1.0)).collect();
            // the first row of A zero: its outputs are the initial row, which
            // holds -0.0, +0.0 and NaN (ReLU's edge cases)
            a.iter_mut().take(k).for_each(|x| *x = 0.0);
            let bias: Vec<f32> = (0..n)
                .map(|j| match j % 5 {
                    0 => -0.0,
                    1 => 0.0,
                    2 => f32::NAN,
                    _ => rng.random_range(-1.0..1.0),
                })
                .collect();
            let y: Vec<f32> = (0..m * n)
                .map(|i| match i % 6 {
                    0 => -0.0,
                    1 => f32::NAN,
                    _ => rng.random_range(-1.0..1.0),
                })
                .collect();
            let mut plain = vec![f32::NAN; m * n];
            matmul(
                &mut plain,
                &a,
                Layout::RowMajor,
                &b,
                (m, k, n),
                Init::Row(&bias),
            );
            let mut relu = plain.clone();
            crate::nn::activate(wisemove_policy::Activation::Relu, &mut relu);
            let mut back = plain.clone();
            let mut back_sums = vec![f32::NAN; n];
            relu_backward(&y, &mut back, n, Some(&mut back_sums));
            let mut plain_sums = vec![0f32; n];
            for r in plain.chunks_exact(n) {
                plain_sums.iter_mut().zip(r).for_each(|(s, x)| *s += x);
            }
            for (epi, want, want_sums) in [
                (Epilogue::None, &plain, &plain_sums),
                (Epilogue::Relu, &relu, &plain_sums),
                (Epilogue::ReluBackward(&y), &back, &back_sums),
            ] {
                let p = Operands {
                    a: &a,
                    rs: k,
                    cs: 1,
                    b: &b,
                    m,
                    k,
                    n,
                    init: Init::Row(&bias),
                    epi,
                };
                for (path, c, s) in every_path_with_sums(&p, true) {
                    assert_eq!(bits(&c), bits(want), "{path} {epi:?} {m}x{k}x{n}");
                    if matches!(epi, Epilogue::ReluBackward(_)) {
                        assert_eq!(bits(&s), bits(want_sums), "{path} sums {m}x{k}x{n}");
                    }
                }
                let mut got = vec![f32::NAN; m * n];
                let mut sums = vec![f32::NAN; n];
                let shape = (m, k, n);
                let init = Init::Row(&bias);
                matmul_then(
                    &mut got,
                    &a,
                    Layout::RowMajor,
                    &b,
                    shape,
                    init,
                    epi,
                    Some(&mut sums),
                );
                assert_eq!(bits(&got), bits(want), "{epi:?} {m}x{k}x{n}");
            }
        }
    }

    #[test]
    fn every_path_of_the_transpose_moves_every_element() {
        for &(m, n) in &[
            (1, 1),
            (8, 8),
            (64, 64),
            (84, 64),
            (64, 2),
            (2, 64),
            (13, 21),
            (9, 17),
        ] {
            let s: Vec<f32> = (0..m * n).map(|x| x as f32).collect();
            let mut want = vec![f32::NAN; m * n];
            for i in 0..m {
                for j in 0..n {
                    want[j * m + i] = s[i * n + j];
                }
            }
            let mut t = vec![f32::NAN; m * n];
            transpose(&s, (m, n), &mut t);
            assert_eq!(t, want, "{m}x{n}");
            let mut t = vec![f32::NAN; m * n];
            transpose_portable(&s, (m, n), &mut t);
            assert_eq!(t, want, "portable {m}x{n}");
        }
    }

    #[test]
    fn every_path_of_the_dot_kernel_keeps_the_documented_order() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for &(m, k, n) in &[
            (1, 1, 1),
            (64, 64, 1),
            (64, 64, 2),
            (7, 37, 3),
            (5, 16, 2),
            (3, 90, 1),
            (7, 32, 3),
            (4, 48, 1),
            (9, 64, 2),
        ] {
            let a: Vec<f32> = (0..m * k).map(|_| rng.random_range(-1.0..1.0)).collect();
            let bt: Vec<f32> = (0..k * n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let bias: Vec<f32> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
            // by the definition: chain l sums the terms k ≡ l (mod LANES) in order,
            // then the chains are added pairwise, then to the initial value
            let mut want = vec![0f32; m * n];
            for i in 0..m {
                for j in 0..n {
                    let mut acc = [0f32; LANES];
                    for kk in 0..k {
                        acc[kk % LANES] = a[i * k + kk].mul_add(bt[j * k + kk], acc[kk % LANES]);
                    }
                    let mut w = LANES;
                    while w > 1 {
                        w /= 2;
                        for l in 0..w {
                            acc[l] += acc[l + w];
                        }
                    }
                    want[i * n + j] = bias[j] + acc[0];
                }
            }
            let init = Init::Row(&bias);
            let mut got = vec![f32::NAN; m * n];
            matmul_dot(&mut got, &a, &bt, (m, k, n), init);
            assert_eq!(got, want, "{m}x{k}x{n}");
            let mut got = vec![f32::NAN; m * n];
            dot_body(&mut got, &a, &bt, (m, k, n), init);
            assert_eq!(got, want, "portable {m}x{k}x{n}");
            #[cfg(target_arch = "x86_64")]
            {
                use std::arch::is_x86_feature_detected as has;
                if has!("avx2") && has!("fma") {
                    let mut got = vec![f32::NAN; m * n];
                    // SAFETY: the CPU has the features.
                    unsafe { dot_avx2(&mut got, &a, &bt, (m, k, n), init) };
                    assert_eq!(got, want, "avx2 {m}x{k}x{n}");
                }
                if has!("avx512f") {
                    let mut got = vec![f32::NAN; m * n];
                    // SAFETY: as above.
                    unsafe { dot_avx512(&mut got, &a, &bt, (m, k, n), init) };
                    assert_eq!(got, want, "avx512 {m}x{k}x{n}");
                }
            }
        }
    }

    #[test]
    fn relu_backward_is_the_select_on_every_path_bit_for_bit() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for &(rows, n) in &[(1, 1), (3, 7), (64, 64), (5, 8), (9, 17), (64, 1), (4, 70)] {
            // outputs with zeros of both signs and NaNs, gradients of both signs
            let y: Vec<f32> = (0..rows * n)
                .map(|i| match i % 7 {
                    0 => 0.0,
                    1 => -0.0,
                    2 => f32::NAN,
                    _ => rng.random_range(-1.0..1.0),
                })
                .collect();
            let d: Vec<f32> = (0..rows * n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let mut want = d.clone();
            let mut want_g = vec![0f32; n];
            for (dr, yr) in want.chunks_exact_mut(n).zip(y.chunks_exact(n)) {
                for j in 0..n {
                    dr[j] = if yr[j] > 0.0 { dr[j] } else { 0.0 };
                    want_g[j] += dr[j];
                }
            }
            for with_bias in [false, true] {
                let mut got = d.clone();
                let mut g = vec![f32::NAN; n];
                relu_backward(&y, &mut got, n, with_bias.then_some(&mut g[..]));
                assert_eq!(bits(&got), bits(&want), "{rows}x{n}");
                let mut portable = d.clone();
                let mut pg = vec![f32::NAN; n];
                relu_backward_portable(&y, &mut portable, n, with_bias.then_some(&mut pg[..]));
                assert_eq!(bits(&portable), bits(&want), "{rows}x{n}");
                if with_bias {
                    assert_eq!(bits(&g), bits(&want_g), "{rows}x{n}");
                    assert_eq!(bits(&pg), bits(&want_g), "{rows}x{n}");
                }
            }
        }
    }
}
