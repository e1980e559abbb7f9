/* A minimal FMI 2.0 co-simulation host that is not Python (tests/gptc_fmi/test_native_host.py,
   tests/native_fmu/test_win64.py, the win64 check of gptc build --win64).

   It loads each FMU's binary with dlopen(RTLD_NOW | RTLD_LOCAL), as FMI Library, the FMU
   Compliance Checker and OMSimulator do (on Windows: binaries/win64/<id>.dll with LoadLibraryA
   and GetProcAddress; host_load.h), and runs ROUNDS rounds in one process (it cross-builds for
   win64 with native_fmu/cross.py): instantiate every FMU, set the -i/-d start values, set up,
   initialise, take STEPS steps of 1 ms, terminate, free.  Every message an FMU logs goes to
   stderr as one line "[STATUS] instance: category: message".

   native_host [-r ROUNDS] [-s STEPS] [-i VR=INT]... [-d VR=REAL]... [-e init|instantiate]
               [-k VR=GAIN... -u VR] [-o VR]... EXTRACTED_DIR:MODEL_IDENTIFIER:GUID...

   -e init         the first round must fail at fmi2ExitInitializationMode with fmi2Error (the
                   instance is then freed without fmi2Terminate); later rounds run without the
                   -i/-d values and must succeed.
   -e instantiate  fmi2Instantiate must return NULL in every round.
   -k VR=GAIN, -u VR  a linear state feedback computed here: before every step the Real input
                   -u VR of each FMU is set to -(sum of GAIN * the Real output VR).
   -o VR           after the last step of each round print "ID VR %.17g" for the Real VR of
                   each FMU.
   DIR:ID:GUID is split at its last two colons (DIR may start with a drive letter).
   Exit status 0 when everything went as expected ("ok" on stdout). */

#define _GNU_SOURCE
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "host_load.h"

typedef void *Component;
typedef int Status; /* fmi2OK 0, Warning 1, Discard 2, Error 3, Fatal 4 */
typedef struct {
    void (*logger)(void *, const char *, Status, const char *, const char *, ...);
    void *(*allocate)(size_t, size_t);
    void (*release)(void *);
    void *step_finished;
    void *environment;
} Callbacks;

static const char *LABEL[] = {"OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING"};

static const char *label(Status s) { return s >= 0 && s <= 5 ? LABEL[s] : "?"; }

static void logger(void *env, const char *name, Status s, const char *category,
                   const char *message, ...)
{
    va_list ap;
    (void)env;
    fprintf(stderr, "[%s] %s: %s: ", label(s), name ? name : "?", category ? category : "");
    va_start(ap, message);
    vfprintf(stderr, message, ap);
    va_end(ap);
    fputc('\n', stderr);
}

typedef struct {
    const char *dir, *id, *guid;
    char uri[4200];
    void *lib;
    Component (*instantiate)(const char *, int, const char *, const char *, const Callbacks *,
                             int, int);
    Status (*setup)(Component, int, double, double, int, double);
    Status (*enter)(Component);
    Status (*exit_init)(Component);
    Status (*get_real)(Component, const unsigned *, size_t, double *);
    Status (*set_real)(Component, const unsigned *, size_t, const double *);
    Status (*set_integer)(Component, const unsigned *, size_t, const int *);
    Status (*do_step)(Component, double, double, int);
    Status (*terminate)(Component);
    void (*free_instance)(Component);
    Component c;
} Fmu;

#define MAX_SETS 32
static unsigned int_vr[MAX_SETS], real_vr[MAX_SETS];
static int int_value[MAX_SETS], n_int, n_real;
static double real_value[MAX_SETS];
static unsigned gain_vr[MAX_SETS], out_vr[MAX_SETS], u_vr;
static double gain[MAX_SETS];
static int n_gain, n_out, has_u;

static int load(Fmu *f, char *spec)
{
    if (!split_spec(spec, &f->dir, &f->id, &f->guid)) {
        fprintf(stderr, "bad FMU spec (DIR:ID:GUID)\n");
        return 0;
    }
    if (!(f->lib = open_binary(f->dir, f->id, f->uri, sizeof f->uri)))
        return 0;
#define SYM(field, name)                                                                        \
    if (!(*(void **)&f->field = binary_symbol(f->lib, name))) {                                 \
        fprintf(stderr, "%s: no %s\n", f->id, name);                                           \
        return 0;                                                                              \
    }
    SYM(instantiate, "fmi2Instantiate") SYM(setup, "fmi2SetupExperiment")
    SYM(enter, "fmi2EnterInitializationMode") SYM(exit_init, "fmi2ExitInitializationMode")
    SYM(get_real, "fmi2GetReal") SYM(set_real, "fmi2SetReal")
    SYM(set_integer, "fmi2SetInteger") SYM(do_step, "fmi2DoStep")
    SYM(terminate, "fmi2Terminate") SYM(free_instance, "fmi2FreeInstance")
    return 1;
}

/* Set the input -u of f to -(sum of the gains * the outputs -k); the status of the calls. */
static Status feedback(Fmu *f)
{
    double y[MAX_SETS], u = 0.0;
    Status s = f->get_real(f->c, gain_vr, (size_t)n_gain, y);
    if (s > 1)
        return s;
    for (int j = 0; j < n_gain; j++)
        u -= gain[j] * y[j];
    return f->set_real(f->c, &u_vr, 1, &u);
}

