/* aerohook.vision._vis: the CPython entry of ah_vis (numpy arrays in and out, one call per frame
 * and step with all markers at once). Every argument is checked here: a wrong dtype or shape is a
 * TypeError / ValueError naming the argument, a NaN or infinite corner a ValueError; the C core
 * then runs without the GIL where it touches only its own buffers. */
#define PY_SSIZE_T_CLEAN
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <Python.h>
#include <numpy/arrayobject.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "ah_vis.h"

static const char *type_name(int type)
{
    return type == NPY_DOUBLE ? "float64" : type == NPY_UINT8 ? "uint8" : type == NPY_INT32 ? "int32" : "bool";
}

/* a C-contiguous aligned native array of `type` with `nd` dims (-1: any size) or NULL with the error set */
static PyArrayObject *arr(PyObject *o, const char *name, int type, int nd, const npy_intp *dims, const char *shape)
{
    PyArrayObject *a = (PyArrayObject *)o;
    int i;
    if (!PyArray_Check(o) || PyArray_TYPE(a) != type) {
        PyErr_Format(PyExc_TypeError, "%s: expected a numpy %s array of shape %s, got %s", name,
                     type_name(type), shape,
                     PyArray_Check(o) ? PyArray_DESCR(a)->typeobj->tp_name : Py_TYPE(o)->tp_name);
        return NULL;
    }
    if (PyArray_NDIM(a) != nd) {
        PyErr_Format(PyExc_ValueError, "%s: expected shape %s, got %d dimensions", name, shape, PyArray_NDIM(a));
        return NULL;
    }
    for (i = 0; i < nd; i++) {
        if (dims[i] >= 0 && PyArray_DIM(a, i) != dims[i]) {
            PyErr_Format(PyExc_ValueError, "%s: expected shape %s, got size %zd in dimension %d", name, shape,
                         (Py_ssize_t)PyArray_DIM(a, i), i);
            return NULL;
        }
    }
    if (!PyArray_ISALIGNED(a) || !PyArray_ISNOTSWAPPED(a) ||
        (type != NPY_UINT8 && !PyArray_IS_C_CONTIGUOUS(a))) {
        PyErr_Format(PyExc_ValueError, "%s: expected a C-contiguous native-endian array", name);
        return NULL;
    }
    return a;
}

static int all_finite(const double *v, npy_intp n, const char *name)
{
    npy_intp i;
    for (i = 0; i < n; i++) {
        if (!isfinite(v[i])) {
            PyErr_Format(PyExc_ValueError, "%s: not finite (NaN or infinite value at flat index %zd)", name,
                         (Py_ssize_t)i);
            return -1;
        }
    }
    return 0;
}

/* the camera of K (3 x 3) and OpenCV's distortion vector (4, 5, 8, 12 or 14 coefficients) */
static int camera(PyObject *K_o, PyObject *d_o, ah_vis_cam_t *c)
{
    static const npy_intp k3[2] = {3, 3};
    PyArrayObject *K = arr(K_o, "K", NPY_DOUBLE, 2, k3, "(3, 3)"), *d;
    const double *k, *dv;
    npy_intp n;
    int i;
    if (!K)
        return -1;
    if (!PyArray_Check(d_o) || PyArray_TYPE((PyArrayObject *)d_o) != NPY_DOUBLE ||
        !PyArray_IS_C_CONTIGUOUS((PyArrayObject *)d_o)) {
        PyErr_SetString(PyExc_TypeError, "dist: expected a C-contiguous float64 array");
        return -1;
    }
    d = (PyArrayObject *)d_o;
    n = PyArray_SIZE(d);
    if (n != 4 && n != 5 && n != 8 && n != 12 && n != 14) {
        PyErr_Format(PyExc_ValueError, "dist: expected 4, 5, 8, 12 or 14 coefficients, got %zd", (Py_ssize_t)n);
        return -1;
    }
    k = (const double *)PyArray_DATA(K);
    dv = (const double *)PyArray_DATA(d);
    if (all_finite(k, 9, "K") || all_finite(dv, n, "dist"))
        return -1;
    if (!(k[0] > 0.0 && k[4] > 0.0)) {
        PyErr_SetString(PyExc_ValueError, "K: fx and fy must be > 0");
        return -1;
    }
    if (n == 14 && (dv[12] != 0.0 || dv[13] != 0.0)) {
        PyErr_SetString(PyExc_ValueError, "dist: the tilted-sensor terms (tauX, tauY) are not supported");
        return -1;
    }
    c->fx = k[0];
    c->fy = k[4];
    c->cx = k[2];
    c->cy = k[5];
    for (i = 0; i < AH_VIS_NDIST; i++)
        c->k[i] = i < n ? dv[i] : 0.0;
    return 0;
}

