/* What the FMI 2.0 and FMI 3.0 binaries of the seacosim FMUs share (fmi2_python.c, fmi3_python.c):
 * running an FMU's Python slave class (resources/, Python) for any host. Each binary defines
 * `struct Host` (how to reach its host's logger) and `host_log` before including this file, and
 * exports its standard's functions as thin calls of what is here.
 *
 * - the slave module is imported once per process (from resources/, which is then taken off
 *   sys.path again); later instances reuse it, so a host may free an instance, delete its
 *   folder and instantiate from a fresh one as often as it likes;
 * - a missing or broken bundle, a wrong GUID / instantiation token or a failing slave
 *   constructor make instantiation return NULL with the reason logged;
 * - a Python exception in any call is logged with its message and gives Error (never Fatal),
 *   and the instance stays usable; the slave's checks of FMI's rules (fmi_slave.py) raise
 *   CallError, logged as the reason itself;
 * - a NULL instance, or a pointer that is not a live instance of this library (freed, forged,
 *   unmapped), gives Error; so does an FMU state pointer that is not a live state of this
 *   library: pointers are looked up in the set of those handed out before any is dereferenced;
 * - a host's calls on one instance run one at a time, whatever threads make them, and a free
 *   waits for the call inside (FMI forbids both; a host's bug must not crash the process);
 * - a host without Python (a C program) needs no LD_PRELOAD: a self-contained FMU (seacosim
 *   build --self-contained) starts the interpreter it carries (resources/runtime/: libpython, the
 *   standard library its slave imports), isolated from the host's environment, with its home in
 *   the FMU's own folder; another FMU loads the libpython recorded at build time in
 *   resources/loader.txt (or $SEACOSIM_LIBPYTHON) as the interpreter recorded there (or
 *   $SEACOSIM_PYTHON), so that its environment's packages (numpy, ...) are found;
 * - the interpreter is started once per process, under one lock that every seacosim FMU binary in
 *   the process shares (a GNU unique symbol: one object however many copies of the binary a host
 *   loads, each RTLD_LOCAL), so several threads may instantiate their first FMUs at once;
 * - every file of resources/ is checked against resources/MANIFEST (CRC-32 and size, written by
 *   the build) before any of it is loaded, once per folder and process: a damaged member gives
 *   NULL with its name logged, never a crash inside a damaged library.
 *
 * Python is called through symbols looked up at run time (the stable C API), so neither binary
 * has a link to libpython or needs Python headers; the FMUs' Python code needs 3.11 or newer
 * (3.9 and 3.10 start and refuse with the reason). Linux only.
 * The statuses are FMI 2.0's and FMI 3.0's common codes: OK 0, Warning 1, Discard 2, Error 3.
 */
#ifndef SEACOSIM_PYTHON_SLAVE_H
#define SEACOSIM_PYTHON_SLAVE_H

#include <dlfcn.h>
#include <fcntl.h>
#include <ftw.h>
#include <limits.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <wchar.h>

#define EXPORT __attribute__((visibility("default")))

#define STATUS_OK 0
#define STATUS_WARNING 1
#define STATUS_DISCARD 2
#define STATUS_ERROR 3
#define STATUS_FATAL 4

typedef struct Host Host;
static void host_log(const Host* host, const char* instance, int status, const char* category, const char* message);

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
    X(int, PyObject_HasAttrString, (PyObject*, const char*))                          \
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

/* The interpreter's start, one for the process: a GNU unique object is one object shared by every
 * binary that defines it (the FMI 2.0 and 3.0 binaries of all seacosim FMUs), even RTLD_LOCAL. */
EXPORT pthread_mutex_t seacosim_python_start_lock = PTHREAD_MUTEX_INITIALIZER;
__asm__(".type seacosim_python_start_lock, %gnu_unique_object");

/* ---- one FMU instance ---- */
typedef struct {
    pthread_mutex_t lock; /* held for each call: a host's calls on one instance run one at a time */
    int users;            /* calls inside or waiting (under registry_lock): the last one out frees */
    int freed;            /* fmi2FreeInstance has run (under registry_lock) */
    PyObject* slave;      /* the slave instance (a CheckedSlave with its FMI binding) */
    PyObject* cls;        /* its class, to build a fresh instance at Reset */
    PyObject* strings;    /* the values of the last GetString, kept alive until the next one */
    struct Host host;
    char name[256];
    char resources[PATH_MAX];
    int visible;
} Instance;

/* An FMU state: the slave's state object (a Python dict naming its FMU). */
typedef struct {
    PyObject* value;
} State;

/* ---- the pointers this library handed out and that are still live: a host's pointer is looked
 *      up here before it is dereferenced, so that a freed, foreign or garbage pointer (even one
 *      to bytes that look like ours) is refused, never read ---- */
typedef struct {
    void** slots; /* open addressing, linear probing; NULL is empty */
    size_t capacity, count;
} PointerSet;

/* A binary's instances are its own; the states are those of every seacosim FMU in the process
 * (GNU unique objects, like seacosim_python_start_lock), so that a state of another FMU reaches
 * the slave, which names both FMUs in its refusal. _v1: the layout of PointerSet and State. */
