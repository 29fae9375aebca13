/* ah_dyn_vec_aba.h — internal to ah_dyn_batch.c (x86-64 GCC only): the ABA of
 * ah_dyn_aba_t.h instantiated on four states at once in GCC vector types (ah_v4d: one
 * state per element), fed from the rows by 4 x 4 transposes in registers.
 *
 * Every ABA row of a batch on x86-64 GCC goes through ah_v4_aba_lanes, whatever its
 * place: full groups, the last n mod 4 rows (on a group padded with copies of its
 * first row) and groups with an unsound row alike, so a row comes out the same bit for
 * bit wherever it falls in the batch or a thread's chunk. The results go into the lane
 * block of ah_dyn_batch.c (value j of lane l at [j * AH_DYN_BLOCK + l]) with its flags,
 * so run() stores them and hands unsound rows to the single call as for any block. */
#ifndef AH_DYN_VEC_ABA_H
#define AH_DYN_VEC_ABA_H

#include "ah_dyn_vec.h"
#include "ah_dyn_vec_crba.h"

/* the model's values that the ABA reads, each in every element (AH_LT_M): splatted once
 * per block, so that the kernel's products take them straight from memory; cols: what
 * the group's joint angles give through the mass matrix's constants (ah_v4_crba_cols),
 * with two of those constants, 2 p'_z and the total mass */
typedef struct {
    ah_v4d mass[3], mcom[9], inertia_o[27], joint_p[6], gravity, pz2, cm0;
    ah_v4_crba_cols_t cols;
} ah_v4_model_t;

AH_LANE_FN void ah_v4_model(const ah_dyn_model_t *m, ah_v4_model_t *v)
{
    int i;
    AH_UNROLL
    for (i = 0; i < 3; ++i) v->mass[i] = ah_v4_splat(m->mass[i]);
    AH_UNROLL
    for (i = 0; i < 9; ++i) v->mcom[i] = ah_v4_splat(m->mcom[i]);
    AH_UNROLL
    for (i = 0; i < 27; ++i) v->inertia_o[i] = ah_v4_splat(m->inertia_o[i]);
    AH_UNROLL
    for (i = 0; i < 6; ++i) v->joint_p[i] = ah_v4_splat(m->joint_p[i]);
    v->gravity = ah_v4_splat(m->gravity);
}

/* Pass 2's quantities that depend on the joint angles only, from the mass matrix's closed
 * forms instead of rigid-body transforms per state (AH_LT_ABA_COLS of ah_dyn_aba_t.h):
 * W_2 = X_2^T U_2 is its joint-2 column in {L1} (U_2 = I_2 e_6 = F_2), C_1 its composite
 * inertia of bodies 1 and 2 in {L1}, W = X_1^T W_2 and F_1b = X_1^T (C_1 e_6) its joint
 * columns in {B}, C_0 the composite inertia of the three bodies in {B}. */
AH_LANE_FN void ah_v4_aba_cols(const ah_v4_model_t *vm, ah_v4d W2[6], ah_v4d *cm1, ah_v4d ch1[3], ah_v4d cI1[9],
                               ah_v4d W[6], ah_v4d F1[6], ah_v4d *cm0, ah_v4d ch0[3], ah_v4d cI0[9])
{
    const ah_v4_crba_cols_t *b = &vm->cols;
    /* y[0] = (xx + yy) / 2 + 2 p'_z h_z (the shift that stage 1 of the mass matrix wants) */
    const ah_v4d sA = b->y[0] - vm->pz2 * b->h[2];
    int i;
    AH_UNROLL
    for (i = 0; i < 6; ++i) {
        W2[i] = b->f2[i];
        W[i] = b->f2c[i];
        F1[i] = b->f1[i];
        cI0[3 * ah_crba_ui[i] + ah_crba_uj[i]] = cI0[3 * ah_crba_uj[i] + ah_crba_ui[i]] = b->i0c[i];
    }
    AH_UNROLL
    for (i = 0; i < 3; ++i) {
        ch1[i] = b->h[i];
        ch0[i] = b->ch0[i];
    }
    *cm1 = vm->mass[1] + vm->mass[2];
    *cm0 = vm->cm0;
    cI1[0] = sA + b->y[1];
    cI1[4] = sA - b->y[1];
    cI1[8] = b->y[5];
    cI1[1] = cI1[3] = b->y[2];
    cI1[2] = cI1[6] = b->y[3];
    cI1[5] = cI1[7] = b->y[4];
}

/* The model of an ABA batch followed by the mass matrix's constants, set up once per
 * call (ah_aba_batch): the block functions get a pointer to m and find K behind it.
 * They read m there and do not copy it as the other block functions do: with the copy,
 * GCC 12 emitted a register-to-register vmovq that valgrind 3.19 cannot decode. */
typedef struct {
    ah_dyn_model_t m;
    ah_v4_crba_k K;
} ah_v4_aba_model_t;

static const ah_dyn_model_t *ah_v4_aba_setup(const ah_dyn_model_t *m, ah_v4_aba_model_t *am)
{
    am->m = *m;
    ah_v4_crba_setup(&am->m, &am->K);
    return &am->m;
}

