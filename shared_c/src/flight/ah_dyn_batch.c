/* ah_dyn_batch.c — forward kinematics on a prebuilt model and the batch entries of
 * ah_dyn_batch.h: the kernels of ah_dyn_kernels.h (the very ones the single calls
 * run) inlined into loops over states that the compiler vectorises across states.
 *
 * How a batch runs, a block of AH_DYN_BLOCK rows at a time:
 *  1. a branch-free loop computes every row into a scratch block together with a
 *     flag that is 0 when the row was sound: inputs and outputs finite (s - s of
 *     their sum is 0 only for a finite sum), |q|^2 in range, |theta| within the lane sine's range,
 *     the pivots positive;
 *  2. sound rows are copied out; any other row is handed to the single call, which
 *     returns its exact status, writes nothing on failure and takes libm's sine for
 *     a huge angle. What is the same for every row is not moved through the block:
 *     the frames' last rows [0 0 0 1] are stored as constants, and the mass matrix's
 *     lower triangle is read from its upper one (the matrix is exactly symmetric).
 * The frames skip the block on x86-64 GCC: ah_dyn_vec.h computes four rows at a time in
 * vector registers and transposes them straight into the output (about 40 % fewer
 * instructions per state), and only a group with an unsound row, and the last n mod 4
 * rows, go through a block. So does the mass matrix (ah_dyn_vec_crba.h, the model's
 * constants hoisted: 45 % fewer), and there even those groups come from its one vector
 * kernel, padded to four, so that a row's bits never depend on where it falls. An
 * output over AH_DYN_STREAM_BYTES goes out with streaming stores, whole lines in address
 * order (the frames: four rows at a time gathered in L1 first, see ah_v4_stream_rows).
 * On x86-64 Linux with GCC the loops are compiled twice (target_clones: x86-64-v3,
 * i.e. AVX2 and FMA, and the portable default, chosen once at load time by the CPU)
 * at -O3 with FMA contraction: a row differs from the single call (plain -O2 code)
 * by rounding only, a few ulps. Elsewhere (the Cortex-M7) they are plain scalar loops.
 * A thread's part of a batch stores its rows as the whole batch would (ah_*_batch_part). */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#pragma GCC optimize("O3", "fp-contract=fast")
#define AH_DYN_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#define AH_DYN_CLONES_ON 1
#else
#define AH_DYN_CLONES
#endif

#include "aerohook/ah_dyn_batch.h"

#include <float.h>
#include <stdint.h>
#include "ah_dyn_kernels.h"
#include "ah_spatial.h"
#if defined(AH_DYN_CLONES_ON)
#include "ah_dyn_vec.h"
#include "ah_dyn_vec_crba.h"
#endif

#define AH_DYN_BLOCK 16

#if defined(AH_DYN_CLONES_ON)
#include "ah_dyn_vec_aba.h"
#endif

int ah_frames_md(const ah_dyn_model_t *m, const double xi[9], double T_W[64])
{
    double R[9], Rj[18];
    int st;
    if (m == 0 || xi == 0 || T_W == 0) return AH_ERR_ARG;
    st = ah_dyn_pose(m, xi, R, Rj); /* finiteness, |q|, R_fix Rot_z(theta) per joint */
    if (st != AH_OK) return st;     /* the only failure: T_W is untouched */
    ah_lane_frames(m, R, Rj, xi, T_W);
    return AH_OK;
}

/* 0 when all n values are finite and their sum does not overflow, else NaN (s - s is
 * 0 only for finite s). An overflowing sum of finite values only sends the row to the
 * single call, which then decides; one add per value, in four independent chains (one
 * chain of 64 dependent adds made the check the longest latency of the CRBA block). */
AH_LANE_FN double nonfinite(const double *x, int n)
{
    double s[4] = {0.0, 0.0, 0.0, 0.0};
    int i;
    AH_UNROLL
    for (i = 0; i < n; ++i) s[i & 3] += x[i];
    s[0] = (s[0] + s[1]) + (s[2] + s[3]);
    return s[0] - s[0];
}

