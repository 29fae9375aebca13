/* _fastcall_pool.c — the persistent worker threads of aerohook._fastcall's batches
 * (see _fastcall_pool.h). No Python here: the workers run C only, without the GIL.
 *
 * One batch at a time owns the workers. The caller cuts the rows into a few tasks per
 * thread, publishes them, bumps a generation counter and broadcasts; then it takes
 * tasks itself, racing the workers that woke for the next one (an atomic counter). So
 * a worker that the scheduler does not run in time (a busy machine) costs nothing but
 * its share, which the caller does. The caller returns when no task is left and no
 * joined worker is still running one: no worker touches a batch after its call. A
 * worker remembers the generation it last saw, so a wake-up is never lost or taken
 * twice. */
#define _GNU_SOURCE
#include "_fastcall_pool.h"

#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <stdint.h>
#include <time.h>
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
/* the current batch: its tasks, the next task to take, the workers that may join and those that did */
static const fc_batch_t *job_now;
static fc_chunk_t *task_now;
static int ntasks_now, helpers_now, active;
static long next_task;

static void run_chunk(const fc_batch_t *j, fc_chunk_t *c)
{
    long k0 = c->k0, n = c->k1 - c->k0;
    c->bad = -1;
    if (j->nin == 3) {
        c->st = ((fc_bdyn3_fn)j->fn)(j->model, n, j->n_all, j->a + 9 * k0, j->b + 8 * k0, j->c + 8 * k0,
                                     j->out + j->out_len * k0, &c->bad);
    } else {
        c->st = ((fc_bxi_fn)j->fn)(j->model, n, j->n_all, j->a + 9 * k0, j->out + j->out_len * k0, &c->bad);
    }
    if (c->bad >= 0) {
        c->bad += k0;
    }
}

/* take tasks until none is left (the caller and the joined workers race for them) */
static void take_tasks(const fc_batch_t *j, fc_chunk_t *t, int nt)
{
    for (;;) {
        long i = __atomic_fetch_add(&next_task, 1, __ATOMIC_RELAXED);
        if (i >= nt) {
            return;
        }
        run_chunk(j, &t[i]);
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
        const fc_batch_t *j;
        fc_chunk_t *t;
        int nt;
        while (gen == seen) {
            pthread_cond_wait(&go, &mu);
        }
        seen = gen;
        if (!busy || id > helpers_now) {
            continue; /* woken too late (that batch is done) or not wanted by this one */
        }
        __atomic_add_fetch(&active, 1, __ATOMIC_RELAXED);
        j = job_now;
        t = task_now;
        nt = ntasks_now;
        pthread_mutex_unlock(&mu);
        take_tasks(j, t, nt);
        pthread_mutex_lock(&mu);
        if (__atomic_sub_fetch(&active, 1, __ATOMIC_RELEASE) == 0) {
            pthread_cond_signal(&done);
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

/* Without mu: wait up to FC_SPIN_NS for the joined workers to finish their last task
 * while keeping this core. Sleeping on the condition instead hands the core to the
 * scheduler, and on a busy machine getting it back can take milliseconds. */
#define FC_SPIN_NS 2000000L
static void wait_spinning(void)
{
    struct timespec t0, t1;
    long spins = 0;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    while (__atomic_load_n(&active, __ATOMIC_ACQUIRE) > 0) {
#if defined(__x86_64__) || defined(__i386__)
        __builtin_ia32_pause();
#endif
        if ((++spins & 255) == 0) {
            clock_gettime(CLOCK_MONOTONIC, &t1);
            if ((t1.tv_sec - t0.tv_sec) * 1000000000L + (t1.tv_nsec - t0.tv_nsec) > FC_SPIN_NS) {
                return;
            }
        }
    }
}

int fc_pool_run(const fc_batch_t *job, long n, int chunks, long *bad_row)
{
    fc_chunk_t t[FC_TASKS_PER_THREAD * FC_MAX_THREADS];
    long blocks = (n + FC_ROW_ALIGN - 1) / FC_ROW_ALIGN, k = 0;
    int i, nt = 1, parallel = 0;
    if (chunks > FC_MAX_THREADS) {
        chunks = FC_MAX_THREADS;
    }
    if (chunks > 1) {
        pthread_mutex_lock(&mu);
        if (!busy && ensure_workers(chunks - 1) > 0) {
            parallel = 1; /* mu stays held until the batch is published */
            nt = chunks * FC_TASKS_PER_THREAD;
            nt = nt < blocks ? nt : (int)blocks;
        } else {
            pthread_mutex_unlock(&mu); /* the workers are taken: this batch runs here, with the same results */
        }
    }
    for (i = 0; i < nt; ++i) { /* contiguous, whole blocks, sizes differing by one block at most */
        long b = blocks / nt + (i < blocks % nt);
        t[i].k0 = k;
        k += b * FC_ROW_ALIGN;
        t[i].k1 = k < n ? k : n;
    }
    if (parallel) {
        busy = 1;
        job_now = job;
        task_now = t;
        ntasks_now = nt;
        helpers_now = chunks - 1 < started ? chunks - 1 : started;
        next_task = 0;
        ++gen;
        pthread_cond_broadcast(&go);
        pthread_mutex_unlock(&mu);
        take_tasks(job, t, nt); /* a worker that does not wake in time leaves its share to this thread */
        wait_spinning();
        pthread_mutex_lock(&mu);
        while (active > 0) {
            pthread_cond_wait(&done, &mu);
        }
        busy = 0;
        job_now = NULL;
        task_now = NULL;
        pthread_mutex_unlock(&mu);
    } else {
        run_chunk(job, &t[0]);
    }
    for (i = 0; i < nt; ++i) { /* the first failing row in row order, as one call reports it */
        if (t[i].st < 0) {
            *bad_row = t[i].bad;
            return t[i].st;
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
    active = 0;
    job_now = NULL;
    task_now = NULL;
}

int fc_pool_init(void)
{
    return pthread_atfork(before_fork, after_fork_parent, after_fork_child);
}
