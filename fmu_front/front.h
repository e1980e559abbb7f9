/* front.h: the parts of the front library (the C files of fmu_front/) and what they share.

   The front library is the whole binary of the project's Python FMUs: one build implements FMI
   2.0 co-simulation over a pythonfmu slave (binaries/linux64/<modelIdentifier>.so, in place of
   pythonfmu's library), another FMI 3.0 co-simulation over a pythonfmu3 slave
   (binaries/x86_64-linux/<modelIdentifier>.so, in place of pythonfmu3's).  Neither has a
   link-time dependency on Python.  Version-neutral parts (in both builds):

   - python_host.c  starts the interpreter when the host process has no Python, and resolves
                    the Python C API functions it uses;
   - find_libpython.c  finds and loads that shared libpython (recorded path, soname, python3.X
                    on PATH, pyenv, conda and uv folders; GPTC_LIBPYTHON overrides);
   - uri.c          turns the resource location (FMI 2.0: a file: URI; FMI 3.0: a path) into a
                    folder;
   - record.c       reads the FMU's record of its build (resources/fmu_front.txt);
   - slave.c        the Python slave of one instance (pythonfmu's or pythonfmu3's protocol):
                    creating it, calling it, its messages, its variables' sizes;
   - core.c         what both fronts' instances share (Core): logging, the error state,
                    fmi*SetDebugLogging, value-reference checks, instantiation and FMU states;
   - state_blob.c   the serialised form of an FMU state (header, GUID, length, CRC-32 of
                    crc32.h, which the C chain plant shares);

   and one per FMI version:

   - fmi2_front.c   the fmi2* functions: arguments, the FMI 2.0 state machine;
   - fmi3_front.c   the fmi3* functions: arguments, array sizes, the FMI 3.0 state machine. */

#ifndef GPTC_FRONT_H
#define GPTC_FRONT_H

#include <stddef.h>
#include <stdint.h>
#include <limits.h>


#define FRONT_RECORD "fmu_front.txt"        /* in the FMU's resources folder */
#define FRONT_ENV_LIBPYTHON "GPTC_LIBPYTHON" /* overrides the search for libpython */
#define FRONT_MESSAGE 4096

/* -- the record of the build (record.c) ------------------------------------------------- */

typedef struct {
    char version[32];        /* Python "3.11" */
    char libpython[PATH_MAX];
    char soname[256];
    char home[PATH_MAX];
    char guid[128];          /* the model's GUID */
    char slave_module[256];  /* the pythonfmu script's module, in resources/ */
    char slave_class[256];   /* the slave class in it */
    char file[PATH_MAX];     /* where it was read (or looked for) */
    int error;               /* errno of a failed read */
} Record;

int read_record(const char *resources, Record *r);
/* the record next to this library (binaries/<platform>/../../resources), for instantiation calls
   that give no usable resource location */
int read_own_record(Record *r);
int own_dir(char *out, size_t n);

/* -- the resource location (uri.c) -------------------------------------------------------- */

/* The folder a resource location names, or 0 with the reason in why: candidates are the
   URI's path percent-decoded (RFC 3986) and, for hosts that do not encode (OMSimulator writes
   "file:///" + the raw path), as written; the first one that is a folder wins. */
int resource_folder(const char *uri, char *out, size_t n, char *why, size_t nwhy);
/* The folder of FMI 3.0's resourcePath, a native absolute path (with a trailing '/', which may
   be missing), or 0 with the reason in why.  A file: URI (an FMI 2.0 habit of some hosts) is
   accepted as resource_folder reads it; NULL is refused here (the caller falls back to the
   folder next to its library). */
int resource_path_folder(const char *path, char *out, size_t n, char *why, size_t nwhy);

/* -- Python (python_host.c) --------------------------------------------------------------- */

typedef struct _object PyObject; /* opaque here */
typedef ptrdiff_t Py_ssize_t;

