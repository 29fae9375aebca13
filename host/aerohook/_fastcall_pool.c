/* _fastcall_pool.c — the persistent worker threads of aerohook._fastcall's batches
 * (see _fastcall_pool.h). No Python here: the workers run C only, without the GIL.
 *
 * One batch at a time owns the workers. The caller publishes the job, bumps a
 * generation counter and broadcasts; worker i runs chunk i (if there is one) and
 * counts down; the caller runs chunk 0 and waits for the count. A worker remembers the
 * generation it last saw, so a wake-up is never lost or taken twice. */
#define _GNU_SOURCE
#include "_fastcall_pool.h"

#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <stdint.h>
#include <unistd.h>

typedef struct {
    long k0, k1;
    int st;
    long bad;
} fc_chunk_t;

static pthread_mutex_t mu = PTHREAD_MUTEX_INITIALIZER;
static pthread_cond_t go = PTHREAD_COND_INITIALIZER, done = PTHREAD_COND_INITIALIZER;
static int started;                       /* workers 1 .. started are running */
static int busy;                          /* a batch owns the workers */
static unsigned long gen;                 /* bumped once per dispatched batch */
static unsigned long start_gen[FC_MAX_THREADS];
static int nchunks, pending;              /* the current batch: chunks, and chunks 1.. not done */
static const fc_batch_t *job_now;
static fc_chunk_t *chunk_now;

static void run_chunk(const fc_batch_t *j, fc_chunk_t *c)
{
    long k0 = c->k0, n = c->k1 - c->k0;
    c->bad = -1;
    if (j->nin == 3) {
        c->st = ((fc_bdyn3_fn)j->fn)(j->model, n, j->a + 9 * k0, j->b + 8 * k0, j->c + 8 * k0, j->out + j->out_len * k0,
                                     &c->bad);
    } else {
        c->st = ((fc_bxi_fn)j->fn)(j->model, n, j->a + 9 * k0, j->out + j->out_len * k0, &c->bad);
    }
    if (c->bad >= 0) {
        c->bad += k0;
    }
}

static void *worker(void *arg)
{
    int id = (int)(intptr_t)arg;
    unsigned long seen;
    sigset_t all;
    sigfillset(&all); /* signals are the interpreter's main thread's business */
    pthread_sigmask(SIG_BLOCK, &all, NULL);
    pthread_mutex_lock(&mu);
    seen = start_gen[id]; /* the generation before any batch that counts on this worker */
    for (;;) {
        while (gen == seen) {
            pthread_cond_wait(&go, &mu);
        }
        seen = gen;
        if (id < nchunks) {
            const fc_batch_t *j = job_now;
            fc_chunk_t *c = &chunk_now[id];
            pthread_mutex_unlock(&mu);
            run_chunk(j, c);
            pthread_mutex_lock(&mu);
            if (--pending == 0) {
                pthread_cond_signal(&done);
            }
        }
    }
    return NULL;
}

/* with mu held: start workers up to `want`; returns how many run */
static int ensure_workers(int want)
{
    pthread_attr_t attr;
    if (want > FC_MAX_THREADS - 1) {
        want = FC_MAX_THREADS - 1;
    }
    if (started >= want || pthread_attr_init(&attr) != 0) {
        return started;
    }
    pthread_attr_setdetachstate(&attr, PTHREAD_CREATE_DETACHED);
    pthread_attr_setstacksize(&attr, 1 << 20); /* the kernels need a few KiB of stack */
    while (started < want) {
        pthread_t t;
        start_gen[started + 1] = gen;
        if (pthread_create(&t, &attr, worker, (void *)(intptr_t)(started + 1)) != 0) {
            break;
        }
        ++started;
    }
    pthread_attr_destroy(&attr);
    return started;
}

int fc_chunks(long n, int threads, long min_rows)
{
    long c;
    if (threads > FC_MAX_THREADS) {
        threads = FC_MAX_THREADS;
    }
    if (min_rows < FC_ROW_ALIGN) {
        min_rows = FC_ROW_ALIGN;
    }
    c = n / min_rows;
    if (c > threads) {
        c = threads;
    }
    return c < 1 ? 1 : (int)c;
}

int fc_pool_run(const fc_batch_t *job, long n, int chunks, long *bad_row)
{
    fc_chunk_t ch[FC_MAX_THREADS];
    long blocks = (n + FC_ROW_ALIGN - 1) / FC_ROW_ALIGN, k = 0;
    int i, parallel = 0;
    if (chunks < 1) {
        chunks = 1;
    }
    if (chunks > FC_MAX_THREADS) {
        chunks = FC_MAX_THREADS;
    }
    if (chunks > 1) {
        pthread_mutex_lock(&mu);
        if (!busy) {
            int w = ensure_workers(chunks - 1);
            if (w > 0) {
                chunks = w + 1 < chunks ? w + 1 : chunks;
                parallel = 1;
            }
        }
        if (!parallel) {
            pthread_mutex_unlock(&mu);
            chunks = 1; /* the workers are taken: this batch runs here, with the same results */
        }
    }
    for (i = 0; i < chunks; ++i) { /* contiguous, whole blocks, sizes differing by one block at most */
        long b = blocks / chunks + (i < blocks % chunks);
        ch[i].k0 = k;
        k += b * FC_ROW_ALIGN;
        ch[i].k1 = k < n ? k : n;
    }
    if (parallel) { /* mu held */
        busy = 1;
        job_now = job;
        chunk_now = ch;
        nchunks = chunks;
        pending = chunks - 1;
        ++gen;
        pthread_cond_broadcast(&go);
        pthread_mutex_unlock(&mu);
        run_chunk(job, &ch[0]);
        pthread_mutex_lock(&mu);
        while (pending > 0) {
            pthread_cond_wait(&done, &mu);
        }
        busy = 0;
        nchunks = 0;
        job_now = NULL;
        chunk_now = NULL;
        pthread_mutex_unlock(&mu);
    } else {
        run_chunk(job, &ch[0]);
    }
    for (i = 0; i < chunks; ++i) { /* the first failing row in row order, as one call reports it */
        if (ch[i].st < 0) {
            *bad_row = ch[i].bad;
            return ch[i].st;
        }
    }
    *bad_row = -1;
    return 0;
}

int fc_usable_cores(void)
{
    long c;
#if defined(__linux__)
    cpu_set_t s;
    if (sched_getaffinity(0, sizeof s, &s) == 0 && CPU_COUNT(&s) > 0) {
        return CPU_COUNT(&s);
    }
#endif
    c = sysconf(_SC_NPROCESSORS_ONLN);
    return c > 0 ? (int)c : 1;
}

/* fork: the child has only the forking thread, so it starts again with no workers */
static void before_fork(void)
{
    pthread_mutex_lock(&mu);
}

static void after_fork_parent(void)
{
    pthread_mutex_unlock(&mu);
}

static void after_fork_child(void)
{
    pthread_mutex_init(&mu, NULL);
    pthread_cond_init(&go, NULL);
    pthread_cond_init(&done, NULL);
    started = 0;
    busy = 0;
    nchunks = 0;
    pending = 0;
    job_now = NULL;
    chunk_now = NULL;
}

int fc_pool_init(void)
{
    return pthread_atfork(before_fork, after_fork_parent, after_fork_child);
}
