/* _fastcall_pool.h — the worker threads of aerohook._fastcall's batch calls.
 *
 * A batch of n rows on k threads is cut into contiguous chunks (whole blocks of
 * FC_ROW_ALIGN rows, FC_TASKS_PER_THREAD per thread, taken first come first served
 * like OpenMP's dynamic schedule) and every chunk is one call of the single-threaded
 * C batch entry (ah_dyn_batch.h) on its rows. Rows are independent, so the result is
 * the same bit for bit whatever the chunking. The calling thread takes chunks too; the
 * others go to persistent workers (started on first use, never touching Python), so a
 * call costs a wake-up, not a thread start. */
#ifndef AEROHOOK_FASTCALL_POOL_H
#define AEROHOOK_FASTCALL_POOL_H

/* the most threads a batch is split over (a larger request is capped: same results) */
#define FC_MAX_THREADS 64
/* chunk boundaries fall on multiples of this many rows (the C batch's block) */
#define FC_ROW_ALIGN 16
/* a batch on k threads is cut into k times this many tasks, taken first come first served */
#define FC_TASKS_PER_THREAD 4

/* the C batch's part entries (ah_*_batch_part of ah_dyn_batch.h): n rows of a batch of
 * n_all, so a chunk's output is stored as the whole batch's would be */
typedef int (*fc_bdyn3_fn)(const void *model, long n, long n_all, const double *a, const double *b,
                           const double *c, double *out, long *bad_row);
typedef int (*fc_bxi_fn)(const void *model, long n, long n_all, const double *xi, double *out, long *bad_row);

/* one batch of n_all rows: fn is a fc_bdyn3_fn when nin == 3 (a: 9 values a row, b and
 * c: 8), else a fc_bxi_fn (a only); out_len values a row */
typedef struct {
    void *fn;
    const void *model;
    int nin;
    long n_all;
    long out_len;
    const double *a, *b, *c;
    double *out;
} fc_batch_t;

/* The chunk count for n rows on at most `threads` threads, no chunk under min_rows rows. */
int fc_chunks(long n, int threads, long min_rows);

/* Runs the batch on up to `chunks` threads (fc_chunks) and returns what the single-threaded
 * call over all n rows would: AH_OK (0), or the status of the first failing row and
 * that row in *bad_row (-1 when none). Call without the GIL. When another batch holds
 * the workers, this one runs its chunks in turn on the calling thread. */
int fc_pool_run(const fc_batch_t *job, long n, int chunks, long *bad_row);

/* the cores this process may run on (sched_getaffinity), at least 1 */
int fc_usable_cores(void);

/* once, at module import: makes a forked child start with no workers */
int fc_pool_init(void);

#endif /* AEROHOOK_FASTCALL_POOL_H */