int main(int argc, char **argv)
{
    int rounds = 2, steps = 20, opt;
    const char *expect = "";
    Callbacks cb = {logger, calloc, free, NULL, NULL};

    while ((opt = getopt(argc, argv, "r:s:i:d:e:k:u:o:")) != -1) {
        char *eq = optarg ? strchr(optarg, '=') : NULL;
        switch (opt) {
        case 'r': rounds = atoi(optarg); break;
        case 's': steps = atoi(optarg); break;
        case 'i':
            if (!eq || n_int == MAX_SETS) return 2;
            int_vr[n_int] = (unsigned)strtoul(optarg, NULL, 10);
            int_value[n_int++] = atoi(eq + 1);
            break;
        case 'd':
            if (!eq || n_real == MAX_SETS) return 2;
            real_vr[n_real] = (unsigned)strtoul(optarg, NULL, 10);
            real_value[n_real++] = strtod(eq + 1, NULL);
            break;
        case 'e': expect = optarg; break;
        case 'k':
            if (!eq || n_gain == MAX_SETS) return 2;
            gain_vr[n_gain] = (unsigned)strtoul(optarg, NULL, 10);
            gain[n_gain++] = strtod(eq + 1, NULL);
            break;
        case 'u': u_vr = (unsigned)strtoul(optarg, NULL, 10), has_u = 1; break;
        case 'o':
            if (n_out == MAX_SETS) return 2;
            out_vr[n_out++] = (unsigned)strtoul(optarg, NULL, 10);
            break;
        default: return 2;
        }
    }
    int n = argc - optind;
    if (n < 1 || (n_gain > 0) != has_u) {
        fprintf(stderr, "usage: native_host [-r R] [-s N] [-i VR=INT] [-d VR=REAL] "
                        "[-e init|instantiate] [-k VR=GAIN... -u VR] [-o VR]... "
                        "DIR:ID:GUID...\n");
        return 2;
    }
    Fmu *fmus = calloc((size_t)n, sizeof *fmus);
    for (int k = 0; k < n; k++)
        if (!load(&fmus[k], argv[optind + k]))
            return 3;

    for (int round = 1; round <= rounds; round++) {
        int sets = strcmp(expect, "init") != 0 || round == 1;
        int fail_init = strcmp(expect, "init") == 0 && round == 1;
        for (int k = 0; k < n; k++) {
            Fmu *f = &fmus[k];
            f->c = f->instantiate(f->id, 1 /* fmi2CoSimulation */, f->guid, f->uri, &cb, 0, 0);
            if (strcmp(expect, "instantiate") == 0) {
                if (f->c) {
                    fprintf(stderr, "%s: fmi2Instantiate succeeded (round %d)\n", f->id, round);
                    return 4;
                }
                continue;
            }
            if (!f->c) {
                fprintf(stderr, "%s: fmi2Instantiate returned NULL (round %d)\n", f->id, round);
                return 4;
            }
        }
        if (strcmp(expect, "instantiate") == 0)
            continue;
        for (int k = 0; k < n; k++) {
            Fmu *f = &fmus[k];
            int ok = 1;
#define RUN(call, what)                                                                         \
    do {                                                                                       \
        Status s_ = (call);                                                                    \
        if (s_ > 1) {                                                                          \
            fprintf(stderr, "%s: %s returned %s (round %d)\n", f->id, what, label(s_), round); \
            ok = 0;                                                                            \
        }                                                                                      \
    } while (0)
            if (sets && n_int)
                RUN(f->set_integer(f->c, int_vr, (size_t)n_int, int_value), "fmi2SetInteger");
            if (sets && n_real)
                RUN(f->set_real(f->c, real_vr, (size_t)n_real, real_value), "fmi2SetReal");
            if (ok)
                RUN(f->setup(f->c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment");
            if (ok)
                RUN(f->enter(f->c), "fmi2EnterInitializationMode");
            if (ok && fail_init) {
                Status s = f->exit_init(f->c);
                printf("%s: fmi2ExitInitializationMode returned %s\n", f->id, label(s));
                if (s != 3)
                    return 5;
                f->free_instance(f->c); /* after an Error only fmi2FreeInstance */
                f->c = NULL;
                continue;
            }
            if (ok)
                RUN(f->exit_init(f->c), "fmi2ExitInitializationMode");
            if (!ok)
                return 5;
        }
        for (int i = 0; i < steps; i++)
            for (int k = 0; k < n; k++) {
                Status s = fmus[k].c && has_u ? feedback(&fmus[k]) : 0;
                if (s > 1) {
                    fprintf(stderr, "%s: the feedback returned %s at step %d (round %d)\n",
                            fmus[k].id, label(s), i, round);
                    return 6;
                }
                s = fmus[k].c ? fmus[k].do_step(fmus[k].c, i * 1e-3, 1e-3, 1) : 0;
                if (s > 1) {
                    fprintf(stderr, "%s: fmi2DoStep returned %s at step %d (round %d)\n",
                            fmus[k].id, label(s), i, round);
                    return 6;
                }
            }
        for (int k = 0; k < n; k++) {
            Fmu *f = &fmus[k];
            double y[MAX_SETS];
            if (!f->c)
                continue;
            if (n_out && f->get_real(f->c, out_vr, (size_t)n_out, y) > 1) {
                fprintf(stderr, "%s: fmi2GetReal failed (round %d)\n", f->id, round);
                return 7;
            }
            for (int j = 0; j < n_out; j++)
                printf("%s %u %.17g\n", f->id, out_vr[j], y[j]);
            if (f->terminate(f->c) > 1) {
                fprintf(stderr, "%s: fmi2Terminate failed (round %d)\n", f->id, round);
                return 7;
            }
            f->free_instance(f->c);
            f->c = NULL;
        }
        printf("round %d done\n", round);
    }
    free(fmus);
    printf("ok\n");
    return 0;
}
