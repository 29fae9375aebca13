/* ah_dyn_vec.h — internal to ah_dyn_batch.c (x86-64 GCC only): the frames kernel of
 * ah_dyn_kernels.h written out on four states at once in GCC vector types (ah_v4d:
 * one state per element; the baseline x86-64 clone lowers each to two SSE2 halves),
 * so that its 64-value result goes from registers straight into the caller's rows
 * through 4 x 4 transposes, with no lane block in between.
 *
 * Each expression is the scalar kernel's, term for term and in its order: the
 * compiler's vectorised loop over the scalar kernel and this code round (and contract
 * into FMAs) alike, so a row is the same bit for bit whichever path computed it (the
 * block path of ah_dyn_batch.c still takes the unsound rows and a batch's tail).
 * Compare a change here with the block path bit for bit: written out this way, the
 * CRBA's composite inertias differed from it by an ulp in a few rows in 1000. */
#ifndef AH_DYN_VEC_H
#define AH_DYN_VEC_H

#include <emmintrin.h> /* SSE2 streaming stores: baseline x86-64, so both clones have them */
#include <float.h>

#include "ah_dyn_lane.h"

/* The helpers below take and return vectors by value; all are inlined (AH_LANE_FN), so no
 * call crosses an ABI boundary and GCC's note that the AVX calling convention differs
 * from the baseline one does not apply. GCC gives it at the end of the translation unit,
 * so it stays off for the includer. */
#pragma GCC diagnostic ignored "-Wpsabi"

typedef double ah_v4d __attribute__((vector_size(32)));
typedef long long ah_v4i __attribute__((vector_size(32)));

/* a 4 x 4 tile transposed in registers (unpack, then swap 128-bit halves: 8 shuffles) */
AH_LANE_FN void ah_v4_transpose(ah_v4d a, ah_v4d b, ah_v4d c, ah_v4d d, ah_v4d o[4])
{
    const ah_v4i lo = {0, 4, 2, 6}, hi = {1, 5, 3, 7}, h0 = {0, 1, 4, 5}, h1 = {2, 3, 6, 7};
    ah_v4d t0 = __builtin_shuffle(a, b, lo), t1 = __builtin_shuffle(a, b, hi);
    ah_v4d t2 = __builtin_shuffle(c, d, lo), t3 = __builtin_shuffle(c, d, hi);
    o[0] = __builtin_shuffle(t0, t2, h0);
    o[1] = __builtin_shuffle(t1, t3, h0);
    o[2] = __builtin_shuffle(t0, t2, h1);
    o[3] = __builtin_shuffle(t1, t3, h1);
}

/* values j .. j + 3 of four states (a, b, c, d: one value each, per state) into the rows
 * rows + w * s + j of states s = 0 .. 3 */
AH_LANE_FN void ah_v4_put(ah_v4d a, ah_v4d b, ah_v4d c, ah_v4d d, double *rows, int w, int j)
{
    ah_v4d o[4];
    int s;
    ah_v4_transpose(a, b, c, d, o);
    AH_UNROLL
    for (s = 0; s < 4; ++s) memcpy(rows + w * s + j, &o[s], sizeof o[s]);
}

AH_LANE_FN ah_v4d ah_v4_splat(double a)
{
    return (ah_v4d){a, a, a, a};
}

AH_LANE_FN ah_v4d ah_v4_sel(ah_v4i mask, ah_v4d a, ah_v4d b)
{
    return (ah_v4d)(((ah_v4i)a & mask) | ((ah_v4i)b & ~mask));
}

/* ah_lane_sincos, four at a time: its reduction and polynomials (AH_LANE_SINCOS_POLY), its
 * selects as blends */
AH_LANE_FN void ah_v4_sincos(ah_v4d x, ah_v4d *c_out, ah_v4d *s_out)
{
    ah_v4d ps, pc, q, s, c;
    ah_v4i odd;
    AH_LANE_SINCOS_POLY(ah_v4d, x, ps, pc, q);
    odd = (q == 1.0) | (q == 3.0);
    s = ah_v4_sel(odd, pc, ps);
    c = ah_v4_sel(odd, ps, pc);
    *s_out = ah_v4_sel(q >= 2.0, -s, s);
    *c_out = ah_v4_sel((q == 1.0) | (q == 2.0), -c, c);
}

