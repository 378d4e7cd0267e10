/* MUMPS's statistics for every factorization IPOPT asks of it, for the
 * benchmarks in docs/benchmarks.md: a wrapper around MUMPS's C entry point
 * `dmumps_c`, loaded before Debian's libdmumps_seq with LD_PRELOAD, that
 * calls the real one and sums what MUMPS reports (MUMPS 5.5 user's guide,
 * section 7: INFOG(13) delayed pivots, RINFOG(1) the analysis's flop
 * estimate, RINFOG(3) the flops of the elimination, INFOG(20) the estimated
 * entries of the factors, INFOG(5) the largest front) and the wall time of
 * each phase (JOB 1 analysis, 2 factorization, 3 solve). Printed to stderr
 * when the process exits.
 *
 * MUMPS_STATS_ICNTL="12=2,7=3" sets those ICNTL entries before each
 * analysis (an experiment: IPOPT does not expose them).
 *
 * Built and used by scripts/bench/mumps_stats.sh; not part of predgait. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <dmumps_c.h>

typedef void (*dmumps_fn)(DMUMPS_STRUC_C *);

static dmumps_fn real_dmumps;
static long calls[7];
static double seconds[7];
static long delayed;
static double flops;
static int analyses;

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static void report(void) {
    long factorizations = calls[2] + calls[4] + calls[5] + calls[6];
    fprintf(stderr, "mumps_stats: %ld factorizations, %ld delayed pivots, %.4e flops", factorizations, delayed, flops);
    if (factorizations > 0)
        fprintf(stderr, " (per factorization: %.0f delayed, %.4e flops)", (double)delayed / factorizations, flops / factorizations);
    fprintf(stderr, "\n");
    for (int job = 1; job <= 6; job++)
        if (calls[job])
            fprintf(stderr, "mumps_stats: JOB %d: %ld calls, %.3f s\n", job, calls[job], seconds[job]);
}

/* ICNTL(k) = v for each "k=v" of MUMPS_STATS_ICNTL. */
static void set_icntl(DMUMPS_STRUC_C *id) {
    const char *spec = getenv("MUMPS_STATS_ICNTL");
    if (!spec)
        return;
    char *copy = strdup(spec), *save = NULL;
    for (char *item = strtok_r(copy, ",", &save); item; item = strtok_r(NULL, ",", &save)) {
        int k, v;
        if (sscanf(item, "%d=%d", &k, &v) == 2 && k >= 1 && k <= 60)
            id->icntl[k - 1] = v;
        else
            fprintf(stderr, "mumps_stats: MUMPS_STATS_ICNTL: not k=v with 1 <= k <= 60: %s\n", item);
    }
    free(copy);
}

void dmumps_c(DMUMPS_STRUC_C *id) {
    if (!real_dmumps) {
        real_dmumps = (dmumps_fn)dlsym(RTLD_NEXT, "dmumps_c");
        if (!real_dmumps) {
            fprintf(stderr, "mumps_stats: no dmumps_c after this library: %s\n", dlerror());
            abort();
        }
        atexit(report);
    }
    int job = id->job;
    int analysis = job == 1 || job == 4 || job == 6;
    int factorization = job == 2 || job == 4 || job == 5 || job == 6;
    if (analysis)
        set_icntl(id);
    double t0 = now();
    real_dmumps(id);
    if (job >= 1 && job <= 6) {
        calls[job]++;
        seconds[job] += now() - t0;
    }
    if (analysis)
        fprintf(stderr, "mumps_stats: analysis %d: order %d, ordering %d (ICNTL(7) asked %d), estimated %.4e flops, %d factor entries, largest front %d\n",
                ++analyses, id->n, id->infog[6], id->icntl[6], id->rinfog[0], id->infog[19], id->infog[4]);
    if (factorization) {
        delayed += id->infog[12];
        flops += id->rinfog[2];
    }
}
