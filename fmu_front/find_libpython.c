/* find_libpython.c: the shared libpython the front library loads into a process that has no
   Python (front.h; python_host.c starts it).

   It needs the minor version the FMU was built with (the record's "3.11": the bundled code and
   the C API it calls are that version's) and looks, in this order, until one loads:

   1. GPTC_LIBPYTHON, when set, and then nothing else: the user's explicit choice for this
      process comes before what the build machine recorded (that path may exist here and be
      another build), and a wrong value is reported rather than hidden by another Python;
   2. the recorded path (the build's sysconfig LIBDIR / INSTSONAME);
   3. the recorded soname through the loader (LD_LIBRARY_PATH, the ld.so cache);
   4. python3.X on PATH: for each PATH folder holding an executable python3.X, the prefix above
      it (and the one above its real path, for a symlink), in <prefix>/lib, lib64 and
      lib/x86_64-linux-gnu (Debian's multiarch folder; the FMUs are linux64 only).  The
      interpreter is never run: LIBDIR is <prefix>/lib in CPython's configure default (pyenv,
      conda, uv, python.org builds), Debian and Fedora put the library in the other two; and
      running a program from inside a host's process (a fork, a wait with a timeout and a kill)
      could hang it on a slow pyenv shim, run whatever is named python3.X there, and hand the
      host a SIGCHLD of a child it never started (or lose our child to the host's reaper);
   5. pyenv ($PYENV_ROOT, ~/.pyenv: versions/3.X.<patch>/lib), conda ($CONDA_PREFIX, ~/miniconda3,
      ~/anaconda3, ~/miniforge3: lib), uv ($UV_PYTHON_INSTALL_DIR, else
      ${XDG_DATA_HOME:-~/.local/share}/uv/python: cpython-3.X.<patch>/lib).

   In a folder the names are libpython3.X.so.1.0, libpython3.X.so and the recorded soname.  A
   library is taken only with its standard library (PYTHONHOME set, or lib/python3.X/os.py in
   the prefix it was found in; above the recorded or GPTC_LIBPYTHON path: python_home_for):
   without one Py_InitializeEx would abort the host, and a prefix's library runs with that
   prefix's standard library, not with another installation's further up.  When none is found, the reason
   names the version and every place looked at. */

#define _GNU_SOURCE
#include <dlfcn.h>
#include <glob.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "front.h"

typedef struct {
    const Record *r;
    char names[3][300];  /* the file names looked for */
    size_t n_names;
    char *msg;           /* the reason, should nothing load */
    size_t n;
    char rejected[FRONT_MESSAGE]; /* files found that could not be used, and why */
    int n_globs;         /* folder patterns listed in msg */
} Search;

