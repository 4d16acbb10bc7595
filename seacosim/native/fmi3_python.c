/* The FMI 3.0 co-simulation binary of every seacosim FMU (binaries/x86_64-linux/<modelIdentifier>.so):
 * it runs the FMU's slave class (resources/, Python; fmi3_slave.Fmi3Slave) for any FMI 3.0 host.
 *
 * It replaces pythonfmu3's export library for the reasons the FMI 2.0 binary replaces pythonfmu's
 * (fmi2_python.c), and one more: that library turns every Python exception into fmi3Fatal, so
 * a host that sets a NaN would have to give the instance up. What both binaries share is in
 * python_slave.h; here:
 *
 * - the resource path is the native path FMI 3.0 passes (a file URI is accepted too); an
 *   instantiation token that is not the FMU's, a Model Exchange or Scheduled Execution request,
 *   or eventModeUsed (these FMUs have no event mode) give NULL with the reason logged;
 * - fmi3DoStep reports the slave's step: fmi3OK, or fmi3Discard with terminateSimulation set
 *   (the step was undone, the slave cannot go on by itself) and lastSuccessfulTime the time of
 *   the last good communication point;
 * - the value types these FMUs have are Float64, Int32, Boolean and String (scalars: nValues
 *   must equal nValueReferences); a get or set of any other type names a variable that is not
 *   there and gives fmi3Error, as do clocks, directional and adjoint derivatives, configuration
 *   and event mode.
 */
#define _GNU_SOURCE
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* ---- FMI 3.0 types (fmi3PlatformTypes.h, fmi3FunctionTypes.h) ---- */
typedef void* fmi3Instance;
typedef void* fmi3InstanceEnvironment;
typedef void* fmi3FMUState;
typedef uint32_t fmi3ValueReference;
typedef double fmi3Float64;
typedef int32_t fmi3Int32;
typedef bool fmi3Boolean;
typedef const char* fmi3String;
typedef uint8_t fmi3Byte;
typedef enum { fmi3OK, fmi3Warning, fmi3Discard, fmi3Error, fmi3Fatal } fmi3Status;
typedef void (*fmi3LogMessageCallback)(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String);
typedef void (*fmi3IntermediateUpdateCallback)(fmi3InstanceEnvironment, fmi3Float64, fmi3Boolean, fmi3Boolean,
                                               fmi3Boolean, fmi3Boolean, fmi3Boolean*, fmi3Float64*);

struct Host {
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log;
};

#include "python_slave.h"

static void host_log(const Host* host, const char* instance, int status, const char* category, const char* message) {
    if (host && host->log)
        host->log(host->environment, (fmi3Status)status, category, message);
    else if (status >= STATUS_ERROR)
        fprintf(stderr, "%s: %s\n", instance, message);
}

/* The folder the resource path names, without its trailing separators (a file URI, which some
 * hosts pass as in FMI 2.0, is decoded); 0 if it is not an absolute local path. */
static int resource_folder(const char* given, char* path, size_t size) {
    if (strncmp(given, "file:", 5) == 0) return uri_to_path(given, path, size);
    size_t n = strlen(given);
    if (given[0] != '/' || n >= size) return 0;
    memcpy(path, given, n + 1);
    while (n > 1 && path[n - 1] == '/') path[--n] = 0;
    return 1;
}

EXPORT const char* fmi3GetVersion(void) { return "3.0"; }

EXPORT fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String categories[]) {
    (void)on, (void)n, (void)categories;
    return (fmi3Status)live(c); /* the slaves log what matters at every level */
}

EXPORT fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                                fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                                fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                                const fmi3ValueReference requiredIntermediateVariables[],
                                                size_t nRequiredIntermediateVariables,
                                                fmi3InstanceEnvironment instanceEnvironment,
                                                fmi3LogMessageCallback logMessage,
                                                fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)loggingOn, (void)earlyReturnAllowed, (void)requiredIntermediateVariables, (void)intermediateUpdate;
    (void)nRequiredIntermediateVariables; /* no intermediate update: steps are not interrupted */
    Host host = {instanceEnvironment, logMessage};
    char resources[PATH_MAX];
    if (eventModeUsed) {
        log_error(&host, instanceName, "this FMU has no event mode (hasEventMode=\"false\"): instantiate it with "
                                       "eventModeUsed = false");
        return NULL;
    }
    if (!resourcePath || !resource_folder(resourcePath, resources, sizeof resources)) {
        log_error(&host, instanceName, "resource path %s is not an absolute local path",
                  resourcePath ? resourcePath : "(null)");
        return NULL;
    }
    return instantiate(&host, instanceName, instantiationToken, resources, visible, "instantiation token");
}