typedef struct {
    int nd;
    npy_intp dims[3];
    int type;
} spec_t;

/* the n result arrays of `spec` into o[]; 0, or -1 with none left allocated */
static int new_arrays(int n, const spec_t *spec, PyObject **o)
{
    int i;
    for (i = 0; i < n; i++) {
        o[i] = PyArray_SimpleNew(spec[i].nd, (npy_intp *)spec[i].dims, spec[i].type);
        if (!o[i]) {
            while (i-- > 0)
                Py_DECREF(o[i]);
            return -1;
        }
    }
    return 0;
}

static double *dbl(PyObject *o) { return (double *)PyArray_DATA((PyArrayObject *)o); }

static PyObject *py_edge_fit(PyObject *self, PyObject *args, PyObject *kw)
{
    static char *kwl[] = {"gray", "corners", "K", "dist", "bits", "max_move", "max_depth", "n", "m", NULL};
    static const npy_intp g2[2] = {-1, -1}, c3[3] = {-1, 4, 2};
    PyObject *g_o, *c_o, *K_o, *d_o, *out, *good;
    PyArrayObject *g, *co;
    int bits, n = 16, m = 25;
    double max_move = 2.0, max_depth = 6.0;
    ah_vis_cam_t cam;
    ah_vis_image_t im;
    npy_intp M;
    (void)self;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "OOOOi|ddii", kwl, &g_o, &c_o, &K_o, &d_o, &bits, &max_move,
                                     &max_depth, &n, &m))
        return NULL;
    if (!(g = arr(g_o, "gray", NPY_UINT8, 2, g2, "(H, W)")) || !(co = arr(c_o, "corners", NPY_DOUBLE, 3, c3, "(M, 4, 2)")) ||
        camera(K_o, d_o, &cam))
        return NULL;
    if (PyArray_DIM(g, 0) < 1 || PyArray_DIM(g, 1) < 1) {
        PyErr_SetString(PyExc_ValueError, "gray: empty image");
        return NULL;
    }
    if (PyArray_STRIDE(g, 1) != 1 || PyArray_STRIDE(g, 0) < PyArray_DIM(g, 1)) {
        PyErr_SetString(PyExc_ValueError, "gray: rows must be contiguous bytes");
        return NULL;
    }
    if (bits < 1 || n < 3 || m < 7 || n > AH_VIS_MAX_SAMPLES || m > AH_VIS_MAX_SAMPLES) {
        PyErr_Format(PyExc_ValueError, "edge_fit: needs bits >= 1, 3 <= n <= %d, 7 <= m <= %d", AH_VIS_MAX_SAMPLES,
                     AH_VIS_MAX_SAMPLES);
        return NULL;
    }
    if (!(max_move >= 0.0) || !(max_depth > 0.0)) {
        PyErr_SetString(PyExc_ValueError, "edge_fit: max_move must be >= 0 and max_depth > 0 px");
        return NULL;
    }
    M = PyArray_DIM(co, 0);
    if (all_finite((const double *)PyArray_DATA(co), 8 * M, "corners"))
        return NULL;
    {
        spec_t sp[2] = {{3, {M, 4, 2}, NPY_DOUBLE}, {1, {M, 0, 0}, NPY_BOOL}};
        PyObject *o[2];
        if (new_arrays(2, sp, o))
            return NULL;
        out = o[0], good = o[1];
    }
    im.img = (const unsigned char *)PyArray_DATA(g);
    im.width = (long)PyArray_DIM(g, 1);
    im.height = (long)PyArray_DIM(g, 0);
    im.stride = (long)PyArray_STRIDE(g, 0);
    Py_BEGIN_ALLOW_THREADS
    ah_vis_edge_fit(&im, &cam, (long)M, (const double *)PyArray_DATA(co), bits, n, m, max_move, max_depth,
                    (double *)PyArray_DATA((PyArrayObject *)out), (unsigned char *)PyArray_DATA((PyArrayObject *)good));
    Py_END_ALLOW_THREADS
    return Py_BuildValue("(NN)", out, good);
}