static PointerSet live_instances;
EXPORT PointerSet seacosim_live_states_v1;
__asm__(".type seacosim_live_states_v1, %gnu_unique_object");
EXPORT pthread_mutex_t seacosim_registry_lock_v1 = PTHREAD_MUTEX_INITIALIZER;
__asm__(".type seacosim_registry_lock_v1, %gnu_unique_object");
#define live_states seacosim_live_states_v1
#define registry_lock seacosim_registry_lock_v1

static size_t slot_of(const PointerSet* set, const void* p) {
    return (size_t)(((uintptr_t)p >> 4) * 0x9E3779B97F4A7C15ull) & (set->capacity - 1);
}

static int set_has(const PointerSet* set, const void* p) {
    if (!p || !set->capacity) return 0;
    for (size_t i = slot_of(set, p); set->slots[i]; i = (i + 1) & (set->capacity - 1))
        if (set->slots[i] == p) return 1;
    return 0;
}

static int set_add(PointerSet* set, void* p) {
    if (2 * (set->count + 1) > set->capacity) { /* at most half full */
        PointerSet grown = {calloc(set->capacity ? 2 * set->capacity : 64, sizeof(void*)),
                            set->capacity ? 2 * set->capacity : 64, 0};
        if (!grown.slots) return 0;
        for (size_t i = 0; i < set->capacity; ++i)
            if (set->slots[i]) set_add(&grown, set->slots[i]);
        free(set->slots);
        *set = grown;
    }
    size_t i = slot_of(set, p);
    while (set->slots[i]) i = (i + 1) & (set->capacity - 1);
    set->slots[i] = p;
    set->count++;
    return 1;
}

/* Remove p (1 if it was there); the entries after it move back, so no lookup stops early. */
static int set_remove(PointerSet* set, const void* p) {
    if (!set_has(set, p)) return 0;
    size_t mask = set->capacity - 1, i = slot_of(set, p);
    while (set->slots[i] != p) i = (i + 1) & mask;
    set->slots[i] = NULL;
    for (size_t j = (i + 1) & mask; set->slots[j]; j = (j + 1) & mask) {
        size_t home = slot_of(set, set->slots[j]);
        if (((j - home) & mask) >= ((j - i) & mask)) { /* its home is at or before the gap */
            set->slots[i] = set->slots[j];
            set->slots[j] = NULL;
            i = j;
        }
    }
    set->count--;
    return 1;
}

static int registered(PointerSet* set, void* p, int add) {
    pthread_mutex_lock(&registry_lock);
    int done = add ? set_add(set, p) : set_remove(set, p);
    pthread_mutex_unlock(&registry_lock);
    return done;
}

static int is_live_state(const void* p) {
    pthread_mutex_lock(&registry_lock);
    int live = set_has(&live_states, p);
    pthread_mutex_unlock(&registry_lock);
    return live;
}

/* The end of a call: the instance's lock given up; the last call out of a freed instance frees it. */
static void leave(Instance* inst) {
    pthread_mutex_unlock(&inst->lock);
    pthread_mutex_lock(&registry_lock);
    int last = --inst->users == 0 && inst->freed;
    pthread_mutex_unlock(&registry_lock);
    if (last) {
        pthread_mutex_destroy(&inst->lock);
        free(inst);
    }
}

/* The start of a call: the live instance behind a host's pointer with its lock held (calls on
 * it wait for each other, and a free waits for the call inside), or NULL. */
static Instance* enter(void* c) {
    pthread_mutex_lock(&registry_lock);
    Instance* inst = set_has(&live_instances, c) ? c : NULL;
    if (inst) inst->users++;
    pthread_mutex_unlock(&registry_lock);
    if (!inst) return NULL;
    pthread_mutex_lock(&inst->lock);
    pthread_mutex_lock(&registry_lock);
    int freed = inst->freed; /* freed while this call waited */
    pthread_mutex_unlock(&registry_lock);
    if (freed) {
        leave(inst);
        return NULL;
    }
    return inst;
}

static void log_error(const Host* host, const char* instance, const char* fmt, ...) {
    char message[4 * PATH_MAX];
    va_list args;
    va_start(args, fmt);
    vsnprintf(message, sizeof message, fmt, args);
    va_end(args);
    host_log(host, instance ? instance : "", STATUS_ERROR, "logStatusError", message);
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

/* ---- the bundle's integrity: resources/MANIFEST lists "crc32 size path" for each file ---- */

static uint32_t crc_table[8][256];

static void crc_init(void) {
    for (uint32_t i = 0; i < 256; ++i) {
        uint32_t c = i;
        for (int k = 0; k < 8; ++k) c = c & 1 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        crc_table[0][i] = c;
    }
    for (uint32_t i = 0; i < 256; ++i)
        for (int t = 1; t < 8; ++t) crc_table[t][i] = (crc_table[t - 1][i] >> 8) ^ crc_table[0][crc_table[t - 1][i] & 0xFF];
}

/* zlib's CRC-32 (what the build writes), eight bytes a round (slicing-by-8, little-endian) */
static uint32_t crc32_update(uint32_t crc, const unsigned char* p, size_t n) {
    crc = ~crc;
    for (; n >= 8; n -= 8, p += 8) {
        uint32_t lo, hi;
        memcpy(&lo, p, 4);
        memcpy(&hi, p + 4, 4);
        lo ^= crc;
        crc = crc_table[7][lo & 0xFF] ^ crc_table[6][(lo >> 8) & 0xFF] ^ crc_table[5][(lo >> 16) & 0xFF] ^
              crc_table[4][lo >> 24] ^ crc_table[3][hi & 0xFF] ^ crc_table[2][(hi >> 8) & 0xFF] ^
              crc_table[1][(hi >> 16) & 0xFF] ^ crc_table[0][hi >> 24];
    }
    while (n--) crc = crc_table[0][(crc ^ *p++) & 0xFF] ^ (crc >> 8);
    return ~crc;
}

/* 1 if `path` is a regular file of `size` bytes whose CRC-32 is `expected`: never blocks on a
 * FIFO nor reads a device or a file grown past its size. */
static int file_matches(const char* path, uint32_t expected, unsigned long long size) {
    static unsigned char buffer[1 << 16];
    static pthread_mutex_t buffer_lock = PTHREAD_MUTEX_INITIALIZER;
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) return 0;
    struct stat s;
    if (fstat(fd, &s) != 0 || !S_ISREG(s.st_mode) || (unsigned long long)s.st_size != size) {
        close(fd);
        return 0;
    }
    pthread_mutex_lock(&buffer_lock);
    uint32_t crc = 0;
    unsigned long long total = 0;
    ssize_t n;
    while (total <= size && (n = read(fd, buffer, sizeof buffer)) > 0) {
        crc = crc32_update(crc, buffer, (size_t)n);
        total += (unsigned long long)n;
    }
    pthread_mutex_unlock(&buffer_lock);
    close(fd);
    return total == size && crc == expected;
}