/* ah_dyn_lane_t.h and ah_dyn_aba_t.h on four states: ah_v4_cross, ..., ah_v4_aba */
#undef AH_LT_T
#undef AH_LT_FN
#undef AH_LT_C
#undef AH_LT_MIN
#undef AH_LT_M
#define AH_LT_T ah_v4d
#define AH_LT_FN(f) ah_v4_##f
#define AH_LT_C(x) ah_v4_splat(x)
#define AH_LT_MIN(a, b) ah_v4_sel((a) < (b), (a), (b))
#define AH_LT_M ah_v4_model_t
#include "ah_dyn_lane_t.h"
#define AH_LT_ABA_COLS(m, W2, cm1, ch1, cI1, W, F1, cm0, ch0, cI0) \
    ah_v4_aba_cols(m, W2, cm1, ch1, cI1, W, F1, cm0, ch0, cI0)
#include "ah_dyn_aba_t.h"
#undef AH_LT_ABA_COLS

/* 4 rows of 8 values (stride 8) into o[j] = value j of each row */
AH_LANE_FN void ah_v4_rows8(const double *rows, ah_v4d o[8])
{
    ah_v4d r[4];
    int c, i;
    AH_UNROLL
    for (c = 0; c < 2; ++c) {
        AH_UNROLL
        for (i = 0; i < 4; ++i) memcpy(&r[i], rows + 8 * i + 4 * c, sizeof r[i]);
        ah_v4_transpose(r[0], r[1], r[2], r[3], o + 4 * c);
    }
}

/* all ones where the n values of a state and their sum are finite (nonfinite of
 * ah_dyn_batch.c: four chains) */
AH_LANE_FN ah_v4i ah_v4_finite(const ah_v4d *x, int n)
{
    ah_v4d s[4] = {{0.0}, {0.0}, {0.0}, {0.0}};
    int i;
    AH_UNROLL
    for (i = 0; i < n; ++i) s[i & 3] += x[i];
    s[0] = (s[0] + s[1]) + (s[2] + s[3]);
    return (s[0] - s[0]) == 0.0;
}

/* rows 0 .. 3 of xi, nu, u through the ABA: o[j] = value j of each state's nu_dot;
 * returns all ones where the state was sound (the flag of dyn3_block in ah_dyn_batch.c:
 * inputs and outputs finite, pose in range, pivots positive) */
AH_LANE_FN ah_v4i ah_v4_aba_rows(const ah_dyn_model_t *m, const ah_v4_crba_k *K, ah_v4_model_t *vm,
                                 const double *xi, const double *nu, const double *u, ah_v4d o[8])
{
    ah_v4d x[9] = {{0.0}}, R[9], Rj[18], v[8], w[8], c1, s1, c2, s2; /* x[8] set: GCC took its element-wise build for a read */
    ah_v4i ok = ah_v4_xi(xi, x);
    ok &= ah_v4_pose(m, x, R, Rj);
    ah_v4_sincos(x[7], &c1, &s1); /* the same expressions as in ah_v4_pose: computed once */
    ah_v4_sincos(x[8], &c2, &s2);
    ah_v4_crba_cols(K, c1, s1, c2, s2, &vm->cols);
    ah_v4_rows8(nu, v);
    ah_v4_rows8(u, w);
    ok &= ah_v4_aba(vm, R, Rj, v, w, o) > 0.0;
    return ok & ah_v4_finite(v, 8) & ah_v4_finite(w, 8) & ah_v4_finite(o, 8);
}

/* The block function of the ABA batch on x86-64 GCC: rows 0 .. n - 1 (n <= AH_DYN_BLOCK)
 * into the lane block out and flag (0 for a sound row, else NaN), in groups of four,
 * the last one padded with copies of its first row */
AH_LANE_FN void ah_v4_aba_lanes(const ah_dyn_model_t *m, const ah_v4_crba_k *K, int n, const double *xi,
                                const double *nu, const double *u, double *restrict out, double *restrict flag)
{
    double px[9 * 4], pv[8 * 4], pu[8 * 4];
    ah_v4_model_t vm;
    int g, l, j;
    ah_v4_model(m, &vm);
    vm.pz2 = K->pp[2] + K->pp[2];
    vm.cm0 = K->cm0;
    for (g = 0; g < n; g += 4) {
        const double *x = xi + 9 * g, *v = nu + 8 * g, *w = u + 8 * g;
        ah_v4d o[8], fl;
        ah_v4i ok;
        if (n - g < 4) {
            for (l = 0; l < 4; ++l) {
                int k = g + (l < n - g ? l : 0);
                memcpy(px + 9 * l, xi + 9 * k, 9 * sizeof *px);
                memcpy(pv + 8 * l, nu + 8 * k, 8 * sizeof *pv);
                memcpy(pu + 8 * l, u + 8 * k, 8 * sizeof *pu);
            }
            x = px;
            v = pv;
            w = pu;
        }
        ok = ah_v4_aba_rows(m, K, &vm, x, v, w, o);
        AH_UNROLL
        for (j = 0; j < 8; ++j) memcpy(out + j * AH_DYN_BLOCK + g, &o[j], sizeof o[j]);
        fl = ah_v4_sel(ok, ah_v4_splat(0.0), ah_v4_splat(NAN));
        memcpy(flag + g, &fl, sizeof fl);
    }
}

#endif /* AH_DYN_VEC_ABA_H */
