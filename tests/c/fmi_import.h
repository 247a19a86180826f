/* The FMI 2.0 importer side shared by the test masters (fmu_driver.c, rig_loop.c): an FMU
 * binary's fmi2* functions, a logger that prints every message and counts the errors, and
 * small helpers (loading, value references and CSV in fmi_common.h).
 * Static functions: each master is one translation unit. */
#ifndef FMI_IMPORT_H
#define FMI_IMPORT_H

#include "format.h"
#include "fmi_common.h"
#include "fmi2Functions.h"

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
    FORMAT_VARARGS(buf, message);
    printf("   [log %s %d %s] %s\n", instanceName, (int)status, category, buf);
    if (status >= fmi2Error) (*n_error)++;
}

/* The library at path with its functions, or NULL (message printed). */
static Library api_load(const char *path, Api *api)
{
    Library lib = lib_load(path);
    if (!lib) return NULL;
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

static int ok(fmi2Status st, const char *what) { return status_ok((int)st, what); }

#endif
