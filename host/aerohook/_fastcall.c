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
 *    crossed once per batch, the arrays are validated once, the output allocated once
 *    (a large one in a reused block of _fastcall_out.c: no fresh pages to zero), and
 *    the GIL is released around the loop (the model is held alive meanwhile).
 *    `threads=` (default: every core this process may use) splits the rows into
 *    contiguous chunks on the worker threads of _fastcall_pool.c; a batch under the
 *    function's min_rows per thread stays on the calling thread.
 *
 * The registry holds a weak reference to each Params (its callback drops the entry
 * when the Params dies, so a key pointer in it always belongs to a live object) and a
 * strong reference to the cffi objects that own the model's memory.
 */
#define FC_MODULE_FILE
#include "_fastcall.h"

#include <structmember.h>
#include <string.h>

#include "_fastcall_pool.h"

typedef int (*dyn3_fn)(const void *model, const double *a, const double *b, const double *c, double *out);
typedef int (*xi_fn)(const void *model, const double *xi, double *out);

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
    long out_len;       /* values per state */
    long min_rows;      /* a batch thread gets at least this many rows (the measured crossover) */
} fastfn_t;

static PyObject *str_out, *str_threads; /* interned "out", "threads" */

static PyObject *slow(fastfn_t *f, PyObject *const *args, size_t nargsf, PyObject *kwnames)
{
    return PyObject_Vectorcall(f->fallback, args, nargsf, kwnames);
}

static int kw_is(PyObject *k, PyObject *name)
{
    int eq = k == name || PyUnicode_Compare(k, name) == 0;
    PyErr_Clear();
    return eq;
}

/* The keywords: out= (Py_None or absent: NULL) and, for a batch, threads= (None or
 * absent: 0, the default; else a positive int that fits). -1 for anything else: the
 * fallback then takes the call and names what is wrong. */
static int kw_parse(PyObject *const *args, Py_ssize_t nargs, PyObject *kwnames, int batch, PyObject **out,
                    int *threads)
{
    Py_ssize_t i, nk = kwnames == NULL ? 0 : PyTuple_GET_SIZE(kwnames);
    *out = NULL;
    *threads = 0;
    for (i = 0; i < nk; ++i) {
        PyObject *k = PyTuple_GET_ITEM(kwnames, i), *v = args[nargs + i];
        if (kw_is(k, str_out)) {
            *out = v == Py_None ? NULL : v;
        } else if (batch && kw_is(k, str_threads)) {
            long t;
            if (v == Py_None) {
                continue;
            }
            if (!PyLong_CheckExact(v)) {
                return -1;
            }
            t = PyLong_AsLong(v);
            if (t < 1 || t > FC_MAX_THREADS) {
                PyErr_Clear();
                return -1;
            }
            *threads = (int)t;
        } else {
            return -1;
        }
    }
    return 0;
}