/* The Python C API functions the front library calls, resolved with dlsym. */
typedef struct {
    int (*Py_IsInitialized)(void);
    void (*Py_InitializeEx)(int);
    void *(*PyEval_SaveThread)(void);
    int (*PyGILState_Ensure)(void);
    void (*PyGILState_Release)(int);
    void (*Py_IncRef)(PyObject *);
    void (*Py_DecRef)(PyObject *);
    PyObject *(*PyUnicode_DecodeFSDefault)(const char *);
    PyObject *(*PyUnicode_DecodeUTF8)(const char *, Py_ssize_t, const char *);
    const char *(*PyUnicode_AsUTF8AndSize)(PyObject *, Py_ssize_t *);
    PyObject *(*PyLong_FromLong)(long);
    long (*PyLong_AsLong)(PyObject *);
    PyObject *(*PyLong_FromLongLong)(long long);
    long long (*PyLong_AsLongLong)(PyObject *);
    PyObject *(*PyLong_FromUnsignedLongLong)(unsigned long long);
    unsigned long long (*PyLong_AsUnsignedLongLong)(PyObject *);
    PyObject *(*PyFloat_FromDouble)(double);
    double (*PyFloat_AsDouble)(PyObject *);
    PyObject *(*PyBool_FromLong)(long);
    int (*PyObject_IsTrue)(PyObject *);
    PyObject *(*PyBytes_FromStringAndSize)(const char *, Py_ssize_t);
    int (*PyBytes_AsStringAndSize)(PyObject *, char **, Py_ssize_t *);
    PyObject *(*PyTuple_New)(Py_ssize_t);
    int (*PyTuple_SetItem)(PyObject *, Py_ssize_t, PyObject *);
    Py_ssize_t (*PySequence_Size)(PyObject *);
    PyObject *(*PySequence_GetItem)(PyObject *, Py_ssize_t);
    PyObject *(*PyObject_GetAttrString)(PyObject *, const char *);
    PyObject *(*PyObject_CallObject)(PyObject *, PyObject *);
    PyObject *(*PyErr_Occurred)(void);
    void (*PyErr_Fetch)(PyObject **, PyObject **, PyObject **);
    void (*PyErr_NormalizeException)(PyObject **, PyObject **, PyObject **);
    void (*PyErr_Clear)(void);
    PyObject *(*Py_CompileString)(const char *, const char *, int);
    PyObject *(*PyEval_EvalCode)(PyObject *, PyObject *, PyObject *);
    PyObject *(*PyDict_New)(void);
    int (*PyDict_SetItemString)(PyObject *, const char *, PyObject *);
    PyObject *(*PyDict_GetItemString)(PyObject *, const char *);
    PyObject *(*PyEval_GetBuiltins)(void);
    PyObject *Py_None;
    int (*is_finalizing)(void); /* Py_IsFinalizing (3.13) or _Py_IsFinalizing; may be NULL */
} PyApi;

extern PyApi py; /* valid once python_ready() returned 1 */

/* The installation prefix of the libpython at `path`: the recorded home when it is the
   recorded library, else the nearest ancestor folder holding lib/python<version>/os.py
   (Debian: /usr for /usr/lib/x86_64-linux-gnu/libpython3.11.so.1.0); 0 if there is none. */
int python_home_for(const char *path, const Record *r, char *home, size_t n);
/* A libpython of the recorded version loaded with RTLD_NOW | RTLD_GLOBAL (find_libpython.c:
   where it is looked for): its handle, or NULL with the reason (every place looked at) in msg. */
void *load_libpython(const Record *r, char *msg, size_t n);
/* append printf-style text to the string buf of n bytes (truncated to fit) */
void text_append(char *buf, size_t n, const char *fmt, ...) __attribute__((format(printf, 3, 4)));

/* Python loaded (or found in the process), the API resolved and the interpreter running, or 0
   with a one-line reason in msg.  Thread-safe; done once per process and library copy. */
int python_ready(const Record *r, char *msg, size_t n);
/* whether Python may still be called: initialised and not finalising (a Python host may free
   instances from destructors while it shuts down) */
int python_alive(void);

/* -- the slave of one instance (slave.c) ------------------------------------------------ */

