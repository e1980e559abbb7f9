/* fmu_front.c: the front library of the project's pythonfmu FMUs (linux64).

   pythonfmu 0.7's binary (libpythonfmu-export.so) runs the FMU's Python script in an embedded
   interpreter but leaves the Py* symbols unresolved: a host process that is not Python cannot
   load it.  master/build.py keeps that library inside the FMU as
   binaries/linux64/libpythonfmu-export.so (FRONT_INNER_LIBRARY) and puts this library in its
   place as binaries/linux64/<modelIdentifier>.so.  It exports the same fmi2* functions and

   - on the first fmi2Instantiate makes the interpreter's symbols globally visible: nothing to do
     when Python is already in the process (dlsym(RTLD_DEFAULT, "Py_IsInitialized") finds it: a
     Python host such as fmpy); otherwise it dlopens the shared libpython recorded at build time
     in resources/libpython.txt (the path, then the soname; the environment variable
     GPTC_LIBPYTHON overrides both) with RTLD_NOW | RTLD_GLOBAL and sets the Python home to that
     interpreter's prefix, so that the embedded interpreter uses the standard library of that
     libpython whatever `python3` is on PATH.  Then it dlopens pythonfmu's library from its own
     folder with RTLD_NOW | RTLD_LOCAL (and never unloads it: pythonfmu does not survive that);
   - instantiates pythonfmu with logging always on, with its own logger, and forwards each
     message to the host's logger as a "%s" argument (a '%' in a message is text, not a format),
     Warning and worse always, OK (debug) messages only when the host enabled logging
     (fmi2Instantiate's loggingOn, fmi2SetDebugLogging, which it handles itself);
   - returns, for every call, the worse of pythonfmu's status and the worst status logged during
     the call: the project's blocks report their errors by logging them with status Error, and
     pythonfmu's fmi2ExitInitializationMode returns OK whatever the Python code did.

   Compiled by fmu_front/build_front.py (gcc -shared -fPIC -fvisibility=hidden -Wl,-Bsymbolic),
   against the standard FMI 2.0 headers. */

#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <limits.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <wchar.h>

#include "fmi2Functions.h"

#ifndef FRONT_INNER_LIBRARY
#define FRONT_INNER_LIBRARY "libpythonfmu-export.so"
#endif
#define FRONT_RECORD "libpython.txt"        /* in the FMU's resources folder */
#define FRONT_ENV_LIBPYTHON "GPTC_LIBPYTHON" /* overrides the recorded libpython */
#define FRONT_MESSAGE 4096

/* -- pythonfmu's functions, resolved once per process ------------------------------------- */

#define INNER_FUNCTIONS(X)                                                                      \
    X(Instantiate) X(FreeInstance) X(SetupExperiment) X(EnterInitializationMode)                \
    X(ExitInitializationMode) X(Terminate) X(Reset) X(GetReal) X(GetInteger) X(GetBoolean)      \
    X(GetString) X(SetReal) X(SetInteger) X(SetBoolean) X(SetString) X(GetFMUstate)             \
    X(SetFMUstate) X(FreeFMUstate) X(SerializedFMUstateSize) X(SerializeFMUstate)               \
    X(DeSerializeFMUstate) X(GetDirectionalDerivative) X(SetRealInputDerivatives)               \
    X(GetRealOutputDerivatives) X(DoStep) X(CancelStep) X(GetStatus) X(GetRealStatus)           \
    X(GetIntegerStatus) X(GetBooleanStatus) X(GetStringStatus)

#define DECLARE(name) fmi2##name##TYPE *name;
static struct { INNER_FUNCTIONS(DECLARE) } inner;
#undef DECLARE

static pthread_mutex_t init_lock = PTHREAD_MUTEX_INITIALIZER;
static int inner_ready; /* set once, under init_lock */
static const char anchor = 0; /* an address inside this library, for dladdr */

/* -- one instance ---------------------------------------------------------------------------- */

