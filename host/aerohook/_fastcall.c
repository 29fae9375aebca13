/* aerohook._fastcall: the per-call and batch entry of aerohook.dynamics' hot functions.
 *
 * Why this exists next to the cffi module: a cffi call costs one ffi.from_buffer per
 * numpy argument (a new cdata object, a buffer export and release), about 0.4 us
 * each, and a Python wrapper function adds its own frame and model lookup; together
 * that exceeds Pinocchio's whole Python binding (boost.python + eigenpy). Here:
 *
 *  - `fastfn` objects ARE the public functions (aerohook.dynamics.aba is one): a
 *    vectorcall object that finds the model of its Params argument in a small
 *    identity-keyed registry, reads the numpy arrays' data pointers directly (numpy's
 *    C API, as eigenpy does), calls the C core through a function pointer that the
 *    cffi module (aerohook.core._core) hands over, and returns a new float64 array (or
 *    fills `out=`). There is one copy of the C core: the addresses come from
 *    ffi.addressof(lib, ...), so this file holds no dynamics.
 *  - Anything the fast path does not take as it is (a dict or an unseen Params, lists,
 *    other dtypes or shapes, a C error status) goes to the object's Python fallback
 *    with the original arguments: that path converts, registers the model, or raises
 *    the one-line error. So the fast path never decides an error message.
 *  - Batch kinds take (N, k) arrays and run the N rows in one C call: the boundary is
 *    crossed once per batch, the arrays are validated once, the output allocated once,
 *    and the GIL is released around the loop (the model is held alive meanwhile).
 *
 * The registry holds a weak reference to each Params (its callback drops the entry
 * when the Params dies, so a key pointer in it always belongs to a live object) and a
 * strong reference to the cffi objects that own the model's memory.
 */
#define PY_SSIZE_T_CLEAN
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <Python.h>
#include <numpy/arrayobject.h>
#include <structmember.h>
#include <string.h>

typedef int (*dyn3_fn)(const void *model, const double *a, const double *b, const double *c, double *out);
typedef int (*xi_fn)(const void *model, const double *xi, double *out);
typedef int (*bdyn3_fn)(const void *model, long n, const double *a, const double *b, const double *c, double *out,
                        long *bad_row);
typedef int (*bxi_fn)(const void *model, long n, const double *xi, double *out, long *bad_row);
typedef int (*est2_fn)(void *e, const void *p, const double *a, const double *b, double t);

/* ------------------------------------------------------------------ registry */
#define REG_SIZE 16

typedef struct {
    PyObject *key;    /* the Params (borrowed: valid while wr is alive) */
    PyObject *wr;     /* weakref to key, callback dead_cb */
    PyObject *keep;   /* owner(s) of the model memory */
    const void *model;
} reg_entry_t;

static reg_entry_t reg[REG_SIZE];
static int reg_next;
static PyObject *dead_cb; /* the module's _dead function, the weakrefs' callback */

static void reg_clear(reg_entry_t *r)
{
    PyObject *wr = r->wr, *keep = r->keep;
    r->key = NULL;
    r->model = NULL;
    r->wr = NULL;
    r->keep = NULL;
    Py_XDECREF(wr);
    Py_XDECREF(keep);
}

static reg_entry_t *reg_find(PyObject *key)
{
    int i;
    for (i = 0; i < REG_SIZE; ++i) {
        if (reg[i].key == key) {
            return &reg[i];
        }
    }
    return NULL;
}

/* register(params, model_address, keep): params' model is at model_address, owned by keep */
static PyObject *reg_register(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    reg_entry_t *r;
    PyObject *wr;
    void *model;
    (void)self;
    if (nargs != 3) {
        PyErr_SetString(PyExc_TypeError, "register(params, model_address, keep)");
        return NULL;
    }
    model = PyLong_AsVoidPtr(args[1]);
    if (model == NULL) {
        if (!PyErr_Occurred()) {
            PyErr_SetString(PyExc_ValueError, "register: NULL model address");
        }
        return NULL;
    }
    wr = PyWeakref_NewRef(args[0], dead_cb);
    if (wr == NULL) {
        return NULL;
    }
    r = reg_find(args[0]);
    if (r == NULL) {
        r = reg_find(NULL); /* a free slot first: a live model is evicted only when all REG_SIZE are in use */
    }
    if (r == NULL) {
        r = &reg[reg_next];
        reg_next = (reg_next + 1) % REG_SIZE;
    }
    reg_clear(r);
    Py_INCREF(args[2]);
    r->key = args[0];
    r->wr = wr;
    r->keep = args[2];
    r->model = model;
    Py_RETURN_NONE;
}