/* The folders whose MANIFEST held (by the MANIFEST's inode and time): checked once per process. */
#define VERIFIED_MAX 64
static struct { char path[PATH_MAX]; ino_t inode; struct timespec mtime; } verified[VERIFIED_MAX];
static int verified_count;
static pthread_mutex_t verified_lock = PTHREAD_MUTEX_INITIALIZER;

/* The runtime's files as MANIFEST lists them, while nftw walks the folder (under walk_lock). */
static struct { char** paths; size_t count, root; const char* extra; char found[PATH_MAX]; } walk;
static pthread_mutex_t walk_lock = PTHREAD_MUTEX_INITIALIZER;

static int by_name(const void* a, const void* b) { return strcmp(*(char* const*)a, *(char* const*)b); }

static int unlisted(const char* path, const struct stat* s, int kind, struct FTW* at) {
    (void)s, (void)at;
    if (kind == FTW_D || kind == FTW_DP) return 0;
    const char* relative = path + walk.root;
    if (!bsearch(&relative, walk.paths, walk.count, sizeof *walk.paths, by_name)) {
        snprintf(walk.found, sizeof walk.found, "%s", relative);
        return 1;
    }
    return 0;
}

/* 1 if the runtime folder holds only the files MANIFEST lists (a planted module would run
 * before any check of the slave's); else 0 with the first other file logged. */
static int runtime_is_as_built(const char* resources, const char* runtime, char** paths, size_t count,
                               const Host* host, const char* instance) {
    char folder[PATH_MAX + 8];
    snprintf(folder, sizeof folder, "%s/%s", resources, runtime);
    pthread_mutex_lock(&walk_lock);
    qsort(paths, count, sizeof *paths, by_name);
    walk.paths = paths;
    walk.count = count;
    walk.root = strlen(resources) + 1;
    walk.found[0] = 0;
    int walked = nftw(folder, unlisted, 16, FTW_PHYS);
    int ok = walked == 0;
    if (walked > 0)
        log_error(host, instance, "the FMU's folder holds resources/%s, which it was not built with (not in its "
                                  "MANIFEST): extract the FMU again", walk.found);
    else if (walked < 0)
        log_error(host, instance, "cannot read the FMU's folder %s", folder);
    pthread_mutex_unlock(&walk_lock);
    return ok;
}

/* 1 if every file resources/MANIFEST lists is there as built (an ordinary FMU built without a
 * MANIFEST passes; a self-contained one must have one, listing its libpython, and its runtime
 * folder must hold nothing else); else 0 with the first damaged, missing or extra member logged. */
