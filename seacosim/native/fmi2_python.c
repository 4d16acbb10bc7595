/* The FMI 2.0 co-simulation binary of every seacosim FMU (binaries/linux64/<modelIdentifier>.so):
 * it runs the FMU's pythonfmu slave class (resources/, Python) for any FMI 2.0 host.
 *
 * It replaces pythonfmu's C++ export library, whose behaviour it keeps (the same Fmi2Slave
 * methods are called the same way), because that library cannot be guarded from in front:
 * its fmi2Instantiate re-executes the slave module, leaks about 17 Python objects and releases
 * a reference it never took to the module's namespace (a crash after a few instances of the
 * same FMU), appends to sys.path for ever, turns file:/ and file://localhost/ URIs into wrong
 * paths, dereferences NULL when resources/ is missing, and needs libpython preloaded in a C host.
 * Here:
 *
 * - every resource URI form FMI 2.0 allows (file:///p, file:/p, file://localhost/p,
 *   percent-encoded) is accepted;
 * - a missing or broken bundle, a wrong GUID, a Model Exchange request or a failing slave
 *   constructor make fmi2Instantiate return NULL with the reason logged;
 * - the slave module is imported once per process (from resources/, which is then taken off
 *   sys.path again); later instances reuse it, so a host may free an instance, delete its
 *   folder and instantiate from a fresh one as often as it likes;
 * - a Python exception in any call is logged with its message and gives fmi2Error (never
 *   fmi2Fatal), and the instance stays usable; the slave's checks of FMI's rules (fmi_slave.py:
 *   unknown value references, setting an output, a fixed parameter after initialisation, doStep
 *   out of mode or back in time) raise CallError, logged as the reason itself;
 * - a NULL component, or a pointer that is not a live instance of this library (freed, say),
 *   gives fmi2Error; so does an FMU state pointer that is not a live state made by a seacosim
 *   FMU, and the slave refuses a state of another FMU or one whose values fail its checks;
 * - fmi2GetRealStatus(fmi2LastSuccessfulTime) and fmi2GetBooleanStatus(fmi2Terminated) ask the
 *   slave, which keeps its time in its FMU state and asks to stop after a discarded step;
 * - a host without Python (a C program) needs no LD_PRELOAD: libpython (recorded at build time
 *   in resources/loader.txt, or $SEACOSIM_LIBPYTHON) is loaded and initialised as the
 *   interpreter recorded there (or $SEACOSIM_PYTHON), so that its environment's packages
 *   (numpy, ...) are found.
 *
 * Python is called through symbols looked up at run time (the stable C API), so this library
 * has no link to libpython and no Python headers, and works with any Python 3.8+. Linux only.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <limits.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <wchar.h>

#define EXPORT __attribute__((visibility("default")))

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

/* ---- the Python C API, looked up once the process has a Python ---- */
typedef struct _object PyObject;
typedef long Py_ssize_t;
#define PY_FUNCTIONS(X)                                                               \
    X(int, Py_IsInitialized, (void))                                                  \
    X(int, PyGILState_Ensure, (void))                                                 \
    X(void, PyGILState_Release, (int))                                                \
    X(PyObject*, PyImport_ImportModule, (const char*))                                \
    X(PyObject*, PySys_GetObject, (const char*))                                      \
    X(int, PyList_Insert, (PyObject*, Py_ssize_t, PyObject*))                         \
    X(PyObject*, PyList_New, (Py_ssize_t))                                            \
    X(int, PyList_SetItem, (PyObject*, Py_ssize_t, PyObject*))                        \
    X(Py_ssize_t, PySequence_Index, (PyObject*, PyObject*))                           \
    X(int, PySequence_DelItem, (PyObject*, Py_ssize_t))                               \
    X(PyObject*, PySequence_GetItem, (PyObject*, Py_ssize_t))                         \
    X(Py_ssize_t, PySequence_Size, (PyObject*))                                       \
    X(PyObject*, PyUnicode_DecodeFSDefault, (const char*))                            \
    X(PyObject*, PyUnicode_FromString, (const char*))                                 \
    X(const char*, PyUnicode_AsUTF8, (PyObject*))                                     \
    X(PyObject*, PyObject_GetAttrString, (PyObject*, const char*))                    \
    X(PyObject*, PyObject_Call, (PyObject*, PyObject*, PyObject*))                    \
    X(PyObject*, PyObject_CallMethod, (PyObject*, const char*, const char*, ...))    \
    X(PyObject*, PyObject_Str, (PyObject*))                                           \
    X(int, PyObject_IsTrue, (PyObject*))                                              \
    X(PyObject*, PyTuple_New, (Py_ssize_t))                                           \
    X(PyObject*, PyDict_New, (void))                                                  \
    X(int, PyDict_SetItemString, (PyObject*, const char*, PyObject*))                 \
    X(PyObject*, PyLong_FromLong, (long))                                             \
    X(PyObject*, PyLong_FromUnsignedLong, (unsigned long))                            \
    X(long, PyLong_AsLong, (PyObject*))                                               \
    X(PyObject*, PyFloat_FromDouble, (double))                                        \
    X(double, PyFloat_AsDouble, (PyObject*))                                          \
    X(PyObject*, PyBool_FromLong, (long))                                             \
    X(int, PySequence_Check, (PyObject*))                                             \
    X(PyObject*, PyBytes_FromStringAndSize, (const char*, Py_ssize_t))                \
    X(int, PyBytes_AsStringAndSize, (PyObject*, char**, Py_ssize_t*))                 \
    X(PyObject*, PyErr_Occurred, (void))                                              \
    X(void, PyErr_Fetch, (PyObject**, PyObject**, PyObject**))                        \
    X(void, PyErr_Clear, (void))                                                      \
    X(void, Py_IncRef, (PyObject*))                                                   \
    X(void, Py_DecRef, (PyObject*))
