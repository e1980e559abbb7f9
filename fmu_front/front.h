/* front.h: the parts of the front library (the C files of fmu_front/) and what they share.

   The front library is the whole binary of the project's Python FMUs
   (binaries/linux64/<modelIdentifier>.so): it implements FMI 2.0 co-simulation over a pythonfmu
   slave, in place of pythonfmu's own library.  It has no link-time dependency on Python:

   - python_host.c  starts the interpreter when the host process has no Python, and resolves
                    the Python C API functions it uses;
   - find_libpython.c  finds and loads that shared libpython (recorded path, soname, python3.X
                    on PATH, pyenv, conda and uv folders; GPTC_LIBPYTHON overrides);
   - uri.c          turns the resource location (a file: URI) into a folder;
   - record.c       reads the FMU's record of its build (resources/fmu_front.txt);
   - slave.c        the Python slave of one instance: creating it, calling it, its messages;
   - state_blob.c   the serialised form of an FMU state (header, GUID, length, CRC-32 of
                    crc32.h, which the C chain plant shares);
   - fmi2_front.c   the fmi2* functions: arguments, the FMI 2.0 state machine, FMU states. */

#ifndef GPTC_FRONT_H
#define GPTC_FRONT_H

#include <stddef.h>
#include <stdint.h>
#include <limits.h>

#include "fmi2Functions.h"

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
/* the record next to this library (binaries/linux64/../../resources), for fmi2Instantiate calls
   that give no usable resource location */
int read_own_record(Record *r);
int own_dir(char *out, size_t n);

/* -- the resource location (uri.c) -------------------------------------------------------- */

/* The folder a resource location names, or 0 with the reason in why: candidates are the
   URI's path percent-decoded (RFC 3986) and, for hosts that do not encode (OMSimulator writes
   "file:///" + the raw path), as written; the first one that is a folder wins. */
int resource_folder(const char *uri, char *out, size_t n, char *why, size_t nwhy);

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

enum { VAR_REAL = 0, VAR_INTEGER = 1, VAR_BOOLEAN = 2, VAR_STRING = 3, VAR_NONE = 255 };
enum { SET_INSTANTIATED = 1, SET_INITIALIZATION = 2, SET_STEPPING = 4 }; /* bridge.py's rules */

typedef struct Front Front;

typedef void (*LogFn)(Front *f, fmi2Status status, const char *category, const char *message);

typedef struct {
    PyObject *slave, *queue;   /* the pythonfmu slave and its log queue */
    PyObject *m_get[4], *m_set[4]; /* its get_real ... set_string */
    PyObject *m_do_step, *m_setup, *m_enter, *m_exit, *m_terminate, *m_get_state, *m_set_state;
    PyObject *strings;         /* what the last fmi2GetString returned (kept valid until the next) */
    PyObject *last_get_vrs;    /* cache of the value-reference tuple of the last fmi2GetReal */
    fmi2ValueReference *last_get;
    size_t n_last_get;
    /* the variables, by value reference: type (VAR_*) and setting rules (SET_*) */
    unsigned char *kind, *rules;
    char **names;
    size_t n_vars;
    /* the Real outputs' values, fetched in one call into Python by the first fmi2GetReal of a
       communication point (slave_get with cacheable set) and answered from here until the
       next call of any other slave_* function, which drops them */
    int *out_slot;             /* by value reference: index in out_values, or -1 */
    PyObject *out_vrs;         /* the tuple of their value references */
    double *out_values;
    size_t n_out;
    int out_fresh;             /* 1: out_values hold the current values; -1: fetching them
                                  failed (the slave is called per call until dropped) */
    char **categories;
    size_t n_categories;
} Slave;

/* Create the slave (Python: module and class from the record, pythonfmu's arguments): 1, or 0
   with the reason logged through log.  Both slave_* calls below take the GIL themselves. */
int slave_open(Front *f, Slave *s, const Record *r, const char *resources, const char *name,
               int visible, LogFn log);
void slave_close(Slave *s);
/* fmi2Reset: a new slave in place of the old one (pythonfmu's Reset); 1 or 0 (logged) */
int slave_reset(Front *f, Slave *s, const Record *r, const char *resources, const char *name,
                int visible, LogFn log);

/* The calls; each returns the worst of: an exception (Error, message logged), the statuses of
   the messages the slave logged during the call (forwarded), and what the call says itself
   (do_step returning False: Discard). */
fmi2Status slave_call0(Front *f, Slave *s, PyObject *method, LogFn log, const char *what);
fmi2Status slave_setup(Front *f, Slave *s, LogFn log, double start, int has_stop, double stop,
                       int has_tol, double tol);
fmi2Status slave_do_step(Front *f, Slave *s, LogFn log, double t, double h);
/* cacheable: the values of the Real outputs cannot change until the next slave_* call (the
   caller's state machine says so: stepping, not initialisation mode) */
fmi2Status slave_get(Front *f, Slave *s, LogFn log, int kind, const fmi2ValueReference vr[],
                     size_t nvr, void *values, int cacheable);
fmi2Status slave_set(Front *f, Slave *s, LogFn log, int kind, const fmi2ValueReference vr[],
                     size_t nvr, const void *values);
/* FMU states: a new reference to the slave's state object, or NULL (logged) */
PyObject *slave_get_state(Front *f, Slave *s, LogFn log);
fmi2Status slave_set_state(Front *f, Slave *s, LogFn log, PyObject *state);
/* the slave's serialised form of a state (*data, *size: a new malloc'ed buffer), or its state
   object from such bytes (checked; NULL and logged if invalid) */
fmi2Status slave_state_bytes(Front *f, Slave *s, LogFn log, PyObject *state, char **data,
                             size_t *size);
PyObject *slave_state_from(Front *f, Slave *s, LogFn log, const char *data, size_t size);
void slave_release(PyObject *state); /* takes the GIL */

/* -- serialised FMU states (state_blob.c) ------------------------------------------------ */

typedef struct {
    int32_t mode;            /* the instance's state machine state */
    int32_t wants_to_terminate;
    double time;             /* the communication point reached */
    double start;            /* fmi2SetupExperiment's start time */
} BlobFields;

size_t blob_size(size_t payload);
/* write header, fields, payload and CRC into out (blob_size(payload) bytes) */
void blob_write(char *out, const char *guid, const BlobFields *fields, const char *payload,
                size_t payload_size);
/* check a blob: 1 with *fields, *payload and *payload_size set (pointing into blob), or 0 with
   the reason in why */
int blob_read(const char *blob, size_t size, const char *guid, BlobFields *fields,
              const char **payload, size_t *payload_size, char *why, size_t nwhy);

/* -- one instance (fmi2_front.c) ----------------------------------------------------------- */

struct Front {
    uint32_t magic;              /* FRONT_MAGIC while alive */
    fmi2CallbackFunctions host;  /* the host's callbacks (copied) */
    char *name;
    char resources[PATH_MAX];
    Record record;
    int visible;
    int logging_on;              /* the host's debug logging switch */
    size_t n_enabled;            /* categories enabled with fmi2SetDebugLogging (0: all) */
    char **enabled;
    int mode;                    /* the state machine (fmi2_front.c) */
    double start, time;          /* start time, communication point reached */
    int wants_to_terminate;      /* the last fmi2DoStep returned Discard */
    Slave slave;
};

#endif