EXPORT fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                                 fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                                 fmi3InstanceEnvironment instanceEnvironment,
                                                 fmi3LogMessageCallback logMessage) {
    (void)instantiationToken, (void)resourcePath, (void)visible, (void)loggingOn;
    Host host = {instanceEnvironment, logMessage};
    log_error(&host, instanceName, "this FMU supports co-simulation only");
    return NULL;
}

EXPORT fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                                      fmi3String resourcePath, fmi3Boolean visible,
                                                      fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                                      fmi3LogMessageCallback logMessage, void (*clockUpdate)(void*),
                                                      void (*lockPreemption)(void), void (*unlockPreemption)(void)) {
    (void)instantiationToken, (void)resourcePath, (void)visible, (void)loggingOn;
    (void)clockUpdate, (void)lockPreemption, (void)unlockPreemption;
    Host host = {instanceEnvironment, logMessage};
    log_error(&host, instanceName, "this FMU supports co-simulation only");
    return NULL;
}

EXPORT void fmi3FreeInstance(fmi3Instance c) { free_instance(c); }

EXPORT fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                              fmi3Float64 startTime, fmi3Boolean stopTimeDefined,
                                              fmi3Float64 stopTime) {
    GUARD(c)
    PyObject* py_tol = toleranceDefined ? py_PyFloat_FromDouble(tolerance) : (py_Py_IncRef(py_None), py_None);
    PyObject* py_stop = stopTimeDefined ? py_PyFloat_FromDouble(stopTime) : (py_Py_IncRef(py_None), py_None);
    PyObject* result = py_PyObject_CallMethod(inst->slave, "enter_initialization_mode", "(OdO)", py_tol, startTime,
                                              py_stop);
    py_Py_DecRef(py_tol);
    py_Py_DecRef(py_stop);
    RETURN(finish(inst, result, "fmi3EnterInitializationMode"));
}
EXPORT fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    return call_slave(c, "exit_initialization_mode", "fmi3ExitInitializationMode");
}
EXPORT fmi3Status fmi3Terminate(fmi3Instance c) { return call_slave(c, "terminate", "fmi3Terminate"); }
EXPORT fmi3Status fmi3Reset(fmi3Instance c) { return reset(c, "fmi3Reset"); }

EXPORT fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                             fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean* eventHandlingNeeded,
                             fmi3Boolean* terminateSimulation, fmi3Boolean* earlyReturn,
                             fmi3Float64* lastSuccessfulTime) {
    (void)noSetFMUStatePriorToCurrentPoint;
    int terminate = 0;
    double t = currentCommunicationPoint;
    int status = do_step(c, currentCommunicationPoint, communicationStepSize, &terminate, &t, "fmi3DoStep");
    if (eventHandlingNeeded) *eventHandlingNeeded = false;
    if (earlyReturn) *earlyReturn = false;
    if (terminateSimulation) *terminateSimulation = terminate != 0;
    if (lastSuccessfulTime) *lastSuccessfulTime = t;
    return (fmi3Status)status;
}

/* ---- values ---- */

static int scalars(fmi3Instance c, size_t nvr, size_t n, const char* where) {
    if (nvr == n) return 1;
    refuse(c, "%s: %zu values for %zu value references (these FMUs' variables are scalars)", where, n, nvr);
    return 0;
}