#define PY_POINTER(ret, name, params) static ret(*py_##name) params;
PY_FUNCTIONS(PY_POINTER)
static PyObject* py_None;

static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;

/* ---- one FMU instance ---- */
#define INSTANCE_MAGIC 0x5EAC1A57u /* set while the instance lives: a freed or foreign pointer is refused */
typedef struct {
    unsigned magic;
    PyObject* slave;    /* the Fmi2Slave instance */
    PyObject* cls;      /* its class, to build a fresh instance at fmi2Reset */
    PyObject* strings;  /* the values of the last fmi2GetString, kept alive until the next one */
    fmi2CallbackFunctions functions;
    char name[256];
    char resources[PATH_MAX];
    int visible;
} Instance;

/* An FMU state: the slave's state object (a Python dict naming its FMU) behind a tag, so that
 * a pointer that is no state of these FMUs (freed, or another tool's) is refused, not used. */
#define STATE_MAGIC 0x5EAC57A7u
typedef struct {
    unsigned magic;
    PyObject* value;
} State;

static void vlog(const fmi2CallbackFunctions* f, const char* instance, fmi2Status status, const char* category,
                 const char* fmt, va_list args) {
    char message[4 * PATH_MAX];
    vsnprintf(message, sizeof message, fmt, args);
    if (f && f->logger)
        f->logger(f->componentEnvironment, instance ? instance : "", status, category, "%s", message);
    else
        fprintf(stderr, "%s: %s\n", instance ? instance : "", message);
}

static void log_error(const fmi2CallbackFunctions* f, const char* instance, const char* fmt, ...) {
    va_list args;
    va_start(args, fmt);
    vlog(f, instance, fmi2Error, "logStatusError", fmt, args);
    va_end(args);
}

/* ---- bundle checks ---- */

/* The folder a resource URI names, decoded; 0 if it is not a local file URI. */
static int uri_to_path(const char* uri, char* path, size_t size) {
    const char* p = uri;
    if (strncmp(p, "file:", 5) == 0) {
        p += 5;
        if (strncmp(p, "//", 2) == 0) {
            p += 2;
            if (strncmp(p, "localhost/", 10) == 0) p += 9;
            else if (*p != '/') return 0; /* file://otherhost/... */
        }
    }
    if (*p != '/') return 0;
    size_t n = 0;
    for (; *p && n + 1 < size; ++p) {
        if (*p == '%') {
            char hex[3] = {p[1], p[1] ? p[2] : 0, 0}, *end;
            long c = strtol(hex, &end, 16);
            if (end != hex + 2 || c == 0) return 0;
            path[n++] = (char)c;
            p += 2;
        } else {
            path[n++] = *p;
        }
    }
    if (*p) return 0; /* too long */
    while (n > 1 && path[n - 1] == '/') --n;
    path[n] = 0;
    return 1;
}