/* nonfinite over the upper triangle (diagonal included) of a symmetric 8 x 8 matrix:
 * the lower one holds the same values */
AH_LANE_FN double nonfinite_sym8(const double *x)
{
    double s[4] = {0.0, 0.0, 0.0, 0.0};
    int i, j;
    AH_UNROLL
    for (i = 0; i < 8; ++i)
        AH_UNROLL
        for (j = i; j < 8; ++j) s[j & 3] += x[8 * i + j];
    s[0] = (s[0] + s[1]) + (s[2] + s[3]);
    return s[0] - s[0];
}

/* a row's poses; returns 0 when xi was in range for them, else NaN */
AH_LANE_FN double lane_pose(const ah_dyn_model_t *m, const double xi[9], double R[9], double Rj[18])
{
    double c[2], s[2], q2;
    ah_lane_sincos(xi[7], &c[0], &s[0]);
    ah_lane_sincos(xi[8], &c[1], &s[1]);
    q2 = ah_lane_pose(m, xi, c, s, R, Rj);
    return (q2 >= AH_LANE_Q2_MIN && q2 <= DBL_MAX && fabs(xi[7]) <= AH_LANE_TRIG_MAX &&
            fabs(xi[8]) <= AH_LANE_TRIG_MAX) ? 0.0 : NAN;
}

#if defined(AH_DYN_CLONES_ON)
/* 4 x 4 tiles of doubles transposed in registers (GCC vector extensions; the default
 * clone lowers them to SSE2 pairs) */
AH_LANE_FN void tile4_rows(const double *s0, const double *s1, const double *s2, const double *s3, ah_v4d o[4])
{
    ah_v4d a, b, c, d;
    memcpy(&a, s0, sizeof a);
    memcpy(&b, s1, sizeof b);
    memcpy(&c, s2, sizeof c);
    memcpy(&d, s3, sizeof d);
    ah_v4_transpose(a, b, c, d, o);
}

AH_LANE_FN void tile4_regs(const double *src, long ss, ah_v4d o[4])
{
    tile4_rows(src, src + ss, src + 2 * ss, src + 3 * ss, o);
}

AH_LANE_FN void tile4(const double *src, long ss, double *dst, long ds)
{
    ah_v4d o[4];
    int i;
    tile4_regs(src, ss, o);
    AH_UNROLL
    for (i = 0; i < 4; ++i) memcpy(dst + i * ds, &o[i], sizeof o[i]);
}
#endif

/* Rows k0 .. k0 + n - 1 (n <= AH_DYN_BLOCK) of an (N, w) array into the columns of a
 * block, s[j * AH_DYN_BLOCK + l]: the kernels' loops then read each input as one
 * contiguous vector. The lanes past n repeat the first row (a full block is computed,
 * so the loop has a fixed count; those lanes are never copied out). A full block
 * moves in 4 x 4 tiles where they are available. */
AH_LANE_FN void to_lanes(const double *rows, int w, int n, double *s)
{
    int l, j;
#if defined(AH_DYN_CLONES_ON)
    if (n == AH_DYN_BLOCK) {
        int l0, j0;
        for (l0 = 0; l0 < AH_DYN_BLOCK; l0 += 4) {
            for (j0 = 0; j0 + 4 <= w; j0 += 4) tile4(rows + w * l0 + j0, w, s + j0 * AH_DYN_BLOCK + l0, AH_DYN_BLOCK);
            for (j = j0; j < w; ++j)
                AH_UNROLL
                for (l = 0; l < 4; ++l) s[j * AH_DYN_BLOCK + l0 + l] = rows[w * (l0 + l) + j];
        }
        return;
    }
#endif
    for (l = 0; l < AH_DYN_BLOCK; ++l) {
        const double *r = rows + w * (l < n ? l : 0);
        AH_UNROLL
        for (j = 0; j < w; ++j) s[j * AH_DYN_BLOCK + l] = r[j];
    }
}