AH_LANE_FN ah_v4d ah_v4_abs(ah_v4d x)
{
    return (ah_v4d)((ah_v4i)x & 0x7fffffffffffffffLL);
}

/* xi of states 0 .. 3 (rows of 9) into x[j] = value j of each; returns nonfinite(x) of
 * ah_dyn_batch.c as a mask: all ones where the state's sum was finite */
AH_LANE_FN ah_v4i ah_v4_xi(const double *xi, ah_v4d x[9])
{
    ah_v4d a[4], b[4], sum[4] = {{0.0, 0.0, 0.0, 0.0}, {0.0, 0.0, 0.0, 0.0}, {0.0, 0.0, 0.0, 0.0}, {0.0, 0.0, 0.0, 0.0}};
    ah_v4d t;
    int i;
    AH_UNROLL
    for (i = 0; i < 4; ++i) {
        memcpy(&a[i], xi + 9 * i, sizeof a[i]);
        memcpy(&b[i], xi + 9 * i + 4, sizeof b[i]);
    }
    ah_v4_transpose(a[0], a[1], a[2], a[3], x);
    ah_v4_transpose(b[0], b[1], b[2], b[3], x + 4);
    x[8] = (ah_v4d){xi[8], xi[17], xi[26], xi[35]};
    AH_UNROLL
    for (i = 0; i < 9; ++i) sum[i & 3] += x[i];
    t = (sum[0] + sum[1]) + (sum[2] + sum[3]);
    return (t - t) == 0.0;
}

/* ah_lane_joint_rot */
AH_LANE_FN void ah_v4_joint_rot(const double F[9], ah_v4d c, ah_v4d s, ah_v4d o[9])
{
    o[0] = c * F[0] + s * F[1];
    o[1] = -s * F[0] + c * F[1];
    o[2] = ah_v4_splat(F[2]);
    o[3] = c * F[3] + s * F[4];
    o[4] = -s * F[3] + c * F[4];
    o[5] = ah_v4_splat(F[5]);
    o[6] = c * F[6] + s * F[7];
    o[7] = -s * F[6] + c * F[7];
    o[8] = ah_v4_splat(F[8]);
}

/* lane_pose of ah_dyn_batch.c (ah_lane_sincos, ah_lane_pose) on four states; returns its
 * range test as a mask, all ones where the state passed */
AH_LANE_FN ah_v4i ah_v4_pose(const ah_dyn_model_t *m, const ah_v4d xi[9], ah_v4d R[9], ah_v4d Rj[18])
{
    ah_v4d c0, s0, c1, s1;
    ah_v4d w = xi[3], x = xi[4], y = xi[5], z = xi[6];
    ah_v4d n2 = w * w + x * x + y * y + z * z, inv = 1.0 / n2, sq = w * w - (x * x + y * y + z * z);
    ah_v4_sincos(xi[7], &c0, &s0);
    ah_v4_sincos(xi[8], &c1, &s1);
    AH_LANE_QUAT_R(R, w, x, y, z, sq, inv);
    ah_v4_joint_rot(m->joint_R, c0, s0, Rj);
    ah_v4_joint_rot(m->joint_R + 9, c1, s1, Rj + 9);
    return (n2 >= AH_LANE_Q2_MIN) & (n2 <= DBL_MAX) & (ah_v4_abs(xi[7]) <= AH_LANE_TRIG_MAX) &
           (ah_v4_abs(xi[8]) <= AH_LANE_TRIG_MAX);
}

AH_LANE_FN int ah_v4_all(ah_v4i mask)
{
    return (mask[0] & mask[1] & mask[2] & mask[3]) != 0;
}

/* ah_lane_row_next, four states at a time */
AH_LANE_FN void ah_v4_row_next(const ah_v4d a[4], const ah_v4d R[9], const double p[3], ah_v4d c[4])
{
    c[0] = a[0] * R[0] + a[1] * R[3] + a[2] * R[6];
    c[1] = a[0] * R[1] + a[1] * R[4] + a[2] * R[7];
    c[2] = a[0] * R[2] + a[1] * R[5] + a[2] * R[8];
    c[3] = a[0] * p[0] + a[1] * p[1] + a[2] * p[2] + a[3];
}

