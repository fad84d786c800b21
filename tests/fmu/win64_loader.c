/* A minimal FMI 2.0 co-simulation importer for Windows (built with mingw-w64,
 * run under wine by tests/fmu/win64_smoke.py): loads binaries/win64/cranetwin_fmu.dll
 * from an extracted FMU, instantiates it, holds main_command at 0.6 for STEPS
 * steps of H seconds and prints the outputs asked for, one `name=value` per
 * line (%.17g: the double's bits), then `done`.
 *
 * usage: win64_loader DLL RESOURCE_URI GUID STEPS H CMD_VR NAME=VR...
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <windows.h>

typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Boolean;
typedef int fmi2Status;
typedef struct {
    void (*logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} fmi2CallbackFunctions;

static void logger(void *env, const char *name, fmi2Status status, const char *category,
                   const char *message, ...) {
    (void)env;
    fprintf(stderr, "[%s %d %s] %s\n", name, status, category, message);
}

static void *sym(HMODULE lib, const char *name) {
    void *p = (void *)GetProcAddress(lib, name);
    if (!p) {
        printf("FAIL: %s not exported\n", name);
        exit(1);
    }
    return p;
}

#define CHECK(call, what)                                  \
    do {                                                   \
        fmi2Status s_ = (call);                            \
        if (s_ != 0) {                                     \
            printf("FAIL: %s returned %d\n", what, s_);    \
            return 1;                                      \
        }                                                  \
    } while (0)

int main(int argc, char **argv) {
    if (argc < 8) {
        printf("usage: %s DLL RESOURCE_URI GUID STEPS H CMD_VR NAME=VR...\n", argv[0]);
        return 2;
    }
    HMODULE lib = LoadLibraryA(argv[1]);
    if (!lib) {
        printf("FAIL: LoadLibrary %s: error %lu\n", argv[1], GetLastError());
        return 1;
    }
    const char *(*getVersion)(void) = sym(lib, "fmi2GetVersion");
    const char *(*getTypesPlatform)(void) = sym(lib, "fmi2GetTypesPlatform");
    fmi2Component (*instantiate)(const char *, int, const char *, const char *,
                                 const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean) =
        sym(lib, "fmi2Instantiate");
    fmi2Status (*setup)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real) =
        sym(lib, "fmi2SetupExperiment");
    fmi2Status (*enterInit)(fmi2Component) = sym(lib, "fmi2EnterInitializationMode");
    fmi2Status (*exitInit)(fmi2Component) = sym(lib, "fmi2ExitInitializationMode");
    fmi2Status (*setReal)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Real *) =
        sym(lib, "fmi2SetReal");
    fmi2Status (*getReal)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *) =
        sym(lib, "fmi2GetReal");
    fmi2Status (*doStep)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) = sym(lib, "fmi2DoStep");
    fmi2Status (*terminate)(fmi2Component) = sym(lib, "fmi2Terminate");
    void (*freeInstance)(fmi2Component) = sym(lib, "fmi2FreeInstance");

    printf("version=%s platform=%s\n", getVersion(), getTypesPlatform());
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = instantiate("win64", 1, argv[3], argv[2], &cb, 0, 0);
    if (!c) {
        printf("FAIL: fmi2Instantiate returned NULL\n");
        return 1;
    }
    int steps = atoi(argv[4]);
    double h = atof(argv[5]);
    fmi2ValueReference cmd = (fmi2ValueReference)strtoul(argv[6], NULL, 10);
    CHECK(setup(c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment");
    CHECK(enterInit(c), "fmi2EnterInitializationMode");
    CHECK(exitInit(c), "fmi2ExitInitializationMode");
    double u = 0.6;
    for (int k = 0; k < steps; k++) {
        CHECK(setReal(c, &cmd, 1, &u), "fmi2SetReal");
        CHECK(doStep(c, k * h, h, 1), "fmi2DoStep");
    }
    for (int i = 7; i < argc; i++) {
        char *eq = strchr(argv[i], '=');
        if (!eq) continue;
        fmi2ValueReference vr = (fmi2ValueReference)strtoul(eq + 1, NULL, 10);
        double v = 0.0;
        CHECK(getReal(c, &vr, 1, &v), "fmi2GetReal");
        printf("%.*s=%.17g\n", (int)(eq - argv[i]), argv[i], v);
    }
    CHECK(terminate(c), "fmi2Terminate");
    freeInstance(c);
    printf("done\n");
    return 0;
}
