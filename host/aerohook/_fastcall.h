/* _fastcall.h — internal to aerohook._fastcall (the module is _fastcall.c): the numpy
 * API shared by its files, the array checks of _fastcall_arrays.c, the batch results of
 * _fastcall_out.c and the estimator entries of _fastcall_est.c. */
#ifndef AEROHOOK_FASTCALL_H
#define AEROHOOK_FASTCALL_H

#define PY_SSIZE_T_CLEAN
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#define PY_ARRAY_UNIQUE_SYMBOL aerohook_fastcall_ARRAY_API
#ifndef FC_MODULE_FILE
#define NO_IMPORT_ARRAY /* import_array() runs once, in the module's init */
#endif
#include <Python.h>
#include <numpy/arrayobject.h>

/* The data of an aligned, C-contiguous, native-byte-order, 1-D float64 ndarray of
 * exactly n values, else NULL (no exception set: the caller hands the call to the
 * fallback). */
const double *fc_in_vec(PyObject *obj, npy_intp n);
/* (rows, n) float64, C-contiguous and aligned: its row count, else -1 */
npy_intp fc_in_rows(PyObject *obj, npy_intp n);
/* a writeable out= array of exactly the given shape, else NULL */
double *fc_out_arr(PyObject *obj, int nd, const npy_intp *dims);

/* a new C-contiguous float64 array for a batch result: a large one in a block of the
 * result pool (_fastcall_out.c), else numpy's own; NULL with an exception on failure */
PyObject *fc_out_new(int nd, const npy_intp *dims);
int fc_out_init(void);
PyObject *fc_out_pool(PyObject *self, PyObject *unused);
PyObject *fc_out_pool_clear(PyObject *self, PyObject *unused);
PyObject *fc_out_pool_min(PyObject *self, PyObject *const *args, Py_ssize_t nargs);

PyObject *fc_est2(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
PyObject *fc_est_rows(PyObject *self, PyObject *const *args, Py_ssize_t nargs);

#endif /* AEROHOOK_FASTCALL_H */