static PyObject *py_marker_poses(PyObject *self, PyObject *args, PyObject *kw)
{
    static char *kwl[] = {"corners", "sizes", "K", "dist", "priors", "has_prior", "tol", "ambiguity_ratio",
                          "ambiguity_margin_px", "harmless", "max_reproj_px", NULL};
    static const npy_intp c3[3] = {-1, 4, 2};
    PyObject *c_o, *z_o, *K_o, *d_o, *p_o, *h_o, *out, *flags;
    PyArrayObject *co, *z, *p, *h;
    ah_vis_choice_cfg_t cfg;
    ah_vis_cam_t cam;
    double tol;
    npy_intp M, i;
    const double *cr, *sz;
    const unsigned char *has;
    (void)self;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "OOOOOOddddd", kwl, &c_o, &z_o, &K_o, &d_o, &p_o, &h_o, &tol,
                                     &cfg.ambiguity_ratio, &cfg.ambiguity_margin_px, &cfg.harmless, &cfg.max_reproj_px))
        return NULL;
    if (!(co = arr(c_o, "corners", NPY_DOUBLE, 3, c3, "(M, 4, 2)")))
        return NULL;
    M = PyArray_DIM(co, 0);
    {
        npy_intp m1[1] = {M}, m3[3] = {M, 3, 3};
        if (!(z = arr(z_o, "sizes", NPY_DOUBLE, 1, m1, "(M,)")) || !(p = arr(p_o, "priors", NPY_DOUBLE, 3, m3, "(M, 3, 3)")) ||
            !(h = arr(h_o, "has_prior", NPY_BOOL, 1, m1, "(M,)")) || camera(K_o, d_o, &cam))
            return NULL;
    }
    cr = (const double *)PyArray_DATA(co);
    sz = (const double *)PyArray_DATA(z);
    has = (const unsigned char *)PyArray_DATA(h);
    if (all_finite(cr, 8 * M, "corners"))
        return NULL;
    for (i = 0; i < M; i++) {
        if (!(sz[i] > 0.0) || !isfinite(sz[i])) {
            char msg[96];
            snprintf(msg, sizeof msg, "sizes: marker %ld has side %g (must be > 0 m)", (long)i, sz[i]);
            PyErr_SetString(PyExc_ValueError, msg);
            return NULL;
        }
        if (has[i] && all_finite((const double *)PyArray_DATA(p) + 9 * i, 9, "priors"))
            return NULL;
    }
    {
        spec_t sp[2] = {{3, {M, 2, 7}, NPY_DOUBLE}, {2, {M, 4, 0}, NPY_INT32}};
        PyObject *o[2];
        if (new_arrays(2, sp, o))
            return NULL;
        out = o[0], flags = o[1];
    }
    Py_BEGIN_ALLOW_THREADS
    for (i = 0; i < M; i++) {
        double sol[2][7];
        int n = ah_vis_ippe_square(&cam, cr + 8 * i, sz[i], sol);
        ah_vis_choose(&cfg, n, (const double(*)[7])sol, has[i] ? (const double *)PyArray_DATA(p) + 9 * i : NULL, tol,
                      (double(*)[7])(dbl(out) + 14 * i),
                      (int *)PyArray_DATA((PyArrayObject *)flags) + 4 * i);
    }
    Py_END_ALLOW_THREADS
    return Py_BuildValue("(NN)", out, flags);
}

