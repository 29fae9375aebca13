/* aerohook._fastcall: the per-call entry of aerohook.dynamics' hot functions.
 *
 * Why this exists next to the cffi module: a cffi call costs one ffi.from_buffer per
 * numpy argument (a new cdata object, a buffer export and release), about 0.4 us
 * each; four of them already exceed Pinocchio's whole Python binding (boost.python +
 * eigenpy). Here a METH_FASTCALL function reads the numpy arrays' data pointers
 * directly (numpy's C API, as eigenpy does), calls the C core through the function
 * pointer that the cffi module (aerohook._core) hands over, and returns a new
 * float64 array. There is one copy of the C core: the addresses come from
 * ffi.addressof(lib, ...), so this file holds no dynamics.
 *
 * The GIL stays held during the C call (it is microseconds): calls sharing one
 * model's scratch (the kinematics record) cannot interleave.
 */
#define PY_SSIZE_T_CLEAN
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <Python.h>
#include <numpy/arrayobject.h>
#include <string.h>

typedef int (*dyn3_fn)(const void *model, const double *a, const double *b, const double *c, double *out);
typedef int (*mm_fn)(const void *model, const double *xi, double *out);
typedef int (*est2_fn)(void *e, const void *p, const double *a, const double *b, double t);

/* The data of an aligned, C-contiguous float64 ndarray of exactly n values, or NULL
 * with ValueError (the Python wrapper then converts the argument itself and retries,
 * so lists, other dtypes and strided views still work, at the checked path's cost). */
static const double *in_f64(PyObject *obj, npy_intp n)
{
    PyArrayObject *a = (PyArrayObject *)obj;
    if (!PyArray_Check(obj) || PyArray_TYPE(a) != NPY_DOUBLE || PyArray_SIZE(a) != n ||
        !PyArray_IS_C_CONTIGUOUS(a) || !PyArray_ISALIGNED(a) || PyArray_NDIM(a) != 1) {
        PyErr_Format(PyExc_ValueError, "need a contiguous float64 array of %zd values", (Py_ssize_t)n);
        return NULL;
    }
    return (const double *)PyArray_DATA(a);
}

static PyObject *new_out(int nd, const npy_intp *dims)
{
    return PyArray_SimpleNew(nd, (npy_intp *)dims, NPY_DOUBLE);
}

static PyObject *status_error(int st)
{
    PyErr_Format(PyExc_RuntimeError, "C core returned status %d", st);
    return NULL;
}

static void *as_ptr(PyObject *o)
{
    return PyLong_AsVoidPtr(o);
}

/* dyn3(fn, model, a[9], b[8], c[8]) -> out[8]: ah_aba_md, ah_rnea_md */
static PyObject *dyn3(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    static const npy_intp dims[1] = {8};
    const double *a, *b, *c;
    PyObject *out;
    void *fn, *model;
    int st;
    (void)self;
    if (nargs != 5) {
        PyErr_SetString(PyExc_TypeError, "dyn3(fn, model, xi, nu, u)");
        return NULL;
    }
    fn = as_ptr(args[0]);
    model = as_ptr(args[1]);
    if (PyErr_Occurred() || (a = in_f64(args[2], 9)) == NULL || (b = in_f64(args[3], 8)) == NULL ||
        (c = in_f64(args[4], 8)) == NULL || (out = new_out(1, dims)) == NULL) {
        return NULL;
    }
    st = ((dyn3_fn)fn)(model, a, b, c, (double *)PyArray_DATA((PyArrayObject *)out));
    if (st < 0) {
        Py_DECREF(out);
        return status_error(st);
    }
    return out;
}

/* one configuration in, an nd array out: mm (8, 8) ah_mass_matrix_md, frames (4, 4, 4) ah_frames_md */
static PyObject *xi_call(PyObject *const *args, Py_ssize_t nargs, int nd, const npy_intp *dims)
{
    const double *x;
    PyObject *out;
    void *fn, *model;
    int st;
    if (nargs != 3) {
        PyErr_SetString(PyExc_TypeError, "expected (fn, model, xi)");
        return NULL;
    }
    fn = as_ptr(args[0]);
    model = as_ptr(args[1]);
    if (PyErr_Occurred() || (x = in_f64(args[2], 9)) == NULL || (out = new_out(nd, dims)) == NULL) {
        return NULL;
    }
    st = ((mm_fn)fn)(model, x, (double *)PyArray_DATA((PyArrayObject *)out));
    if (st < 0) {
        Py_DECREF(out);
        return status_error(st);
    }
    return out;
}

static PyObject *mm(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    static const npy_intp dims[2] = {8, 8};
    (void)self;
    return xi_call(args, nargs, 2, dims);
}

static PyObject *frames(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    static const npy_intp dims[3] = {4, 4, 4};
    (void)self;
    return xi_call(args, nargs, 3, dims);
}

/* est2(fn, est, est_params, a, na, b, nb, t) -> status: ah_est_predict (gyro 3, accel 3, dt),
 * ah_est_update_body_pose / ah_est_update_camera (p 3, q 4, age) */
static PyObject *est2(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    const double *a, *b;
    void *fn, *e, *p;
    Py_ssize_t na, nb;
    double t;
    int st;
    (void)self;
    if (nargs != 8) {
        PyErr_SetString(PyExc_TypeError, "est2(fn, est, params, a, na, b, nb, t)");
        return NULL;
    }
    fn = as_ptr(args[0]);
    e = as_ptr(args[1]);
    p = as_ptr(args[2]);
    na = PyLong_AsSsize_t(args[4]);
    nb = PyLong_AsSsize_t(args[6]);
    t = PyFloat_AsDouble(args[7]);
    if (PyErr_Occurred() || (a = in_f64(args[3], na)) == NULL || (b = in_f64(args[5], nb)) == NULL) {
        return NULL;
    }
    st = ((est2_fn)fn)(e, p, a, b, t);
    return PyLong_FromLong(st);
}

static PyMethodDef methods[] = {
    {"est2", (PyCFunction)(void (*)(void))est2, METH_FASTCALL, "est2(fn, est, params, a, na, b, nb, t) -> status"},
    {"dyn3", (PyCFunction)(void (*)(void))dyn3, METH_FASTCALL, "dyn3(fn, model, xi, nu, u) -> (8,)"},
    {"mm", (PyCFunction)(void (*)(void))mm, METH_FASTCALL, "mm(fn, model, xi) -> (8, 8)"},
    {"frames", (PyCFunction)(void (*)(void))frames, METH_FASTCALL, "frames(fn, model, xi) -> (4, 4, 4)"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "aerohook._fastcall",
                                    "numpy fast calls into the C core (see the file's comment).", -1,
                                    methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__fastcall(void)
{
    import_array();
    return PyModule_Create(&module);
}