AH_LANE_FN void lane_in(const double *s, int w, int l, double *x)
{
    int j;
    AH_UNROLL
    for (j = 0; j < w; ++j) x[j] = s[j * AH_DYN_BLOCK + l];
}

AH_LANE_FN void lane_out(const double *o, int w, int l, double *s)
{
    int j;
    AH_UNROLL
    for (j = 0; j < w; ++j) s[j * AH_DYN_BLOCK + l] = o[j];
}

/* lane_out for a symmetric 8 x 8: the upper triangle (diagonal included) only */
AH_LANE_FN void lane_out_sym8(const double *o, int l, double *s)
{
    int j;
    AH_UNROLL
    for (j = 0; j < 64; ++j)
        if ((j & 7) >= (j >> 3)) s[j * AH_DYN_BLOCK + l] = o[j];
}

/* lane_out for the four 4 x 4 frames without their constant last rows [0 0 0 1], which
 * from_lanes_frames writes itself */
AH_LANE_FN void lane_out_frames(const double *o, int l, double *s)
{
    int j;
    AH_UNROLL
    for (j = 0; j < 64; ++j)
        if ((j & 15) < 12) s[j * AH_DYN_BLOCK + l] = o[j];
}

/* One block of an (xi, nu, X) -> 8 kernel (ABA when aba, else RNEA), the kind a constant
 * at each call so that it folds away */
AH_LANE_FN void dyn3_block(int aba, const ah_dyn_model_t *m, int n, const double *xi, const double *nu,
                           const double *w3, double *restrict out, double *restrict flag)
{
    double xs[AH_NQ * AH_DYN_BLOCK], vs[AH_NV * AH_DYN_BLOCK], ws[AH_NV * AH_DYN_BLOCK];
    int l;
    to_lanes(xi, AH_NQ, n, xs);
    to_lanes(nu, AH_NV, n, vs);
    to_lanes(w3, AH_NV, n, ws);
    for (l = 0; l < AH_DYN_BLOCK; ++l) {
        double x[AH_NQ], v[AH_NV], w[AH_NV], o[AH_NV], R[9], Rj[18], ok, piv = 1.0;
        lane_in(xs, AH_NQ, l, x);
        lane_in(vs, AH_NV, l, v);
        lane_in(ws, AH_NV, l, w);
        ok = lane_pose(m, x, R, Rj);
        if (aba) piv = ah_lane_aba(m, R, Rj, v, w, o);
        else ah_lane_rnea(m, R, Rj, v, w, o);
        flag[l] = ok + (piv > 0.0 ? 0.0 : NAN) + nonfinite(x, AH_NQ) + nonfinite(v, AH_NV) + nonfinite(w, AH_NV) +
                  nonfinite(o, AH_NV);
        lane_out(o, AH_NV, l, out);
    }
}

/* One block of an xi -> 64 kernel (CRBA when crba, else the frames) */
AH_LANE_FN void xi_block(int crba, const ah_dyn_model_t *m, int n, const double *xi, double *restrict out,
                         double *restrict flag)
{
    double xs[AH_NQ * AH_DYN_BLOCK];
    int l;
    to_lanes(xi, AH_NQ, n, xs);
    for (l = 0; l < AH_DYN_BLOCK; ++l) {
        double x[AH_NQ], o[64], R[9], Rj[18], ok;
        lane_in(xs, AH_NQ, l, x);
        ok = lane_pose(m, x, R, Rj);
        if (crba) ah_lane_crba(m, R, Rj, o);
        else ah_lane_frames(m, R, Rj, x, o);
        flag[l] = ok + nonfinite(x, AH_NQ) + (crba ? nonfinite_sym8(o) : 0.0);
        if (crba) lane_out_sym8(o, l, out);
        else lane_out_frames(o, l, out);
    }
}