static PyObject *call_single(fastfn_t *f, const void *model, PyObject *const *args, PyObject *out_obj)
{
    const double *in[3];
    double *o;
    PyObject *out;
    int i, st;
    for (i = 0; i < f->nin; ++i) {
        if ((in[i] = fc_in_vec(args[1 + i], f->in_len[i])) == NULL) {
            return NULL;
        }
    }
    if (out_obj != NULL) {
        if ((o = fc_out_arr(out_obj, f->out_nd, f->out_dims)) == NULL) {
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

/* the chunk count of a batch of n rows for threads= t (0: every usable core) */
static int batch_chunks(long n, int t, long min_rows)
{
    if (n < 2 * min_rows || t == 1) {
        return 1; /* too small to gain from a second thread: no core count asked either */
    }
    return fc_chunks(n, t > 0 ? t : fc_usable_cores(), min_rows);
}

static PyObject *call_batch(fastfn_t *f, reg_entry_t *r, PyObject *const *args, PyObject *out_obj, int threads)
{
    const double *in[3] = {NULL, NULL, NULL};
    fc_batch_t job;
    npy_intp n = -1, dims[4];
    double *o;
    PyObject *out, *keep;
    const void *model = r->model;
    long bad = -1;
    int i, st;
    for (i = 0; i < f->nin; ++i) {
        npy_intp rows = fc_in_rows(args[1 + i], f->in_len[i]);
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
        if ((o = fc_out_arr(out_obj, 1 + f->out_nd, dims)) == NULL) {
            return NULL;
        }
        Py_INCREF(out_obj);
        out = out_obj;
    } else {
        out = fc_out_new(1 + f->out_nd, dims); /* a large result reuses a pooled block */
        if (out == NULL) {
            PyErr_Clear();
            return NULL;
        }
        o = (double *)PyArray_DATA((PyArrayObject *)out);
    }
    job.fn = f->fn;
    job.model = model;
    job.nin = f->nin;
    job.n_all = (long)n;
    job.out_len = f->out_len;
    job.a = in[0];
    job.b = in[1];
    job.c = in[2];
    job.out = o;
    keep = r->keep; /* the model outlives the call even if its Params dies in another thread */
    Py_INCREF(keep);
    Py_BEGIN_ALLOW_THREADS
    st = fc_pool_run(&job, (long)n, batch_chunks((long)n, threads, f->min_rows), &bad);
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
    int threads;
    if (nargs != 1 + f->nin || kw_parse(args, nargs, kwnames, f->batch, &out_obj, &threads) < 0 ||
        (r = reg_find(args[0])) == NULL) {
        return slow(f, args, nargsf, kwnames);
    }
    res = f->batch ? call_batch(f, r, args, out_obj, threads) : call_single(f, r->model, args, out_obj);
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

/* fastfn(fallback, fn_address, batch, in_lens, out_shape[, min_rows]): fn_address is the
 * single call (ah_*_md) or, for a batch, its part entry (ah_*_batch_part, fc_bdyn3_fn or
 * fc_bxi_fn of _fastcall_pool.h) */
static PyObject *fastfn_new(PyTypeObject *type, PyObject *args, PyObject *kw)
{
    PyObject *fallback, *fn_addr, *in_lens, *out_shape;
    int batch, i;
    long min_rows = 1024;
    fastfn_t *f;
    if (kw != NULL && PyDict_GET_SIZE(kw) != 0) {
        PyErr_SetString(PyExc_TypeError, "fastfn takes positional arguments only");
        return NULL;
    }
    if (!PyArg_ParseTuple(args, "OOpOO|l:fastfn", &fallback, &fn_addr, &batch, &in_lens, &out_shape,
                          &min_rows)) {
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
    f->min_rows = min_rows;
    f->out_len = 1;
    for (i = 0; i < f->out_nd; ++i) {
        f->out_len *= (long)f->out_dims[i];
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

/* rows(fn_address, model_address, nin, out_len, min_rows, threads, n, out_address, a_address, b_address,
 * c_address) -> (status, bad_row): a batch (fn_address: its ah_*_batch_part) on the worker threads for the
 * checked path, whose arrays are validated and kept alive by the caller (addresses as ints; b and c 0 when
 * nin is 1; threads None or >= 1) */
static PyObject *rows(PyObject *self, PyObject *args)
{
    unsigned long long fn, model, out, a, b, c;
    long out_len, min_rows, n, bad = -1;
    int nin, st, t = 0;
    PyObject *threads;
    fc_batch_t job;
    (void)self;
    if (!PyArg_ParseTuple(args, "KKillOlKKKK:rows", &fn, &model, &nin, &out_len, &min_rows, &threads, &n, &out, &a,
                          &b, &c)) {
        return NULL;
    }
    if (threads != Py_None) {
        long v = PyLong_AsLong(threads);
        if (v == -1 && PyErr_Occurred()) {
            return NULL;
        }
        t = v < 1 ? 1 : v > FC_MAX_THREADS ? FC_MAX_THREADS : (int)v;
    }
    if (fn == 0 || model == 0 || (nin != 1 && nin != 3) || n < 0 || out_len < 1 ||
        (n > 0 && (out == 0 || a == 0 || (nin == 3 && (b == 0 || c == 0))))) {
        PyErr_SetString(PyExc_ValueError, "rows: bad arguments");
        return NULL;
    }
    job.fn = (void *)(uintptr_t)fn;
    job.model = (const void *)(uintptr_t)model;
    job.nin = nin;
    job.n_all = n;
    job.out_len = out_len;
    job.a = (const double *)(uintptr_t)a;
    job.b = (const double *)(uintptr_t)b;
    job.c = (const double *)(uintptr_t)c;
    job.out = (double *)(uintptr_t)out;
    Py_BEGIN_ALLOW_THREADS
    st = fc_pool_run(&job, n, batch_chunks(n, t, min_rows), &bad);
    Py_END_ALLOW_THREADS
    return Py_BuildValue("il", st, bad);
}

static PyObject *usable_cores(PyObject *self, PyObject *unused)
{
    (void)self;
    (void)unused;
    return PyLong_FromLong(fc_usable_cores());
}

/* ------------------------------------------------------------------ module */
static PyMethodDef methods[] = {
    {"rows", rows, METH_VARARGS,
     "rows(fn_address, model_address, nin, out_len, min_rows, threads, n, out_address, a_address, b_address, "
     "c_address) -> (status, bad_row)"},
    {"usable_cores", usable_cores, METH_NOARGS, "usable_cores() -> the cores this process may run on"},
    {"est2", (PyCFunction)(void (*)(void))fc_est2, METH_FASTCALL, "est2(fn, est, params, a, na, b, nb, t) -> status"},
    {"est_rows", (PyCFunction)(void (*)(void))fc_est_rows, METH_FASTCALL,
     "est_rows(fn, est, params, a (N, 3), b (N, 3), dt) -> accepted (N,) bool"},
    {"out_pool", fc_out_pool, METH_NOARGS,
     "out_pool() -> (blocks, bytes, hits, misses): the kept blocks of large batch results and the pool's use"},
    {"out_pool_clear", fc_out_pool_clear, METH_NOARGS, "out_pool_clear(): frees the kept result blocks"},
    {"out_pool_min", (PyCFunction)(void (*)(void))fc_out_pool_min, METH_FASTCALL,
     "out_pool_min([bytes]) -> the smallest batch result (bytes) that takes a pooled block; sets it when given"},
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
    if (PyType_Ready(&fastfn_type) < 0 || fc_out_init() < 0) {
        return NULL;
    }
    m = PyModule_Create(&module);
    if (m == NULL) {
        return NULL;
    }
    str_out = PyUnicode_InternFromString("out");
    str_threads = PyUnicode_InternFromString("threads");
    dead_cb = PyCFunction_NewEx(&dead_def, NULL, NULL);
    Py_INCREF(&fastfn_type);
    if (str_out == NULL || str_threads == NULL || dead_cb == NULL || fc_pool_init() != 0 ||
        PyModule_AddIntConstant(m, "MAX_THREADS", FC_MAX_THREADS) < 0 ||
        PyModule_AddObject(m, "fastfn", (PyObject *)&fastfn_type) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