/* Value of `key=` in resources/loader.txt (written by the build), or "" if absent. */
static void setting(const char* resources, const char* key, char* value, size_t size) {
    char file[PATH_MAX + 32], line[PATH_MAX + 64];
    size_t k = strlen(key);
    value[0] = 0;
    snprintf(file, sizeof file, "%s/loader.txt", resources);
    FILE* f = fopen(file, "r");
    if (!f) return;
    while (fgets(line, sizeof line, f)) {
        line[strcspn(line, "\r\n")] = 0;
        if (strncmp(line, key, k) == 0 && line[k] == '=') {
            snprintf(value, size, "%s", line + k + 1);
            break;
        }
    }
    fclose(f);
}

static int is_file(const char* path) {
    struct stat s;
    return stat(path, &s) == 0 && S_ISREG(s.st_mode);
}

/* ---- Python ---- */

static int resolve_python(void) {
#define PY_RESOLVE(ret, name, params) \
    if (!(py_##name = (ret(*) params)dlsym(RTLD_DEFAULT, #name))) return 0;
    PY_FUNCTIONS(PY_RESOLVE)
    py_None = (PyObject*)dlsym(RTLD_DEFAULT, "_Py_NoneStruct");
    return py_None != NULL;
}

/* Make sure the process has an initialised Python whose GIL is free; 0 with a logged reason if not. */
static int ensure_python(const char* resources, const fmi2CallbackFunctions* f, const char* instance) {
    char python[PATH_MAX], libpython[PATH_MAX];
    if (!dlsym(RTLD_DEFAULT, "Py_IsInitialized")) { /* a host without Python: load the recorded libpython */
        setting(resources, "libpython", libpython, sizeof libpython);
        if (getenv("SEACOSIM_LIBPYTHON")) snprintf(libpython, sizeof libpython, "%s", getenv("SEACOSIM_LIBPYTHON"));
        if (!libpython[0]) {
            log_error(f, instance, "this host has no Python and the FMU names no libpython (built with a static "
                                   "Python): set SEACOSIM_LIBPYTHON to a libpython3 shared library");
            return 0;
        }
        if (!dlopen(libpython, RTLD_NOW | RTLD_GLOBAL | RTLD_NODELETE)) {
            log_error(f, instance, "cannot load libpython %s (set SEACOSIM_LIBPYTHON): %s", libpython, dlerror());
            return 0;
        }
    }
    if (!py_PyObject_CallMethod && !resolve_python()) {
        log_error(f, instance, "the process's libpython lacks part of the Python C API this FMU calls");
        return 0;
    }
    if (py_Py_IsInitialized()) return 1;
    /* the interpreter's path decides its prefix, so that a virtual environment's packages are found */
    setting(resources, "python", python, sizeof python);
    if (getenv("SEACOSIM_PYTHON")) snprintf(python, sizeof python, "%s", getenv("SEACOSIM_PYTHON"));
    wchar_t* (*decode)(const char*, size_t*) = (wchar_t * (*)(const char*, size_t*)) dlsym(RTLD_DEFAULT, "Py_DecodeLocale");
    void (*set_program_name)(const wchar_t*) = (void (*)(const wchar_t*))dlsym(RTLD_DEFAULT, "Py_SetProgramName");
    void (*initialize)(int) = (void (*)(int))dlsym(RTLD_DEFAULT, "Py_InitializeEx");
    void* (*save_thread)(void) = (void* (*)(void))dlsym(RTLD_DEFAULT, "PyEval_SaveThread");
    if (!initialize || !save_thread) {
        log_error(f, instance, "the loaded libpython lacks Py_InitializeEx or PyEval_SaveThread");
        return 0;
    }
    if (python[0] && decode && set_program_name) {
        static wchar_t* program; /* Python keeps the pointer */
        program = decode(python, NULL);
        if (program) set_program_name(program);
    }
    initialize(0); /* 0: leave the host's signal handlers alone */
    save_thread(); /* every call below takes the GIL with PyGILState_Ensure */
    return 1;
}

/* Log the pending Python exception (GIL held) and clear it. */
static void log_exception(const fmi2CallbackFunctions* f, const char* instance, const char* where) {
    PyObject *type, *value, *traceback;
    py_PyErr_Fetch(&type, &value, &traceback);
    PyObject* text = value ? py_PyObject_Str(value) : NULL;
    PyObject* type_name = type ? py_PyObject_GetAttrString(type, "__name__") : NULL;
    const char* message = text ? py_PyUnicode_AsUTF8(text) : NULL;
    const char* kind = type_name ? py_PyUnicode_AsUTF8(type_name) : NULL;
    if (kind && strcmp(kind, "CallError") == 0) /* fmi_slave.CallError: the reason, already a sentence */
        log_error(f, instance, "%s: %s", where, message ? message : "");
    else
        log_error(f, instance, "%s failed: %s: %s", where, kind ? kind : "exception", message ? message : "");
    py_PyErr_Clear();
    PyObject* objects[] = {text, type_name, type, value, traceback};
    for (size_t i = 0; i < sizeof objects / sizeof *objects; ++i)
        if (objects[i]) py_Py_DecRef(objects[i]);
}

/* Forward the slave's queued log messages to the host (GIL held). */
static void flush_log(Instance* inst) {
    PyObject* queue = py_PyObject_GetAttrString(inst->slave, "log_queue");
    if (!queue) {
        py_PyErr_Clear();
        return;
    }
    Py_ssize_t n = py_PySequence_Size(queue);
    for (Py_ssize_t i = 0; i < n; ++i) {
        PyObject* entry = py_PySequence_GetItem(queue, i);
        PyObject* msg = entry ? py_PyObject_GetAttrString(entry, "msg") : NULL;
        PyObject* category = entry ? py_PyObject_GetAttrString(entry, "category") : NULL;
        PyObject* status = entry ? py_PyObject_GetAttrString(entry, "status") : NULL;
        PyObject* msg_text = msg ? py_PyObject_Str(msg) : NULL;
        PyObject* category_text = category && category != py_None ? py_PyObject_Str(category) : NULL;
        const char* m = msg_text ? py_PyUnicode_AsUTF8(msg_text) : NULL;
        const char* c = category_text ? py_PyUnicode_AsUTF8(category_text) : NULL;
        long s = status ? py_PyLong_AsLong(status) : fmi2OK;
        if (py_PyErr_Occurred()) py_PyErr_Clear();
        if (inst->functions.logger && m)
            inst->functions.logger(inst->functions.componentEnvironment, inst->name,
                                   s >= fmi2OK && s <= fmi2Pending ? (fmi2Status)s : fmi2Error, c ? c : "", "%s", m);
        PyObject* objects[] = {category_text, msg_text, status, category, msg, entry};
        for (size_t k = 0; k < sizeof objects / sizeof *objects; ++k)
            if (objects[k]) py_Py_DecRef(objects[k]);
    }
    if (n > 0) {
        PyObject* cleared = py_PyObject_CallMethod(queue, "clear", NULL);
        if (cleared) py_Py_DecRef(cleared);
        else py_PyErr_Clear();
    }
    py_Py_DecRef(queue);
}

/* Import the slave module from resources/ (once per process) and return its slave class. */
static PyObject* slave_class(const char* resources, const char* module, const char* class_name) {
    PyObject* path = py_PySys_GetObject("path"); /* borrowed */
    PyObject* folder = py_PyUnicode_DecodeFSDefault(resources);
    PyObject* cls = NULL;
    if (!path || !folder || py_PyList_Insert(path, 0, folder) != 0) goto done;
    PyObject* mod = py_PyImport_ImportModule(module);
    Py_ssize_t at = py_PySequence_Index(path, folder); /* the import is done: take the folder off again */
    if (at >= 0) py_PySequence_DelItem(path, at);
    if (mod) {
        if (py_PyErr_Occurred()) py_PyErr_Clear();
        cls = py_PyObject_GetAttrString(mod, class_name);
        py_Py_DecRef(mod);
    }
done:
    if (folder) py_Py_DecRef(folder);
    return cls;
}

static PyObject* new_slave(Instance* inst) {
    PyObject* args = py_PyTuple_New(0);
    PyObject* kwargs = py_PyDict_New();
    PyObject* name = py_PyUnicode_FromString(inst->name);
    PyObject* resources = py_PyUnicode_DecodeFSDefault(inst->resources);
    PyObject* visible = py_PyBool_FromLong(inst->visible);
    PyObject* slave = NULL;
    if (args && kwargs && name && resources && visible && py_PyDict_SetItemString(kwargs, "instance_name", name) == 0 &&
        py_PyDict_SetItemString(kwargs, "resources", resources) == 0 &&
        py_PyDict_SetItemString(kwargs, "visible", visible) == 0)
        slave = py_PyObject_Call(inst->cls, args, kwargs);
    PyObject* objects[] = {args, kwargs, name, resources, visible};
    for (size_t i = 0; i < sizeof objects / sizeof *objects; ++i)
        if (objects[i]) py_Py_DecRef(objects[i]);
    return slave;
}

EXPORT const char* fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char* fmi2GetVersion(void) { return "2.0"; }

EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                     fmi2String fmuResourceLocation, const fmi2CallbackFunctions* functions,
                                     fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)loggingOn;
    char resources[PATH_MAX], file[PATH_MAX + 600], slave[512], guid[128];
    if (fmuType != fmi2CoSimulation) {
        log_error(functions, instanceName, "this FMU supports co-simulation only");
        return NULL;
    }
    if (!fmuResourceLocation || !uri_to_path(fmuResourceLocation, resources, sizeof resources)) {
        log_error(functions, instanceName, "resource location %s is not a local file URI",
                  fmuResourceLocation ? fmuResourceLocation : "(null)");
        return NULL;
    }
    setting(resources, "slave", slave, sizeof slave); /* module:Class */
    char* colon = strchr(slave, ':');
    if (!colon) {
        log_error(functions, instanceName, "%s/loader.txt is missing or names no slave: the FMU's resources folder "
                                           "is not there or incomplete", resources);
        return NULL;
    }
    *colon = 0;
    snprintf(file, sizeof file, "%s/%s.py", resources, slave);
    if (!is_file(file)) {
        log_error(functions, instanceName, "the FMU's slave module %s is missing", file);
        return NULL;
    }
    setting(resources, "guid", guid, sizeof guid);
    if (fmuGUID && strcmp(fmuGUID, guid) != 0) {
        log_error(functions, instanceName, "GUID %s does not match this FMU's %s", fmuGUID, guid);
        return NULL;
    }
    Instance* inst = calloc(1, sizeof *inst);
    if (!inst) return NULL;
    inst->magic = INSTANCE_MAGIC;
    if (functions) inst->functions = *functions;
    snprintf(inst->name, sizeof inst->name, "%s", instanceName ? instanceName : "");
    snprintf(inst->resources, sizeof inst->resources, "%s", resources);
    inst->visible = visible;
    pthread_mutex_lock(&lock);
    int ready = ensure_python(resources, functions, instanceName);
    pthread_mutex_unlock(&lock);
    if (!ready) {
        free(inst);
        return NULL;
    }
    int gil = py_PyGILState_Ensure();
    inst->cls = slave_class(resources, slave, colon + 1);
    inst->slave = inst->cls ? new_slave(inst) : NULL;
    if (!inst->slave) {
        log_exception(functions, instanceName, "loading the FMU's Python slave");
        if (inst->cls) py_Py_DecRef(inst->cls);
        py_PyGILState_Release(gil);
        free(inst);
        return NULL;
    }
    flush_log(inst);
    py_PyGILState_Release(gil);
    return inst;
}

