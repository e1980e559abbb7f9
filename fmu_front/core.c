/* core.c: what the instances of both fronts share (front.h: Core).

   fmi2_front.c and fmi3_front.c each check their version's arguments and state machine; the
   rest is here, the same for both, with the version's function names (Names) in the messages:

   - logging: every message of the front or the slave goes to the host's logger (the front's
     emit), Warning and worse always, OK messages when logging is on and their category is
     enabled (fmi*SetDebugLogging, checked against the slave's log categories);
   - the error state: a misuse is one Error message and the version's error state, from which
     only the calls its state machine allows after an error are accepted;
   - instantiation: the record (next to the library, else in the resources folder), the
     model's GUID / instantiation token, Python (python_host.c) and the slave (slave.c);
   - value references: NULL arrays, references that are no variable of the called type;
   - FMU states: handles of this library, kept in a registry, so that a pointer that is not one
     (a state of another FMU, freed, or garbage) is refused without being dereferenced.  A
     serialised state carries the GUID, a length and a CRC-32 (state_blob.c) and is
     range-checked; serialising checks the buffer size. */

#define _GNU_SOURCE
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "front.h"

#define STATE_MAGIC 0x47505453u /* "GPTS" */

/* -- logging ------------------------------------------------------------------------------ */

static int wants_debug(const Core *c, const char *category)
{
    if (!c->logging_on)
        return 0;
    if (c->n_enabled == 0)
        return 1;
    for (size_t i = 0; i < c->n_enabled; i++)
        if (strcmp(c->enabled[i], "logAll") == 0 ||
            (category && strcmp(c->enabled[i], category) == 0))
            return 1;
    return 0;
}

void core_log(void *owner, Status status, const char *category, const char *message)
{
    Core *c = (Core *)owner;
    if (status == ST_OK && !wants_debug(c, category))
        return;
    c->emit(c, status, category ? category : "", message ? message : "");
}

Status core_fail(Core *c, const char *fmt, ...)
{
    char msg[FRONT_MESSAGE];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    core_log(c, ST_ERROR, "logStatusError", msg);
    c->mode = c->error_mode;
    return ST_ERROR;
}

Core *core_instance(void *p, uint32_t magic)
{
    Core *c = (Core *)p;
    return c != NULL && c->magic == magic ? c : NULL;
}

Core *core_enter(void *p, uint32_t magic, const char *function, int modes)
{
    Core *c = core_instance(p, magic);
    return c != NULL && core_allowed(c, function, modes) ? c : NULL;
}

int core_experiment_ok(Core *c, const char *function, int has_tol, double tol, double start,
                       int has_stop, double stop)
{
    if (!isfinite(start))
        core_fail(c, "%s: startTime = %g is not finite", function, start);
    else if (has_stop && !(isfinite(stop) && stop >= start))
        core_fail(c, "%s: stopTime = %.17g must be finite and >= startTime = %.17g", function,
                  stop, start);
    else if (has_tol && !(isfinite(tol) && tol > 0.0))
        core_fail(c, "%s: tolerance = %g must be finite and > 0", function, tol);
    else
        return 1;
    return 0;
}

int core_step_ok(Core *c, double t, double h)
{
    if (!isfinite(t) || !(isfinite(h) && h > 0.0))
        core_fail(c, "%s: currentCommunicationPoint = %.17g and communicationStepSize = %.17g "
                     "must be finite, the step size > 0", c->names->do_step, t, h);
    else if (fabs(t - c->time) > 1e-9 * fmax(1.0, fabs(c->time)))
        core_fail(c, "%s: currentCommunicationPoint = %.17g is not the point the FMU reached, "
                     "%.17g (a step starts where the last one ended, or where %s put the FMU)",
                  c->names->do_step, t, c->time, c->names->set_state);
    else
        return 1;
    return 0;
}

int core_allowed(Core *c, const char *function, int modes)
{
    if (!(c->mode & modes)) {
        core_fail(c, "%s is not allowed %s", function, c->mode_name(c->mode));
        return 0;
    }
    if (c->slave.slave == NULL) {
        core_fail(c, "%s: the instance has no slave (%s failed); only %s and %s are possible",
                  function, c->names->reset, c->names->free_instance, c->names->reset);
        return 0;
    }
    return 1;
}