static PyObject *reg_registered(PyObject *self, PyObject *arg)
{
    (void)self;
    return PyBool_FromLong(reg_find(arg) != NULL);
}

static PyObject *reg_count(PyObject *self, PyObject *unused)
{
    int i, n = 0;
    (void)self;
    (void)unused;
    for (i = 0; i < REG_SIZE; ++i) {
        n += reg[i].key != NULL;
    }
    return PyLong_FromLong(n);
}

static PyObject *reg_capacity(PyObject *self, PyObject *unused)
{
    (void)self;
    (void)unused;
    return PyLong_FromLong(REG_SIZE);
}

/* the weakref callback: the Params is being destroyed */
static PyObject *reg_dead(PyObject *self, PyObject *wr)
{
    int i;
    (void)self;
    for (i = 0; i < REG_SIZE; ++i) {
        if (reg[i].wr == wr) {
            reg_clear(&reg[i]);
        }
    }
    Py_RETURN_NONE;
}

/* ------------------------------------------------------------------ array checks */
/* The data of an aligned, C-contiguous, native-byte-order, 1-D float64 ndarray of exactly n values, else NULL
 * (no exception set: the caller hands the call to the fallback). */
static const double *in_vec(PyObject *obj, npy_intp n)
{
    PyArrayObject *a = (PyArrayObject *)obj;
    if (!PyArray_Check(obj) || PyArray_TYPE(a) != NPY_DOUBLE || PyArray_NDIM(a) != 1 || PyArray_DIM(a, 0) != n ||
        !PyArray_IS_C_CONTIGUOUS(a) || !PyArray_ISALIGNED(a) || !PyArray_ISNOTSWAPPED(a)) {
        return NULL;
    }
    return (const double *)PyArray_DATA(a);
}

/* (rows, n) float64, C-contiguous and aligned: its row count, else -1 */
static npy_intp in_rows(PyObject *obj, npy_intp n)
{
    PyArrayObject *a = (PyArrayObject *)obj;
    if (!PyArray_Check(obj) || PyArray_TYPE(a) != NPY_DOUBLE || PyArray_NDIM(a) != 2 || PyArray_DIM(a, 1) != n ||
        !PyArray_IS_C_CONTIGUOUS(a) || !PyArray_ISALIGNED(a) || !PyArray_ISNOTSWAPPED(a)) {
        return -1;
    }
    return PyArray_DIM(a, 0);
}

/* a writeable out= array of exactly the given shape, else NULL */
static double *out_arr(PyObject *obj, int nd, const npy_intp *dims)
{
    PyArrayObject *a = (PyArrayObject *)obj;
    int i;
    if (!PyArray_Check(obj) || PyArray_TYPE(a) != NPY_DOUBLE || PyArray_NDIM(a) != nd ||
        !PyArray_IS_C_CONTIGUOUS(a) || !PyArray_ISALIGNED(a) || !PyArray_ISNOTSWAPPED(a) || !PyArray_ISWRITEABLE(a)) {
        return NULL;
    }
    for (i = 0; i < nd; ++i) {
        if (PyArray_DIM(a, i) != dims[i]) {
            return NULL;
        }
    }
    return (double *)PyArray_DATA(a);
}

/* ------------------------------------------------------------------ fastfn */
typedef struct {
    PyObject_HEAD
    vectorcallfunc vectorcall;
    PyObject *fallback; /* the checked Python path, same signature */
    PyObject *dict;     /* __doc__, __name__, __wrapped__ ... (functools.update_wrapper) */
    void *fn;           /* the C entry */
    int batch;          /* 0: one state; 1: (N, k) rows */
    int nin;            /* array arguments after params: 1 (xi) or 3 (xi, nu, u) */
    npy_intp in_len[3]; /* their lengths (per row for a batch) */
    int out_nd;         /* output shape of one state */
    npy_intp out_dims[3];
} fastfn_t;