/* The block functions: the model copied locally first, so that no store in the loop can alias it */
#if defined(AH_DYN_CLONES_ON)
/* The ABA's, on x86-64 GCC: the four-state vector kernel of ah_dyn_vec_aba.h for every row.
 * Its AVX2 build is scheduled for Zen's pipelines (tune=znver2: 5 to 10 % less time per
 * row on this EPYC than generic tuning; any x86-64-v3 CPU runs it), which target_clones
 * cannot say, so the build is picked here by the CPU as target_clones would pick it */
#define AH_ABA_LANES_FN(name, attr)                                                                        \
    attr static void name(const ah_dyn_model_t *mp, int n, const double *xi, const double *nu, const double *u, \
                          double *restrict out, double *restrict flag)                                     \
    {                                                                                                     \
        const ah_v4_aba_model_t *am = (const ah_v4_aba_model_t *)mp; /* ah_aba_batch's copy */            \
        ah_v4_aba_lanes(&am->m, &am->K, n, xi, nu, u, out, flag);                                         \
    }
AH_ABA_LANES_FN(aba_lanes_v3, __attribute__((target("arch=x86-64-v3,tune=znver2"))))
AH_ABA_LANES_FN(aba_lanes_base, )
#if __GNUC__ >= 12
#define AH_CPU_V3 __builtin_cpu_supports("x86-64-v3")
#else
#define AH_CPU_V3 (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && __builtin_cpu_supports("bmi2"))
#endif

static void aba_block(const ah_dyn_model_t *mp, int n, const double *xi, const double *nu, const double *u,
                      double *restrict out, double *restrict flag)
{
    (AH_CPU_V3 ? aba_lanes_v3 : aba_lanes_base)(mp, n, xi, nu, u, out, flag);
}
#else
AH_DYN_CLONES static void aba_block(const ah_dyn_model_t *mp, int n, const double *xi, const double *nu,
                                    const double *u, double *restrict out, double *restrict flag)
{
    const ah_dyn_model_t m = *mp;
    dyn3_block(1, &m, n, xi, nu, u, out, flag);
}
#endif

AH_DYN_CLONES static void rnea_block(const ah_dyn_model_t *mp, int n, const double *xi, const double *nu,
                                     const double *nd, double *restrict out, double *restrict flag)
{
    const ah_dyn_model_t m = *mp;
    dyn3_block(0, &m, n, xi, nu, nd, out, flag);
}

/* an xi -> 64 block function (b and c unused), one per kernel */
#define AH_XI_BLOCK_FN(name, crba)                                                                          \
    AH_DYN_CLONES static void name(const ah_dyn_model_t *mp, int n, const double *xi, const double *b,     \
                                   const double *c, double *restrict out, double *restrict flag)           \
    {                                                                                                       \
        const ah_dyn_model_t m = *mp;                                                                       \
        (void)b;                                                                                            \
        (void)c;                                                                                            \
        xi_block(crba, &m, n, xi, out, flag);                                                               \
    }
#if !defined(AH_DYN_CLONES_ON) /* there, crba_group below */
AH_XI_BLOCK_FN(crba_block, 1)
#endif
AH_XI_BLOCK_FN(frames_block, 0)

/* Where value j of an output row is in the block: column j, except for a symmetric 8 x 8
 * (sym) whose strictly lower triangle is read from the upper one (never stored) */
AH_LANE_FN int src_col(int j, int sym)
{
    return sym && (j & 7) < (j >> 3) ? 8 * (j & 7) + (j >> 3) : j;
}

/* one 4 x 4 tile of from_lanes: values j0 .. j0 + 3 of rows l0 .. l0 + 3 of the block into
 * the four rows at dst (row l0's first value) */