Status core_transition(Core *c, const char *function, int from, PyObject *method, int to)
{
    if (!core_allowed(c, function, from))
        return ST_ERROR;
    Status s = core_settle(c, slave_call0(c, &c->slave, method, core_log, function));
    if (s < ST_ERROR)
        c->mode = to;
    return s;
}

Status core_settle(Core *c, Status s)
{
    if (s >= ST_ERROR)
        c->mode = c->error_mode;
    return s;
}

/* -- instances ---------------------------------------------------------------------------- */

int core_open(Core *c, int fmi, const char *folder, const char *token, const char *token_what)
{
    char msg[FRONT_MESSAGE];
    const char *fn = c->names->instantiate;
    Record own;
    if (read_own_record(&own)) {
        c->record = own;
    } else if (!read_record(folder, &c->record)) {
        core_fail(c, "%s: cannot read the FMU's record %s (%s) nor the one next to its library "
                     "(%s)", fn, c->record.file, strerror(c->record.error), own.file);
        return 0;
    }
    if (token == NULL || strcmp(token, c->record.guid) != 0) {
        core_fail(c, "%s: wrong %s %s, expected %s (the %s in this FMU's modelDescription.xml)",
                  fn, token_what, token ? token : "(NULL)", c->record.guid, token_what);
        return 0;
    }
    if (!python_ready(&c->record, msg, sizeof msg)) {
        core_fail(c, "%s", msg);
        return 0;
    }
    snprintf(c->resources, sizeof c->resources, "%s", folder);
    return slave_open(c, &c->slave, fmi, &c->record, c->resources, c->name, c->visible,
                      core_log);
}

static void free_boxes_of(Core *c);

void *core_start(Core *c, int fmi, const char *folder, const char *token, const char *token_what,
                 uint32_t magic, int mode)
{
    if (!core_open(c, fmi, folder, token, token_what)) {
        core_free(c);
        return NULL;
    }
    c->magic = magic;
    c->mode = mode;
    return c;
}

void core_free(Core *c)
{
    if (c == NULL)
        return;
    core_close(c);
    free(c);
}

void core_close(Core *c)
{
    free_boxes_of(c);
    if (c->slave.slave != NULL)
        slave_close(&c->slave);
    for (size_t i = 0; i < c->n_enabled; i++)
        free(c->enabled[i]);
    free(c->enabled);
    free(c->name);
    c->enabled = NULL;
    c->name = NULL;
    c->n_enabled = 0;
    c->magic = 0;
}

Status core_reset(Core *c, int mode)
{
    if (!slave_reset(c, &c->slave, &c->record, c->resources, c->name, c->visible, core_log)) {
        c->mode = c->error_mode;
        return ST_ERROR;
    }
    c->mode = mode;
    c->start = c->time = 0.0;
    c->wants_to_terminate = 0;
    return ST_OK;
}

Status core_debug_logging(Core *c, int on, size_t n, const char *const categories[])
{
    const char *fn = c->names->debug_logging;
    char **copy = NULL;
    if (n > 0 && categories == NULL)
        return core_fail(c, "%s: categories is NULL with nCategories = %zu", fn, n);
    for (size_t i = 0; i < n; i++) {
        size_t k = 0;
        if (categories[i] == NULL)
            return core_fail(c, "%s: category %zu is NULL", fn, i);
        while (k < c->slave.n_categories && strcmp(c->slave.categories[k], categories[i]) != 0)
            k++;
        if (k == c->slave.n_categories)
            return core_fail(c, "%s: unknown log category '%.200s' (the modelDescription.xml "
                                "lists this FMU's LogCategories)", fn, categories[i]);
    }
    if (n > 0 && (copy = (char **)calloc(n, sizeof *copy)) == NULL)
        return core_fail(c, "%s: out of memory", fn);
    for (size_t i = 0; i < n; i++)
        if ((copy[i] = strdup(categories[i])) == NULL) {
            for (size_t j = 0; j < i; j++)
                free(copy[j]);
            free(copy);
            return core_fail(c, "%s: out of memory", fn);
        }
    for (size_t i = 0; i < c->n_enabled; i++)
        free(c->enabled[i]);
    free(c->enabled);
    c->enabled = copy;
    c->n_enabled = n;
    c->logging_on = on;
    return ST_OK;
}

