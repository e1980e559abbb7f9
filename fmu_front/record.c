/* record.c: the FMU's record of its build, resources/fmu_front.txt (front.h).

   Lines "key=value" written by fmu_front/build_front.py: the Python the FMU was built with
   (version, libpython, soname, home), the model's GUID, and the pythonfmu script's module and
   slave class in resources/.  Lines starting with '#' are comments. */

#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "front.h"

static const char anchor = 0; /* an address inside this library, for dladdr */

int own_dir(char *out, size_t n)
{
    Dl_info info;
    if (dladdr(&anchor, &info) == 0 || info.dli_fname == NULL)
        return 0;
    snprintf(out, n, "%s", info.dli_fname);
    char *slash = strrchr(out, '/');
    if (slash == NULL)
        return 0;
    *slash = '\0';
    return 1;
}

static void field(char *dst, size_t n, const char *value)
{
    snprintf(dst, n, "%s", value);
}

int read_record(const char *resources, Record *r)
{
    memset(r, 0, sizeof *r);
    snprintf(r->file, sizeof r->file, "%.*s/%s", PATH_MAX - 32, resources, FRONT_RECORD);
    FILE *fp = fopen(r->file, "r");
    if (fp == NULL) {
        r->error = errno;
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
            field(r->version, sizeof r->version, value);
        else if (strcmp(line, "libpython") == 0)
            field(r->libpython, sizeof r->libpython, value);
        else if (strcmp(line, "soname") == 0)
            field(r->soname, sizeof r->soname, value);
        else if (strcmp(line, "home") == 0)
            field(r->home, sizeof r->home, value);
        else if (strcmp(line, "guid") == 0)
            field(r->guid, sizeof r->guid, value);
        else if (strcmp(line, "slave_module") == 0)
            field(r->slave_module, sizeof r->slave_module, value);
        else if (strcmp(line, "slave_class") == 0)
            field(r->slave_class, sizeof r->slave_class, value);
    }
    fclose(fp);
    return 1;
}

int read_own_record(Record *r)
{
    char dir[PATH_MAX];
    if (!own_dir(dir, sizeof dir)) {
        memset(r, 0, sizeof *r);
        r->error = ENOENT;
        return 0;
    }
    char resources[PATH_MAX + 32];
    snprintf(resources, sizeof resources, "%.*s/../../resources", PATH_MAX - 32, dir);
    return read_record(resources, r);
}