EXPORT void fmi2FreeInstance(fmi2Component c) {
    Instance* inst = c;
    if (!inst || inst->magic != INSTANCE_MAGIC) return;
    inst->magic = 0;
    int gil = py_PyGILState_Ensure();
    flush_log(inst);
    PyObject* objects[] = {inst->slave, inst->cls, inst->strings};
    for (size_t i = 0; i < sizeof objects / sizeof *objects; ++i)
        if (objects[i]) py_Py_DecRef(objects[i]);
    py_PyGILState_Release(gil);
    free(inst);
}

/* The status of a slave call from its result (a new reference, released here; NULL: the
 * exception is logged), after its log messages went to the host (GIL held). */
static fmi2Status finish(Instance* inst, PyObject* result, const char* where) {
    fmi2Status status = fmi2OK;
    if (!result) {
        log_exception(&inst->functions, inst->name, where);
        status = fmi2Error;
    } else {
        py_Py_DecRef(result);
    }
    flush_log(inst);
    return status;
}

static int live(fmi2Component c) { return c && ((Instance*)c)->magic == INSTANCE_MAGIC; }

#define GUARD(c)                        \
    Instance* inst = (c);               \
    if (!live(inst)) return fmi2Error;  \
    int gil = py_PyGILState_Ensure();
