/* _fastcall_out.c — the float64 arrays that aerohook._fastcall's batches return
 * (declared in _fastcall.h).
 *
 * Why not numpy's allocator for large results: a batch's output of a few MB freed and
 * allocated again on the next call comes back from glibc as fresh pages (the heap's top
 * is trimmed, or the block is mmap'd), and the kernel zeroes every page on its first
 * touch: for crba and fk at N = 10000 (5 MB) that cost as much as the batch's own work.
 * Changing glibc's thresholds (mallopt) would fix it for the whole process behind the
 * user's back, so here the batch results of at least FC_OUT_POOL_MIN bytes live in
 * blocks of our own:
 *
 *  - each result array's base is a small fc_block object that owns its block (64-byte
 *    aligned); the array and every view of it keep the block alive, so two results
 *    never share memory and a result survives any later call;
 *  - when the last reference to a block goes, the block is not freed but kept (at most
 *    FC_OUT_POOL_SLOTS blocks, FC_OUT_POOL_BYTES in all: the least recently kept ones
 *    are freed to make room), and the next batch whose result fits (within 2x) takes
 *    it: its pages are already mapped, so writing them costs stores only;
 *  - the pool is touched only with the GIL held (allocation in the call, release in
 *    the block's dealloc), so it needs no lock; a forked child inherits it as it is.
 *
 * The cost: up to FC_OUT_POOL_BYTES of memory kept after the results are dropped
 * (`_fastcall.out_pool_clear()` frees it). A result's `base` is its block, so numpy's
 * `resize` in place refuses it (as for any array that does not own its data). */
#include "_fastcall.h"

#include <stdlib.h>
#include <string.h>
#if defined(__linux__)
#include <sys/mman.h>
#endif

#define FC_OUT_POOL_SLOTS 8
#define FC_OUT_POOL_BYTES (64L * 1024L * 1024L)
#define FC_OUT_HUGE (4L * 1024L * 1024L)     /* numpy's threshold for transparent huge pages */

typedef struct {
    PyObject_HEAD
    void *ptr;
    size_t cap;
} fc_block_t;

static struct {
    void *ptr;
    size_t cap;
    unsigned long stamp; /* when it was kept (pool_clock) */
} pool[FC_OUT_POOL_SLOTS];
static unsigned long pool_clock;
static size_t pool_bytes;
static long pool_min = 16L * 1024L; /* smaller results: numpy's own allocator */
static long pool_hits, pool_misses;

/* the pooled block that fits `bytes` best (within 2x, so a small result does not pin a
 * large block), or NULL */
static void *pool_take(size_t bytes, size_t *cap)
{
    int i, best = -1;
    for (i = 0; i < FC_OUT_POOL_SLOTS; ++i) {
        if (pool[i].ptr != NULL && pool[i].cap >= bytes && pool[i].cap / 2 <= bytes &&
            (best < 0 || pool[i].cap < pool[best].cap)) {
            best = i;
        }
    }
    if (best < 0) {
        return NULL;
    }
    *cap = pool[best].cap;
    pool_bytes -= pool[best].cap;
    pool[best].cap = 0;
    {
        void *p = pool[best].ptr;
        pool[best].ptr = NULL;
        return p;
    }
}

/* keep a block for the next result: the least recently kept blocks make room (a free
 * slot, FC_OUT_POOL_BYTES in all), so the block of the call being repeated stays */
static void pool_give(void *ptr, size_t cap)
{
    int i, slot = -1;
    if (cap > (size_t)FC_OUT_POOL_BYTES) {
        free(ptr);
        return;
    }
    for (;;) {
        int oldest = -1;
        slot = -1;
        for (i = 0; i < FC_OUT_POOL_SLOTS; ++i) {
            if (pool[i].ptr == NULL) {
                slot = i;
            } else if (oldest < 0 || pool[i].stamp < pool[oldest].stamp) {
                oldest = i;
            }
        }
        if (slot >= 0 && pool_bytes + cap <= (size_t)FC_OUT_POOL_BYTES) {
            break;
        }
        free(pool[oldest].ptr); /* oldest >= 0 here: a full pool or too many bytes means a kept block */
        pool_bytes -= pool[oldest].cap;
        pool[oldest].ptr = NULL;
        pool[oldest].cap = 0;
    }
    pool[slot].ptr = ptr;
    pool[slot].cap = cap;
    pool[slot].stamp = ++pool_clock;
    pool_bytes += cap;
}

