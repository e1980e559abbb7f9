/* python_host.c: Python in the host process, for the front library (front.h).

   - When Python is already in the process (dlsym(RTLD_DEFAULT, "Py_IsInitialized") finds it: a
     Python host such as fmpy, or libpython preloaded) its API is used.
   - Otherwise a shared libpython of the Python version recorded at build time in
     resources/fmu_front.txt is loaded (find_libpython.c says where it is looked for) with
     RTLD_NOW | RTLD_GLOBAL (Python's extension modules expect its symbols in the global
     scope), the Python home is set to that interpreter's prefix (so that the embedded interpreter uses the standard library of that libpython
     whatever `python3` is on PATH), and the interpreter is started with Py_InitializeEx(0): no
     signal handlers of Python's replace the host's.  The GIL is released at once; every call
     takes it with PyGILState_Ensure, from whichever thread the host calls.
   - The interpreter the front library started is never finalised, and libpython is never
     unloaded: finalising an embedded interpreter from a library destructor at exit is what
     corrupted the heap of processes that ran pythonfmu's own library (its destructor reset a
     static std::shared_ptr the C++ runtime had already destroyed).  The front library
     registers no destructor, atexit handler, thread or Python object of its own code, so the
     host may unload it at any time.
   - The Python C API functions are resolved with dlsym into the table `py`: the library has no
     link-time dependency on Python. */

#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <wchar.h>

#include "front.h"

PyApi py;

static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;
static int ready; /* set once, under lock */

void text_append(char *buf, size_t n, const char *fmt, ...)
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

int python_home_for(const char *path, const Record *r, char *home, size_t n)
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

/* Before the interpreter starts: its home, unless PYTHONHOME says otherwise.  Without it an
   embedded interpreter derives its prefix from `python3` found on PATH (Python 3.11's getpath:
   program name "python3", no argv[0]), i.e. possibly another installation's standard
   library. */
static void set_python_home(void *lib, const char *lib_path, const Record *r)
{
    void (*set_home)(const wchar_t *) = (void (*)(const wchar_t *))dlsym(lib, "Py_SetPythonHome");
    wchar_t *(*decode)(const char *, size_t *) =
        (wchar_t * (*)(const char *, size_t *)) dlsym(lib, "Py_DecodeLocale");
    const char *env = getenv("PYTHONHOME");
    static char home[PATH_MAX];
    static wchar_t whome[PATH_MAX];

    if ((env && *env) || !python_home_for(lib_path, r, home, sizeof home))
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

/* Resolve the table `py` from `lib` (a dlopen handle or RTLD_DEFAULT); 0 with the missing
   symbol in msg. */
static int resolve(void *lib, char *msg, size_t n)
{
#define RESOLVE(name)                                                                          \
    if ((*(void **)&py.name = dlsym(lib, #name)) == NULL) {                                    \
        text_append(msg, n, "the Python in this process has no function " #name);                  \
        return 0;                                                                              \
    }
    RESOLVE(Py_IsInitialized) RESOLVE(Py_InitializeEx) RESOLVE(PyEval_SaveThread)
    RESOLVE(PyGILState_Ensure) RESOLVE(PyGILState_Release) RESOLVE(Py_IncRef) RESOLVE(Py_DecRef)
    RESOLVE(PyUnicode_DecodeFSDefault) RESOLVE(PyUnicode_DecodeUTF8)
    RESOLVE(PyUnicode_AsUTF8AndSize) RESOLVE(PyLong_FromLong) RESOLVE(PyLong_AsLong)
    RESOLVE(PyLong_FromLongLong) RESOLVE(PyLong_AsLongLong) RESOLVE(PyLong_FromUnsignedLongLong)
    RESOLVE(PyLong_AsUnsignedLongLong)
    RESOLVE(PyFloat_FromDouble) RESOLVE(PyFloat_AsDouble) RESOLVE(PyBool_FromLong)
    RESOLVE(PyObject_IsTrue) RESOLVE(PyBytes_FromStringAndSize) RESOLVE(PyBytes_AsStringAndSize)
    RESOLVE(PyTuple_New) RESOLVE(PyTuple_SetItem) RESOLVE(PySequence_Size)
    RESOLVE(PySequence_GetItem) RESOLVE(PyObject_GetAttrString) RESOLVE(PyObject_CallObject)
    RESOLVE(PyErr_Occurred) RESOLVE(PyErr_Fetch) RESOLVE(PyErr_NormalizeException)
    RESOLVE(PyErr_Clear) RESOLVE(Py_CompileString) RESOLVE(PyEval_EvalCode) RESOLVE(PyDict_New)
    RESOLVE(PyDict_SetItemString) RESOLVE(PyDict_GetItemString) RESOLVE(PyEval_GetBuiltins)
#undef RESOLVE
    if ((py.Py_None = (PyObject *)dlsym(lib, "_Py_NoneStruct")) == NULL) {
        text_append(msg, n, "the Python in this process has no _Py_NoneStruct");
        return 0;
    }
    *(void **)&py.is_finalizing = dlsym(lib, "Py_IsFinalizing");
    if (py.is_finalizing == NULL)
        *(void **)&py.is_finalizing = dlsym(lib, "_Py_IsFinalizing");
    return 1;
}

static int start(const Record *r, char *msg, size_t n)
{
    void *lib = RTLD_DEFAULT;
    if (dlsym(RTLD_DEFAULT, "Py_IsInitialized") == NULL) { /* no Python in the process yet */
        lib = load_libpython(r, msg, n);
        if (lib == NULL)
            return 0;
    }
    if (!resolve(lib, msg, n))
        return 0;
    if (!py.Py_IsInitialized()) {
        Dl_info info;
        if (dladdr((void *)py.Py_IsInitialized, &info) && info.dli_fname)
            set_python_home(lib, info.dli_fname, r);
        py.Py_InitializeEx(0);
        if (!py.Py_IsInitialized()) {
            text_append(msg, n, "the Python interpreter did not start");
            return 0;
        }
        py.PyEval_SaveThread(); /* the GIL is taken per call from now on */
    }
    return 1;
}

int python_alive(void)
{
    return ready && py.Py_IsInitialized() && !(py.is_finalizing && py.is_finalizing());
}

int python_ready(const Record *r, char *msg, size_t n)
{
    int ok;
    pthread_mutex_lock(&lock);
    msg[0] = '\0';
    ok = ready || start(r, msg, n);
    ready = ok;
    pthread_mutex_unlock(&lock);
    return ok;
}