#define RETURN(status)               \
    do {                             \
        fmi2Status s_ = (status);    \
        py_PyGILState_Release(gil);  \
        return s_;                   \
    } while (0)

EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String categories[]) {
    (void)on, (void)n, (void)categories;
    return live(c) ? fmi2OK : fmi2Error; /* the slaves log what matters at every level */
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

static fmi2Status no_argument(fmi2Component c, const char* method, const char* where) {
    GUARD(c)
    RETURN(finish(inst, py_PyObject_CallMethod(inst->slave, method, NULL), where));
}

EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    return no_argument(c, "enter_initialization_mode", "fmi2EnterInitializationMode");
}
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    return no_argument(c, "exit_initialization_mode", "fmi2ExitInitializationMode");
}
EXPORT fmi2Status fmi2Terminate(fmi2Component c) { return no_argument(c, "terminate", "fmi2Terminate"); }

EXPORT fmi2Status fmi2Reset(fmi2Component c) {
    GUARD(c)
    PyObject* fresh = new_slave(inst);
    if (!fresh) {
        log_exception(&inst->functions, inst->name, "fmi2Reset");
        RETURN(fmi2Error);
    }
    flush_log(inst);
    py_Py_DecRef(inst->slave);
    inst->slave = fresh;
    RETURN(fmi2OK);
}

EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    GUARD(c)
    PyObject* result = py_PyObject_CallMethod(inst->slave, "do_step", "(dd)", t, h);
    if (!result) RETURN(finish(inst, NULL, "fmi2DoStep"));
    int ok = py_PyObject_IsTrue(result) == 1;
    py_Py_DecRef(result);
    flush_log(inst);
    RETURN(ok ? fmi2OK : fmi2Discard); /* a step undone or refused for a bad value, as pythonfmu reports it */
}

/* ---- values ---- */

static PyObject* references(const fmi2ValueReference vr[], size_t n) {
    PyObject* list = py_PyList_New((Py_ssize_t)n);
    for (size_t i = 0; list && i < n; ++i) py_PyList_SetItem(list, (Py_ssize_t)i, py_PyLong_FromUnsignedLong(vr[i]));
    return list;
}

enum kind { REAL, INTEGER, BOOLEAN, STRING };
static const char* const GETTERS[] = {"get_real", "get_integer", "get_boolean", "get_string"};
static const char* const SETTERS[] = {"set_real", "set_integer", "set_boolean", "set_string"};
static const char* const GET_NAMES[] = {"fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString"};
static const char* const SET_NAMES[] = {"fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString"};

static fmi2Status get_values(fmi2Component c, const fmi2ValueReference vr[], size_t n, enum kind kind, void* out) {
    GUARD(c)
    if (n && (!vr || !out)) {
        log_error(&inst->functions, inst->name, "%s: NULL value reference or value array for %zu values",
                  GET_NAMES[kind], n);
        RETURN(fmi2Error);
    }
    PyObject* refs = references(vr, n);
    PyObject* values = refs ? py_PyObject_CallMethod(inst->slave, GETTERS[kind], "(O)", refs) : NULL;
    if (refs) py_Py_DecRef(refs);
    if (!values) RETURN(finish(inst, NULL, GET_NAMES[kind]));
    if (kind == STRING) { /* the strings stay valid until the next fmi2GetString */
        if (inst->strings) py_Py_DecRef(inst->strings);
        inst->strings = values;
        py_Py_IncRef(values);
    }
    fmi2Status status = py_PySequence_Check(values) && py_PySequence_Size(values) == (Py_ssize_t)n ? fmi2OK : fmi2Error;
    if (status != fmi2OK) {
        if (py_PyErr_Occurred()) py_PyErr_Clear();
        log_error(&inst->functions, inst->name, "%s: the slave did not return %zu values", GET_NAMES[kind], n);
    }
    for (size_t i = 0; status == fmi2OK && i < n; ++i) {
        PyObject* v = py_PySequence_GetItem(values, (Py_ssize_t)i);
        if (kind == REAL) ((fmi2Real*)out)[i] = py_PyFloat_AsDouble(v);
        else if (kind == INTEGER) ((fmi2Integer*)out)[i] = (fmi2Integer)py_PyLong_AsLong(v);
        else if (kind == BOOLEAN) ((fmi2Boolean*)out)[i] = py_PyObject_IsTrue(v) == 1;
        else ((fmi2String*)out)[i] = py_PyUnicode_AsUTF8(v); /* owned by inst->strings */
        if (v) py_Py_DecRef(v);
        if (py_PyErr_Occurred()) status = finish(inst, NULL, GET_NAMES[kind]);
    }
    py_Py_DecRef(values);
    flush_log(inst);
    RETURN(status);
}