int core_check_refs(Core *c, const char *function, int kind, const ValueRef vr[], size_t nvr,
                    const void *value)
{
    const Slave *s = &c->slave;
    const char *const *type = c->names->type;
    if (nvr == 0)
        return 1;
    if (vr == NULL || value == NULL) {
        core_fail(c, "%s: %s is NULL with nvr = %zu", function, vr == NULL ? "vr" : "value",
                  nvr);
        return 0;
    }
    for (size_t i = 0; i < nvr; i++) {
        ValueRef r = vr[i];
        if (r >= s->n_vars || s->kind[r] == VAR_NONE) {
            core_fail(c, "%s: no variable has value reference %u", function, r);
            return 0;
        }
        if (s->kind[r] != kind) {
            core_fail(c, "%s: %s (value reference %u) is of type %s, not %s", function,
                      s->names[r], r, type[s->kind[r]], type[kind]);
            return 0;
        }
    }
    return 1;
}

/* -- FMU states: handles of this library ----------------------------------------------------- */

typedef struct Box {
    uint32_t magic;
    struct Box *next;
    Core *owner;
    BlobFields fields;
    PyObject *state;  /* the slave's state object */
    char *bytes;      /* its serialised form, once asked for */
    size_t n_bytes;
} Box;

static pthread_mutex_t boxes_lock = PTHREAD_MUTEX_INITIALIZER;
static Box *boxes; /* every live state of every instance of this library copy */

/* Freed boxes are kept (emptied) for a while before their memory goes back to malloc, so that a
   host's dangling pointer to a state it freed is not the address of a new one: it is refused
   as long as fewer than QUARANTINE states were freed since. */
#define QUARANTINE 64
static Box *quarantine[QUARANTINE];
static size_t quarantined;

static Box *find_box(const void *p)
{
    Box *b;
    pthread_mutex_lock(&boxes_lock);
    for (b = boxes; b != NULL && (const void *)b != p; b = b->next)
        ;
    pthread_mutex_unlock(&boxes_lock);
    return b;
}

static Box *new_box(Core *owner)
{
    Box *b = (Box *)calloc(1, sizeof *b);
    if (b == NULL)
        return NULL;
    b->magic = STATE_MAGIC;
    b->owner = owner;
    pthread_mutex_lock(&boxes_lock);
    b->next = boxes;
    boxes = b;
    pthread_mutex_unlock(&boxes_lock);
    return b;
}

static void clear_box(Box *b)
{
    slave_release(b->state);
    b->state = NULL;
    free(b->bytes);
    b->bytes = NULL;
    b->n_bytes = 0;
}

static void free_box(Box *b)
{
    clear_box(b);
    b->magic = 0;
    pthread_mutex_lock(&boxes_lock);
    for (Box **p = &boxes; *p != NULL; p = &(*p)->next)
        if (*p == b) {
            *p = b->next;
            break;
        }
    Box *oldest = quarantine[quarantined % QUARANTINE];
    quarantine[quarantined++ % QUARANTINE] = b;
    pthread_mutex_unlock(&boxes_lock);
    free(oldest);
}

static void free_boxes_of(Core *c)
{
    for (;;) {
        Box *b;
        pthread_mutex_lock(&boxes_lock);
        for (b = boxes; b != NULL && b->owner != c; b = b->next)
            ;
        pthread_mutex_unlock(&boxes_lock);
        if (b == NULL)
            return;
        free_box(b);
    }
}

/* a state handle of this library, or NULL (logged, error state) */
static Box *state_arg(Core *c, const char *function, const void *p)
{
    Box *b = p ? find_box(p) : NULL;
    if (b == NULL)
        core_fail(c, "%s: %s is not an FMU state of this FMU (not returned by %s or %s of %s, or "
                     "already freed)", function, p ? "the state" : "FMUstate NULL",
                  c->names->get_state, c->names->deserialize, c->record.slave_class);
    return b;
}

/* The slave's state object (NULL: its call failed, logged) and the instance's fields in the
   box b (a new one if NULL), *state set to it; fn: the call, for messages. */
static Status keep(Core *c, const char *fn, Box *b, PyObject *object, const BlobFields *fields,
                   void **state)
{
    if (object == NULL)
        return core_settle(c, ST_ERROR);
    if (b == NULL && (b = new_box(c)) == NULL) {
        slave_release(object);
        return core_fail(c, "%s: out of memory", fn);
    }
    clear_box(b);
    b->state = object;
    b->fields = *fields;
    *state = b;
    return ST_OK;
}

