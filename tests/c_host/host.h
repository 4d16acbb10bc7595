/* What the C hosts of both FMI versions (fmu_host.c, fmu3_host.c) do alike: open an FMU's
 * binary, look up its functions, stop on a call that returned Discard or worse, and read the
 * loop's value references from the command line. */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>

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