static int is_file(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

/* dlopen `path` (a file, or the soname when by_loader) if it is a libpython with a standard
   library (in `prefix` when given, else above the file): the handle (never dlclosed once
   taken), or NULL with the reason in why. */
static void *open_one(Search *S, const char *path, const char *prefix, int by_loader, char *why,
                      size_t n)
{
    char home[PATH_MAX + 64];
    const char *env_home = getenv("PYTHONHOME");
    int has_home = (env_home && *env_home) || by_loader || !is_file(path); /* (dlopen says) */
    why[0] = '\0';
    if (!has_home && prefix != NULL) {
        snprintf(home, sizeof home, "%s/lib/python%s/os.py", prefix, S->r->version);
        has_home = is_file(home);
    } else if (!has_home) {
        has_home = python_home_for(path, S->r, home, sizeof home);
    }
    if (!has_home) {
        snprintf(why, n, "no standard library lib/python%s/os.py %s it, PYTHONHOME unset",
                 S->r->version, prefix ? "beside" : "above");
        return NULL;
    }
    void *h = dlopen(path, RTLD_NOW | RTLD_GLOBAL);
    if (h == NULL) {
        const char *e = dlerror();
        snprintf(why, n, "%s", e ? e : "unknown error");
        return NULL;
    }
    if (dlsym(h, "Py_IsInitialized") == NULL) {
        dlclose(h);
        snprintf(why, n, "not a libpython: no Py_IsInitialized");
        return NULL;
    }
    return h;
}

/* The libpython in folder `dir` of `prefix`, or NULL (files there that would not do noted in
   rejected). */
static void *in_folder(Search *S, const char *dir, const char *prefix)
{
    char path[PATH_MAX + 300], why[1024];
    for (size_t i = 0; i < S->n_names; i++) {
        snprintf(path, sizeof path, "%s/%s", dir, S->names[i]);
        if (!is_file(path))
            continue;
        void *h = open_one(S, path, prefix, 0, why, sizeof why);
        if (h != NULL)
            return h;
        text_append(S->rejected, sizeof S->rejected, "; '%s' (%s)", path, why);
    }
    return NULL;
}

/* The libpython in the lib folders of `prefix` (lib, lib64, lib/x86_64-linux-gnu). */
static void *in_prefix(Search *S, const char *prefix)
{
    static const char *const libs[] = {"lib", "lib64", "lib/x86_64-linux-gnu"};
    char dir[PATH_MAX + 32];
    for (size_t i = 0; i < sizeof libs / sizeof *libs; i++) {
        snprintf(dir, sizeof dir, "%s/%s", strcmp(prefix, "/") ? prefix : "", libs[i]);
        void *h = in_folder(S, dir, prefix);
        if (h != NULL)
            return h;
    }
    return NULL;
}

static void parent(char *path) /* "/a/b/c" -> "/a/b"; "/a" -> "/" */
{
    char *slash = strrchr(path, '/');
    if (slash == path)
        path[1] = '\0';
    else if (slash != NULL)
        *slash = '\0';
}

/* python3.X on PATH: the prefixes of each one found (listed in the message). */
static void *on_path(Search *S)
{
    const char *env = getenv("PATH");
    char *copy = strdup(env ? env : ""), *save = NULL, exe[PATH_MAX + 64], prefix[PATH_MAX + 64];
    char real[PATH_MAX];
    void *h = NULL;
    int found = 0;
    text_append(S->msg, S->n, " python%s on PATH", S->r->version);
    for (char *dir = copy ? strtok_r(copy, ":", &save) : NULL; dir && !h;
         dir = strtok_r(NULL, ":", &save)) {
        snprintf(exe, sizeof exe, "%s/python%s", dir, S->r->version);
        if (dir[0] != '/' || !is_file(exe) || access(exe, X_OK) != 0)
            continue;
        snprintf(prefix, sizeof prefix, "%s", dir);
        parent(prefix);
        text_append(S->msg, S->n, "%s %s/{lib,lib64,lib/x86_64-linux-gnu}", found++ ? "," : ":",
                    prefix);
        h = in_prefix(S, prefix);
        if (h == NULL && realpath(exe, real) != NULL) {
            parent(real);
            parent(real);
            if (strcmp(real, prefix) != 0) {
                text_append(S->msg, S->n, ", %s/{lib,...} (its real path)", real);
                h = in_prefix(S, real);
            }
        }
    }
    if (!found)
        text_append(S->msg, S->n, " (none in PATH=%s)", env ? env : "(unset)");
    free(copy);
    return h;
}

/* The folders matching `pattern` (a glob), each listed in the message. */
static void *in_glob(Search *S, const char *pattern)
{
    glob_t g;
    char prefix[PATH_MAX];
    void *h = NULL;
    text_append(S->msg, S->n, "%s%s", S->n_globs++ ? ", " : ": ", pattern);
    if (glob(pattern, GLOB_ONLYDIR, NULL, &g) != 0)
        return NULL;
    for (size_t i = 0; i < g.gl_pathc && !h; i++) { /* (each .../lib) */
        snprintf(prefix, sizeof prefix, "%s", g.gl_pathv[i]);
        parent(prefix);
        h = in_folder(S, g.gl_pathv[i], prefix);
    }
    globfree(&g);
    return h;
}

/* pyenv, conda and uv, from the environment and HOME. */
static void *user_prefixes(Search *S)
{
    const char *home = getenv("HOME"), *v = S->r->version;
    char p[PATH_MAX + 128];
    void *h = NULL;
    const char *env;
    text_append(S->msg, S->n, "; and in pyenv, conda and uv folders");
#define TRY(...)                                                                               \
    if (h == NULL) {                                                                           \
        snprintf(p, sizeof p, __VA_ARGS__);                                                    \
        h = in_glob(S, p);                                                                     \
    }
    if ((env = getenv("PYENV_ROOT")) && *env)
        TRY("%s/versions/%s.*/lib", env, v);
    if (home && *home)
        TRY("%s/.pyenv/versions/%s.*/lib", home, v);
    if ((env = getenv("CONDA_PREFIX")) && *env)
        TRY("%s/lib", env);
    static const char *const condas[] = {"miniconda3", "anaconda3", "miniforge3"};
    for (size_t i = 0; home && *home && i < sizeof condas / sizeof *condas; i++)
        TRY("%s/%s/lib", home, condas[i]);
    if ((env = getenv("UV_PYTHON_INSTALL_DIR")) && *env)
        TRY("%s/cpython-%s.*/lib", env, v);
    if ((env = getenv("XDG_DATA_HOME")) && *env)
        TRY("%s/uv/python/cpython-%s.*/lib", env, v);
    if (home && *home)
        TRY("%s/.local/share/uv/python/cpython-%s.*/lib", home, v);
#undef TRY
    if (!(home && *home))
        text_append(S->msg, S->n, " (HOME unset: none under it)");
    return h;
}

void *load_libpython(const Record *r, char *msg, size_t n)
{
    static Search S; /* (under python_host.c's lock) */
    const char *override = getenv(FRONT_ENV_LIBPYTHON);
    const char *v = r->version[0] ? r->version : "3";
    char why[1024];
    void *h;
    memset(&S, 0, sizeof S);
    S.r = r;
    S.msg = msg;
    S.n = n;
    snprintf(S.names[S.n_names++], sizeof S.names[0], "libpython%s.so.1.0", v);
    snprintf(S.names[S.n_names++], sizeof S.names[0], "libpython%s.so", v);
    const char *base = strrchr(r->soname, '/') ? strrchr(r->soname, '/') + 1 : r->soname;
    if (base[0] && strcmp(base, S.names[0]) && strcmp(base, S.names[1]))
        snprintf(S.names[S.n_names++], sizeof S.names[0], "%s", base);
    text_append(msg, n, "cannot load libpython, the shared library of the Python %s this FMU "
                        "was built with (a host process that is not Python needs it): ", v);
    if (override && *override) {
        if ((h = open_one(&S, override, NULL, 0, why, sizeof why)) != NULL)
            return h;
        text_append(msg, n, "tried '%s' (from %s) (%s); set %s to a libpython%s.so path or "
                    "unset it", override, FRONT_ENV_LIBPYTHON, why, FRONT_ENV_LIBPYTHON, v);
        return NULL;
    }
    text_append(msg, n, "tried");
    if (r->libpython[0]) {
        if ((h = open_one(&S, r->libpython, NULL, 0, why, sizeof why)) != NULL)
            return h;
        text_append(msg, n, " '%s' (the build's) (%s);", r->libpython, why);
    }
    if (r->soname[0] && strcmp(r->soname, r->libpython) != 0) {
        if ((h = open_one(&S, r->soname, NULL, 1, why, sizeof why)) != NULL)
            return h;
        text_append(msg, n, " '%s' (the soname, through the library search path) (%s);",
                    r->soname, why);
    }
    text_append(msg, n, " then looked for %s, %s%s%s in the lib folders of", S.names[0],
                S.names[1], S.n_names > 2 ? ", " : "", S.n_names > 2 ? S.names[2] : "");
    if ((h = on_path(&S)) != NULL || (h = user_prefixes(&S)) != NULL)
        return h;
    if (S.rejected[0])
        text_append(msg, n, "; found but not usable%s", S.rejected);
    text_append(msg, n, "; install Python %s with its shared library (built with "
                        "--enable-shared, or the distribution's libpython%s package) or set %s "
                        "to a libpython%s.so path", v, v, FRONT_ENV_LIBPYTHON, v);
    return NULL;
}
