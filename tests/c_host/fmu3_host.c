/* A minimal FMI 3.0 co-simulation host in C, as fmu_host.c is for FMI 2.0: it dlopens the FMUs'
 * binaries itself, with no Python of its own and no LD_PRELOAD.
 *
 *   fmu3_host instantiate LIB RESOURCE_PATH TOKEN
 *       prints "instance" or "NULL" (fmi3InstantiateCoSimulation's answer), exits 0 either way
 *   fmu3_host loop PLANT_LIB PLANT_RESOURCES PLANT_TOKEN CONTROLLER_LIB CONTROLLER_RESOURCES CONTROLLER_TOKEN
 *                  STEPS H PLANT_VR(x y psi a_port a_starboard) CONTROLLER_VR(x y psi a_port a_starboard)
 *       the homing loop, Gauss-Seidel: plant outputs -> controller -> plant inputs, then both step;
 *       prints t x y psi a_port a_starboard per step, %.17g
 *   fmu3_host nan LIB RESOURCE_PATH TOKEN VR
 *       sets the Float64 VR to NaN and steps once: prints the statuses of the set and the step and
 *       the step's terminateSimulation
 *   fmu3_host run ..., fmu3_host threads ...: host.h
 */
#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "host.h"

typedef void* fmi3Instance;
typedef uint32_t fmi3ValueReference;
typedef void (*LogMessage)(void*, int, const char*, const char*);

struct Fmu {
    fmi3Instance (*instantiate)(const char*, const char*, const char*, bool, bool, bool, bool,
                                const fmi3ValueReference*, size_t, void*, LogMessage, void*);
    void (*free_instance)(fmi3Instance);
    int (*enter)(fmi3Instance, bool, double, double, bool, double);
    int (*exit_)(fmi3Instance);
    int (*get_float64)(fmi3Instance, const fmi3ValueReference*, size_t, double*, size_t);
    int (*set_float64)(fmi3Instance, const fmi3ValueReference*, size_t, const double*, size_t);
    int (*do_step)(fmi3Instance, double, double, bool, bool*, bool*, bool*, double*);
    int (*terminate)(fmi3Instance);
    fmi3Instance c;
};

static void log_message(void* env, int status, const char* category, const char* message) {
    fprintf(stderr, "[%s %d %s] %s\n", (const char*)env, status, category, message);
}

static void load(Fmu* fmu, const char* path, const char* resources, const char* token, const char* name) {
    void* lib = open_library(path);
    fmu->instantiate = symbol(lib, "fmi3InstantiateCoSimulation");
    fmu->free_instance = symbol(lib, "fmi3FreeInstance");
    fmu->enter = symbol(lib, "fmi3EnterInitializationMode");
    fmu->exit_ = symbol(lib, "fmi3ExitInitializationMode");
    fmu->get_float64 = symbol(lib, "fmi3GetFloat64");
    fmu->set_float64 = symbol(lib, "fmi3SetFloat64");
    fmu->do_step = symbol(lib, "fmi3DoStep");
    fmu->terminate = symbol(lib, "fmi3Terminate");
    fmu->c = fmu->instantiate(name, token, resources, false, true, false, false, NULL, 0, (void*)name, log_message,
                              NULL);
}

static void initialise(Fmu* fmu) {
    check(fmu->enter(fmu->c, false, 0.0, 0.0, false, 0.0), "fmi3EnterInitializationMode");
    check(fmu->exit_(fmu->c), "fmi3ExitInitializationMode");
}

