/* _fastcall_est.c — the estimator's fast steps (aerohook.estimator): ah_est_predict and
 * the pose updates through a function pointer handed over by the cffi module, and N
 * predict steps in one call. */
#include "_fastcall.h"

typedef int (*est2_fn)(void *e, const void *p, const double *a, const double *b, double t);

static void *as_ptr(PyObject *o)
{
    return PyLong_AsVoidPtr(o);
}

/* the estimator calls' head: want args (else 0, TypeError: usage), fn, est, params from args 0..2 */
static int est_head(PyObject *const *args, Py_ssize_t nargs, Py_ssize_t want, const char *usage, void **fn,
                    void **e, void **p)
{
    if (nargs != want) {
        PyErr_SetString(PyExc_TypeError, usage);
        return 0;
    }
    *fn = as_ptr(args[0]);
    *e = as_ptr(args[1]);
    *p = as_ptr(args[2]);
    return 1;
}

static const double *in_f64(PyObject *obj, npy_intp n)
{
    const double *d = fc_in_vec(obj, n);
    if (d == NULL) {
        PyErr_Format(PyExc_ValueError, "need a contiguous float64 array of %zd values", (Py_ssize_t)n);
    }
    return d;
}

/* est2(fn, est, est_params, a, na, b, nb, t) -> status: ah_est_predict (gyro 3, accel 3, dt),
 * ah_est_update_body_pose / ah_est_update_camera (p 3, q 4, age) */
PyObject *fc_est2(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    const double *a, *b;
    void *fn, *e, *p;
    Py_ssize_t na, nb;
    double t;
    int st;
    (void)self;
    if (!est_head(args, nargs, 8, "est2(fn, est, params, a, na, b, nb, t)", &fn, &e, &p)) {
        return NULL;
    }
    na = PyLong_AsSsize_t(args[4]);
    nb = PyLong_AsSsize_t(args[6]);
    t = PyFloat_AsDouble(args[7]);
    if (PyErr_Occurred() || (a = in_f64(args[3], na)) == NULL || (b = in_f64(args[5], nb)) == NULL) {
        return NULL;
    }
    st = ((est2_fn)fn)(e, p, a, b, t);
    return PyLong_FromLong(st);
}

/* est_rows(fn, est, est_params, a (N, 3), b (N, 3), dt) -> bool (N,): N sequential
 * ah_est_predict steps in one call (a refused row leaves the estimate as it was and
 * the next rows still run, as N single calls would) */
PyObject *fc_est_rows(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    void *fn, *e, *p;
    npy_intp n, nb, k;
    const double *a, *b;
    PyObject *out;
    npy_bool *ok;
    double dt;
    (void)self;
    if (!est_head(args, nargs, 6, "est_rows(fn, est, params, a, b, dt)", &fn, &e, &p)) {
        return NULL;
    }
    dt = PyFloat_AsDouble(args[5]);
    if (PyErr_Occurred()) {
        return NULL;
    }
    n = fc_in_rows(args[3], 3);
    nb = fc_in_rows(args[4], 3);
    if (n < 0 || nb != n) {
        PyErr_SetString(PyExc_ValueError, "need two contiguous float64 (N, 3) arrays with the same N");
        return NULL;
    }
    a = (const double *)PyArray_DATA((PyArrayObject *)args[3]);
    b = (const double *)PyArray_DATA((PyArrayObject *)args[4]);
    out = PyArray_SimpleNew(1, &n, NPY_BOOL);
    if (out == NULL) {
        return NULL;
    }
    ok = (npy_bool *)PyArray_DATA((PyArrayObject *)out);
    for (k = 0; k < n; ++k) { /* the GIL stays held: the estimator object is shared with Python */
        ok[k] = ((est2_fn)fn)(e, p, a + 3 * k, b + 3 * k, dt) == 0;
    }
    return out;
}