static fmi2Status set_values(fmi2Component c, const fmi2ValueReference vr[], size_t n, enum kind kind, const void* in) {
    GUARD(c)
    if (n && (!vr || !in)) {
        log_error(&inst->functions, inst->name, "%s: NULL value reference or value array for %zu values",
                  SET_NAMES[kind], n);
        RETURN(fmi2Error);
    }
    PyObject* refs = references(vr, n);
    PyObject* values = py_PyList_New((Py_ssize_t)n);
    for (size_t i = 0; values && i < n; ++i) {
        PyObject* v = kind == REAL      ? py_PyFloat_FromDouble(((const fmi2Real*)in)[i])
                      : kind == INTEGER ? py_PyLong_FromLong(((const fmi2Integer*)in)[i])
                      : kind == BOOLEAN ? py_PyBool_FromLong(((const fmi2Boolean*)in)[i] != 0)
                                        : py_PyUnicode_FromString(((const fmi2String*)in)[i] ? ((const fmi2String*)in)[i] : "");
        py_PyList_SetItem(values, (Py_ssize_t)i, v);
    }
    PyObject* result = refs && values ? py_PyObject_CallMethod(inst->slave, SETTERS[kind], "(OO)", refs, values) : NULL;
    if (refs) py_Py_DecRef(refs);
    if (values) py_Py_DecRef(values);
    RETURN(finish(inst, result, SET_NAMES[kind]));
}

EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    return get_values(c, vr, n, REAL, v);
}
EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    return get_values(c, vr, n, INTEGER, v);
}
EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    return get_values(c, vr, n, BOOLEAN, v);
}
EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    return get_values(c, vr, n, STRING, v);
}
EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    return set_values(c, vr, n, REAL, v);
}
EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    return set_values(c, vr, n, INTEGER, v);
}
EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    return set_values(c, vr, n, BOOLEAN, v);
}
EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    return set_values(c, vr, n, STRING, v);
}

/* ---- FMU state: the slave's state object, held as a Python reference in a tagged State ---- */

/* The State behind a host's pointer, or NULL with the reason logged (GIL held or not needed). */
static State* live_state(Instance* inst, fmi2FMUstate pointer, const char* where) {
    State* state = pointer;
    if (!state || state->magic != STATE_MAGIC || !state->value) {
        log_error(&inst->functions, inst->name, "%s: %p is not a live FMU state of a seacosim FMU (NULL, freed, "
                                                "or made by another FMU)", where, pointer);
        return NULL;
    }
    return state;
}

/* Put `value` (a new reference) into *pointer: a new State, or the given one overwritten as
 * FMI 2.0 asks; fmi2Error with the reason logged if *pointer is not one of ours. */
static fmi2Status hand_out(Instance* inst, fmi2FMUstate* pointer, PyObject* value, const char* where) {
    State* state = *pointer ? live_state(inst, *pointer, where) : calloc(1, sizeof(State));
    if (!state) {
        py_Py_DecRef(value);
        return fmi2Error;
    }
    if (state->value) py_Py_DecRef(state->value);
    state->magic = STATE_MAGIC;
    state->value = value;
    *pointer = state;
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* state) {
    GUARD(c)
    if (!state) {
        log_error(&inst->functions, inst->name, "fmi2GetFMUstate: NULL pointer for the state");
        RETURN(fmi2Error);
    }
    PyObject* result = py_PyObject_CallMethod(inst->slave, "_get_fmu_state", NULL);
    if (!result) RETURN(finish(inst, NULL, "fmi2GetFMUstate"));
    flush_log(inst);
    RETURN(hand_out(inst, state, result, "fmi2GetFMUstate"));
}

EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate pointer) {
    GUARD(c)
    State* state = live_state(inst, pointer, "fmi2SetFMUstate");
    if (!state) RETURN(fmi2Error);
    RETURN(finish(inst, py_PyObject_CallMethod(inst->slave, "_set_fmu_state", "(O)", state->value), "fmi2SetFMUstate"));
}

EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate* pointer) {
    GUARD(c)
    if (!pointer || !*pointer) RETURN(fmi2OK); /* nothing to free */
    State* state = live_state(inst, *pointer, "fmi2FreeFMUstate");
    if (!state) RETURN(fmi2Error);
    py_Py_DecRef(state->value);
    state->magic = 0;
    state->value = NULL;
    free(state);
    *pointer = NULL;
    RETURN(fmi2OK);
}

/* The serialized state (a new reference to bytes), or NULL with the reason logged. */
static PyObject* state_bytes(Instance* inst, fmi2FMUstate pointer, const char* where) {
    State* state = live_state(inst, pointer, where);
    PyObject* bytes = state ? py_PyObject_CallMethod(inst->slave, "_fmu_state_to_bytes", "(O)", state->value) : NULL;
    if (state && !bytes) finish(inst, NULL, where);
    return bytes;
}

EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t* size) {
    GUARD(c)
    if (!size) {
        log_error(&inst->functions, inst->name, "fmi2SerializedFMUstateSize: NULL pointer for the size");
        RETURN(fmi2Error);
    }
    PyObject* bytes = state_bytes(inst, state, "fmi2SerializedFMUstateSize");
    char* data;
    Py_ssize_t n;
    if (!bytes) RETURN(fmi2Error);
    if (py_PyBytes_AsStringAndSize(bytes, &data, &n) != 0) {
        py_Py_DecRef(bytes);
        RETURN(finish(inst, NULL, "fmi2SerializedFMUstateSize"));
    }
    *size = (size_t)n;
    py_Py_DecRef(bytes);
    flush_log(inst);
    RETURN(fmi2OK);
}

EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte out[], size_t size) {
    GUARD(c)
    if (!out) {
        log_error(&inst->functions, inst->name, "fmi2SerializeFMUstate: NULL buffer");
        RETURN(fmi2Error);
    }
    PyObject* bytes = state_bytes(inst, state, "fmi2SerializeFMUstate");
    char* data;
    Py_ssize_t n;
    if (!bytes) RETURN(fmi2Error);
    if (py_PyBytes_AsStringAndSize(bytes, &data, &n) != 0) {
        py_Py_DecRef(bytes);
        RETURN(finish(inst, NULL, "fmi2SerializeFMUstate"));
    }
    if ((size_t)n > size) {
        py_Py_DecRef(bytes);
        log_error(&inst->functions, inst->name, "fmi2SerializeFMUstate: the state needs %zd bytes, the buffer has %zu "
                                                "(fmi2SerializedFMUstateSize)", n, size);
        RETURN(fmi2Error);
    }
    memcpy(out, data, (size_t)n);
    py_Py_DecRef(bytes);
    flush_log(inst);
    RETURN(fmi2OK);
}

EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte in[], size_t size, fmi2FMUstate* state) {
    GUARD(c)
    if (!in || !state) {
        log_error(&inst->functions, inst->name, "fmi2DeSerializeFMUstate: NULL %s",
                  in ? "pointer for the state" : "bytes");
        RETURN(fmi2Error);
    }
    PyObject* bytes = py_PyBytes_FromStringAndSize(in, (Py_ssize_t)size);
    PyObject* result = bytes ? py_PyObject_CallMethod(inst->slave, "_fmu_state_from_bytes", "(O)", bytes) : NULL;
    if (bytes) py_Py_DecRef(bytes);
    if (!result) RETURN(finish(inst, NULL, "fmi2DeSerializeFMUstate"));
    flush_log(inst);
    RETURN(hand_out(inst, state, result, "fmi2DeSerializeFMUstate"));
}

/* ---- what these FMUs do not support (canInterpolateInputs, providesDirectionalDerivative,
 *      canRunAsynchronuously are false), and the status queries ---- */

static fmi2Status unsupported(fmi2Component c, const char* what) {
    if (!live(c)) return fmi2Error;
    Instance* inst = c;
    log_error(&inst->functions, inst->name, "%s is not supported by this FMU", what);
    return fmi2Error;
}

/* The result of a status method of the slave (a new reference), or NULL with the error logged. */
static PyObject* slave_status(Instance* inst, const char* method, const char* where) {
    PyObject* result = py_PyObject_CallMethod(inst->slave, method, NULL);
    if (!result) finish(inst, NULL, where);
    return result;
}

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
/* the slave keeps the time and whether it can go on: a restored FMU state brings its own */
EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real* v) {
    if (!live(c) || !v || k != fmi2LastSuccessfulTime) return unsupported(c, "this fmi2GetRealStatus kind");
    GUARD(c)
    PyObject* time = py_PyObject_GetAttrString(inst->slave, "time");
    double t = time ? py_PyFloat_AsDouble(time) : 0.0;
    if (time) py_Py_DecRef(time);
    if (py_PyErr_Occurred()) RETURN(finish(inst, NULL, "fmi2GetRealStatus"));
    *v = t;
    RETURN(fmi2OK);
}
EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer* v) {
    (void)k, (void)v;
    return unsupported(c, "fmi2GetIntegerStatus");
}
EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean* v) {
    if (!live(c) || !v || k != fmi2Terminated) return unsupported(c, "this fmi2GetBooleanStatus kind");
    GUARD(c)
    PyObject* result = slave_status(inst, "_terminated_status", "fmi2GetBooleanStatus");
    if (!result) RETURN(fmi2Error);
    *v = py_PyObject_IsTrue(result) == 1;
    py_Py_DecRef(result);
    RETURN(fmi2OK);
}
EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String* v) {
    (void)k, (void)v;
    return unsupported(c, "fmi2GetStringStatus");
}