/* The statuses of both FMI versions (fmi2Status and fmi3Status number them alike). */
typedef enum { ST_OK = 0, ST_WARNING = 1, ST_DISCARD = 2, ST_ERROR = 3, ST_FATAL = 4 } Status;
typedef uint32_t ValueRef; /* fmi2ValueReference, fmi3ValueReference */

/* The variable types of a slave: FMI 2.0 Real, Integer, Boolean, String are FMI 3.0's Float64,
   Int32, Boolean, String; Int64 and UInt64 are FMI 3.0's only.  The other FMI 3.0 types
   (Float32, Int8 ... UInt32, Binary, Clock) have codes from N_KINDS on: no slave variable has
   them, they name the type of a call in its messages. */
enum { VAR_REAL = 0, VAR_INTEGER = 1, VAR_BOOLEAN = 2, VAR_STRING = 3, VAR_INT64 = 4,
       VAR_UINT64 = 5, N_KINDS = 6, VAR_NONE = 255 };
/* the states in which a variable may be set (bridge.py's rules) */
enum { SET_INSTANTIATED = 1, SET_INITIALIZATION = 2, SET_STEPPING = 4, SET_CONFIGURATION = 8,
       SET_RECONFIGURATION = 16 };
#define MAX_VALUES 10000000 /* the most values one variable (an array) may have */

/* The log function of a slave's owner (core.c: core_log): owner is its Core. */
typedef void (*LogFn)(void *owner, Status status, const char *category, const char *message);

/* The names of the calls of one FMI version, for the messages of slave.c and core.c. */
typedef struct {
    const char *instantiate, *setup, *do_step, *get_state, *set_state, *free_state,
        *state_size, *serialize, *deserialize, *debug_logging, *reset, *free_instance;
    const char *get[N_KINDS], *set[N_KINDS];
    const char *const *type;   /* the type names, by kind code */
    size_t n_types;
} Names;

extern const Names NAMES2, NAMES3; /* slave.c */

typedef struct {
    int fmi;                   /* 2: pythonfmu's Fmi2Slave, 3: pythonfmu3's Fmi3Slave */
    const Names *calls;        /* the names of its version's calls */
    PyObject *slave, *queue;   /* the pythonfmu slave and its log queue */
    PyObject *m_get[N_KINDS], *m_set[N_KINDS]; /* its get_real ... set_string (get_float64 ...) */
    PyObject *m_do_step, *m_setup, *m_enter, *m_exit, *m_terminate, *m_get_state, *m_set_state;
    PyObject *strings;         /* what the last Get<String> returned (kept valid until the next) */
    PyObject *last_get_vrs;    /* cache of the value-reference tuple of the last Get<Real> */
    ValueRef *last_get;
    size_t n_last_get;
    /* the variables, by value reference: type (VAR_*), setting rules (SET_*), number of values
       (1 for a scalar; an FMI 3.0 array's, which structural parameters set: slave_sizes) */
    unsigned char *kind, *rules, *is_output;
    size_t *size;
    char **names;
    size_t n_vars;
    /* the Real outputs' values, fetched in one call into Python by the first Get<Real> of a
       communication point (slave_get with cacheable set) and answered from here until the
       next call of any other slave_* function, which drops them */
    long *out_slot;            /* by value reference: offset of its values in out_values, or -1 */
    PyObject *out_vrs;         /* the tuple of their value references */
    double *out_values;
    size_t n_out;              /* the number of values in out_values */
    int out_fresh;             /* 1: out_values hold the current values; -1: fetching them
                                  failed (the slave is called per call until dropped) */
    char **categories;
    size_t n_categories;
} Slave;

/* What a step said besides its status (FMI 3.0's fmi3DoStep output arguments). */
typedef struct {
    int event_handling_needed, terminate, early_return;
} StepResult;

/* Create the slave (Python: module and class from the record, pythonfmu's arguments) of FMI
   version fmi: 1, or 0 with the reason logged through log (owner: its first argument).  The
   slave_* calls below take the GIL themselves. */