typedef struct {
    fmi2Component inner;        /* pythonfmu's instance */
    fmi2CallbackFunctions host; /* the host's callbacks (copied) */
    fmi2CallbackFunctions mine; /* given to pythonfmu: our logger, componentEnvironment = us */
    char *name;
    int logging_on;             /* the host's debug logging switch */
    size_t n_categories;        /* 0: every category */
    char **categories;
    fmi2Status worst;           /* worst status logged during the current call */
} Front;

static int wants_debug(const Front *f, const char *category)
{
    if (!f->logging_on)
        return 0;
    if (f->n_categories == 0)
        return 1;
    for (size_t i = 0; i < f->n_categories; i++)
        if (strcmp(f->categories[i], "logAll") == 0 ||
            (category && strcmp(f->categories[i], category) == 0))
            return 1;
    return 0;
}

/* pythonfmu calls this with the message as the format string and no arguments. */
static void front_logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                         fmi2String category, fmi2String message, ...)
{
    Front *f = (Front *)env;
    (void)name;
    if (f == NULL)
        return;
    if (status > f->worst && status <= fmi2Fatal)
        f->worst = status;
    if (f->host.logger == NULL || (status == fmi2OK && !wants_debug(f, category)))
        return;
    f->host.logger(f->host.componentEnvironment, f->name, status, category ? category : "", "%s",
                   message ? message : "");
}

static void host_log(const fmi2CallbackFunctions *cb, fmi2String name, fmi2Status status,
                     const char *message)
{
    if (cb != NULL && cb->logger != NULL)
        cb->logger(cb->componentEnvironment, name ? name : "", status,
                   status == fmi2Error ? "logStatusError" : "logStatusFatal", "%s", message);
}

static fmi2Status worse(fmi2Status a, fmi2Status b) { return a > b ? a : b; }

/* Every forwarded call: reset the worst logged status, call pythonfmu, return the worse. */
#define FORWARD(c, name, ...)                                                                   \
    do {                                                                                       \
        Front *f_ = (Front *)(c);                                                              \
        if (f_ == NULL || f_->inner == NULL)                                                   \
            return fmi2Error;                                                                  \
        f_->worst = fmi2OK;                                                                    \
        fmi2Status s_ = inner.name(f_->inner, __VA_ARGS__);                                    \
        return worse(s_, f_->worst);                                                           \
    } while (0)

#define FORWARD0(c, name)                                                                      \
    do {                                                                                       \
        Front *f_ = (Front *)(c);                                                              \
        if (f_ == NULL || f_->inner == NULL)                                                   \
            return fmi2Error;                                                                  \
        f_->worst = fmi2OK;                                                                    \
        fmi2Status s_ = inner.name(f_->inner);                                                 \
        return worse(s_, f_->worst);                                                           \
    } while (0)

/* -- small string helpers ------------------------------------------------------------------- */

__attribute__((format(printf, 3, 4)))
static void append(char *buf, size_t n, const char *fmt, ...)
{
    size_t used = strlen(buf);
    if (used + 1 >= n)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf + used, n - used, fmt, ap);
    va_end(ap);
}

