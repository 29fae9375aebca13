/* _fastcall_arrays.c — the fast path's array checks (declared in _fastcall.h): an
 * argument the fast path cannot take as it is makes it hand the call to the fallback. */
#include "_fastcall.h"

/* The data of an aligned, C-contiguous, native-byte-order, 1-D float64 ndarray of exactly n values, else NULL
 * (no exception set: the caller hands the call to the fallback). */
const double *fc_in_vec(PyObject *obj, npy_intp n)
{
    PyArrayObject *a = (PyArrayObject *)obj;
    if (!PyArray_Check(obj) || PyArray_TYPE(a) != NPY_DOUBLE || PyArray_NDIM(a) != 1 || PyArray_DIM(a, 0) != n ||
        !PyArray_IS_C_CONTIGUOUS(a) || !PyArray_ISALIGNED(a) || !PyArray_ISNOTSWAPPED(a)) {
        return NULL;
    }
    return (const double *)PyArray_DATA(a);
}

/* (rows, n) float64, C-contiguous and aligned: its row count, else -1 */
npy_intp fc_in_rows(PyObject *obj, npy_intp n)
{
    PyArrayObject *a = (PyArrayObject *)obj;
    if (!PyArray_Check(obj) || PyArray_TYPE(a) != NPY_DOUBLE || PyArray_NDIM(a) != 2 || PyArray_DIM(a, 1) != n ||
        !PyArray_IS_C_CONTIGUOUS(a) || !PyArray_ISALIGNED(a) || !PyArray_ISNOTSWAPPED(a)) {
        return -1;
    }
    return PyArray_DIM(a, 0);
}

/* a writeable out= array of exactly the given shape, else NULL */
double *fc_out_arr(PyObject *obj, int nd, const npy_intp *dims)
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
