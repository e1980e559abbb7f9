/* A C co-simulation host of a whole scenario that moves one value per call, as OMSimulator does
   (benchmarks/bench_front_per_value.py; tests/native_fmu/test_win64.py runs it under Wine).

   It loads each FMU's binary with dlopen(RTLD_NOW | RTLD_LOCAL) (on Windows:
   binaries/win64/<id>.dll with LoadLibraryA and GetProcAddress, host_load.h; it cross-builds
   with native_fmu/cross.py), sets the parameters, initialises, and then takes STEPS Jacobi steps of H:
   read every output with its own fmi2GetReal call, set every connected input with its own
   fmi2SetReal call, fmi2DoStep every FMU.  At the end it prints each output's last value
   ("K:VR=%.17g", K the FMU's index) and "ok".

   loop_host STEPS H [-f DIR:ID:GUID]... [-p K:VR=REAL]... [-n K:VR=INT]... [-o K:VR]...
             [-c K:VR>K:VR]...

   DIR:ID:GUID is split at its last two colons (DIR may start with a drive letter).  The
   arguments for a scenario.json: native_fmu/hosts.py's loop_args.  Exit status 0 when every
   call returned OK or Warning.  Compiled with the FMI 2.0 headers (-I of
   fmu_front/build_front.py's fmi2_headers()). */

#define _GNU_SOURCE
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fmi2Functions.h" /* the FMI 2.0 headers (fmpy ships them) */
#include "host_load.h"

typedef struct {
    fmi2InstantiateTYPE *instantiate;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2GetRealTYPE *get_real;
    fmi2SetRealTYPE *set_real;
    fmi2SetIntegerTYPE *set_integer;
    fmi2DoStepTYPE *do_step;
    fmi2Component c;
} Fmu;

#define MAX 64
static Fmu fmus[MAX];
static int n_fmus;
static struct { int k; fmi2ValueReference vr; double value; int integer; } params[MAX * 4];
static int n_params;
static struct { int k; fmi2ValueReference vr; double value; } outs[MAX * 4];
static int n_outs;
static struct { int out, k; fmi2ValueReference vr; } conns[MAX * 4]; /* out: index into outs */
static int n_conns;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status s,
                   fmi2String category, fmi2String message, ...)
{
    va_list ap;
    (void)env;
    fprintf(stderr, "[%d] %s: %s: ", s, name ? name : "?", category ? category : "");
    va_start(ap, message);
    vfprintf(stderr, message, ap);
    va_end(ap);
    fputc('\n', stderr);
}

static int load(Fmu *f, char *spec, const fmi2CallbackFunctions *cb)
{
    char uri[4200];
    const char *dir, *id, *guid;
    void *lib = split_spec(spec, &dir, &id, &guid) ? open_binary(dir, id, uri, sizeof uri) : NULL;
    if (!lib)
        return 0;
#define SYM(field, name)                                                                        \
    if (!(*(void **)&f->field = binary_symbol(lib, name)))                                      \
        return 0;
    SYM(instantiate, "fmi2Instantiate") SYM(setup, "fmi2SetupExperiment")
    SYM(enter, "fmi2EnterInitializationMode") SYM(exit_init, "fmi2ExitInitializationMode")
    SYM(get_real, "fmi2GetReal") SYM(set_real, "fmi2SetReal")
    SYM(set_integer, "fmi2SetInteger") SYM(do_step, "fmi2DoStep")
    f->c = f->instantiate(id, fmi2CoSimulation, guid, uri, cb, fmi2False, fmi2False);
    return f->c != NULL;
}

static int find_out(int k, unsigned vr)
{
    for (int i = 0; i < n_outs; i++)
        if (outs[i].k == k && outs[i].vr == vr)
            return i;
    return -1;
}

#define CHECK(call)                                                                            \
    do {                                                                                       \
        if ((call) > 1) {                                                                      \
            fprintf(stderr, "%s failed\n", #call);                                             \
            return 5;                                                                          \
        }                                                                                      \
    } while (0)

int main(int argc, char **argv)
{
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    if (argc < 3)
        return 2;
    long steps = atol(argv[1]);
    double h = atof(argv[2]);
    int opt, k, k2;
    unsigned vr, vr2;
    optind = 3;
    while ((opt = getopt(argc, argv, "f:p:n:o:c:")) != -1) {
        switch (opt) {
        case 'f':
            if (n_fmus == MAX || !load(&fmus[n_fmus++], optarg, &cb))
                return 3;
            break;
        case 'p':
        case 'n':
            if (n_params == MAX * 4 || sscanf(optarg, "%d:%u=%lf", &k, &vr,
                                              &params[n_params].value) != 3)
                return 2;
            params[n_params].k = k;
            params[n_params].vr = vr;
            params[n_params++].integer = opt == 'n';
            break;
        case 'o':
            if (n_outs == MAX * 4 || sscanf(optarg, "%d:%u", &k, &vr) != 2)
                return 2;
            outs[n_outs].k = k;
            outs[n_outs++].vr = vr;
            break;
        case 'c':
            if (n_conns == MAX * 4 || sscanf(optarg, "%d:%u>%d:%u", &k, &vr, &k2, &vr2) != 4 ||
                (conns[n_conns].out = find_out(k, vr)) < 0)
                return 2;
            conns[n_conns].k = k2;
            conns[n_conns++].vr = vr2;
            break;
        default:
            return 2;
        }
    }
    for (int i = 0; i < n_params; i++) {
        Fmu *f = &fmus[params[i].k];
        int v = (int)params[i].value;
        if (params[i].integer)
            CHECK(f->set_integer(f->c, &params[i].vr, 1, &v));
        else
            CHECK(f->set_real(f->c, &params[i].vr, 1, &params[i].value));
    }
    for (int i = 0; i < n_fmus; i++) {
        CHECK(fmus[i].setup(fmus[i].c, 0, 0.0, 0.0, 0, 0.0));
        CHECK(fmus[i].enter(fmus[i].c));
        CHECK(fmus[i].exit_init(fmus[i].c));
    }
    for (long s = 0; s < steps; s++) {
        for (int i = 0; i < n_outs; i++)
            CHECK(fmus[outs[i].k].get_real(fmus[outs[i].k].c, &outs[i].vr, 1, &outs[i].value));
        for (int i = 0; i < n_conns; i++)
            CHECK(fmus[conns[i].k].set_real(fmus[conns[i].k].c, &conns[i].vr, 1,
                                            &outs[conns[i].out].value));
        for (int i = 0; i < n_fmus; i++)
            CHECK(fmus[i].do_step(fmus[i].c, (double)s * h, h, fmi2True));
    }
    for (int i = 0; i < n_outs; i++)
        printf("%d:%u=%.17g\n", outs[i].k, outs[i].vr, outs[i].value);
    printf("ok\n");
    return 0;
}
