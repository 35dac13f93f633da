//! The dense layer's kernel: `y = W x + b`, several rows and lanes at a time, summed in a fixed
//! order.

/// `y = W x + b` for row-major `W`, [`ROWS`] rows at a time so that they share the loads of `x`
/// and keep enough independent sums in flight to fill the floating-point units.
pub(super) fn dense(w: &[f32], bias: &[f32], x: &[f32], y: &mut [f32]) {
    let n = x.len();
    if n == 0 {
        return;
    }
    let blocks = w.chunks_exact(ROWS * n);
    let rest = blocks.remainder();
    let (bias_blocks, rest_bias) = bias.as_chunks::<ROWS>();
    let (y_blocks, rest_y) = y.as_chunks_mut::<ROWS>();
    for ((block, b), out) in blocks.zip(bias_blocks).zip(y_blocks) {
        let mut rows = block.chunks_exact(n);
        let (Some(r0), Some(r1), Some(r2), Some(r3)) = (rows.next(), rows.next(), rows.next(), rows.next()) else {
            continue;
        };
        for ((o, s), b) in out.iter_mut().zip(dot4([r0, r1, r2, r3], x)).zip(b) {
            *o = s + b;
        }
    }
    for ((row, b), o) in rest.chunks_exact(n).zip(rest_bias).zip(rest_y) {
        *o = dot1(row, x) + b;
    }
}

/// Rows [`dense`] works on together.
const ROWS: usize = 4;
/// Independent partial sums per row; two SSE or NEON registers, one AVX register.
const LANES: usize = 8;

type Lanes = [f32; LANES];

#[inline(always)]
fn mul_add(acc: &mut Lanes, w: &Lanes, x: &Lanes) {
    for ((a, w), x) in acc.iter_mut().zip(w).zip(x) {
        *a += w * x;
    }
}

fn tail_dot(w: &[f32], x: &[f32]) -> f32 {
    w.iter().zip(x).fold(0.0, |s, (w, x)| s + w * x)
}

/// Four rows' dot products with `x`.
#[inline(never)]
fn dot4(rows: [&[f32]; ROWS], x: &[f32]) -> [f32; ROWS] {
    let (x_chunks, x_tail) = x.as_chunks::<LANES>();
    let [(c0, t0), (c1, t1), (c2, t2), (c3, t3)] = rows.map(|r| r.as_chunks::<LANES>());
    let mut acc = [[0.0; LANES]; ROWS];
    for ((((xk, w0), w1), w2), w3) in x_chunks.iter().zip(c0).zip(c1).zip(c2).zip(c3) {
        let [a0, a1, a2, a3] = &mut acc;
        mul_add(a0, w0, xk);
        mul_add(a1, w1, xk);
        mul_add(a2, w2, xk);
        mul_add(a3, w3, xk);
    }
    finish(&acc, [t0, t1, t2, t3].map(|t| tail_dot(t, x_tail)))
}

/// One row's dot product with `x`.
#[inline(never)]
fn dot1(row: &[f32], x: &[f32]) -> f32 {
    let (x_chunks, x_tail) = x.as_chunks::<LANES>();
    let (w_chunks, w_tail) = row.as_chunks::<LANES>();
    let mut acc = [[0.0; LANES]];
    for (xk, wk) in x_chunks.iter().zip(w_chunks) {
        let [a] = &mut acc;
        mul_add(a, wk, xk);
    }
    let [sum] = finish(&acc, [tail_dot(w_tail, x_tail)]);
    sum
}

/// Adds up each row's lanes and tail, in a fixed order so that results are reproducible.
// This and the dot products stay out of line on purpose: inlined, the vectoriser splits the
// accumulators into mismatched lane pairs, or spills them, and the loops run 2–5 times slower.
#[inline(never)]
fn finish<const R: usize>(acc: &[Lanes; R], tails: [f32; R]) -> [f32; R] {
    let mut sums = tails;
    for (sum, &[s0, s1, s2, s3, s4, s5, s6, s7]) in sums.iter_mut().zip(acc) {
        *sum = *sum + (s0 + s4) + (s1 + s5) + (s2 + s6) + (s3 + s7);
    }
    sums
}