AH_LANE_FN void from_tile(const double *restrict s, int w, int sym, int l0, int j0, double *restrict dst)
{
#if defined(AH_DYN_CLONES_ON)
    ah_v4d o[4];
    int i;
    tile4_rows(s + src_col(j0, sym) * AH_DYN_BLOCK + l0, s + src_col(j0 + 1, sym) * AH_DYN_BLOCK + l0,
               s + src_col(j0 + 2, sym) * AH_DYN_BLOCK + l0, s + src_col(j0 + 3, sym) * AH_DYN_BLOCK + l0, o);
    AH_UNROLL
    for (i = 0; i < 4; ++i) memcpy(dst + w * i + j0, &o[i], sizeof o[i]);
#else
    int l, j;
    for (l = 0; l < 4; ++l)
        for (j = 0; j < 4; ++j) dst[w * l + j0 + j] = s[src_col(j0 + j, sym) * AH_DYN_BLOCK + l0 + l];
#endif
}

/* The inverse of to_lanes for the first n rows: rows[w * l + j] = s[src_col(j) * AH_DYN_BLOCK + l],
 * in 4 x 4 tiles (w is a multiple of 4); stream: four rows at a time gathered in an L1
 * scratch, then streamed out in address order (ah_v4_stream_rows: tiles streamed as they
 * come leave lines partly written; rows 16-byte aligned). The stream test is outside the
 * loops: inside, it kept the tile loops rolled, or GCC hoisted the tiles shared by both
 * branches into a stack copy (26 instructions per state more for the mass matrices). */
AH_LANE_FN void from_lanes(const double *restrict s, int w, int sym, int n, double *restrict rows, int stream)
{
    int j0, l0 = 0, l, j;
#if defined(AH_DYN_CLONES_ON)
    if (stream) {
        for (; l0 + 4 <= n; l0 += 4) {
            double g[4 * 64] __attribute__((aligned(64)));
            AH_UNROLL
            for (j0 = 0; j0 < w; j0 += 4) from_tile(s, w, sym, l0, j0, g);
            ah_v4_stream_rows(g, rows + w * l0, 4 * w);
        }
    }
#else
    (void)stream;
#endif
    for (; l0 + 4 <= n; l0 += 4)
        AH_UNROLL
        for (j0 = 0; j0 < w; j0 += 4) from_tile(s, w, sym, l0, j0, rows + w * l0);
    for (l = l0; l < n; ++l)
        for (j = 0; j < w; ++j) rows[w * l + j] = s[src_col(j, sym) * AH_DYN_BLOCK + l];
}

/* from_lanes for the output kinds: constant widths unroll the tile loop into fixed offsets */
AH_DYN_CLONES static void from_lanes8(const double *restrict s, int n, double *restrict rows, int stream)
{
    from_lanes(s, AH_NV, 0, n, rows, stream);
}

/* the mass matrices: the upper triangle is in the block (lane_out_sym8) */
AH_DYN_CLONES static void from_lanes_sym8(const double *restrict s, int n, double *restrict rows, int stream)
{
    from_lanes(s, 64, 1, n, rows, stream);
}

/* from_lanes for the frames, four rows at dst: the constant row [0 0 0 1] of each 4 x 4
 * frame is stored as it is, the other rows come from the block (lane_out_frames left those
 * rows unset) */
AH_LANE_FN void frames_tiles(const double *restrict s, int l0, double *restrict dst)
{
    static const double e3[4] = {0.0, 0.0, 0.0, 1.0};
    int f, r, l;
    AH_UNROLL
    for (f = 0; f < 64; f += 16) {
        AH_UNROLL
        for (r = 0; r < 12; r += 4) from_tile(s, 64, 0, l0, f + r, dst);
        AH_UNROLL
        for (l = 0; l < 4; ++l) memcpy(dst + 64 * l + f + 12, e3, sizeof e3);
    }
}

