/* What the C hosts of both FMI versions (fmu_host.c, fmu3_host.c) do alike: open an FMU's
 * binary, look up its functions, stop on a call that returned Discard or worse, read the loop's
 * value references from the command line, and the modes written once over each host's calls
 * (fmu_new, fmu_load, fmu_instantiated, fmu_initialise, fmu_set, fmu_get, fmu_step, fmu_free):
 *
 *   HOST run LIB RESOURCES TOKEN STEPS H NSET [VR VALUE]... OUT_VR...
 *       one FMU: NSET start values, initialisation, STEPS steps of H; prints t and the OUT_VR
 *       values at t = 0 and after each step (%.17g), and on stderr "first step S" (the seconds
 *       from the call of instantiate to the end of the first doStep)
 *   HOST threads N LIB RESOURCES TOKEN [LIB RESOURCES TOKEN]...
 *       N threads, released together, each instantiating FMU i mod the number given, stepping it
 *       once and freeing it; prints "instantiated K of N"
 */
#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

typedef struct Fmu Fmu;
static Fmu* fmu_new(void);
static void fmu_load(Fmu* fmu, const char* lib, const char* resources, const char* token, const char* name);
static int fmu_instantiated(const Fmu* fmu);
static void fmu_initialise(Fmu* fmu);
static void fmu_set(Fmu* fmu, const unsigned int* vr, size_t n, const double* values);
static void fmu_get(Fmu* fmu, const unsigned int* vr, size_t n, double* values);
static void fmu_step(Fmu* fmu, double t, double h);
static void fmu_free(Fmu* fmu);

static void* open_library(const char* path) {
    void* lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "dlopen %s: %s\n", path, dlerror());
        exit(3);
    }
    return lib;
}

static void* symbol(void* lib, const char* name) {
    void* f = dlsym(lib, name);
    if (!f) {
        fprintf(stderr, "missing %s\n", name);
        exit(3);
    }
    return f;
}

static void check(int status, const char* what) {
    if (status > 1) {
        fprintf(stderr, "%s returned %d\n", what, status);
        exit(4);
    }
}

/* The loop's value references (x y psi a_port a_starboard) of plant and controller: args[0 .. 9]. */
static void loop_references(char** args, unsigned int plant[5], unsigned int controller[5]) {
    for (int i = 0; i < 5; ++i) {
        plant[i] = (unsigned int)atoi(args[i]);
        controller[i] = (unsigned int)atoi(args[5 + i]);
    }
}

static double seconds(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static int run_one(int argc, char** argv) {
    if (argc < 8) return 2;
    int steps = atoi(argv[5]), n_set = atoi(argv[7]);
    double h = atof(argv[6]);
    if (argc < 8 + 2 * n_set) return 2;
    char** outs = argv + 8 + 2 * n_set;
    size_t n_out = (size_t)(argc - 8 - 2 * n_set);
    unsigned int* out_vr = calloc(n_out + 1, sizeof *out_vr);
    double* values = calloc(n_out + 1, sizeof *values);
    for (size_t k = 0; k < n_out; ++k) out_vr[k] = (unsigned int)atoi(outs[k]);
    Fmu* fmu = fmu_new();
    double start = seconds();
    fmu_load(fmu, argv[2], argv[3], argv[4], "run");
    if (!fmu_instantiated(fmu)) return 5;
    for (int k = 0; k < n_set; ++k) {
        unsigned int vr = (unsigned int)atoi(argv[8 + 2 * k]);
        double value = atof(argv[9 + 2 * k]);
        fmu_set(fmu, &vr, 1, &value);
    }
    fmu_initialise(fmu);
    for (int i = 0; i <= steps; ++i) {
        fmu_get(fmu, out_vr, n_out, values);
        printf("%.17g", i * h);
        for (size_t k = 0; k < n_out; ++k) printf(" %.17g", values[k]);
        putchar('\n');
        if (i == steps) break;
        fmu_step(fmu, i * h, h);
        if (i == 0) fprintf(stderr, "first step %.6f\n", seconds() - start);
    }
    fmu_free(fmu);
    return 0;
}

typedef struct {
    char** fmu; /* LIB RESOURCES TOKEN */
    pthread_barrier_t* barrier;
    int index, instantiated;
} Job;

static void* thread_job(void* arg) {
    Job* job = arg;
    char name[32];
    snprintf(name, sizeof name, "thread %d", job->index);
    Fmu* fmu = fmu_new();
    pthread_barrier_wait(job->barrier);
    fmu_load(fmu, job->fmu[0], job->fmu[1], job->fmu[2], name);
    job->instantiated = fmu_instantiated(fmu);
    if (job->instantiated) {
        fmu_initialise(fmu);
        fmu_step(fmu, 0.0, 0.1);
        fmu_free(fmu);
    }
    return NULL;
}

static int run_threads(int argc, char** argv) {
    int n = argc > 2 ? atoi(argv[2]) : 0, fmus = (argc - 3) / 3;
    if (n < 1 || fmus < 1 || argc != 3 + 3 * fmus) return 2;
    pthread_t* threads = calloc((size_t)n, sizeof *threads);
    Job* jobs = calloc((size_t)n, sizeof *jobs);
    pthread_barrier_t barrier;
    pthread_barrier_init(&barrier, NULL, (unsigned)n);
    for (int i = 0; i < n; ++i) {
        jobs[i] = (Job){argv + 3 + 3 * (i % fmus), &barrier, i, 0};
        pthread_create(&threads[i], NULL, thread_job, &jobs[i]);
    }
    int count = 0;
    for (int i = 0; i < n; ++i) {
        pthread_join(threads[i], NULL);
        count += jobs[i].instantiated;
    }
    printf("instantiated %d of %d\n", count, n);
    return 0;
}
