/* A minimal FMI 2.0 co-simulation host in C, as a third-party tool or a HIL rig would be: it
 * dlopens the FMUs' binaries itself, with no Python of its own and no LD_PRELOAD.
 *
 *   fmu_host instantiate LIB URI GUID
 *       prints "instance" or "NULL" (fmi2Instantiate's answer), exits 0 either way
 *   fmu_host loop PLANT_LIB PLANT_URI PLANT_GUID CONTROLLER_LIB CONTROLLER_URI CONTROLLER_GUID STEPS H
 *                 PLANT_VR(x y psi a_port a_starboard) CONTROLLER_VR(x y psi a_port a_starboard)
 *       the homing loop, Gauss-Seidel: plant outputs -> controller -> plant inputs, then both step;
 *       prints t x y psi a_port a_starboard per step, %.17g
 *   fmu_host run ..., fmu_host threads ...: host.h
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "host.h"

typedef void* fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef void (*Logger)(void*, const char*, int, const char*, const char*, ...);
typedef struct {
    Logger logger;
    void* (*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void*);
    void (*stepFinished)(void*, int);
    void* componentEnvironment;
} Callbacks;

struct Fmu {
    fmi2Component (*instantiate)(const char*, int, const char*, const char*, const Callbacks*, int, int);
    void (*free_instance)(fmi2Component);
    int (*setup)(fmi2Component, int, double, double, int, double);
    int (*enter)(fmi2Component);
    int (*exit_)(fmi2Component);
    int (*get_real)(fmi2Component, const fmi2ValueReference*, size_t, double*);
    int (*set_real)(fmi2Component, const fmi2ValueReference*, size_t, const double*);
    int (*do_step)(fmi2Component, double, double, int);
    int (*terminate)(fmi2Component);
    fmi2Component c;
};

static void logger(void* env, const char* instance, int status, const char* category, const char* fmt, ...) {
    (void)env, (void)category;
    va_list args;
    va_start(args, fmt);
    fprintf(stderr, "[%s %d] ", instance, status);
    vfprintf(stderr, fmt, args);
    fputc('\n', stderr);
    va_end(args);
}

static Callbacks callbacks = {logger, calloc, free, NULL, NULL};

static void load(Fmu* fmu, const char* path, const char* uri, const char* guid, const char* name) {
    void* lib = open_library(path);
    fmu->instantiate = symbol(lib, "fmi2Instantiate");
    fmu->free_instance = symbol(lib, "fmi2FreeInstance");
    fmu->setup = symbol(lib, "fmi2SetupExperiment");
    fmu->enter = symbol(lib, "fmi2EnterInitializationMode");
    fmu->exit_ = symbol(lib, "fmi2ExitInitializationMode");
    fmu->get_real = symbol(lib, "fmi2GetReal");
    fmu->set_real = symbol(lib, "fmi2SetReal");
    fmu->do_step = symbol(lib, "fmi2DoStep");
    fmu->terminate = symbol(lib, "fmi2Terminate");
    fmu->c = fmu->instantiate(name, 1 /* co-simulation */, guid, uri, &callbacks, 0, 1);
}

static Fmu* fmu_new(void) { return calloc(1, sizeof(Fmu)); }
static void fmu_load(Fmu* fmu, const char* lib, const char* uri, const char* guid, const char* name) {
    load(fmu, lib, uri, guid, name);
}
static int fmu_instantiated(const Fmu* fmu) { return fmu->c != NULL; }
static void fmu_initialise(Fmu* fmu) {
    check(fmu->setup(fmu->c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment");
    check(fmu->enter(fmu->c), "fmi2EnterInitializationMode");
    check(fmu->exit_(fmu->c), "fmi2ExitInitializationMode");
}
static void fmu_set(Fmu* fmu, const unsigned int* vr, size_t n, const double* values) {
    check(fmu->set_real(fmu->c, vr, n, values), "fmi2SetReal");
}
static void fmu_get(Fmu* fmu, const unsigned int* vr, size_t n, double* values) {
    check(fmu->get_real(fmu->c, vr, n, values), "fmi2GetReal");
}
static void fmu_step(Fmu* fmu, double t, double h) { check(fmu->do_step(fmu->c, t, h, 1), "fmi2DoStep"); }
static void fmu_free(Fmu* fmu) {
    fmu->terminate(fmu->c);
    fmu->free_instance(fmu->c);
    free(fmu);
}

int main(int argc, char** argv) {
    if (argc >= 2 && strcmp(argv[1], "run") == 0) return run_one(argc, argv);
    if (argc >= 2 && strcmp(argv[1], "threads") == 0) return run_threads(argc, argv);
    if (argc == 5 && strcmp(argv[1], "instantiate") == 0) {
        Fmu fmu;
        load(&fmu, argv[2], argv[3], argv[4], "probe");
        puts(fmu.c ? "instance" : "NULL");
        if (fmu.c) fmu.free_instance(fmu.c);
        return 0;
    }
    if (argc != 20 || strcmp(argv[1], "loop") != 0) {
        fprintf(stderr, "usage: see the comment at the top of fmu_host.c\n");
        return 2;
    }
    Fmu plant, controller;
    load(&plant, argv[2], argv[3], argv[4], "Plant");
    load(&controller, argv[5], argv[6], argv[7], "Controller");
    if (!plant.c || !controller.c) return 5;
    int steps = atoi(argv[8]);
    double h = atof(argv[9]);
    fmi2ValueReference pv[5], cv[5];
    loop_references(argv + 10, pv, cv);
    Fmu* both[] = {&plant, &controller};
    for (int k = 0; k < 2; ++k) fmu_initialise(both[k]);
    double pose[3], commands[2];
    for (int i = 0; i <= steps; ++i) {
        double t = i * h;
        check(plant.get_real(plant.c, pv, 3, pose), "plant fmi2GetReal");
        check(controller.set_real(controller.c, cv, 3, pose), "controller fmi2SetReal");
        check(controller.get_real(controller.c, cv + 3, 2, commands), "controller fmi2GetReal");
        check(plant.set_real(plant.c, pv + 3, 2, commands), "plant fmi2SetReal");
        printf("%.17g %.17g %.17g %.17g %.17g %.17g\n", t, pose[0], pose[1], pose[2], commands[0], commands[1]);
        if (i == steps) break;
        check(plant.do_step(plant.c, t, h, 1), "plant fmi2DoStep");
        check(controller.do_step(controller.c, t, h, 1), "controller fmi2DoStep");
    }
    for (int k = 0; k < 2; ++k) {
        both[k]->terminate(both[k]->c);
        both[k]->free_instance(both[k]->c);
    }
    return 0;
}