AH_DYN_CLONES static void from_lanes_frames(const double *restrict s, int n, double *restrict rows, int stream)
{
    int l0 = 0, l, j;
#if defined(AH_DYN_CLONES_ON)
    if (stream) { /* as in from_lanes */
        for (; l0 + 4 <= n; l0 += 4) {
            double g[4 * 64] __attribute__((aligned(64)));
            frames_tiles(s, l0, g);
            ah_v4_stream_rows(g, rows + 64 * l0, 4 * 64);
        }
    }
#else
    (void)stream;
#endif
    for (; l0 + 4 <= n; l0 += 4) frames_tiles(s, l0, rows + 64 * l0);
    for (l = l0; l < n; ++l)
        for (j = 0; j < 64; ++j) rows[64 * l + j] = (j & 15) < 12 ? s[j * AH_DYN_BLOCK + l] : (j & 15) == 15;
}

/* An output larger than this goes out with streaming stores: it would not stay in the
 * core's cache anyway, and a normal store first reads each line it writes. Also into
 * rows that start mid-line (numpy's 16-byte alignment): plain stores there made the
 * frames into an out= array 1.3x slower (N = 10000, with single calls in between) */
#ifndef AH_DYN_STREAM_BYTES
#define AH_DYN_STREAM_BYTES (1024L * 1024L)
#endif

/* whether a batch of n rows of out_len values at out goes out with streaming stores (16-byte
 * aligned rows only). n is the whole batch's, also for a part (a thread's chunk) of it: a part
 * storing normally into a large output reads each line in first (two threads took 1.3x to 1.8x
 * one thread's time). run decides once for its direct paths, and fences. */
AH_LANE_FN int stream_out(long n, long out_len, const double *out)
{
    return n * out_len * (long)sizeof(double) > AH_DYN_STREAM_BYTES && ((uintptr_t)out & 15u) == 0;
}

/* The direct path (the frames; on x86-64 GCC): groups of four states through the vector
 * kernel of ah_dyn_vec.h straight into their rows of out. Returns how many rows it
 * wrote: n rounded down to a multiple of 4, or up to the first group with an unsound
 * state, which (with the tail) goes through the blocks and their single-call fallback. */
typedef long (*direct_fn)(const ah_dyn_model_t *m, long n, const double *xi, double *out, int stream);

#if defined(AH_DYN_CLONES_ON)
/* the groups of four up to the first unsound one; stream is a constant at each call, so
 * each call site inlines its own store path */
AH_LANE_FN long frames_groups(const ah_dyn_model_t *m, long n, const double *xi, double *restrict out,
                              double *spare, int stream)
{
    long k;
    for (k = 0; k + 4 <= n; k += 4)
        if (!ah_v4_frames(m, xi + AH_NQ * k, out + 64 * k, spare, stream)) break;
    return k;
}

AH_DYN_CLONES static long frames_direct(const ah_dyn_model_t *mp, long n, const double *xi, double *restrict out,
                                        int stream)
{
    const ah_dyn_model_t m = *mp;
    double spare[4 * 64] __attribute__((aligned(64)));
    /* streamed: the caller (run) fences */
    return stream ? frames_groups(&m, n, xi, out, spare, 1) : frames_groups(&m, n, xi, out, spare, 0);
}
#else
#define frames_direct 0
#endif

typedef void (*block_fn)(const ah_dyn_model_t *m, int n, const double *a, const double *b, const double *c,
                         double *out, double *flag);
typedef int (*row_fn)(const ah_dyn_model_t *m, const double *a, const double *b, const double *c, double *out);

static int crba_row(const ah_dyn_model_t *m, const double *a, const double *b, const double *c, double *out)
{
    (void)b;
    (void)c;
    return ah_mass_matrix_md(m, a, out);
}

static int frames_row(const ah_dyn_model_t *m, const double *a, const double *b, const double *c, double *out)
{
    (void)b;
    (void)c;
    return ah_frames_md(m, a, out);
}