Status core_get_state(Core *c, void **state)
{
    const char *fn = c->names->get_state;
    if (state == NULL)
        return core_fail(c, "%s: FMUstate is NULL", fn);
    Box *b = NULL;
    if (*state != NULL && (b = state_arg(c, fn, *state)) == NULL)
        return ST_ERROR;
    BlobFields fields = {c->mode, c->wants_to_terminate, c->time, c->start};
    return keep(c, fn, b, slave_get_state(c, &c->slave, core_log), &fields, state);
}

Status core_set_state(Core *c, void *state)
{
    Box *b = state_arg(c, c->names->set_state, state);
    if (b == NULL)
        return ST_ERROR;
    Status s = core_settle(c, slave_set_state(c, &c->slave, core_log, b->state));
    if (s < ST_ERROR) /* (FMI 3.0: the state may have other structural parameters) */
        s = core_settle(c, slave_sizes(c, &c->slave, core_log));
    if (s < ST_ERROR) {
        c->mode = b->fields.mode;
        c->wants_to_terminate = b->fields.wants_to_terminate;
        c->time = b->fields.time;
        c->start = b->fields.start;
    }
    return s;
}

Status core_free_state(Core *c, void **state)
{
    const char *fn = c->names->free_state;
    if (state == NULL)
        return core_fail(c, "%s: FMUstate is NULL", fn);
    if (*state == NULL)
        return ST_OK;
    Box *b = state_arg(c, fn, *state);
    if (b == NULL)
        return ST_ERROR;
    free_box(b);
    *state = NULL;
    return ST_OK;
}

/* the box's serialised form (computed once) */
static Status serialised(Core *c, Box *b)
{
    if (b->bytes != NULL)
        return ST_OK;
    char *payload = NULL;
    size_t n = 0;
    Status s = slave_state_bytes(c, &c->slave, core_log, b->state, &payload, &n);
    if (s >= ST_ERROR)
        return core_settle(c, s);
    b->n_bytes = blob_size(n);
    b->bytes = (char *)malloc(b->n_bytes);
    if (b->bytes == NULL) {
        free(payload);
        return core_fail(c, "serialising the FMU state: out of memory");
    }
    blob_write(b->bytes, c->record.guid, &b->fields, payload, n);
    free(payload);
    return s;
}

Status core_state_size(Core *c, void *state, size_t *size)
{
    const char *fn = c->names->state_size;
    if (size == NULL)
        return core_fail(c, "%s: size is NULL", fn);
    Box *b = state_arg(c, fn, state);
    if (b == NULL)
        return ST_ERROR;
    Status s = serialised(c, b);
    if (s < ST_ERROR)
        *size = b->n_bytes;
    return s;
}

Status core_serialize(Core *c, void *state, char *out, size_t size)
{
    const char *fn = c->names->serialize;
    Box *b = state_arg(c, fn, state);
    if (b == NULL)
        return ST_ERROR;
    if (out == NULL)
        return core_fail(c, "%s: serializedState is NULL", fn);
    Status s = serialised(c, b);
    if (s >= ST_ERROR)
        return s;
    if (size < b->n_bytes)
        return core_fail(c, "%s: the buffer has %zu bytes, the state needs %zu (%s)", fn, size,
                         b->n_bytes, c->names->state_size);
    memcpy(out, b->bytes, b->n_bytes);
    return s;
}

Status core_deserialize(Core *c, const char *blob, size_t size, void **state)
{
    const char *fn = c->names->deserialize;
    BlobFields fields;
    const char *payload;
    size_t n;
    char why[512];
    if (blob == NULL || state == NULL)
        return core_fail(c, "%s: %s is NULL", fn, blob == NULL ? "serializedState" : "FMUstate");
    if (!blob_read(blob, size, c->record.guid, &fields, &payload, &n, why, sizeof why))
        return core_fail(c, "%s: %s", fn, why);
    if (!(fields.mode & c->all_modes) || (fields.mode & (fields.mode - 1)) ||
        (fields.wants_to_terminate != 0 && fields.wants_to_terminate != 1) ||
        !isfinite(fields.time) || !isfinite(fields.start))
        return core_fail(c, "%s: the state's fields are out of range (state machine %d, time "
                            "%g, start %g)", fn, fields.mode, fields.time, fields.start);
    Box *b = *state != NULL ? find_box(*state) : NULL;
    return keep(c, fn, b, slave_state_from(c, &c->slave, core_log, payload, n), &fields, state);
}