static PyObject *str_out; /* interned "out" */

static PyObject *slow(fastfn_t *f, PyObject *const *args, size_t nargsf, PyObject *kwnames)
{
    return PyObject_Vectorcall(f->fallback, args, nargsf, kwnames);
}

/* the out= keyword (Py_None or absent: NULL); -1 when kwnames holds anything else */
static int kw_out(PyObject *const *args, Py_ssize_t nargs, PyObject *kwnames, PyObject **out)
{
    PyObject *k;
    *out = NULL;
    if (kwnames == NULL || PyTuple_GET_SIZE(kwnames) == 0) {
        return 0;
    }
    if (PyTuple_GET_SIZE(kwnames) != 1) {
        return -1;
    }
    k = PyTuple_GET_ITEM(kwnames, 0);
    if (k != str_out && PyUnicode_Compare(k, str_out) != 0) {
        PyErr_Clear();
        return -1;
    }
    *out = args[nargs] == Py_None ? NULL : args[nargs];
    return 0;
}

static PyObject *call_single(fastfn_t *f, const void *model, PyObject *const *args, PyObject *out_obj)
{
    const double *in[3];
    double *o;
    PyObject *out;
    int i, st;
    for (i = 0; i < f->nin; ++i) {
        if ((in[i] = in_vec(args[1 + i], f->in_len[i])) == NULL) {
            return NULL;
        }
    }
    if (out_obj != NULL) {
        if ((o = out_arr(out_obj, f->out_nd, f->out_dims)) == NULL) {
            return NULL;
        }
        Py_INCREF(out_obj);
        out = out_obj;
    } else {
        out = PyArray_SimpleNew(f->out_nd, f->out_dims, NPY_DOUBLE);
        if (out == NULL) {
            PyErr_Clear();
            return NULL;
        }
        o = (double *)PyArray_DATA((PyArrayObject *)out);
    }
    st = f->nin == 3 ? ((dyn3_fn)f->fn)(model, in[0], in[1], in[2], o) : ((xi_fn)f->fn)(model, in[0], o);
    if (st < 0) {
        Py_DECREF(out);
        return NULL;
    }
    return out;
}

static PyObject *call_batch(fastfn_t *f, reg_entry_t *r, PyObject *const *args, PyObject *out_obj)
{
    const double *in[3];
    npy_intp n = -1, dims[4];
    double *o;
    PyObject *out, *keep;
    const void *model = r->model;
    long bad = -1;
    int i, st;
    for (i = 0; i < f->nin; ++i) {
        npy_intp rows = in_rows(args[1 + i], f->in_len[i]);
        if (rows < 0 || (i > 0 && rows != n)) {
            return NULL;
        }
        n = rows;
        in[i] = (const double *)PyArray_DATA((PyArrayObject *)args[1 + i]);
    }
    dims[0] = n;
    for (i = 0; i < f->out_nd; ++i) {
        dims[1 + i] = f->out_dims[i];
    }
    if (out_obj != NULL) {
        if ((o = out_arr(out_obj, 1 + f->out_nd, dims)) == NULL) {
            return NULL;
        }
        Py_INCREF(out_obj);
        out = out_obj;
    } else {
        out = PyArray_SimpleNew(1 + f->out_nd, dims, NPY_DOUBLE);
        if (out == NULL) {
            PyErr_Clear();
            return NULL;
        }
        o = (double *)PyArray_DATA((PyArrayObject *)out);
    }
    keep = r->keep; /* the model outlives the call even if its Params dies in another thread */
    Py_INCREF(keep);
    Py_BEGIN_ALLOW_THREADS
    st = f->nin == 3 ? ((bdyn3_fn)f->fn)(model, (long)n, in[0], in[1], in[2], o, &bad)
                     : ((bxi_fn)f->fn)(model, (long)n, in[0], o, &bad);
    Py_END_ALLOW_THREADS
    Py_DECREF(keep);
    if (st < 0) {
        Py_DECREF(out);
        return NULL;
    }
    return out;
}

