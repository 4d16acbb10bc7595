/* The FMI 2.0 co-simulation binary of every seacosim FMU (binaries/linux64/<modelIdentifier>.so):
 * it runs the FMU's slave class (resources/, Python; fmi2_slave.Fmi2Slave) for any FMI 2.0 host.
 *
 * It replaces pythonfmu's C++ export library, whose behaviour it keeps (the same Fmi2Slave
 * methods are called the same way), because that library cannot be guarded from in front:
 * its fmi2Instantiate re-executes the slave module, leaks about 17 Python objects and releases
 * a reference it never took to the module's namespace (a crash after a few instances of the
 * same FMU), appends to sys.path for ever, turns file:/ and file://localhost/ URIs into wrong
 * paths, dereferences NULL when resources/ is missing, and needs libpython preloaded in a C host.
 * What it shares with the FMI 3.0 binary is in python_slave.h (one import per process, errors
 * as fmi2Error never fmi2Fatal, live-pointer checks, libpython found without LD_PRELOAD); here:
 *
 * - every resource URI form FMI 2.0 allows (file:///p, file:/p, file://localhost/p,
 *   percent-encoded) is accepted; a Model Exchange request gives NULL;
 * - fmi2GetRealStatus(fmi2LastSuccessfulTime) and fmi2GetBooleanStatus(fmi2Terminated) ask the
 *   slave, which keeps its time in its FMU state and asks to stop after a discarded step.
 */
#define _GNU_SOURCE
#include <stddef.h>

/* ---- FMI 2.0 types (fmi2TypesPlatform.h, fmi2FunctionTypes.h) ---- */
typedef void* fmi2Component;
typedef void* fmi2ComponentEnvironment;
typedef void* fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef const char* fmi2String;
typedef char fmi2Byte;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum { fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated } fmi2StatusKind;
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
typedef struct {
    fmi2CallbackLogger logger;
    void* (*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void*);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

struct Host {
    fmi2CallbackFunctions functions;
};

#include "python_slave.h"

static void host_log(const Host* host, const char* instance, int status, const char* category, const char* message) {
    if (host && host->functions.logger)
        host->functions.logger(host->functions.componentEnvironment, instance, (fmi2Status)status, category, "%s",
                               message);
    else if (status >= STATUS_ERROR)
        fprintf(stderr, "%s: %s\n", instance, message);
}

EXPORT const char* fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char* fmi2GetVersion(void) { return "2.0"; }

EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                     fmi2String fmuResourceLocation, const fmi2CallbackFunctions* functions,
                                     fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)loggingOn;
    char resources[PATH_MAX];
    const Host* host = (const Host*)functions; /* a Host is the callback struct */
    if (fmuType != fmi2CoSimulation) {
        log_error(host, instanceName, "this FMU supports co-simulation only");
        return NULL;
    }
    if (!fmuResourceLocation || !uri_to_path(fmuResourceLocation, resources, sizeof resources)) {
        log_error(host, instanceName, "resource location %s is not a local file URI",
                  fmuResourceLocation ? fmuResourceLocation : "(null)");
        return NULL;
    }
    return instantiate(host, instanceName, fmuGUID, resources, visible, "GUID");
}

EXPORT void fmi2FreeInstance(fmi2Component c) { free_instance(c); }

EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String categories[]) {
    (void)on, (void)n, (void)categories;
    return (fmi2Status)live(c); /* the slaves log what matters at every level */
}

EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDefined, fmi2Real tol, fmi2Real start,
                                      fmi2Boolean stopDefined, fmi2Real stop) {
    GUARD(c)
    PyObject* py_stop = stopDefined ? py_PyFloat_FromDouble(stop) : (py_Py_IncRef(py_None), py_None);
    PyObject* py_tol = tolDefined ? py_PyFloat_FromDouble(tol) : (py_Py_IncRef(py_None), py_None);
    PyObject* result = py_PyObject_CallMethod(inst->slave, "setup_experiment", "(dOO)", start, py_stop, py_tol);
    py_Py_DecRef(py_stop);
    py_Py_DecRef(py_tol);
    RETURN(finish(inst, result, "fmi2SetupExperiment"));
}

EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    return call_slave(c, "enter_initialization_mode", "fmi2EnterInitializationMode");
}
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    return call_slave(c, "exit_initialization_mode", "fmi2ExitInitializationMode");
}
EXPORT fmi2Status fmi2Terminate(fmi2Component c) { return call_slave(c, "terminate", "fmi2Terminate"); }
EXPORT fmi2Status fmi2Reset(fmi2Component c) { return reset(c, "fmi2Reset"); }

EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    return do_step(c, t, h, NULL, NULL, "fmi2DoStep");
}

/* ---- values ---- */

EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    return get_values(c, vr, n, FLOAT64, v, "get_real", "fmi2GetReal");
}
EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    return get_values(c, vr, n, INT32, v, "get_integer", "fmi2GetInteger");
}
EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    return get_values(c, vr, n, BOOL_INT, v, "get_boolean", "fmi2GetBoolean");
}
EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    return get_values(c, vr, n, STRING, v, "get_string", "fmi2GetString");
}
EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    return set_values(c, vr, n, FLOAT64, v, "set_real", "fmi2SetReal");
}
EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    return set_values(c, vr, n, INT32, v, "set_integer", "fmi2SetInteger");
}
EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    return set_values(c, vr, n, BOOL_INT, v, "set_boolean", "fmi2SetBoolean");
}
EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    return set_values(c, vr, n, STRING, v, "set_string", "fmi2SetString");
}

/* ---- FMU state ---- */

EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* state) {
    return get_state(c, state, "fmi2GetFMUstate");
}
EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    return set_state(c, state, "fmi2SetFMUstate");
}
EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate* state) {
    return free_state(c, state, "fmi2FreeFMUstate");
}
EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t* size) {
    return serialize_state(c, state, NULL, 0, size, 1, "fmi2SerializedFMUstateSize");
}
EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte out[], size_t size) {
    return serialize_state(c, state, out, size, NULL, 0, "fmi2SerializeFMUstate");
}
EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte in[], size_t size, fmi2FMUstate* state) {
    return deserialize_state(c, in, size, state, "fmi2DeSerializeFMUstate");
}

/* ---- what these FMUs do not support (canInterpolateInputs, providesDirectionalDerivative,
 *      canRunAsynchronuously are false), and the status queries ---- */

EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                               const fmi2ValueReference z[], size_t nz, const fmi2Real dv[],
                                               fmi2Real df[]) {
    (void)u, (void)nu, (void)z, (void)nz, (void)dv, (void)df;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}
EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                              const fmi2Integer order[], const fmi2Real v[]) {
    (void)vr, (void)n, (void)order, (void)v;
    return unsupported(c, "fmi2SetRealInputDerivatives");
}
EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                               const fmi2Integer order[], fmi2Real v[]) {
    (void)vr, (void)n, (void)order, (void)v;
    return unsupported(c, "fmi2GetRealOutputDerivatives");
}
EXPORT fmi2Status fmi2CancelStep(fmi2Component c) { return unsupported(c, "fmi2CancelStep (steps are synchronous)"); }
EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status* v) {
    (void)k, (void)v;
    return unsupported(c, "fmi2GetStatus (steps are synchronous)");
}
EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real* v) {
    if (!v || k != fmi2LastSuccessfulTime) return unsupported(c, "this fmi2GetRealStatus kind");
    return slave_time(c, v, "fmi2GetRealStatus");
}
EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer* v) {
    (void)k, (void)v;
    return unsupported(c, "fmi2GetIntegerStatus");
}
EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean* v) {
    if (!v || k != fmi2Terminated) return unsupported(c, "this fmi2GetBooleanStatus kind");
    return slave_terminated(c, v, "fmi2GetBooleanStatus");
}
EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String* v) {
    (void)k, (void)v;
    return unsupported(c, "fmi2GetStringStatus");
}