static int verify_bundle(const char* resources, const Host* host, const char* instance) {
    static pthread_once_t once = PTHREAD_ONCE_INIT;
    char manifest[PATH_MAX + 16], line[PATH_MAX + 64], file[2 * PATH_MAX + 2], runtime[PATH_MAX], libpython[PATH_MAX];
    char wanted[2 * PATH_MAX + 2];
    struct stat s;
    setting(resources, "runtime", runtime, sizeof runtime);
    setting(resources, "libpython", libpython, sizeof libpython);
    snprintf(wanted, sizeof wanted, "%s/%s", runtime, libpython);
    snprintf(manifest, sizeof manifest, "%s/MANIFEST", resources);
    if (stat(manifest, &s) != 0 && !runtime[0]) return 1;
    if (stat(manifest, &s) != 0 || !S_ISREG(s.st_mode)) {
        log_error(host, instance, "%s is missing or not a file: extract the FMU again", manifest);
        return 0;
    }
    pthread_mutex_lock(&verified_lock);
    for (int i = 0; i < verified_count; ++i)
        if (strcmp(verified[i].path, resources) == 0 && verified[i].inode == s.st_ino &&
            verified[i].mtime.tv_sec == s.st_mtim.tv_sec && verified[i].mtime.tv_nsec == s.st_mtim.tv_nsec) {
            pthread_mutex_unlock(&verified_lock);
            return 1;
        }
    pthread_mutex_unlock(&verified_lock);
    pthread_once(&once, crc_init);
    int fd = open(manifest, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    FILE* f = fd < 0 ? NULL : fdopen(fd, "r");
    if (!f) {
        if (fd >= 0) close(fd);
        log_error(host, instance, "cannot read %s", manifest);
        return 0;
    }
    int ok = 1, has_libpython = !runtime[0];
    size_t count = 0, capacity = 0, prefix = strlen(runtime);
    char** paths = NULL;
    while (ok && fgets(line, sizeof line, f)) {
        unsigned int crc;
        unsigned long long size;
        int offset = 0;
        line[strcspn(line, "\r\n")] = 0;
        if (!line[0]) continue;
        const char* name = line;
        if (sscanf(line, "%8x %llu %n", &crc, &size, &offset) != 2 || !offset || strstr(line + offset, "..") ||
            line[offset] == '/') {
            log_error(host, instance, "%s is damaged (line \"%.80s\")", manifest, line);
            ok = 0;
            continue;
        }
        name = line + offset;
        snprintf(file, sizeof file, "%s/%s", resources, name);
        if (!file_matches(file, crc, size)) {
            log_error(host, instance, "the FMU's member resources/%s is missing or damaged (not the %llu bytes "
                                      "with CRC-32 %08x that were built): extract the FMU again", name, size, crc);
            ok = 0;
            continue;
        }
        has_libpython |= strcmp(name, wanted) == 0;
        if (runtime[0] && strncmp(name, runtime, prefix) == 0 && name[prefix] == '/') {
            if (count == capacity) {
                capacity = capacity ? 2 * capacity : 1024;
                char** grown = realloc(paths, capacity * sizeof *paths);
                if (!grown) ok = 0;
                else paths = grown;
            }
            if (ok && !(paths[count++] = strdup(name))) ok = 0;
        }
    }
    fclose(f);
    if (ok && !has_libpython) {
        log_error(host, instance, "%s lists no resources/%s: extract the FMU again", manifest, wanted);
        ok = 0;
    }
    if (ok && runtime[0]) ok = runtime_is_as_built(resources, runtime, paths, count, host, instance);
    for (size_t i = 0; i < count; ++i) free(paths[i]);
    free(paths);
    if (ok) {
        pthread_mutex_lock(&verified_lock);
        int slot = verified_count < VERIFIED_MAX ? verified_count++ : VERIFIED_MAX - 1;
        snprintf(verified[slot].path, sizeof verified[slot].path, "%s", resources);
        verified[slot].inode = s.st_ino;
        verified[slot].mtime = s.st_mtim;
        pthread_mutex_unlock(&verified_lock);
    }
    return ok;
}

/* ---- Python ---- */

static int resolve_python(void) {
#define PY_RESOLVE(ret, name, params) \
    if (!(py_##name = (ret(*) params)dlsym(RTLD_DEFAULT, #name))) return 0;
    PY_FUNCTIONS(PY_RESOLVE)
    py_None = (PyObject*)dlsym(RTLD_DEFAULT, "_Py_NoneStruct");
    return py_None != NULL;
}

/* Set the int flag `name` of the legacy configuration (before Py_InitializeEx), where it exists. */
static void set_flag(const char* name, int value) {
    int* flag = (int*)dlsym(RTLD_DEFAULT, name);
    if (flag) *flag = value;
}

/* Make sure the process has an initialised Python whose GIL is free; 0 with a logged reason if
 * not. Called under seacosim_python_start_lock. */
static int ensure_python(const char* resources, const Host* host, const char* instance) {
    char python[PATH_MAX], libpython[PATH_MAX], runtime[PATH_MAX], home[PATH_MAX];
    home[0] = 0;
    if (!dlsym(RTLD_DEFAULT, "Py_IsInitialized")) { /* a host without Python */
        setting(resources, "runtime", runtime, sizeof runtime);
        setting(resources, "libpython", libpython, sizeof libpython);
        if (runtime[0]) { /* self-contained: the FMU's own interpreter, whatever the environment says */
            char file[PATH_MAX];
            snprintf(home, sizeof home, "%s/%s", resources, runtime);
            snprintf(file, sizeof file, "%s/%s", home, libpython);
            snprintf(libpython, sizeof libpython, "%s", file);
        } else if (getenv("SEACOSIM_LIBPYTHON")) {
            snprintf(libpython, sizeof libpython, "%s", getenv("SEACOSIM_LIBPYTHON"));
        }
        if (!libpython[0]) {
            log_error(host, instance, "this host has no Python and the FMU names no libpython (built with a static "
                                      "Python): set SEACOSIM_LIBPYTHON to a libpython3 shared library, or build the "
                                      "FMU with seacosim build --self-contained");
            return 0;
        }
        if (!dlopen(libpython, RTLD_NOW | RTLD_GLOBAL | RTLD_NODELETE)) {
            log_error(host, instance, "cannot load libpython %s (%s): %s", libpython,
                      home[0] ? "the FMU's own" : "set SEACOSIM_LIBPYTHON, or build the FMU with --self-contained",
                      dlerror());
            return 0;
        }
    }
    if (!py_PyObject_CallMethod && !resolve_python()) {
        log_error(host, instance, "the process's libpython lacks part of the Python C API this FMU calls");
        return 0;
    }
    if (py_Py_IsInitialized()) return 1;
    wchar_t* (*decode)(const char*, size_t*) = (wchar_t * (*)(const char*, size_t*)) dlsym(RTLD_DEFAULT, "Py_DecodeLocale");
    void (*set_program_name)(const wchar_t*) = (void (*)(const wchar_t*))dlsym(RTLD_DEFAULT, "Py_SetProgramName");
    void (*set_home)(const wchar_t*) = (void (*)(const wchar_t*))dlsym(RTLD_DEFAULT, "Py_SetPythonHome");
    void (*initialize)(int) = (void (*)(int))dlsym(RTLD_DEFAULT, "Py_InitializeEx");
    void* (*save_thread)(void) = (void* (*)(void))dlsym(RTLD_DEFAULT, "PyEval_SaveThread");
    if (!initialize || !save_thread || !decode) {
        log_error(host, instance, "the loaded libpython lacks Py_InitializeEx, PyEval_SaveThread or Py_DecodeLocale");
        return 0;
    }
    static wchar_t* name; /* Python keeps the pointers */
    if (home[0]) {
        /* isolated: the host's PYTHONPATH, PYTHONHOME, user site and site-packages stay out, and
         * nothing is written into the FMU's folder (which may be read-only) */
        if (!set_home || !(name = decode(home, NULL))) {
            log_error(host, instance, "cannot set the FMU's Python home %s", home);
            return 0;
        }
        set_flag("Py_IgnoreEnvironmentFlag", 1);
        set_flag("Py_NoUserSiteDirectory", 1);
        set_flag("Py_NoSiteFlag", 1);
        set_flag("Py_DontWriteBytecodeFlag", 1);
        set_home(name);
    } else {
        /* the interpreter's path decides its prefix, so that a virtual environment's packages are found */
        setting(resources, "python", python, sizeof python);
        if (getenv("SEACOSIM_PYTHON")) snprintf(python, sizeof python, "%s", getenv("SEACOSIM_PYTHON"));
        if (python[0] && set_program_name && (name = decode(python, NULL))) set_program_name(name);
    }
    initialize(0); /* 0: leave the host's signal handlers alone */
    save_thread(); /* every call below takes the GIL with PyGILState_Ensure */
    return 1;
}

/* Log the pending Python exception (GIL held) and clear it. */
static void log_exception(const Host* host, const char* instance, const char* where) {
    PyObject *type, *value, *traceback;
    py_PyErr_Fetch(&type, &value, &traceback);
    PyObject* text = value ? py_PyObject_Str(value) : NULL;
    PyObject* type_name = type ? py_PyObject_GetAttrString(type, "__name__") : NULL;
    const char* message = text ? py_PyUnicode_AsUTF8(text) : NULL;
    const char* kind = type_name ? py_PyUnicode_AsUTF8(type_name) : NULL;
    if (kind && strcmp(kind, "CallError") == 0) /* fmi_slave.CallError: the reason, already a sentence */
        log_error(host, instance, "%s: %s", where, message ? message : "");
    else
        log_error(host, instance, "%s failed: %s: %s", where, kind ? kind : "exception", message ? message : "");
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
        long s = status ? py_PyLong_AsLong(status) : STATUS_OK;
        if (py_PyErr_Occurred()) py_PyErr_Clear();
        if (m) host_log(&inst->host, inst->name, s >= STATUS_OK && s <= STATUS_FATAL ? (int)s : STATUS_ERROR,
                        c ? c : "", m);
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

/* Drop the instance's Python objects, its queued log messages sent first. */
static void release_objects(Instance* inst) {
    int gil = py_PyGILState_Ensure();
    flush_log(inst);
    PyObject* objects[] = {inst->slave, inst->cls, inst->strings};
    for (size_t i = 0; i < sizeof objects / sizeof *objects; ++i)
        if (objects[i]) py_Py_DecRef(objects[i]);
    inst->slave = inst->cls = inst->strings = NULL;
    py_PyGILState_Release(gil);
}

/* A new instance of the FMU whose resources folder is `resources` (a local path), or NULL with
 * the reason logged: its loader.txt names the slave (module:Class) and the token (GUID) the
 * host must give. */
static Instance* instantiate(const Host* host, const char* name, const char* token, const char* resources,
                             int visible, const char* token_name) {
    char file[PATH_MAX + 600], slave[512], expected[128];
    setting(resources, "slave", slave, sizeof slave); /* module:Class */
    char* colon = strchr(slave, ':');
    if (!colon) {
        log_error(host, name, "%s/loader.txt is missing or names no slave: the FMU's resources folder is not there "
                              "or incomplete", resources);
        return NULL;
    }
    *colon = 0;
    snprintf(file, sizeof file, "%s/%s.py", resources, slave);
    if (!is_file(file)) {
        log_error(host, name, "the FMU's slave module %s is missing", file);
        return NULL;
    }
    setting(resources, "guid", expected, sizeof expected);
    if (!token || strcmp(token, expected) != 0) {
        log_error(host, name, "%s %s does not match this FMU's %s", token_name, token ? token : "(null)", expected);
        return NULL;
    }
    if (!verify_bundle(resources, host, name)) return NULL;
    Instance* inst = calloc(1, sizeof *inst);
    if (!inst) return NULL;
    if (host) inst->host = *host;
    snprintf(inst->name, sizeof inst->name, "%s", name ? name : "");
    snprintf(inst->resources, sizeof inst->resources, "%s", resources);
    inst->visible = visible;
    pthread_mutex_lock(&seacosim_python_start_lock);
    int ready = ensure_python(resources, host, name);
    pthread_mutex_unlock(&seacosim_python_start_lock);
    if (!ready) {
        free(inst);
        return NULL;
    }
    int gil = py_PyGILState_Ensure();
    inst->cls = slave_class(resources, slave, colon + 1);
    inst->slave = inst->cls ? new_slave(inst) : NULL;
    if (!inst->slave) {
        log_exception(host, name, "loading the FMU's Python slave");
        if (inst->cls) py_Py_DecRef(inst->cls);
        py_PyGILState_Release(gil);
        free(inst);
        return NULL;
    }
    flush_log(inst);
    py_PyGILState_Release(gil);
    pthread_mutexattr_t recursive; /* a host's logger may call the instance back */
    pthread_mutexattr_init(&recursive);
    pthread_mutexattr_settype(&recursive, PTHREAD_MUTEX_RECURSIVE);
    pthread_mutex_init(&inst->lock, &recursive);
    pthread_mutexattr_destroy(&recursive);
    if (!registered(&live_instances, inst, 1)) {
        log_error(host, name, "out of memory for the table of live instances");
        release_objects(inst);
        pthread_mutex_destroy(&inst->lock);
        free(inst);
        return NULL;
    }
    return inst;
}

/* Free an instance once the call inside it (on another thread: a host's bug) is done: later
 * calls with its pointer are refused. */
static void free_instance(void* c) {
    Instance* inst = enter(c);
    if (!inst) return;
    pthread_mutex_lock(&registry_lock);
    set_remove(&live_instances, inst);
    inst->freed = 1;
    pthread_mutex_unlock(&registry_lock);
    release_objects(inst);
    leave(inst);
}

/* The status of a slave call from its result (a new reference, released here; NULL: the
 * exception is logged), after its log messages went to the host (GIL held). */
static int finish(Instance* inst, PyObject* result, const char* where) {
    int status = STATUS_OK;
    if (!result) {
        log_exception(&inst->host, inst->name, where);
        status = STATUS_ERROR;
    } else {
        py_Py_DecRef(result);
    }
    flush_log(inst);
    return status;
}

/* A call's start (the live instance entered, then the GIL) and its end, in the reverse order. */
#define GUARD(c)                               \
    Instance* inst = enter(c);                 \
    if (!inst) return STATUS_ERROR;            \
    int gil = py_PyGILState_Ensure();
#define RETURN(status)               \
    do {                             \
        int s_ = (status);           \
        py_PyGILState_Release(gil);  \
        leave(inst);                 \
        return s_;                   \
    } while (0)

/* Error, with the reason logged where c is a live instance. */
__attribute__((format(printf, 2, 3))) static int refuse(void* c, const char* fmt, ...) {
    Instance* inst = enter(c);
    if (!inst) return STATUS_ERROR;
    char message[1024];
    va_list args;
    va_start(args, fmt);
    vsnprintf(message, sizeof message, fmt, args);
    va_end(args);
    log_error(&inst->host, inst->name, "%s", message);
    leave(inst);
    return STATUS_ERROR;
}

/* OK for a live instance, Error for any other pointer. */
static int live(void* c) {
    Instance* inst = enter(c);
    if (inst) leave(inst);
    return inst ? STATUS_OK : STATUS_ERROR;
}

static int call_slave(void* c, const char* method, const char* where) {
    GUARD(c)
    RETURN(finish(inst, py_PyObject_CallMethod(inst->slave, method, NULL), where));
}

static int reset(void* c, const char* where) {
    GUARD(c)
    PyObject* fresh = new_slave(inst);
    if (!fresh) {
        log_exception(&inst->host, inst->name, where);
        RETURN(STATUS_ERROR);
    }
    flush_log(inst);
    py_Py_DecRef(inst->slave);
    inst->slave = fresh;
    RETURN(STATUS_OK);
}

/* The slave's time, the end of its last good step (GIL held): *t unchanged on an error, logged. */
static int read_time(Instance* inst, double* t, const char* where) {
    PyObject* time = py_PyObject_GetAttrString(inst->slave, "time");
    double value = time ? py_PyFloat_AsDouble(time) : 0.0;
    if (time) py_Py_DecRef(time);
    if (py_PyErr_Occurred()) return finish(inst, NULL, where);
    *t = value;
    return STATUS_OK;
}

/* doStep: OK, or Discard for a step undone or refused for a bad value (the slave returns False,
 * or an FMI 3.0 step result whose status says so); *terminate from the result's
 * terminateSimulation where it has one; *time_after (where given) the slave's time after the
 * call, however it went. */
static int do_step(void* c, double t, double h, int* terminate, double* time_after, const char* where) {
    GUARD(c)
    PyObject* result = py_PyObject_CallMethod(inst->slave, "do_step", "(dd)", t, h);
    if (!result) {
        int status = finish(inst, NULL, where);
        if (time_after) read_time(inst, time_after, where);
        RETURN(status);
    }
    int status = STATUS_OK;
    if (py_PyObject_HasAttrString(result, "status")) {
        PyObject* value = py_PyObject_GetAttrString(result, "status");
        PyObject* stop = py_PyObject_GetAttrString(result, "terminateSimulation");
        status = value ? (int)py_PyLong_AsLong(value) : STATUS_ERROR;
        if (terminate) *terminate = stop && py_PyObject_IsTrue(stop) == 1;
        if (value) py_Py_DecRef(value);
        if (stop) py_Py_DecRef(stop);
        if (py_PyErr_Occurred()) status = finish(inst, NULL, where);
    } else {
        status = py_PyObject_IsTrue(result) == 1 ? STATUS_OK : STATUS_DISCARD;
        if (terminate) *terminate = 0;
    }
    py_Py_DecRef(result);
    flush_log(inst);
    if (time_after) read_time(inst, time_after, where);
    RETURN(status);
}

/* ---- values: `kind` is the C type of the host's array ---- */

enum kind { FLOAT64, INT32, BOOL_INT, BOOL_BYTE, STRING };

static PyObject* references(const unsigned int vr[], size_t n) {
    PyObject* list = py_PyList_New((Py_ssize_t)n);
    for (size_t i = 0; list && i < n; ++i) py_PyList_SetItem(list, (Py_ssize_t)i, py_PyLong_FromUnsignedLong(vr[i]));
    return list;
}

static int get_values(void* c, const unsigned int vr[], size_t n, enum kind kind, void* out, const char* method,
                      const char* where) {
    GUARD(c)
    if (n && (!vr || !out)) {
        log_error(&inst->host, inst->name, "%s: NULL value reference or value array for %zu values", where, n);
        RETURN(STATUS_ERROR);
    }
    PyObject* refs = references(vr, n);
    PyObject* values = refs ? py_PyObject_CallMethod(inst->slave, method, "(O)", refs) : NULL;
    if (refs) py_Py_DecRef(refs);
    if (!values) RETURN(finish(inst, NULL, where));
    if (kind == STRING) { /* the strings stay valid until the next GetString */
        if (inst->strings) py_Py_DecRef(inst->strings);
        inst->strings = values;
        py_Py_IncRef(values);
    }
    int status = py_PySequence_Check(values) && py_PySequence_Size(values) == (Py_ssize_t)n ? STATUS_OK : STATUS_ERROR;
    if (status != STATUS_OK) {
        if (py_PyErr_Occurred()) py_PyErr_Clear();
        log_error(&inst->host, inst->name, "%s: the slave did not return %zu values", where, n);
    }
    for (size_t i = 0; status == STATUS_OK && i < n; ++i) {
        PyObject* v = py_PySequence_GetItem(values, (Py_ssize_t)i);
        if (kind == FLOAT64) ((double*)out)[i] = py_PyFloat_AsDouble(v);
        else if (kind == INT32) ((int*)out)[i] = (int)py_PyLong_AsLong(v);
        else if (kind == BOOL_INT) ((int*)out)[i] = py_PyObject_IsTrue(v) == 1;
        else if (kind == BOOL_BYTE) ((bool*)out)[i] = py_PyObject_IsTrue(v) == 1;
        else ((const char**)out)[i] = py_PyUnicode_AsUTF8(v); /* owned by inst->strings */
        if (v) py_Py_DecRef(v);
        if (py_PyErr_Occurred()) status = finish(inst, NULL, where);
    }
    py_Py_DecRef(values);
    flush_log(inst);
    RETURN(status);
}

static int set_values(void* c, const unsigned int vr[], size_t n, enum kind kind, const void* in, const char* method,
                      const char* where) {
    GUARD(c)
    if (n && (!vr || !in)) {
        log_error(&inst->host, inst->name, "%s: NULL value reference or value array for %zu values", where, n);
        RETURN(STATUS_ERROR);
    }
    PyObject* refs = references(vr, n);
    PyObject* values = py_PyList_New((Py_ssize_t)n);
    for (size_t i = 0; values && i < n; ++i) {
        const char* text = kind == STRING ? ((const char* const*)in)[i] : NULL;
        PyObject* v = kind == FLOAT64     ? py_PyFloat_FromDouble(((const double*)in)[i])
                      : kind == INT32     ? py_PyLong_FromLong(((const int*)in)[i])
                      : kind == BOOL_INT  ? py_PyBool_FromLong(((const int*)in)[i] != 0)
                      : kind == BOOL_BYTE ? py_PyBool_FromLong(((const bool*)in)[i])
                                          : py_PyUnicode_FromString(text ? text : "");
        if (!v) { /* a string that is not UTF-8, say: the pending exception says which, nothing is set */
            py_Py_DecRef(values);
            values = NULL;
            break;
        }
        py_PyList_SetItem(values, (Py_ssize_t)i, v);
    }
    PyObject* result = refs && values ? py_PyObject_CallMethod(inst->slave, method, "(OO)", refs, values) : NULL;
    if (refs) py_Py_DecRef(refs);
    if (values) py_Py_DecRef(values);
    RETURN(finish(inst, result, where));
}

/* ---- FMU state: the slave's state object, held as a Python reference in a State that
 *      live_states lists ---- */

/* The State behind a host's pointer, or NULL with the reason logged (GIL held: a state is
 * freed only under it, so it stays live while the caller uses it). */
static State* live_state(Instance* inst, void* pointer, const char* where) {
    State* state = pointer;
    if (!is_live_state(state)) {
        log_error(&inst->host, inst->name, "%s: %p is not a live FMU state of a seacosim FMU (NULL, freed, "
                                           "or made by another FMU)", where, pointer);
        return NULL;
    }
    return state;
}

/* Put `value` (a new reference) into *pointer: a new State, or the given one overwritten as
 * FMI asks; Error with the reason logged if *pointer is not one of ours. */
static int hand_out(Instance* inst, void** pointer, PyObject* value, const char* where) {
    State* state = *pointer ? live_state(inst, *pointer, where) : calloc(1, sizeof(State));
    if (state && !*pointer && !registered(&live_states, state, 1)) {
        log_error(&inst->host, inst->name, "%s: out of memory for the table of live states", where);
        free(state);
        state = NULL;
    }
    if (!state) {
        py_Py_DecRef(value);
        return STATUS_ERROR;
    }
    PyObject* old = state->value; /* released after the swap: its destructor may run Python code */
    state->value = value;
    if (old) py_Py_DecRef(old);
    *pointer = state;
    return STATUS_OK;
}

static int get_state(void* c, void** state, const char* where) {
    GUARD(c)
    if (!state) {
        log_error(&inst->host, inst->name, "%s: NULL pointer for the state", where);
        RETURN(STATUS_ERROR);
    }
    PyObject* result = py_PyObject_CallMethod(inst->slave, "_get_fmu_state", NULL);
    if (!result) RETURN(finish(inst, NULL, where));
    flush_log(inst);
    RETURN(hand_out(inst, state, result, where));
}

static int set_state(void* c, void* pointer, const char* where) {
    GUARD(c)
    State* state = live_state(inst, pointer, where);
    if (!state) RETURN(STATUS_ERROR);
    RETURN(finish(inst, py_PyObject_CallMethod(inst->slave, "_set_fmu_state", "(O)", state->value), where));
}

static int free_state(void* c, void** pointer, const char* where) {
    GUARD(c)
    if (!pointer || !*pointer) RETURN(STATUS_OK); /* nothing to free */
    State* state = live_state(inst, *pointer, where);
    if (!state || !registered(&live_states, state, 0)) RETURN(STATUS_ERROR);
    *pointer = NULL;
    py_Py_DecRef(state->value);
    free(state);
    RETURN(STATUS_OK);
}

/* The serialized state (a new reference to bytes), or NULL with the reason logged. */
static PyObject* state_bytes(Instance* inst, void* pointer, const char* where) {
    State* state = live_state(inst, pointer, where);
    PyObject* bytes = state ? py_PyObject_CallMethod(inst->slave, "_fmu_state_to_bytes", "(O)", state->value) : NULL;
    if (state && !bytes) finish(inst, NULL, where);
    return bytes;
}

/* Serialize `state` into out[size], or (size_only) its size into *needed. */
static int serialize_state(void* c, void* state, char out[], size_t size, size_t* needed, int size_only,
                           const char* where) {
    GUARD(c)
    if (size_only ? !needed : !out) {
        log_error(&inst->host, inst->name, "%s: NULL %s", where, size_only ? "pointer for the size" : "buffer");
        RETURN(STATUS_ERROR);
    }
    PyObject* bytes = state_bytes(inst, state, where);
    char* data;
    Py_ssize_t n;
    if (!bytes) RETURN(STATUS_ERROR);
    if (py_PyBytes_AsStringAndSize(bytes, &data, &n) != 0) {
        py_Py_DecRef(bytes);
        RETURN(finish(inst, NULL, where));
    }
    if (!size_only && (size_t)n > size) {
        py_Py_DecRef(bytes);
        log_error(&inst->host, inst->name, "%s: the state needs %zd bytes, the buffer has %zu (the state's "
                                           "serialized size)", where, n, size);
        RETURN(STATUS_ERROR);
    }
    if (size_only) *needed = (size_t)n;
    else memcpy(out, data, (size_t)n);
    py_Py_DecRef(bytes);
    flush_log(inst);
    RETURN(STATUS_OK);
}

static int deserialize_state(void* c, const char in[], size_t size, void** state, const char* where) {
    GUARD(c)
    if (!in || !state) {
        log_error(&inst->host, inst->name, "%s: NULL %s", where, in ? "pointer for the state" : "bytes");
        RETURN(STATUS_ERROR);
    }
    PyObject* bytes = py_PyBytes_FromStringAndSize(in, (Py_ssize_t)size);
    PyObject* result = bytes ? py_PyObject_CallMethod(inst->slave, "_fmu_state_from_bytes", "(O)", bytes) : NULL;
    if (bytes) py_Py_DecRef(bytes);
    if (!result) RETURN(finish(inst, NULL, where));
    flush_log(inst);
    RETURN(hand_out(inst, state, result, where));
}

/* ---- status queries: the slave keeps its time and whether it can go on (a restored FMU
 *      state brings its own) ---- */

__attribute__((unused)) static int slave_time(void* c, double* t, const char* where) { /* FMI 2.0's */
    GUARD(c)
    RETURN(read_time(inst, t, where));
}

__attribute__((unused)) static int slave_terminated(void* c, int* terminated, const char* where) { /* FMI 2.0's */
    GUARD(c)
    PyObject* result = py_PyObject_CallMethod(inst->slave, "_terminated_status", NULL);
    if (!result) RETURN(finish(inst, NULL, where));
    *terminated = py_PyObject_IsTrue(result) == 1;
    py_Py_DecRef(result);
    RETURN(STATUS_OK);
}

static int unsupported(void* c, const char* what) { return refuse(c, "%s is not supported by this FMU", what); }

#endif