static PyObject *fastfn_vectorcall(PyObject *self, PyObject *const *args, size_t nargsf, PyObject *kwnames)
{
    fastfn_t *f = (fastfn_t *)self;
    Py_ssize_t nargs = PyVectorcall_NARGS(nargsf);
    PyObject *out_obj, *res;
    reg_entry_t *r;
    if (nargs != 1 + f->nin || kw_out(args, nargs, kwnames, &out_obj) < 0 || (r = reg_find(args[0])) == NULL) {
        return slow(f, args, nargsf, kwnames);
    }
    res = f->batch ? call_batch(f, r, args, out_obj) : call_single(f, r->model, args, out_obj);
    return res != NULL ? res : slow(f, args, nargsf, kwnames);
}

static int shape_of(PyObject *t, npy_intp *dims, int max, const char *what)
{
    Py_ssize_t i, n;
    if (!PyTuple_Check(t) || (n = PyTuple_GET_SIZE(t)) < 1 || n > max) {
        PyErr_Format(PyExc_ValueError, "fastfn: %s must be a tuple of 1 to %d sizes", what, max);
        return -1;
    }
    for (i = 0; i < n; ++i) {
        dims[i] = (npy_intp)PyLong_AsSsize_t(PyTuple_GET_ITEM(t, i));
        if (dims[i] <= 0) {
            if (!PyErr_Occurred()) {
                PyErr_Format(PyExc_ValueError, "fastfn: %s sizes must be positive", what);
            }
            return -1;
        }
    }
    return (int)n;
}

/* fastfn(fallback, fn_address, batch, in_lens, out_shape) */
static PyObject *fastfn_new(PyTypeObject *type, PyObject *args, PyObject *kw)
{
    PyObject *fallback, *fn_addr, *in_lens, *out_shape;
    int batch;
    fastfn_t *f;
    if (kw != NULL && PyDict_GET_SIZE(kw) != 0) {
        PyErr_SetString(PyExc_TypeError, "fastfn takes positional arguments only");
        return NULL;
    }
    if (!PyArg_ParseTuple(args, "OOpOO:fastfn", &fallback, &fn_addr, &batch, &in_lens, &out_shape)) {
        return NULL;
    }
    if (!PyCallable_Check(fallback)) {
        PyErr_SetString(PyExc_TypeError, "fastfn: fallback must be callable");
        return NULL;
    }
    f = (fastfn_t *)type->tp_alloc(type, 0);
    if (f == NULL) {
        return NULL;
    }
    f->vectorcall = fastfn_vectorcall;
    f->batch = batch;
    f->fn = PyLong_AsVoidPtr(fn_addr);
    if (f->fn == NULL || (f->nin = shape_of(in_lens, f->in_len, 3, "in_lens")) < 0 ||
        (f->out_nd = shape_of(out_shape, f->out_dims, 3, "out_shape")) < 0) {
        if (!PyErr_Occurred()) {
            PyErr_SetString(PyExc_ValueError, "fastfn: NULL function address");
        }
        Py_DECREF(f);
        return NULL;
    }
    if (f->nin != 1 && f->nin != 3) {
        PyErr_SetString(PyExc_ValueError, "fastfn: 1 or 3 array arguments");
        Py_DECREF(f);
        return NULL;
    }
    Py_INCREF(fallback);
    f->fallback = fallback;
    return (PyObject *)f;
}

static int fastfn_traverse(PyObject *self, visitproc visit, void *arg)
{
    fastfn_t *f = (fastfn_t *)self;
    Py_VISIT(f->fallback);
    Py_VISIT(f->dict);
    return 0;
}

static int fastfn_clear(PyObject *self)
{
    fastfn_t *f = (fastfn_t *)self;
    Py_CLEAR(f->fallback);
    Py_CLEAR(f->dict);
    return 0;
}

static void fastfn_dealloc(PyObject *self)
{
    PyObject_GC_UnTrack(self);
    (void)fastfn_clear(self);
    Py_TYPE(self)->tp_free(self);
}

static PyObject *fastfn_repr(PyObject *self)
{
    fastfn_t *f = (fastfn_t *)self;
    PyObject *name = f->dict != NULL ? PyDict_GetItemString(f->dict, "__qualname__") : NULL;
    return name != NULL ? PyUnicode_FromFormat("<aerohook fast function %U>", name)
                        : PyUnicode_FromString("<aerohook fast function>");
}