#if defined(AH_DYN_CLONES_ON)
/* the CRBA on x86-64 GCC (ah_dyn_vec_crba.h): its direct path is ah_v4_crba_direct, and
 * this its block function for a group the direct path stopped at (a tail, an unsound row) */
static void crba_group(const ah_dyn_model_t *m, int n, const double *xi, const double *b, const double *c,
                       double *restrict out, double *restrict flag)
{
    (void)b;
    (void)c;
    ah_v4_crba_group(m, n, xi, out, flag, AH_DYN_BLOCK);
}
#endif

/* out row k (out_len values) from the rows k of a (9 per row) and of b, c (8 per row, or
 * absent): blocks through blk, unsound rows through the single call row; the n rows are
 * part of a batch of n_all (the stores' choice) */
static int run(block_fn blk, direct_fn direct, row_fn row, int nin, long out_len, const ah_dyn_model_t *m, long n,
               long n_all, const double *a, const double *b, const double *c, double *out, long *bad_row)
{
    double tmp[AH_DYN_BLOCK * 64], flag[AH_DYN_BLOCK];
    int first = AH_OK, stream, nb = 0;
    long k0;
    if (bad_row != 0) *bad_row = -1;
    if (m == 0 || n < 0 || (n > 0 && (a == 0 || out == 0 || (nin == 3 && (b == 0 || c == 0))))) return AH_ERR_ARG;
    stream = stream_out(n_all > n ? n_all : n, out_len, out);
    for (k0 = 0; k0 < n; k0 += nb) {
        int l;
        const double *bk, *ck;
        if (direct != 0) { /* a block of 4 rows only where the direct path stopped */
            k0 += direct(m, n - k0, a + AH_NQ * k0, out + out_len * k0, stream);
            if (k0 >= n) break;
            nb = n - k0 < 4 ? (int)(n - k0) : 4;
        } else {
            nb = n - k0 < AH_DYN_BLOCK ? (int)(n - k0) : AH_DYN_BLOCK;
        }
        bk = nin == 3 ? b + AH_NV * k0 : 0;
        ck = nin == 3 ? c + AH_NV * k0 : 0;
        blk(m, nb, a + AH_NQ * k0, bk, ck, tmp, flag);
        for (l = 0; l < nb && flag[l] == 0.0; ++l) {
        }
        if (l == nb) { /* the common case: every row sound */
            if (out_len == AH_NV) from_lanes8(tmp, nb, out + out_len * k0, stream);
            else if (blk == frames_block) from_lanes_frames(tmp, nb, out + out_len * k0, stream);
            else from_lanes_sym8(tmp, nb, out + out_len * k0, stream);
            continue;
        }
        for (l = 0; l < nb; ++l) {
            long k = k0 + l, j;
            double *dst = out + out_len * k;
            if (flag[l] == 0.0) { /* the frames' constant rows and the mass matrix's lower triangle are not in tmp */
                int sym = out_len == 64 && blk != frames_block;
                for (j = 0; j < out_len; ++j)
                    dst[j] = blk == frames_block && (j & 15) >= 12 ? (j & 15) == 15
                                                                   : tmp[src_col((int)j, sym) * AH_DYN_BLOCK + l];
                continue;
            }
            {
                int st = row(m, a + AH_NQ * k, bk ? bk + AH_NV * l : 0, ck ? ck + AH_NV * l : 0, dst);
                if (st < 0 && first == AH_OK) {
                    first = st;
                    if (bad_row != 0) *bad_row = k;
                }
            }
        }
    }
#if defined(AH_DYN_CLONES_ON)
    if (stream) _mm_sfence(); /* streamed stores are weakly ordered: done before the caller reads */
#endif
    return first;
}