static void block_dealloc(PyObject *self)
{
    fc_block_t *b = (fc_block_t *)self;
    if (b->ptr != NULL) {
        pool_give(b->ptr, b->cap);
    }
    Py_TYPE(self)->tp_free(self);
}

static PyTypeObject block_type = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "aerohook._fastcall.out_block",
    .tp_basicsize = sizeof(fc_block_t),
    .tp_dealloc = block_dealloc,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "the memory of a batch result (returned to the result pool when the last array using it dies)",
};

int fc_out_init(void)
{
    return PyType_Ready(&block_type);
}

/* a new block object of at least `bytes` (from the pool when one fits), or NULL */
static fc_block_t *block_new(size_t bytes)
{
    fc_block_t *b;
    size_t cap = 0;
    void *p = pool_take(bytes, &cap);
    if (p == NULL) {
        cap = (bytes + 63u) & ~(size_t)63u;
        if (posix_memalign(&p, 64, cap) != 0) {
            return NULL;
        }
#if defined(__linux__) && defined(MADV_HUGEPAGE)
        if (cap >= (size_t)FC_OUT_HUGE) {
            (void)madvise((void *)(((size_t)p + 4095u) & ~(size_t)4095u), (cap - 4096u) & ~(size_t)4095u,
                          MADV_HUGEPAGE); /* as numpy does for its large arrays; advice only */
        }
#endif
        ++pool_misses;
    } else {
        ++pool_hits;
    }
    b = PyObject_New(fc_block_t, &block_type);
    if (b == NULL) {
        pool_give(p, cap);
        return NULL;
    }
    b->ptr = p;
    b->cap = cap;
    return b;
}

PyObject *fc_out_new(int nd, const npy_intp *dims)
{
    PyObject *arr;
    fc_block_t *b;
    npy_intp count = 1;
    size_t bytes;
    int i;
    for (i = 0; i < nd; ++i) {
        count *= dims[i];
    }
    bytes = (size_t)count * sizeof(double);
    if (bytes < (size_t)pool_min) {
        return PyArray_SimpleNew(nd, (npy_intp *)dims, NPY_DOUBLE);
    }
    if ((b = block_new(bytes)) == NULL) {
        return PyErr_NoMemory();
    }
    arr = PyArray_NewFromDescr(&PyArray_Type, PyArray_DescrFromType(NPY_DOUBLE), nd, (npy_intp *)dims, NULL,
                               b->ptr, NPY_ARRAY_CARRAY, NULL);
    if (arr == NULL) {
        Py_DECREF(b);
        return NULL;
    }
    if (PyArray_SetBaseObject((PyArrayObject *)arr, (PyObject *)b) < 0) { /* steals b */
        Py_DECREF(arr);
        return NULL;
    }
    return arr;
}

/* out_pool() -> (blocks kept, bytes kept, hits, misses) */
PyObject *fc_out_pool(PyObject *self, PyObject *unused)
{
    int i, n = 0;
    (void)self;
    (void)unused;
    for (i = 0; i < FC_OUT_POOL_SLOTS; ++i) {
        n += pool[i].ptr != NULL;
    }
    return Py_BuildValue("inll", n, (Py_ssize_t)pool_bytes, pool_hits, pool_misses);
}

/* out_pool_clear(): frees the kept blocks (results in use are not affected) */
PyObject *fc_out_pool_clear(PyObject *self, PyObject *unused)
{
    int i;
    (void)self;
    (void)unused;
    for (i = 0; i < FC_OUT_POOL_SLOTS; ++i) {
        free(pool[i].ptr);
        pool[i].ptr = NULL;
        pool[i].cap = 0;
    }
    pool_bytes = 0;
    Py_RETURN_NONE;
}

/* out_pool_min([bytes]) -> the smallest result that takes a pooled block (set it when given) */
PyObject *fc_out_pool_min(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    long old = pool_min;
    (void)self;
    if (nargs > 1) {
        PyErr_SetString(PyExc_TypeError, "out_pool_min([bytes])");
        return NULL;
    }
    if (nargs == 1) {
        long v = PyLong_AsLong(args[0]);
        if (v == -1 && PyErr_Occurred()) {
            return NULL;
        }
        if (v < 1) {
            PyErr_SetString(PyExc_ValueError, "out_pool_min: bytes must be >= 1");
            return NULL;
        }
        pool_min = v;
    }
    return PyLong_FromLong(old);
}
