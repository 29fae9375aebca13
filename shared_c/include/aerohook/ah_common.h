/* ah_common.h — status codes and fixed sizes shared by every shared_c module.
 *
 * Every public header of shared_c is C99, guarded for C++ and parseable by cffi:
 * the Python build preprocesses the headers with AH_CFFI_CDEF defined, so system
 * includes sit behind that guard and no header holds inline code or macros that
 * expand to expressions cffi cannot read. */
#ifndef AH_COMMON_H
#define AH_COMMON_H

#ifndef AH_CFFI_CDEF
#include <stddef.h>
#include <stdint.h>
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* Return codes. Zero is success; every failure is negative so `if (st < 0)` works. */
typedef enum {
    AH_OK = 0,
    AH_ERR_ARG = -1,        /* bad argument: size out of range, NULL, ... */
    AH_ERR_NOT_PD = -2,     /* matrix not (numerically) positive definite */
    AH_ERR_SINGULAR = -3,   /* singular / degenerate input (zero quaternion, ...) */
    AH_ERR_NONFINITE = -4,  /* NaN or Inf in the input */
    AH_ERR_RANGE = -5       /* value outside its physical or configured range */
} ah_status_t;

/* Largest dense matrix dimension the linear-algebra helpers accept (24x24). */
#define AH_MAT_MAX 24

#ifdef __cplusplus
}
#endif
#endif /* AH_COMMON_H */