int ah_aba_batch_part(const ah_dyn_model_t *m, long n, long n_all, const double *xi, const double *nu,
                      const double *u_B, double *nu_dot, long *bad_row)
{
#if defined(AH_DYN_CLONES_ON) /* the blocks find the constants behind the model (ah_v4_aba_model_t) */
    ah_v4_aba_model_t am;
    if (m != 0) m = ah_v4_aba_setup(m, &am);
#endif
    return run(aba_block, 0, ah_aba_md, 3, AH_NV, m, n, n_all, xi, nu, u_B, nu_dot, bad_row);
}

int ah_rnea_batch_part(const ah_dyn_model_t *m, long n, long n_all, const double *xi, const double *nu,
                       const double *nu_dot, double *u_B, long *bad_row)
{
    return run(rnea_block, 0, ah_rnea_md, 3, AH_NV, m, n, n_all, xi, nu, nu_dot, u_B, bad_row);
}

int ah_mass_matrix_batch_part(const ah_dyn_model_t *m, long n, long n_all, const double *xi, double *M,
                              long *bad_row)
{
#if defined(AH_DYN_CLONES_ON)
    return run(crba_group, ah_v4_crba_direct, crba_row, 1, AH_NV * AH_NV, m, n, n_all, xi, 0, 0, M, bad_row);
#else
    return run(crba_block, 0, crba_row, 1, AH_NV * AH_NV, m, n, n_all, xi, 0, 0, M, bad_row);
#endif
}

int ah_frames_batch_part(const ah_dyn_model_t *m, long n, long n_all, const double *xi, double *T_W, long *bad_row)
{
    return run(frames_block, frames_direct, frames_row, 1, 64, m, n, n_all, xi, 0, 0, T_W, bad_row);
}

int ah_aba_batch(const ah_dyn_model_t *m, long n, const double *xi, const double *nu, const double *u_B,
                 double *nu_dot, long *bad_row)
{
    return ah_aba_batch_part(m, n, n, xi, nu, u_B, nu_dot, bad_row);
}

int ah_rnea_batch(const ah_dyn_model_t *m, long n, const double *xi, const double *nu, const double *nu_dot,
                  double *u_B, long *bad_row)
{
    return ah_rnea_batch_part(m, n, n, xi, nu, nu_dot, u_B, bad_row);
}

int ah_mass_matrix_batch(const ah_dyn_model_t *m, long n, const double *xi, double *M, long *bad_row)
{
    return ah_mass_matrix_batch_part(m, n, n, xi, M, bad_row);
}

int ah_frames_batch(const ah_dyn_model_t *m, long n, const double *xi, double *T_W, long *bad_row)
{
    return ah_frames_batch_part(m, n, n, xi, T_W, bad_row);
}

int ah_dyn_rows(int fn, const ah_dyn_model_t *m, long n, const double *xi, const double *b, const double *c,
                double *out, long *bad_row)
{
    static const row_fn rows[4] = {ah_aba_md, ah_rnea_md, crba_row, frames_row};
    static const long out_len[4] = {AH_NV, AH_NV, AH_NV * AH_NV, 64};
    int first = AH_OK, nin;
    long k;
    if (bad_row != 0) *bad_row = -1;
    if (fn < AH_DYN_ROWS_ABA || fn > AH_DYN_ROWS_FRAMES) return AH_ERR_ARG;
    nin = fn <= AH_DYN_ROWS_RNEA ? 3 : 1;
    if (m == 0 || n < 0 || (n > 0 && (xi == 0 || out == 0 || (nin == 3 && (b == 0 || c == 0))))) return AH_ERR_ARG;
    for (k = 0; k < n; ++k) {
        int st = rows[fn](m, xi + AH_NQ * k, nin == 3 ? b + AH_NV * k : 0, nin == 3 ? c + AH_NV * k : 0,
                          out + out_len[fn] * k);
        if (st < 0 && first == AH_OK) {
            first = st;
            if (bad_row != 0) *bad_row = k;
        }
    }
    return first;
}