static int is_file(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

static void parent_dir(char *path) /* "/a/b/c" -> "/a/b"; "/a" -> "/" */
{
    char *slash = strrchr(path, '/');
    if (slash == NULL)
        strcpy(path, ".");
    else if (slash == path)
        path[1] = '\0';
    else
        *slash = '\0';
}

static int hexval(int ch)
{
    if (ch >= '0' && ch <= '9') return ch - '0';
    if (ch >= 'a' && ch <= 'f') return ch - 'a' + 10;
    if (ch >= 'A' && ch <= 'F') return ch - 'A' + 10;
    return -1;
}

/* file:///p, file://localhost/p, file:/p -> /p with %XX decoded; 0 if not a file URI. */
static int uri_to_path(const char *uri, char *out, size_t n)
{
    const char *p;
    if (uri == NULL || strncmp(uri, "file:", 5) != 0)
        return 0;
    p = uri + 5;
    if (strncmp(p, "//", 2) == 0) {
        p += 2;
        if (strncmp(p, "localhost", 9) == 0)
            p += 9;
        if (*p != '/')
            return 0; /* another host */
    }
    size_t k = 0;
    for (; *p && k + 1 < n; p++) {
        if (p[0] == '%' && hexval(p[1]) >= 0 && hexval(p[2]) >= 0) {
            out[k++] = (char)(hexval(p[1]) * 16 + hexval(p[2]));
            p += 2;
        } else {
            out[k++] = *p;
        }
    }
    out[k] = '\0';
    while (k > 1 && out[k - 1] == '/')
        out[--k] = '\0';
    return k > 0;
}

/* This library's folder (binaries/linux64), from dladdr on an address inside it. */
static int own_dir(char *out, size_t n)
{
    Dl_info info;
    if (dladdr(&anchor, &info) == 0 || info.dli_fname == NULL)
        return 0;
    snprintf(out, n, "%s", info.dli_fname);
    parent_dir(out);
    return 1;
}

/* -- the record of the Python the FMU was built with ----------------------------------------- */

typedef struct {
    char version[32];       /* "3.11" */
    char libpython[PATH_MAX];
    char soname[256];
    char home[PATH_MAX];
    char file[PATH_MAX];    /* where it was read (or looked for) */
    int error;              /* errno of a failed read */
} Record;

/* resources/libpython.txt: from the resource URI the host passed, else from this library's own
   place in the FMU (binaries/linux64/../../resources). */
static int read_record(const char *resource_uri, Record *r)
{
    char dir[PATH_MAX];
    memset(r, 0, sizeof *r);
    if (uri_to_path(resource_uri, dir, sizeof dir)) {
        snprintf(r->file, sizeof r->file, "%.*s/%s", PATH_MAX - 32, dir, FRONT_RECORD);
    }
    if (!is_file(r->file) && own_dir(dir, sizeof dir)) {
        char probe[PATH_MAX];
        parent_dir(dir);
        parent_dir(dir);
        snprintf(probe, sizeof probe, "%.*s/resources/%s", PATH_MAX - 48, dir, FRONT_RECORD);
        if (is_file(probe) || !r->file[0])
            snprintf(r->file, sizeof r->file, "%s", probe);
    }
    FILE *fp = r->file[0] ? fopen(r->file, "r") : NULL;
    if (fp == NULL) {
        r->error = r->file[0] ? errno : ENOENT;
        return 0;
    }
    char line[PATH_MAX + 64];
    while (fgets(line, sizeof line, fp)) {
        line[strcspn(line, "\r\n")] = '\0';
        char *eq = strchr(line, '=');
        if (line[0] == '#' || eq == NULL)
            continue;
        *eq = '\0';
        const char *value = eq + 1;
        if (strcmp(line, "version") == 0)
            snprintf(r->version, sizeof r->version, "%s", value);
        else if (strcmp(line, "libpython") == 0)
            snprintf(r->libpython, sizeof r->libpython, "%s", value);
        else if (strcmp(line, "soname") == 0)
            snprintf(r->soname, sizeof r->soname, "%s", value);
        else if (strcmp(line, "home") == 0)
            snprintf(r->home, sizeof r->home, "%s", value);
    }
    fclose(fp);
    return 1;
}

/* -- making Python available ----------------------------------------------------------------- */

/* The installation prefix of the libpython (or python executable) at `path`: the recorded home
   when it is the recorded library, else the nearest ancestor folder holding
   lib/python<version>/os.py (Debian: /usr for /usr/lib/x86_64-linux-gnu/libpython3.11.so.1.0). */
static int python_home_for(const char *path, const Record *r, char *home, size_t n)
{
    char real[PATH_MAX], recorded[PATH_MAX];
    if (path == NULL || realpath(path, real) == NULL)
        return 0;
    if (r->home[0] && r->libpython[0] && realpath(r->libpython, recorded) != NULL &&
        strcmp(real, recorded) == 0) {
        snprintf(home, n, "%s", r->home);
        return 1;
    }
    if (!r->version[0])
        return 0;
    char dir[PATH_MAX], probe[PATH_MAX + 64];
    snprintf(dir, sizeof dir, "%s", real);
    do {
        parent_dir(dir);
        snprintf(probe, sizeof probe, "%s/lib/python%s/os.py", strcmp(dir, "/") ? dir : "",
                 r->version);
        if (is_file(probe)) {
            snprintf(home, n, "%s", dir);
            return 1;
        }
    } while (strcmp(dir, "/") != 0 && strcmp(dir, ".") != 0);
    return 0;
}

/* Before pythonfmu initialises the interpreter: its home, unless PYTHONHOME says otherwise.
   Without it an embedded interpreter derives its prefix from `python3` found on PATH (Python
   3.11's getpath: program name "python3", no argv[0]), i.e. possibly another installation's
   standard library. */
static void set_python_home(void *lib, const char *lib_path, const Record *r)
{
    int (*is_initialized)(void) = (int (*)(void))dlsym(lib, "Py_IsInitialized");
    void (*set_home)(const wchar_t *) = (void (*)(const wchar_t *))dlsym(lib, "Py_SetPythonHome");
    wchar_t *(*decode)(const char *, size_t *) =
        (wchar_t * (*)(const char *, size_t *)) dlsym(lib, "Py_DecodeLocale");
    const char *env = getenv("PYTHONHOME");
    static char home[PATH_MAX];
    static wchar_t whome[PATH_MAX];

    if ((env && *env) || is_initialized == NULL || is_initialized())
        return;
    if (!python_home_for(lib_path, r, home, sizeof home))
        return;
    if (set_home == NULL) { /* a Python without the legacy call: the environment variable */
        setenv("PYTHONHOME", home, 0);
        return;
    }
    wchar_t *w = decode ? decode(home, NULL) : NULL; /* kept for the life of the process */
    if (w == NULL) {
        if (mbstowcs(whome, home, PATH_MAX) == (size_t)-1)
            return;
        whome[PATH_MAX - 1] = L'\0';
        w = whome;
    }
    set_home(w);
}

/* Python's symbols globally visible, or a one-line error in msg. */
static int ensure_python(const char *resource_uri, char *msg, size_t n)
{
    Record r;
    int have_record = read_record(resource_uri, &r);
    void *present = dlsym(RTLD_DEFAULT, "Py_IsInitialized");

    if (present != NULL) { /* a Python host, or libpython preloaded */
        Dl_info info;
        const char *(*version)(void) = (const char *(*)(void))dlsym(RTLD_DEFAULT, "Py_GetVersion");
        size_t lv = strlen(r.version);
        if (have_record && version && lv && strncmp(version(), r.version, lv) == 0 &&
            version()[lv] == '.' && dladdr(present, &info) && info.dli_fname)
            set_python_home(RTLD_DEFAULT, info.dli_fname, &r); /* only if not initialised */
        return 1;
    }

    const char *override = getenv(FRONT_ENV_LIBPYTHON);
    const char *candidates[2] = {NULL, NULL};
    const char *labels[2] = {"", ""};
    if (override && *override) {
        candidates[0] = override;
        labels[0] = " (from " FRONT_ENV_LIBPYTHON ")";
    } else if (have_record) {
        int k = 0;
        if (r.libpython[0])
            candidates[k++] = r.libpython;
        if (r.soname[0] && strcmp(r.soname, r.libpython) != 0) {
            candidates[k] = r.soname;
            labels[k] = " (the soname, through the library search path)";
        }
    }
    msg[0] = '\0';
    append(msg, n, "cannot load libpython, the shared library of the Python %s this FMU was "
                     "built with (pythonfmu needs it in a host process that is not Python): ",
             r.version[0] ? r.version : "3");
    if (candidates[0] == NULL) {
        if (have_record)
            append(msg, n, "its record %s names no libpython", r.file);
        else
            append(msg, n, "cannot read the record of it, %s (%s)",
                   r.file[0] ? r.file : "resources/" FRONT_RECORD, strerror(r.error));
        append(msg, n, ", and %s is not set", FRONT_ENV_LIBPYTHON);
        return 0;
    }
    append(msg, n, "tried");
    for (int i = 0; i < 2 && candidates[i]; i++) {
        void *h = dlopen(candidates[i], RTLD_NOW | RTLD_GLOBAL);
        if (h != NULL) {
            Dl_info info;
            void *sym = dlsym(h, "Py_IsInitialized");
            if (sym == NULL) {
                append(msg, n, "%s '%s'%s (not a libpython: no Py_IsInitialized)",
                       i ? ";" : "", candidates[i], labels[i]);
                continue;
            }
            set_python_home(h, dladdr(sym, &info) && info.dli_fname ? info.dli_fname
                                                                    : candidates[i], &r);
            return 1; /* never dlclosed */
        }
        const char *e = dlerror();
        append(msg, n, "%s '%s'%s (%s)", i ? ";" : "", candidates[i], labels[i],
               e ? e : "unknown error");
    }
    append(msg, n, "; install that Python's shared library or set %s to a libpython%s.so path",
           FRONT_ENV_LIBPYTHON, r.version);
    return 0;
}

static int load_inner(char *msg, size_t n)
{
    char dir[PATH_MAX], path[PATH_MAX + 64];
    if (!own_dir(dir, sizeof dir)) {
        append(msg, n, "cannot find the folder of the FMU's library (dladdr failed)");
        return 0;
    }
    msg[0] = '\0';
    snprintf(path, sizeof path, "%.*s/%s", PATH_MAX - 40, dir, FRONT_INNER_LIBRARY);
    void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL); /* never dlclosed */
    if (h == NULL) {
        const char *e = dlerror();
        append(msg, n, "cannot load pythonfmu's library %s: %s", path, e ? e : "unknown error");
        return 0;
    }
#define RESOLVE(name)                                                                           \
    if ((*(void **)&inner.name = dlsym(h, "fmi2" #name)) == NULL) {                             \
        append(msg, n, "pythonfmu's library %s has no function fmi2" #name, path);             \
        return 0;                                                                              \
    }
    INNER_FUNCTIONS(RESOLVE)
#undef RESOLVE
    return 1;
}

static int ensure_ready(const char *resource_uri, char *msg, size_t n)
{
    int ok;
    pthread_mutex_lock(&init_lock);
    ok = inner_ready || (ensure_python(resource_uri, msg, n) && load_inner(msg, n));
    inner_ready = ok;
    pthread_mutex_unlock(&init_lock);
    return ok;
}

/* -- the FMI 2.0 functions --------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

static void free_front(Front *f)
{
    if (f == NULL)
        return;
    for (size_t i = 0; i < f->n_categories; i++)
        free(f->categories[i]);
    free(f->categories);
    free(f->name);
    free(f);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    char msg[FRONT_MESSAGE] = "";
    if (!ensure_ready(fmuResourceLocation, msg, sizeof msg)) {
        host_log(functions, instanceName, fmi2Error, msg);
        return NULL;
    }
    Front *f = (Front *)calloc(1, sizeof *f);
    if (f == NULL || (f->name = strdup(instanceName ? instanceName : "")) == NULL) {
        free(f);
        host_log(functions, instanceName, fmi2Error, "out of memory");
        return NULL;
    }
    if (functions != NULL)
        f->host = *functions;
    f->mine = f->host;
    f->mine.logger = front_logger;
    f->mine.componentEnvironment = f;
    f->logging_on = loggingOn == fmi2True;
    f->worst = fmi2OK;
    f->inner = inner.Instantiate(instanceName, fmuType, fmuGUID, fmuResourceLocation, &f->mine,
                                 visible, fmi2True);
    if (f->inner == NULL) { /* pythonfmu logged why, through front_logger */
        free_front(f);
        return NULL;
    }
    return f;
}

void fmi2FreeInstance(fmi2Component c)
{
    Front *f = (Front *)c;
    if (f == NULL)
        return;
    if (f->inner != NULL)
        inner.FreeInstance(f->inner); /* may still log: f stays valid until it returns */
    free_front(f);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    Front *f = (Front *)c;
    char **copy = NULL;
    if (f == NULL)
        return fmi2Error;
    if (nCategories > 0) {
        if (categories == NULL || (copy = (char **)calloc(nCategories, sizeof *copy)) == NULL)
            return fmi2Error;
        for (size_t i = 0; i < nCategories; i++)
            if ((copy[i] = strdup(categories[i] ? categories[i] : "")) == NULL) {
                for (size_t j = 0; j < i; j++)
                    free(copy[j]);
                free(copy);
                return fmi2Error;
            }
    }
    for (size_t i = 0; i < f->n_categories; i++)
        free(f->categories[i]);
    free(f->categories);
    f->categories = copy;
    f->n_categories = nCategories;
    f->logging_on = loggingOn == fmi2True;
    return fmi2OK; /* pythonfmu keeps logging everything to front_logger */
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    FORWARD(c, SetupExperiment, toleranceDefined, tolerance, startTime, stopTimeDefined,
            stopTime);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { FORWARD0(c, EnterInitializationMode); }

fmi2Status fmi2ExitInitializationMode(fmi2Component c) { FORWARD0(c, ExitInitializationMode); }

fmi2Status fmi2Terminate(fmi2Component c) { FORWARD0(c, Terminate); }

fmi2Status fmi2Reset(fmi2Component c) { FORWARD0(c, Reset); }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[])
{
    FORWARD(c, GetReal, vr, nvr, value);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    FORWARD(c, GetInteger, vr, nvr, value);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    FORWARD(c, GetBoolean, vr, nvr, value);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    FORWARD(c, GetString, vr, nvr, value);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    FORWARD(c, SetReal, vr, nvr, value);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    FORWARD(c, SetInteger, vr, nvr, value);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    FORWARD(c, SetBoolean, vr, nvr, value);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    FORWARD(c, SetString, vr, nvr, value);
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    FORWARD(c, GetFMUstate, FMUstate);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    FORWARD(c, SetFMUstate, FMUstate);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    FORWARD(c, FreeFMUstate, FMUstate);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    FORWARD(c, SerializedFMUstateSize, FMUstate, size);
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                 size_t size)
{
    FORWARD(c, SerializeFMUstate, FMUstate, serializedState, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    FORWARD(c, DeSerializeFMUstate, serializedState, size, FMUstate);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    FORWARD(c, GetDirectionalDerivative, vUnknown_ref, nUnknown, vKnown_ref, nKnown, dvKnown,
            dvUnknown);
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    FORWARD(c, SetRealInputDerivatives, vr, nvr, order, value);
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    FORWARD(c, GetRealOutputDerivatives, vr, nvr, order, value);
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    FORWARD(c, DoStep, currentCommunicationPoint, communicationStepSize,
            noSetFMUStatePriorToCurrentPoint);
}

fmi2Status fmi2CancelStep(fmi2Component c) { FORWARD0(c, CancelStep); }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    FORWARD(c, GetStatus, s, value);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    FORWARD(c, GetRealStatus, s, value);
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    FORWARD(c, GetIntegerStatus, s, value);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    FORWARD(c, GetBooleanStatus, s, value);
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    FORWARD(c, GetStringStatus, s, value);
}