int slave_open(void *owner, Slave *s, int fmi, const Record *r, const char *resources,
               const char *name, int visible, LogFn log);
void slave_close(Slave *s);
/* fmi*Reset: a new slave in place of the old one (pythonfmu's Reset); 1 or 0 (logged) */
int slave_reset(void *owner, Slave *s, const Record *r, const char *resources, const char *name,
                int visible, LogFn log);
/* FMI 3.0: the number of values of every variable again (after structural parameters may have
   changed: bridge.py's sizes), and the output cache's table; FMI 2.0: nothing to do */
Status slave_sizes(void *owner, Slave *s, LogFn log);

/* The calls; each returns the worst of: an exception (Error, message logged), the statuses of
   the messages the slave logged during the call (forwarded), and what the call says itself
   (FMI 2.0 do_step returning False: Discard; FMI 3.0: the status of its Fmi3StepResult). */
Status slave_call0(void *owner, Slave *s, PyObject *method, LogFn log, const char *what);
/* FMI 2.0: setup_experiment(start, stop, tolerance); FMI 3.0: setup_experiment(start) */
Status slave_setup(void *owner, Slave *s, LogFn log, double start, int has_stop, double stop,
                   int has_tol, double tol);
Status slave_do_step(void *owner, Slave *s, LogFn log, double t, double h, StepResult *result);
/* nvalues: the number of values of the nvr variables vr (their sizes added up), checked by the
   caller; cacheable: the values of the Real outputs cannot change until the next slave_* call
   (the caller's state machine says so: stepping, not initialisation mode) */
Status slave_get(void *owner, Slave *s, LogFn log, int kind, const ValueRef vr[], size_t nvr,
                 void *values, size_t nvalues, int cacheable);
Status slave_set(void *owner, Slave *s, LogFn log, int kind, const ValueRef vr[], size_t nvr,
                 const void *values, size_t nvalues);
/* FMU states: a new reference to the slave's state object, or NULL (logged) */
PyObject *slave_get_state(void *owner, Slave *s, LogFn log);
Status slave_set_state(void *owner, Slave *s, LogFn log, PyObject *state);
/* the slave's serialised form of a state (*data, *size: a new malloc'ed buffer), or its state
   object from such bytes (checked; NULL and logged if invalid) */
Status slave_state_bytes(void *owner, Slave *s, LogFn log, PyObject *state, char **data,
                         size_t *size);
PyObject *slave_state_from(void *owner, Slave *s, LogFn log, const char *data, size_t size);
void slave_release(PyObject *state); /* takes the GIL */

/* -- serialised FMU states (state_blob.c) ------------------------------------------------ */

typedef struct {
    int32_t mode;            /* the instance's state machine state */
    int32_t wants_to_terminate;
    double time;             /* the communication point reached */
    double start;            /* the start time */
} BlobFields;

size_t blob_size(size_t payload);
/* write header, fields, payload and CRC into out (blob_size(payload) bytes) */
void blob_write(char *out, const char *guid, const BlobFields *fields, const char *payload,
                size_t payload_size);
/* check a blob: 1 with *fields, *payload and *payload_size set (pointing into blob), or 0 with
   the reason in why */
int blob_read(const char *blob, size_t size, const char *guid, BlobFields *fields,
              const char **payload, size_t *payload_size, char *why, size_t nwhy);

/* -- one instance, either version (core.c) ------------------------------------------------ */

typedef struct Core Core;

/* the host's logger: its message said as the instance's (fmi2_front.c, fmi3_front.c) */
typedef void (*EmitFn)(Core *c, Status status, const char *category, const char *message);

/* The version-neutral part of an instance, the first member of fmi2_front.c's and
   fmi3_front.c's instance structs. */