#define VALUES(Type, CType, kind, get, set)                                                                     \
    EXPORT fmi3Status fmi3Get##Type(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, CType v[],        \
                                    size_t n) {                                                                  \
        if (!scalars(c, nvr, n, "fmi3Get" #Type)) return fmi3Error;                                              \
        return get_values(c, vr, nvr, kind, v, get, "fmi3Get" #Type);                                            \
    }                                                                                                            \
    EXPORT fmi3Status fmi3Set##Type(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const CType v[],  \
                                    size_t n) {                                                                  \
        if (!scalars(c, nvr, n, "fmi3Set" #Type)) return fmi3Error;                                              \
        return set_values(c, vr, nvr, kind, v, set, "fmi3Set" #Type);                                            \
    }
VALUES(Float64, fmi3Float64, FLOAT64, "get_float64", "set_float64")
VALUES(Int32, fmi3Int32, INT32, "get_int32", "set_int32")
VALUES(Boolean, fmi3Boolean, BOOL_BYTE, "get_boolean", "set_boolean")
VALUES(String, fmi3String, STRING, "get_string", "set_string")

/* A type these FMUs have no variable of: nothing to get or set, any reference is not one of it. */
static int no_variables(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const char* type, const char* where) {
    if (nvr == 0) return live(c);
    return refuse(c, "%s: value reference %u is not a variable of type %s (the variables of seacosim FMUs are of the "
                     "types Float64, Int32, Boolean and String)", where, vr ? vr[0] : 0u, type);
}

#define NO_VALUES(Type, CType)                                                                                   \
    EXPORT fmi3Status fmi3Get##Type(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, CType v[],        \
                                    size_t n) {                                                                  \
        (void)v, (void)n;                                                                                        \
        return no_variables(c, vr, nvr, #Type, "fmi3Get" #Type);                                                 \
    }                                                                                                            \
    EXPORT fmi3Status fmi3Set##Type(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const CType v[],  \
                                    size_t n) {                                                                  \
        (void)v, (void)n;                                                                                        \
        return no_variables(c, vr, nvr, #Type, "fmi3Set" #Type);                                                 \
    }
NO_VALUES(Float32, float)
NO_VALUES(Int8, int8_t)
NO_VALUES(UInt8, uint8_t)
NO_VALUES(Int16, int16_t)
NO_VALUES(UInt16, uint16_t)
NO_VALUES(UInt32, uint32_t)
NO_VALUES(Int64, int64_t)
NO_VALUES(UInt64, uint64_t)

EXPORT fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, size_t sizes[],
                                const fmi3Byte* v[], size_t n) {
    (void)sizes, (void)v, (void)n;
    return no_variables(c, vr, nvr, "Binary", "fmi3GetBinary");
}
EXPORT fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const size_t sizes[],
                                const fmi3Byte* const v[], size_t n) {
    (void)sizes, (void)v, (void)n;
    return no_variables(c, vr, nvr, "Binary", "fmi3SetBinary");
}
EXPORT fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean v[]) {
    (void)v;
    return no_variables(c, vr, nvr, "Clock", "fmi3GetClock");
}
EXPORT fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Boolean v[]) {
    (void)v;
    return no_variables(c, vr, nvr, "Clock", "fmi3SetClock");
}

/* ---- FMU state ---- */

EXPORT fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState* state) {
    return get_state(c, state, "fmi3GetFMUState");
}
EXPORT fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState state) {
    return set_state(c, state, "fmi3SetFMUState");
}
EXPORT fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState* state) {
    return free_state(c, state, "fmi3FreeFMUState");
}
EXPORT fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState state, size_t* size) {
    return serialize_state(c, state, NULL, 0, size, 1, "fmi3SerializedFMUStateSize");
}
EXPORT fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState state, fmi3Byte out[], size_t size) {
    return serialize_state(c, state, (char*)out, size, NULL, 0, "fmi3SerializeFMUState");
}
EXPORT fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte in[], size_t size, fmi3FMUState* state) {
    return deserialize_state(c, (const char*)in, size, state, "fmi3DeserializeFMUState");
}

/* ---- what these FMUs do not have: event and configuration mode, clocks, derivatives,
 *      Model Exchange and Scheduled Execution (every such call gives fmi3Error) ---- */