static Fmu* fmu_new(void) { return calloc(1, sizeof(Fmu)); }
static void fmu_load(Fmu* fmu, const char* lib, const char* resources, const char* token, const char* name) {
    load(fmu, lib, resources, token, name);
}
static int fmu_instantiated(const Fmu* fmu) { return fmu->c != NULL; }
static void fmu_initialise(Fmu* fmu) { initialise(fmu); }
static void fmu_set(Fmu* fmu, const unsigned int* vr, size_t n, const double* values) {
    check(fmu->set_float64(fmu->c, vr, n, values, n), "fmi3SetFloat64");
}
static void fmu_get(Fmu* fmu, const unsigned int* vr, size_t n, double* values) {
    check(fmu->get_float64(fmu->c, vr, n, values, n), "fmi3GetFloat64");
}
static void fmu_step(Fmu* fmu, double t, double h) {
    bool event, terminate, early;
    double last;
    check(fmu->do_step(fmu->c, t, h, true, &event, &terminate, &early, &last), "fmi3DoStep");
}
static void fmu_free(Fmu* fmu) {
    fmu->terminate(fmu->c);
    fmu->free_instance(fmu->c);
    free(fmu);
}

int main(int argc, char** argv) {
    bool event, terminate, early;
    double last;
    if (argc >= 2 && strcmp(argv[1], "run") == 0) return run_one(argc, argv);
    if (argc >= 2 && strcmp(argv[1], "threads") == 0) return run_threads(argc, argv);
    if (argc == 5 && strcmp(argv[1], "instantiate") == 0) {
        Fmu fmu;
        load(&fmu, argv[2], argv[3], argv[4], "probe");
        puts(fmu.c ? "instance" : "NULL");
        if (fmu.c) fmu.free_instance(fmu.c);
        return 0;
    }
    if (argc == 6 && strcmp(argv[1], "nan") == 0) {
        Fmu fmu;
        load(&fmu, argv[2], argv[3], argv[4], "nan");
        if (!fmu.c) return 5;
        initialise(&fmu);
        fmi3ValueReference vr = (fmi3ValueReference)atoi(argv[5]);
        double value = NAN;
        int set = fmu.set_float64(fmu.c, &vr, 1, &value, 1);
        int step = fmu.do_step(fmu.c, 0.0, 0.1, true, &event, &terminate, &early, &last);
        printf("%d %d %d %.17g\n", set, step, terminate, last);
        fmu.free_instance(fmu.c);
        return 0;
    }
    if (argc != 20 || strcmp(argv[1], "loop") != 0) {
        fprintf(stderr, "usage: see the comment at the top of fmu3_host.c\n");
        return 2;
    }
    Fmu plant, controller;
    load(&plant, argv[2], argv[3], argv[4], "Plant");
    load(&controller, argv[5], argv[6], argv[7], "Controller");
    if (!plant.c || !controller.c) return 5;
    int steps = atoi(argv[8]);
    double h = atof(argv[9]);
    fmi3ValueReference pv[5], cv[5];
    loop_references(argv + 10, pv, cv);
    initialise(&plant);
    initialise(&controller);
    double pose[3], commands[2];
    for (int i = 0; i <= steps; ++i) {
        double t = i * h;
        check(plant.get_float64(plant.c, pv, 3, pose, 3), "plant fmi3GetFloat64");
        check(controller.set_float64(controller.c, cv, 3, pose, 3), "controller fmi3SetFloat64");
        check(controller.get_float64(controller.c, cv + 3, 2, commands, 2), "controller fmi3GetFloat64");
        check(plant.set_float64(plant.c, pv + 3, 2, commands, 2), "plant fmi3SetFloat64");
        printf("%.17g %.17g %.17g %.17g %.17g %.17g\n", t, pose[0], pose[1], pose[2], commands[0], commands[1]);
        if (i == steps) break;
        check(plant.do_step(plant.c, t, h, true, &event, &terminate, &early, &last), "plant fmi3DoStep");
        check(controller.do_step(controller.c, t, h, true, &event, &terminate, &early, &last), "controller fmi3DoStep");
    }
    plant.terminate(plant.c);
    controller.terminate(controller.c);
    plant.free_instance(plant.c);
    controller.free_instance(controller.c);
    return 0;
}