struct Core {
    uint32_t magic;              /* the version's magic number while alive */
    const Names *names;
    EmitFn emit;
    char *name;
    char resources[PATH_MAX];
    Record record;
    int visible;
    int logging_on;              /* the host's debug logging switch */
    size_t n_enabled;            /* categories enabled with fmi*SetDebugLogging (0: all) */
    char **enabled;
    int mode;                    /* the state machine (fmi2_front.c, fmi3_front.c) */
    int error_mode, all_modes;   /* its error state, all its states (bits) */
    const char *(*mode_name)(int mode); /* a state, as "in initialization mode" */
    double start, time;          /* start time, communication point reached */
    int wants_to_terminate;      /* the last step asked to terminate */
    Slave slave;
};

/* LogFn of every instance: Warning and worse always, OK messages when logging is on and the
   category enabled */
void core_log(void *owner, Status status, const char *category, const char *message);
/* log an Error and enter the error state; returns ST_ERROR */
Status core_fail(Core *c, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* the instance p points to if it is alive with the magic number of its version, else NULL */
Core *core_instance(void *p, uint32_t magic);
/* the instance, if function may be called in its state (core_allowed); else NULL */
Core *core_enter(void *p, uint32_t magic, const char *function, int modes);
/* The start of a function of the fronts: Core *var, the instance c of the version's magic
   allowed in the states modes, or return error (logged when c is an instance). */
#define CORE_ENTER(var, c, magic, function, modes, error)                                     \
    Core *var = core_enter(c, magic, function, modes);                                         \
    if (var == NULL)                                                                           \
        return error
/* the start time, stop time and tolerance of an experiment (finite, stop >= start, tol > 0);
   0 if wrong (logged, error state) */
int core_experiment_ok(Core *c, const char *function, int has_tol, double tol, double start,
                       int has_stop, double stop);
/* a step's communication point t (the one the FMU reached, within 1e-9 max(1, |t|), so that
   a host's own clock may differ by rounding) and size h (finite, > 0); 0 if wrong (logged) */
int core_step_ok(Core *c, double t, double h);
/* whether function may be called in the instance's state (one of the bits modes) and the
   instance has a slave; else 0 (logged, error state) */
int core_allowed(Core *c, const char *function, int modes);
/* function (allowed in the states from) calls the slave's method without arguments and, if
   that did not fail, enters the state to */
Status core_transition(Core *c, const char *function, int from, PyObject *method, int to);
/* the status of a call into the slave: an Error (or worse) there enters the error state */
Status core_settle(Core *c, Status s);
/* Instantiation after the front checked its own arguments (c: zeroed but for magic, names,
   emit and name): the record (the one next to the library, else the one in folder), the
   token (token_what: the argument's name in the messages), Python, the slave of version fmi;
   1, or 0 after one Error message */
int core_open(Core *c, int fmi, const char *folder, const char *token, const char *token_what);
void core_close(Core *c); /* the slave, the FMU states, the copies; not c itself */
/* core_open, then the instance alive (magic) in state mode: c (the instance struct it begins,
   malloc'ed), or NULL with c freed */
void *core_start(Core *c, int fmi, const char *folder, const char *token, const char *token_what,
                 uint32_t magic, int mode);
/* core_close and free the instance struct c begins (NULL: nothing) */
void core_free(Core *c);
/* fmi*Reset: a new slave (slave_reset), the instance in state mode; Error (logged, the error
   state) if that failed */
Status core_reset(Core *c, int mode);
/* fmi*SetDebugLogging */
Status core_debug_logging(Core *c, int on, size_t n, const char *const categories[]);
/* The arrays and value references of a get/set call (vr, value not NULL when nvr > 0, each a
   variable of type kind); 1 if right, else 0 (logged, error state) */
int core_check_refs(Core *c, const char *function, int kind, const ValueRef vr[], size_t nvr,
                    const void *value);
/* FMU states: handles of this library (core.c), the six fmi*FMUstate calls */
Status core_get_state(Core *c, void **state);
Status core_set_state(Core *c, void *state);
Status core_free_state(Core *c, void **state);
Status core_state_size(Core *c, void *state, size_t *size);
Status core_serialize(Core *c, void *state, char *out, size_t size);
Status core_deserialize(Core *c, const char *blob, size_t size, void **state);

#endif