/* The store path of a large output (512 bytes per state for the frames and the mass
 * matrices): a batch's output larger than the core's L2 is not in the cache when it is
 * written (the work between two batches, N single calls in the bench, evicts it), so a
 * plain store first reads each line in from L3 or memory (read for ownership). Streaming
 * (non-temporal) stores skip that read, but only when each line is written whole before
 * the few write-combining buffers are needed for others: the kernels' results come as
 * 4-value pieces of four states' rows, 32 lines partly written at once, and streamed as they
 * come they ran at 300 ns per state (N = 10000; plain stores 65-75 after single calls).
 * So a group's rows are gathered in an L1 scratch and ah_v4_stream_rows streams them out
 * in address order: 36-43 ns per state after single calls; back to back, when the output is
 * still in L3, 30 against plain stores' 26-33. Prefetching the lines for writing
 * (prefetchw, 4 KiB ahead) instead gave 45-67. Smaller outputs stay with plain stores
 * (up to AH_DYN_STREAM_BYTES of ah_dyn_batch.c, 1 MiB: their lines can stay in L2 or L3,
 * and the gather's copy would be pure cost).
 *
 * ah_v4_stream_rows: count doubles (a multiple of 4, a constant so that the loop unrolls)
 * from src to dst (16-byte aligned) with streaming stores, in address order; the caller
 * fences (_mm_sfence) before anyone reads dst. */
AH_LANE_FN void ah_v4_stream_rows(const double *src, double *dst, int count)
{
    int i;
    AH_UNROLL
    for (i = 0; i < count; i += 4) {
        ah_v4d v;
        __m128d h0, h1;
        memcpy(&v, src + i, sizeof v);
        memcpy(&h0, &v, sizeof h0);
        memcpy(&h1, (const char *)&v + sizeof h0, sizeof h1);
        _mm_stream_pd(dst + i, h0);
        _mm_stream_pd(dst + i + 2, h1);
    }
}

/* ah_lane_frames on states 0 .. 3 of xi into their rows of T (64 each); returns 1 when all
 * four are sound. Else 0, T untouched: the rows went to spare (4 x 64) instead. The rows
 * go to one place or the other with no branch around the arithmetic: in one basic block
 * GCC contracts the products into FMAs as in the block path (across a branch it does not).
 * stream (a constant at each call): the rows go to an L1 scratch first and are streamed
 * out (see ah_v4_stream_rows; T and spare 16-byte aligned), else plain stores. Streamed
 * to T or spare alike: with the scratch read only when all four are sound, GCC sank part
 * of the arithmetic into that branch and rounded an ulp away from the block path. */
AH_LANE_FN int ah_v4_frames(const ah_dyn_model_t *m, const double *xi, double *T, double *spare, int stream)
{
    static const double e3[4] = {0.0, 0.0, 0.0, 1.0};
    ah_v4d x[9], R[9], Rj[18], H[9], e;
    int i, f, s, ok;
    double *d, rows[4 * 64] __attribute__((aligned(64)));
    ok = ah_v4_all(ah_v4_xi(xi, x) & ah_v4_pose(m, x, R, Rj));
    d = stream ? rows : ok ? T : spare;
    AH_UNROLL
    for (i = 0; i < 9; ++i) H[i] = ah_v4_splat(m->hook_R[i]);
    AH_UNROLL
    for (i = 0; i < 3; ++i) {
        ah_v4d r0[4] = {R[3 * i + 0], R[3 * i + 1], R[3 * i + 2], x[i]}, r1[4], r2[4], r3[4];
        ah_v4_row_next(r0, Rj, m->joint_p, r1);
        ah_v4_row_next(r1, Rj + 9, m->joint_p + 3, r2);
        ah_v4_row_next(r2, H, m->hook_p, r3);
        ah_v4_put(r0[0], r0[1], r0[2], r0[3], d, 64, 4 * i);
        ah_v4_put(r1[0], r1[1], r1[2], r1[3], d, 64, 16 + 4 * i);
        ah_v4_put(r2[0], r2[1], r2[2], r2[3], d, 64, 32 + 4 * i);
        ah_v4_put(r3[0], r3[1], r3[2], r3[3], d, 64, 48 + 4 * i);
    }
    memcpy(&e, e3, sizeof e);
    AH_UNROLL
    for (s = 0; s < 4; ++s)
        AH_UNROLL
        for (f = 12; f < 64; f += 16) memcpy(d + 64 * s + f, &e, sizeof e);
    if (stream) ah_v4_stream_rows(rows, ok ? T : spare, 4 * 64);
    return ok;
}

#endif /* AH_DYN_VEC_H */