static PyObject *py_ippe_square(PyObject *self, PyObject *args)
{
    static const npy_intp c2[2] = {4, 2};
    PyObject *c_o, *K_o, *d_o, *out;
    PyArrayObject *co;
    double size;
    ah_vis_cam_t cam;
    int n;
    (void)self;
    if (!PyArg_ParseTuple(args, "OdOO", &c_o, &size, &K_o, &d_o))
        return NULL;
    if (!(co = arr(c_o, "corners", NPY_DOUBLE, 2, c2, "(4, 2)")) || camera(K_o, d_o, &cam) ||
        all_finite((const double *)PyArray_DATA(co), 8, "corners"))
        return NULL;
    if (!(size > 0.0) || !isfinite(size)) {
        char msg[64];
        snprintf(msg, sizeof msg, "size: %g (must be > 0 m)", size);
        PyErr_SetString(PyExc_ValueError, msg);
        return NULL;
    }
    {
        spec_t sp[1] = {{2, {2, 7, 0}, NPY_DOUBLE}};
        if (new_arrays(1, sp, &out))
            return NULL;
    }
    n = ah_vis_ippe_square(&cam, (const double *)PyArray_DATA(co), size, (double(*)[7])dbl(out));
    if (n == 0) {
        Py_DECREF(out);
        Py_RETURN_NONE;
    }
    return out;
}

static PyObject *py_rigid(PyObject *self, PyObject *args, PyObject *kw)
{
    static char *kwl[] = {"obj", "img", "K", "dist", "starts", "refine", "ambiguity_ratio", "ambiguity_margin_px",
                          "sigma_floor_px", NULL};
    static const npy_intp o2[2] = {-1, 3}, s2[2] = {-1, 18};
    PyObject *o_o, *i_o, *K_o, *d_o, *s_o, *rv, *tv, *cv;
    PyArrayObject *o, *im, *st;
    int refine, rc;
    double ratio, margin, floor_px;
    ah_vis_cam_t cam;
    ah_vis_rigid_t res;
    npy_intp N;
    (void)self;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "OOOOOpddd", kwl, &o_o, &i_o, &K_o, &d_o, &s_o, &refine, &ratio, &margin,
                                     &floor_px))
        return NULL;
    if (!(o = arr(o_o, "obj", NPY_DOUBLE, 2, o2, "(N, 3)")))
        return NULL;
    N = PyArray_DIM(o, 0);
    {
        npy_intp i2[2] = {N, 2};
        if (!(im = arr(i_o, "img", NPY_DOUBLE, 2, i2, "(N, 2)")) || !(st = arr(s_o, "starts", NPY_DOUBLE, 2, s2, "(S, 18)")) ||
            camera(K_o, d_o, &cam))
            return NULL;
    }
    if (N < 3 || N > AH_VIS_MAX_POINTS) {
        PyErr_Format(PyExc_ValueError, "obj: needs 3 to %d points, got %zd", AH_VIS_MAX_POINTS, (Py_ssize_t)N);
        return NULL;
    }
    if (PyArray_DIM(st, 0) < 1 || PyArray_DIM(st, 0) > AH_VIS_MAX_STARTS) {
        PyErr_Format(PyExc_ValueError, "starts: needs 1 to %d starts, got %zd", AH_VIS_MAX_STARTS,
                     (Py_ssize_t)PyArray_DIM(st, 0));
        return NULL;
    }
    if (all_finite((const double *)PyArray_DATA(o), 3 * N, "obj") || all_finite((const double *)PyArray_DATA(im), 2 * N, "img") ||
        all_finite((const double *)PyArray_DATA(st), 18 * PyArray_DIM(st, 0), "starts"))
        return NULL;
    Py_BEGIN_ALLOW_THREADS
    rc = ah_vis_rigid(&cam, (long)N, (const double *)PyArray_DATA(o), (const double *)PyArray_DATA(im),
                      (int)PyArray_DIM(st, 0), (const double(*)[18])PyArray_DATA(st), refine, ratio, margin, floor_px, &res);
    Py_END_ALLOW_THREADS
    if (rc != 0)
        Py_RETURN_NONE;
    {
        spec_t sp[3] = {{1, {3, 0, 0}, NPY_DOUBLE}, {1, {3, 0, 0}, NPY_DOUBLE}, {2, {6, 6, 0}, NPY_DOUBLE}};
        PyObject *o[3];
        if (new_arrays(3, sp, o))
            return NULL;
        rv = o[0], tv = o[1], cv = o[2];
    }
    memcpy(dbl(rv), res.rvec, sizeof res.rvec);
    memcpy(dbl(tv), res.tvec, sizeof res.tvec);
    memcpy(dbl(cv), res.cov6, sizeof res.cov6);
    return Py_BuildValue("(NNdNN)", rv, tv, res.reproj_px, PyBool_FromLong(res.ambiguous), cv);
}