#define UNSUPPORTED(name, params, ...)                    \
    EXPORT fmi3Status name params {                       \
        __VA_ARGS__;                                      \
        return (fmi3Status)unsupported(c, #name);         \
    }
UNSUPPORTED(fmi3EnterEventMode, (fmi3Instance c), (void)0)
UNSUPPORTED(fmi3EnterStepMode, (fmi3Instance c), (void)0) /* only after event mode, which these FMUs have not */
UNSUPPORTED(fmi3EnterConfigurationMode, (fmi3Instance c), (void)0)
UNSUPPORTED(fmi3ExitConfigurationMode, (fmi3Instance c), (void)0)
UNSUPPORTED(fmi3EvaluateDiscreteStates, (fmi3Instance c), (void)0)
UNSUPPORTED(fmi3UpdateDiscreteStates,
            (fmi3Instance c, fmi3Boolean* a, fmi3Boolean* b, fmi3Boolean* d, fmi3Boolean* e, fmi3Boolean* f,
             fmi3Float64* g),
            (void)a, (void)b, (void)d, (void)e, (void)f, (void)g)
UNSUPPORTED(fmi3GetNumberOfVariableDependencies, (fmi3Instance c, fmi3ValueReference vr, size_t* n), (void)vr, (void)n)
UNSUPPORTED(fmi3GetVariableDependencies,
            (fmi3Instance c, fmi3ValueReference dependent, size_t a[], fmi3ValueReference b[], size_t d[], int e[],
             size_t n),
            (void)dependent, (void)a, (void)b, (void)d, (void)e, (void)n)
UNSUPPORTED(fmi3GetDirectionalDerivative,
            (fmi3Instance c, const fmi3ValueReference u[], size_t nu, const fmi3ValueReference k[], size_t nk,
             const fmi3Float64 s[], size_t ns, fmi3Float64 v[], size_t nv),
            (void)u, (void)nu, (void)k, (void)nk, (void)s, (void)ns, (void)v, (void)nv)
UNSUPPORTED(fmi3GetAdjointDerivative,
            (fmi3Instance c, const fmi3ValueReference u[], size_t nu, const fmi3ValueReference k[], size_t nk,
             const fmi3Float64 s[], size_t ns, fmi3Float64 v[], size_t nv),
            (void)u, (void)nu, (void)k, (void)nk, (void)s, (void)ns, (void)v, (void)nv)
UNSUPPORTED(fmi3GetOutputDerivatives,
            (fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 o[], fmi3Float64 v[], size_t n),
            (void)vr, (void)nvr, (void)o, (void)v, (void)n)
UNSUPPORTED(fmi3GetIntervalDecimal,
            (fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 v[], int q[]),
            (void)vr, (void)nvr, (void)v, (void)q)
UNSUPPORTED(fmi3GetIntervalFraction,
            (fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, uint64_t a[], uint64_t b[], int q[]),
            (void)vr, (void)nvr, (void)a, (void)b, (void)q)
UNSUPPORTED(fmi3GetShiftDecimal, (fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 v[]),
            (void)vr, (void)nvr, (void)v)
UNSUPPORTED(fmi3GetShiftFraction,
            (fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, uint64_t a[], uint64_t b[]),
            (void)vr, (void)nvr, (void)a, (void)b)
UNSUPPORTED(fmi3SetIntervalDecimal, (fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 v[]),
            (void)vr, (void)nvr, (void)v)
UNSUPPORTED(fmi3SetIntervalFraction,
            (fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const uint64_t a[], const uint64_t b[]),
            (void)vr, (void)nvr, (void)a, (void)b)
UNSUPPORTED(fmi3SetShiftDecimal, (fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 v[]),
            (void)vr, (void)nvr, (void)v)
UNSUPPORTED(fmi3SetShiftFraction,
            (fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const uint64_t a[], const uint64_t b[]),
            (void)vr, (void)nvr, (void)a, (void)b)
UNSUPPORTED(fmi3EnterContinuousTimeMode, (fmi3Instance c), (void)0)
UNSUPPORTED(fmi3CompletedIntegratorStep, (fmi3Instance c, fmi3Boolean a, fmi3Boolean* b, fmi3Boolean* d),
            (void)a, (void)b, (void)d)
UNSUPPORTED(fmi3SetTime, (fmi3Instance c, fmi3Float64 t), (void)t)
UNSUPPORTED(fmi3SetContinuousStates, (fmi3Instance c, const fmi3Float64 x[], size_t n), (void)x, (void)n)
UNSUPPORTED(fmi3GetContinuousStateDerivatives, (fmi3Instance c, fmi3Float64 x[], size_t n), (void)x, (void)n)
UNSUPPORTED(fmi3GetEventIndicators, (fmi3Instance c, fmi3Float64 x[], size_t n), (void)x, (void)n)
UNSUPPORTED(fmi3GetContinuousStates, (fmi3Instance c, fmi3Float64 x[], size_t n), (void)x, (void)n)
UNSUPPORTED(fmi3GetNominalsOfContinuousStates, (fmi3Instance c, fmi3Float64 x[], size_t n), (void)x, (void)n)
UNSUPPORTED(fmi3GetNumberOfEventIndicators, (fmi3Instance c, size_t* n), (void)n)
UNSUPPORTED(fmi3GetNumberOfContinuousStates, (fmi3Instance c, size_t* n), (void)n)
UNSUPPORTED(fmi3ActivateModelPartition, (fmi3Instance c, fmi3ValueReference clock, fmi3Float64 t), (void)clock, (void)t)
