/* The FMI 2.0 importer side shared by the test masters (fmu_driver.c, rig_loop.c): load an
 * FMU binary as a simulation tool does (dlopen, or LoadLibrary on Windows), its fmi2*
 * functions, a logger that prints every message and counts the errors, and small helpers.
 * Static functions: each master is one translation unit. */
#ifndef FMI_IMPORT_H
#define FMI_IMPORT_H

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
typedef HMODULE Library;
static Library lib_open(const char *path) { return LoadLibraryA(path); }
static void *lib_sym(Library lib, const char *name) { return (void *)GetProcAddress(lib, name); }
static void lib_close(Library lib) { FreeLibrary(lib); }
static const char *lib_error(void) { return "LoadLibrary failed"; }
#else
#include <dlfcn.h>
typedef void *Library;
static Library lib_open(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *lib_sym(Library lib, const char *name) { return dlsym(lib, name); }
static void lib_close(Library lib) { dlclose(lib); }
static const char *lib_error(void) { return dlerror(); }
#endif

#include "fmi2Functions.h"

#define MAX_VARS 256

typedef struct Api {
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter_init;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2TerminateTYPE *terminate;
    fmi2ResetTYPE *reset;
    fmi2GetRealTYPE *get_real;
    fmi2SetRealTYPE *set_real;
    fmi2DoStepTYPE *do_step;
    fmi2GetFMUstateTYPE *get_state;
    fmi2SetFMUstateTYPE *set_state;
    fmi2FreeFMUstateTYPE *free_state;
    fmi2SerializedFMUstateSizeTYPE *state_size;
    fmi2SerializeFMUstateTYPE *serialize;
    fmi2DeSerializeFMUstateTYPE *deserialize;
    fmi2SetStringTYPE *set_string;
} Api;

/* componentEnvironment: an int counting the messages of status fmi2Error and above */
static void logger(fmi2ComponentEnvironment env, fmi2String instanceName, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    int *n_error = env;
    char buf[4096];
    va_list ap;
    va_start(ap, message);
    vsnprintf(buf, sizeof buf, message, ap);
    va_end(ap);
    printf("   [log %s %d %s] %s\n", instanceName, (int)status, category, buf);
    if (status >= fmi2Error) (*n_error)++;
}

static void *sym(Library lib, const char *name)
{
    void *p = lib_sym(lib, name);
    if (!p) {
        fprintf(stderr, "%s not exported\n", name);
        exit(2);
    }
    return p;
}

/* The library at path with its functions, or NULL (message printed). */
static Library api_load(const char *path, Api *api)
{
    Library lib = lib_open(path);
    if (!lib) {
        fprintf(stderr, "%s: %s\n", path, lib_error());
        return NULL;
    }
    *(void **)&api->instantiate = sym(lib, "fmi2Instantiate");
    *(void **)&api->free_instance = sym(lib, "fmi2FreeInstance");
    *(void **)&api->setup = sym(lib, "fmi2SetupExperiment");
    *(void **)&api->enter_init = sym(lib, "fmi2EnterInitializationMode");
    *(void **)&api->exit_init = sym(lib, "fmi2ExitInitializationMode");
    *(void **)&api->terminate = sym(lib, "fmi2Terminate");
    *(void **)&api->reset = sym(lib, "fmi2Reset");
    *(void **)&api->get_real = sym(lib, "fmi2GetReal");
    *(void **)&api->set_real = sym(lib, "fmi2SetReal");
    *(void **)&api->do_step = sym(lib, "fmi2DoStep");
    *(void **)&api->get_state = sym(lib, "fmi2GetFMUstate");
    *(void **)&api->set_state = sym(lib, "fmi2SetFMUstate");
    *(void **)&api->free_state = sym(lib, "fmi2FreeFMUstate");
    *(void **)&api->state_size = sym(lib, "fmi2SerializedFMUstateSize");
    *(void **)&api->serialize = sym(lib, "fmi2SerializeFMUstate");
    *(void **)&api->deserialize = sym(lib, "fmi2DeSerializeFMUstate");
    *(void **)&api->set_string = sym(lib, "fmi2SetString");
    return lib;
}

static int ok(fmi2Status st, const char *what)
{
    if (st == fmi2OK) return 1;
    printf("FAIL: %s returned %d\n", what, (int)st);
    return 0;
}

/* A comma-separated list of value references into vr (at most MAX_VARS); their number. */
static size_t parse_vrs(char *list, fmi2ValueReference *vr)
{
    size_t n = 0;
    for (char *tok = strtok(list, ","); tok && n < MAX_VARS; tok = strtok(NULL, ","))
        vr[n++] = (fmi2ValueReference)strtoul(tok, NULL, 10);
    return n;
}

/* The --csv output of the masters: time, then the values, as %.17g (exact round trip). */
static FILE *csv_open(const char *path, const char *prog)
{
    FILE *f = path ? fopen(path, "w") : NULL;
    if (path && !f) fprintf(stderr, "%s: cannot write %s\n", prog, path);
    return f;
}

static void csv_row(FILE *f, double t, const double *y, size_t n)
{
    if (!f) return;
    fprintf(f, "%.17g", t);
    for (size_t j = 0; j < n; j++) fprintf(f, ",%.17g", y[j]);
    fputc('\n', f);
}

/* 1 if the file (or none) was written completely. */
static int csv_close(FILE *f, const char *path)
{
    if (!f || fclose(f) == 0) return 1;
    printf("FAIL: writing %s\n", path);
    return 0;
}

#endif
