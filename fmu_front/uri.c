/* uri.c: the resource location of an instance as a folder (front.h).

   FMI 3.0's resourcePath is a native absolute path with a trailing separator: it is taken as
   written (its bytes: UTF-8 on this platform), trailing '/' removed; a file: URI in its place
   is read as below.

   FMI 2.0 passes the FMU's resources folder as a URI (RFC 3986, RFC 8089 for file:).  Accepted
   forms: file:///abs/path, file://localhost/abs/path, file:/abs/path, and file:////abs/path
   (OMSimulator's "file:///" + an absolute path).  The path is percent-decoded ("%C3%A9" is
   the UTF-8 of 'é', "%25" a '%', "%23" a '#'); a decoded NUL or a '%' not followed by two hex
   digits makes the decoded form invalid.  Hosts that do not encode the path (OMSimulator) pass
   characters such as ' ', '#', '%' and UTF-8 bytes as they are: the path as written is the
   second candidate, used when the decoded one is not a folder (a folder literally named
   "a%20b" is found either way).  Another host ("file://server/...") or scheme ("http:") is
   refused, as are relative paths. */

#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "front.h"

static int hexval(int ch)
{
    if (ch >= '0' && ch <= '9') return ch - '0';
    if (ch >= 'a' && ch <= 'f') return ch - 'a' + 10;
    if (ch >= 'A' && ch <= 'F') return ch - 'A' + 10;
    return -1;
}

static int is_dir(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

static int starts_with_ci(const char *s, const char *prefix) /* ASCII, case-insensitive */
{
    for (; *prefix; s++, prefix++) {
        char a = *s, b = *prefix;
        if (a >= 'A' && a <= 'Z') a = (char)(a - 'A' + 'a');
        if (a != b)
            return 0;
    }
    return 1;
}

/* The path part of a file: URI (after scheme and authority), or NULL with why set. */
static const char *path_part(const char *uri, char *why, size_t nwhy)
{
    if (!starts_with_ci(uri, "file:")) {
        const char *colon = strchr(uri, ':');
        if (colon && colon != uri && strspn(uri, "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789+.-") == (size_t)(colon - uri))
            snprintf(why, nwhy, "the scheme %.*s: is not supported (only file: URIs name a "
                     "folder of this machine)", (int)(colon - uri), uri);
        else
            snprintf(why, nwhy, "it is not a file: URI");
        return NULL;
    }
    const char *p = uri + 5;
    if (strncmp(p, "//", 2) == 0) {
        p += 2;
        if (*p == '/')
            return p; /* empty authority: file:///path (and file:////path) */
        if (starts_with_ci(p, "localhost") && p[9] == '/')
            return p + 9;
        const char *end = strchr(p, '/');
        snprintf(why, nwhy, "it names the host '%.*s': only local folders can be used",
                 (int)(end ? end - p : (long)strlen(p)), p);
        return NULL;
    }
    if (*p != '/') {
        snprintf(why, nwhy, "its path is not absolute");
        return NULL;
    }
    return p;
}

/* Percent-decode src into out: 1, or 0 if an escape is malformed, decodes to NUL or the result
   does not fit. */
static int decode(const char *src, char *out, size_t n)
{
    size_t k = 0;
    for (const char *p = src; *p; p++) {
        char ch = *p;
        if (ch == '%') {
            int hi = hexval((unsigned char)p[1]), lo = hi < 0 ? -1 : hexval((unsigned char)p[2]);
            if (hi < 0 || lo < 0 || (hi == 0 && lo == 0))
                return 0;
            ch = (char)(hi * 16 + lo);
            p += 2;
        }
        if (k + 1 >= n)
            return 0;
        out[k++] = ch;
    }
    out[k] = '\0';
    return 1;
}

static void strip_slashes(char *path) /* trailing '/' (not the root), a leading "//" -> "/" */
{
    size_t k = strlen(path);
    while (k > 1 && path[k - 1] == '/')
        path[--k] = '\0';
    if (path[0] == '/' && path[1] == '/') {
        size_t skip = strspn(path, "/") - 1;
        memmove(path, path + skip, strlen(path + skip) + 1);
    }
}

int resource_folder(const char *uri, char *out, size_t n, char *why, size_t nwhy)
{
    char decoded[PATH_MAX], raw[PATH_MAX];
    why[0] = '\0';
    if (uri == NULL) {
        snprintf(why, nwhy, "fmuResourceLocation is NULL");
        return 0;
    }
    const char *path = path_part(uri, why, nwhy);
    if (path == NULL)
        return 0;
    int have_decoded = decode(path, decoded, sizeof decoded);
    int have_raw = strlen(path) < sizeof raw;
    if (have_decoded)
        strip_slashes(decoded);
    if (have_raw) {
        snprintf(raw, sizeof raw, "%s", path);
        strip_slashes(raw);
    }
    if (have_decoded && is_dir(decoded)) {
        snprintf(out, n, "%s", decoded);
        return strlen(decoded) < n;
    }
    if (have_raw && is_dir(raw)) {
        snprintf(out, n, "%s", raw);
        return strlen(raw) < n;
    }
    if (have_decoded)
        snprintf(why, nwhy, "its folder %s does not exist", decoded);
    else
        snprintf(why, nwhy, "it is not a valid percent-encoded path, and %s is no folder either",
                 have_raw ? raw : "the path as written");
    return 0;
}

int resource_path_folder(const char *path, char *out, size_t n, char *why, size_t nwhy)
{
    char folder[PATH_MAX];
    why[0] = '\0';
    if (path == NULL) {
        snprintf(why, nwhy, "resourcePath is NULL");
        return 0;
    }
    if (starts_with_ci(path, "file:") && !is_dir(path))
        return resource_folder(path, out, n, why, nwhy);
    if (path[0] != '/') {
        snprintf(why, nwhy, "it is not an absolute path%s", path[0] ? "" : " (it is empty)");
        return 0;
    }
    if (strlen(path) >= sizeof folder) {
        snprintf(why, nwhy, "it is longer than PATH_MAX");
        return 0;
    }
    snprintf(folder, sizeof folder, "%s", path);
    strip_slashes(folder);
    if (!is_dir(folder)) {
        snprintf(why, nwhy, "the folder %s does not exist", folder);
        return 0;
    }
    snprintf(out, n, "%s", folder);
    return strlen(folder) < n;
}
