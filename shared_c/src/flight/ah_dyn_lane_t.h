/* ah_dyn_lane_t.h — internal: the spatial algebra of the straight-line kernels (RBDA
 * ch. 2) written once for any element type, so that the scalar kernels (double: the
 * single calls, the simulated world, the batch blocks) and the vector ones of
 * ah_dyn_vec_aba.h (one state per vector element) are the same expressions and round
 * alike. No include guard: an includer instantiates it by defining
 *   AH_LT_T       the element type (double, or a GCC vector of doubles),
 *   AH_LT_FN(f)   the name of helper f (ah_lane_f for double),
 *   AH_LT_C(x)    a double constant as an AH_LT_T (x itself for double),
 *   AH_LT_MIN(a, b)  the smaller of a and b, b when they are unordered.
 * ah_dyn_lane.h defines them for double. */

AH_LANE_FN void AH_LT_FN(cross)(const AH_LT_T a[3], const AH_LT_T b[3], AH_LT_T o[3])
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

AH_LANE_FN void AH_LT_FN(mulv)(const AH_LT_T R[9], const AH_LT_T v[3], AH_LT_T o[3])
{
    o[0] = R[0] * v[0] + R[1] * v[1] + R[2] * v[2];
    o[1] = R[3] * v[0] + R[4] * v[1] + R[5] * v[2];
    o[2] = R[6] * v[0] + R[7] * v[1] + R[8] * v[2];
}

AH_LANE_FN void AH_LT_FN(tmulv)(const AH_LT_T R[9], const AH_LT_T v[3], AH_LT_T o[3])
{
    o[0] = R[0] * v[0] + R[3] * v[1] + R[6] * v[2];
    o[1] = R[1] * v[0] + R[4] * v[1] + R[7] * v[2];
    o[2] = R[2] * v[0] + R[5] * v[1] + R[8] * v[2];
}

/* mc = X mp: a motion from the parent to the child frame (RBDA ch. 2):
 * omega_c = R^T omega, v_c = R^T (v + omega x p) */
AH_LANE_FN void AH_LT_FN(motion_in)(const AH_LT_T R[9], const AH_LT_T p[3], const AH_LT_T mp[6], AH_LT_T mc[6])
{
    AH_LT_T t[3];
    AH_LT_FN(cross)(mp + 3, p, t);
    t[0] += mp[0];
    t[1] += mp[1];
    t[2] += mp[2];
    AH_LT_FN(tmulv)(R, t, mc);
    AH_LT_FN(tmulv)(R, mp + 3, mc + 3);
}

/* fp = X^T fc: a force from the child to the parent frame: f = R f_c, n = R n_c + p x f */
AH_LANE_FN void AH_LT_FN(force_out)(const AH_LT_T R[9], const AH_LT_T p[3], const AH_LT_T fc[6], AH_LT_T fp[6])
{
    AH_LT_T pf[3];
    AH_LT_FN(mulv)(R, fc, fp);
    AH_LT_FN(mulv)(R, fc + 3, fp + 3);
    AH_LT_FN(cross)(p, fp, pf);
    fp[3] += pf[0];
    fp[4] += pf[1];
    fp[5] += pf[2];
}

/* f = I v for a rigid inertia (mass ms, first moment h = m c, rotational inertia Io
 * about the frame origin; RBDA ch. 2): f = m v - h x omega, n = Io omega + h x v */
AH_LANE_FN void AH_LT_FN(rigid_apply)(AH_LT_T ms, const AH_LT_T h[3], const AH_LT_T Io[9], const AH_LT_T v[6],
                                      AH_LT_T f[6])
{
    AH_LT_T hw[3], hv[3];
    AH_LT_FN(cross)(h, v + 3, hw);
    AH_LT_FN(cross)(h, v, hv);
    f[0] = ms * v[0] - hw[0];
    f[1] = ms * v[1] - hw[1];
    f[2] = ms * v[2] - hw[2];
    f[3] = Io[0] * v[3] + Io[1] * v[4] + Io[2] * v[5] + hv[0];
    f[4] = Io[3] * v[3] + Io[4] * v[4] + Io[5] * v[5] + hv[1];
    f[5] = Io[6] * v[3] + Io[7] * v[4] + Io[8] * v[5] + hv[2];
}

/* o = v x* f, the spatial force cross product (RBDA ch. 2): [omega x f; omega x n + v x f] */
AH_LANE_FN void AH_LT_FN(cross_force)(const AH_LT_T v[6], const AH_LT_T f[6], AH_LT_T o[6])
{
    AH_LT_T a[3], b[3];
    AH_LT_FN(cross)(v + 3, f, o);
    AH_LT_FN(cross)(v + 3, f + 3, a);
    AH_LT_FN(cross)(v, f, b);
    o[3] = a[0] + b[0];
    o[4] = a[1] + b[1];
    o[5] = a[2] + b[2];
}

/* The rigid inertia (m, h, I) of a child carried to its parent and added to (mp, hp, Ip)
 * (X^T I X of RBDA ch. 2 for a rigid body, kept as 10 numbers):
 * h' = R h, I' = R I R^T + 2 (h'.p) 1 - (h' p^T + p h'^T) + m (|p|^2 1 - p p^T), hp += h' + m p. */
AH_LANE_FN void AH_LT_FN(rigid_out)(const AH_LT_T R[9], const AH_LT_T p[3], AH_LT_T m, const AH_LT_T h[3],
                                    const AH_LT_T I[9], AH_LT_T *mp, AH_LT_T hp[3], AH_LT_T Ip[9])
{
    AH_LT_T t[9], hr[3], hd, p2;
    int i, j;
    AH_UNROLL
    for (i = 0; i < 3; ++i)
        AH_UNROLL
        for (j = 0; j < 3; ++j) t[3 * i + j] = R[3 * i] * I[j] + R[3 * i + 1] * I[3 + j] + R[3 * i + 2] * I[6 + j];
    AH_LT_FN(mulv)(R, h, hr);
    hd = hr[0] * p[0] + hr[1] * p[1] + hr[2] * p[2];
    p2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
    AH_UNROLL
    for (i = 0; i < 3; ++i)
        AH_UNROLL
        for (j = i; j < 3; ++j) {
            AH_LT_T v = t[3 * i] * R[3 * j] + t[3 * i + 1] * R[3 * j + 1] + t[3 * i + 2] * R[3 * j + 2];
            v += (i == j ? 2.0 * hd + m * p2 : AH_LT_C(0.0)) - (hr[i] * p[j] + p[i] * hr[j]) - m * p[i] * p[j];
            Ip[3 * i + j] += v;
            if (j != i) Ip[3 * j + i] += v;
        }
    AH_UNROLL
    for (i = 0; i < 3; ++i) hp[i] += hr[i] + m * p[i];
    *mp += m;
}