/* pickled (and copied) by reference, as a module-level Python function would be */
static PyObject *fastfn_reduce(PyObject *self, PyObject *unused)
{
    fastfn_t *f = (fastfn_t *)self;
    PyObject *name = f->dict != NULL ? PyDict_GetItemString(f->dict, "__name__") : NULL;
    (void)unused;
    if (name == NULL) {
        PyErr_SetString(PyExc_TypeError, "cannot pickle an unnamed fastfn");
        return NULL;
    }
    Py_INCREF(name);
    return name;
}

static PyMethodDef fastfn_methods[] = {
    {"__reduce__", fastfn_reduce, METH_NOARGS, NULL},
    {NULL, NULL, 0, NULL},
};

static PyGetSetDef fastfn_getset[] = {
    {"__dict__", PyObject_GenericGetDict, PyObject_GenericSetDict, NULL, NULL},
    {NULL, NULL, NULL, NULL, NULL},
};

static PyMemberDef fastfn_members[] = {
    {"fallback", T_OBJECT, offsetof(fastfn_t, fallback), READONLY, "the checked Python path"},
    {"__vectorcalloffset__", T_PYSSIZET, offsetof(fastfn_t, vectorcall), READONLY, NULL},
    {NULL, 0, 0, 0, NULL},
};

static PyTypeObject fastfn_type = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "aerohook._fastcall.fastfn",
    .tp_basicsize = sizeof(fastfn_t),
    .tp_dealloc = fastfn_dealloc,
    .tp_vectorcall_offset = offsetof(fastfn_t, vectorcall),
    .tp_repr = fastfn_repr,
    .tp_call = PyVectorcall_Call,
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_HAVE_GC | Py_TPFLAGS_HAVE_VECTORCALL,
    .tp_doc = "fastfn(fallback, fn_address, batch, in_lens, out_shape): a C-speed entry of aerohook.dynamics "
              "with a Python fallback (see the module comment)",
    .tp_traverse = fastfn_traverse,
    .tp_clear = fastfn_clear,
    .tp_methods = fastfn_methods,
    .tp_members = fastfn_members,
    .tp_getset = fastfn_getset,
    .tp_dictoffset = offsetof(fastfn_t, dict),
    .tp_new = fastfn_new,
};

/* ------------------------------------------------------------------ estimator */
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
    const double *d = in_vec(obj, n);
    if (d == NULL) {
        PyErr_Format(PyExc_ValueError, "need a contiguous float64 array of %zd values", (Py_ssize_t)n);
    }
    return d;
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
static PyObject *est_rows(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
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
    n = in_rows(args[3], 3);
    nb = in_rows(args[4], 3);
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

/* ------------------------------------------------------------------ module */
static PyMethodDef methods[] = {
    {"est2", (PyCFunction)(void (*)(void))est2, METH_FASTCALL, "est2(fn, est, params, a, na, b, nb, t) -> status"},
    {"est_rows", (PyCFunction)(void (*)(void))est_rows, METH_FASTCALL,
     "est_rows(fn, est, params, a (N, 3), b (N, 3), dt) -> accepted (N,) bool"},
    {"register", (PyCFunction)(void (*)(void))reg_register, METH_FASTCALL,
     "register(params, model_address, keep): the fast functions find params' model at model_address"},
    {"registered", reg_registered, METH_O, "registered(params) -> bool"},
    {"count", reg_count, METH_NOARGS, "count() -> the number of registered models"},
    {"capacity", reg_capacity, METH_NOARGS, "capacity() -> how many models the registry holds before evicting"},
    {NULL, NULL, 0, NULL},
};

static PyMethodDef dead_def = {"_dead", reg_dead, METH_O, "weakref callback: drops a dead Params' entry"};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "aerohook._fastcall",
                                    "numpy fast calls into the C core (see the file's comment).", -1,
                                    methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__fastcall(void)
{
    PyObject *m;
    import_array();
    if (PyType_Ready(&fastfn_type) < 0) {
        return NULL;
    }
    m = PyModule_Create(&module);
    if (m == NULL) {
        return NULL;
    }
    str_out = PyUnicode_InternFromString("out");
    dead_cb = PyCFunction_NewEx(&dead_def, NULL, NULL);
    Py_INCREF(&fastfn_type);
    if (str_out == NULL || dead_cb == NULL || PyModule_AddObject(m, "fastfn", (PyObject *)&fastfn_type) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