static PyObject *py_body(PyObject *self, PyObject *args)
{
    static const npy_intp d3[1] = {3}, d33[2] = {3, 3}, d66[2] = {6, 6};
    PyObject *r_o, *t_o, *c_o, *R_o, *p_o, *pw, *Rw, *cn, *J;
    PyArrayObject *r, *t, *cv, *R, *p;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOOO", &r_o, &t_o, &c_o, &R_o, &p_o))
        return NULL;
    if (!(r = arr(r_o, "rvec", NPY_DOUBLE, 1, d3, "(3,)")) || !(t = arr(t_o, "tvec", NPY_DOUBLE, 1, d3, "(3,)")) ||
        !(cv = arr(c_o, "cov6", NPY_DOUBLE, 2, d66, "(6, 6)")) || !(R = arr(R_o, "R_BC", NPY_DOUBLE, 2, d33, "(3, 3)")) ||
        !(p = arr(p_o, "p_B", NPY_DOUBLE, 1, d3, "(3,)")))
        return NULL;
    if (all_finite((const double *)PyArray_DATA(r), 3, "rvec") || all_finite((const double *)PyArray_DATA(t), 3, "tvec") ||
        all_finite((const double *)PyArray_DATA(R), 9, "R_BC") || all_finite((const double *)PyArray_DATA(p), 3, "p_B"))
        return NULL;
    {
        spec_t sp[4] = {{1, {3, 0, 0}, NPY_DOUBLE}, {2, {3, 3, 0}, NPY_DOUBLE}, {2, {6, 6, 0}, NPY_DOUBLE},
                        {2, {6, 6, 0}, NPY_DOUBLE}};
        PyObject *o[4];
        if (new_arrays(4, sp, o))
            return NULL;
        pw = o[0], Rw = o[1], cn = o[2], J = o[3];
    }
    ah_vis_body((const double *)PyArray_DATA(r), (const double *)PyArray_DATA(t), (const double *)PyArray_DATA(cv),
                (const double *)PyArray_DATA(R), (const double *)PyArray_DATA(p), dbl(pw), dbl(Rw), dbl(cn), dbl(J));
    return Py_BuildValue("(NNNN)", pw, Rw, cn, J);
}

static PyMethodDef methods[] = {
    {"edge_fit", (PyCFunction)(void (*)(void))py_edge_fit, METH_VARARGS | METH_KEYWORDS,
     "edge_fit(gray, corners, K, dist, bits, max_move=2.0, max_depth=6.0, n=16, m=25) -> (corners, good)"},
    {"marker_poses", (PyCFunction)(void (*)(void))py_marker_poses, METH_VARARGS | METH_KEYWORDS,
     "marker_poses(corners, sizes, K, dist, priors, has_prior, tol, ambiguity_ratio, ambiguity_margin_px, harmless,"
     " max_reproj_px) -> (sols (M, 2, 7): best, alt as (rvec, tvec, RMS corner distance); flags (M, 4): poses in"
     " front, ambiguous, by_prior, passes the reprojection check)"},
    {"ippe_square", py_ippe_square, METH_VARARGS,
     "ippe_square(corners (4, 2), size, K, dist) -> (2, 7): both IPPE poses (rvec, tvec, OpenCV's reprojectionError),"
     " the better first; None for a degenerate outline"},
    {"rigid", (PyCFunction)(void (*)(void))py_rigid, METH_VARARGS | METH_KEYWORDS,
     "rigid(obj, img, K, dist, starts, refine, ambiguity_ratio, ambiguity_margin_px, sigma_floor_px)"
     " -> (rvec, tvec, reproj_px, ambiguous, cov6) or None"},
    {"body", py_body, METH_VARARGS, "body(rvec, tvec, cov6, R_BC, p_B) -> (p_W, R_WB, cov_ned, J)"},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef moddef = {PyModuleDef_HEAD_INIT, "_vis", "aerohook.vision's compiled per-frame numerics",
                                    -1, methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__vis(void)
{
    import_array();
    return PyModule_Create(&moddef);
}
