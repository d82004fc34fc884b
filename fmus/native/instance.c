#include "instance.h"
#include "python_repr.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#define INSTANCE_MAGIC 0x50414649u   /* "PAFI": a live instance */
#define FREED_MAGIC 0x44454144u      /* "DEAD" */
#define STATE_MAGIC "PAFMUST1"
/* A doStep may start this fraction of its step away from where the last one ended (as
 * in fmus/framework.py: hosts passing times as integer nanoseconds differ in the last
 * bits). */
#define TIME_TOLERANCE 1e-6
#define MODEL_DATA(instance, offset) ((char *)(instance)->values + (offset))

/* The header of an FMU state blob; the values and the core follow it. */
typedef struct {
    char magic[8];
    char identifier[64];
    uint64_t values_size;
    uint64_t core_size;
    int32_t fmi_state;
    double start_time;
    double time;
} StateHeader;

static const char *state_name(FmiState state)
{
    switch (state) {
    case STATE_INSTANTIATED: return "instantiated";
    case STATE_INITIALIZATION: return "initialization mode";
    case STATE_STEP: return "step mode";
    case STATE_TERMINATED: return "terminated";
    default: return "error";
    }
}

static const char *causality_name(Causality causality)
{
    return causality == CAUSALITY_PARAMETER ? "parameter"
         : causality == CAUSALITY_INPUT ? "input" : "output";
}

int model_error(ModelMessage *message, const char *format, ...)
{
    va_list args;
    va_start(args, format);
    vsnprintf(message->text, sizeof message->text, format, args);
    va_end(args);
    return MODEL_ERROR;
}

static Status vlog(Instance *instance, Status status, const char *call, const char *format,
                   va_list args)
{
    char text[1024];
    int used;
    if (status >= STATUS_ERROR)
        instance->state = STATE_ERROR;
    if (instance->log == NULL || (status < STATUS_ERROR && !instance->debug_logging))
        return status;
    used = snprintf(text, sizeof text, "%s: %s: ", MODEL.identifier, call);
    if (used < 0 || (size_t)used >= sizeof text)
        used = 0;
    vsnprintf(text + used, sizeof text - (size_t)used, format, args);
    instance->log(instance->host, instance->name, status,
                  status >= STATUS_ERROR ? "logStatusError"
                  : status == STATUS_WARNING ? "logStatusWarning" : "logAll", text);
    return status;
}

Status instance_log(Instance *instance, Status status, const char *call, const char *format,
                    ...)
{
    va_list args;
    Status result;
    va_start(args, format);
    result = vlog(instance, status, call, format, args);
    va_end(args);
    return result;
}

static void set_start_values(Instance *instance)
{
    size_t i;
    for (i = 0; i < MODEL.n_variables; i++) {
        const VariableInfo *v = &MODEL.variables[i];
        if (v->type == VARIABLE_REAL)
            *(double *)MODEL_DATA(instance, v->offset) = v->start;
        else
            *(int32_t *)MODEL_DATA(instance, v->offset) = (int32_t)v->start;
    }
    memset(instance->core, 0, MODEL.core_size);
    instance->start_time = instance->time = 0.0;
}

Instance *instance_new(const char *name, LogSink log, void *host, int debug_logging,
                       Allocate allocate, Release release)
{
    Instance *instance;
    size_t length;
    if (name == NULL || allocate == NULL || release == NULL)
        return NULL;
    instance = allocate(1, sizeof *instance);
    if (instance == NULL)
        return NULL;
    length = strlen(name);
    instance->name = allocate(length + 1, 1);
    instance->values = allocate(1, MODEL.values_size);
    instance->core = allocate(1, MODEL.core_size ? MODEL.core_size : 1);
    if (instance->name == NULL || instance->values == NULL || instance->core == NULL) {
        release(instance->name);
        release(instance->values);
        release(instance->core);
        release(instance);
        return NULL;
    }
    memcpy(instance->name, name, length + 1);
    instance->magic = INSTANCE_MAGIC;
    instance->log = log;
    instance->host = host;
    instance->debug_logging = debug_logging;
    instance->allocate = allocate;
    instance->release = release;
    instance->state = STATE_INSTANTIATED;
    instance->time_reference = NO_TIME_REFERENCE;
    set_start_values(instance);
    return instance;
}

void instance_free(Instance *instance)
{
    Release release;
    if (instance == NULL || instance->magic != INSTANCE_MAGIC)
        return;
    release = instance->release;
    instance->magic = FREED_MAGIC;
    release(instance->name);
    release(instance->values);
    release(instance->core);
    release(instance);
}

Status instance_check(Instance *instance, const char *call)
{
    /* A freed or foreign pointer cannot be logged to; the status says it. */
    return instance != NULL && instance->magic == INSTANCE_MAGIC ? STATUS_OK : STATUS_ERROR;
}

static Status require(Instance *instance, const char *call, int allowed)
{
    if (allowed & (1 << instance->state))
        return STATUS_OK;
    return instance_log(instance, STATUS_ERROR, call, "not allowed in state %s",
                        state_name(instance->state));
}

#define IN(state) (1 << (state))

/* -- values ---------------------------------------------------------------------------- */

static void range_text(const VariableInfo *v, char *text, size_t size)
{
    size_t used = 0;
    size_t i;
    if (v->allowed != NULL) {
        used += (size_t)snprintf(text, size, "one of");
        for (i = 0; i < v->n_allowed && used < size; i++)
            used += (size_t)snprintf(text + used, size - used, " %ld", (long)v->allowed[i]);
        return;
    }
    char low[PYTHON_REPR_SIZE], high[PYTHON_REPR_SIZE];
    python_repr(v->min, low);
    python_repr(v->max, high);
    if (isfinite(v->min) && isfinite(v->max))
        snprintf(text, size, "in %s%s, %s]", v->min_exclusive ? "(" : "[", low, high);
    else if (isfinite(v->min))
        snprintf(text, size, "%s %s", v->min_exclusive ? ">" : ">=", low);
    else if (isfinite(v->max))
        snprintf(text, size, "<= %s", high);
    else
        snprintf(text, size, "finite");
}

/* STATUS_OK or the logged error naming the variable, its value and what it must be. */
static Status check_value(Instance *instance, const char *call, const VariableInfo *v)
{
    char allowed[256], value[PYTHON_REPR_SIZE];
    int ok;
    if (v->type == VARIABLE_REAL) {
        const double x = *(const double *)MODEL_DATA(instance, v->offset);
        ok = isfinite(x) && (v->min_exclusive ? x > v->min : x >= v->min) && x <= v->max;
        if (ok)
            return STATUS_OK;
        range_text(v, allowed, sizeof allowed);
        return instance_log(instance, STATUS_ERROR, call, "%s %s = %s %s (allowed: %s%s%s)",
                            causality_name(v->causality), v->name, python_repr(x, value),
                            isfinite(x) ? "is outside its range" : "is not finite", allowed,
                            *v->unit ? " " : "", v->unit);
    } else {
        const int32_t x = *(const int32_t *)MODEL_DATA(instance, v->offset);
        size_t i;
        ok = (double)x >= v->min && (double)x <= v->max
             && !(v->min_exclusive && (double)x == v->min);
        if (ok && v->allowed != NULL) {
            ok = 0;
            for (i = 0; i < v->n_allowed; i++)
                ok |= v->allowed[i] == x;
        }
        if (ok)
            return STATUS_OK;
        range_text(v, allowed, sizeof allowed);
        return instance_log(instance, STATUS_ERROR, call, "%s %s = %ld is not allowed: %s",
                            causality_name(v->causality), v->name, (long)x, allowed);
    }
}

static Status check_causality(Instance *instance, const char *call, Causality causality)
{
    size_t i;
    for (i = 0; i < MODEL.n_variables; i++) {
        const VariableInfo *v = &MODEL.variables[i];
        if (v->causality == causality && check_value(instance, call, v) != STATUS_OK)
            return STATUS_ERROR;
    }
    return STATUS_OK;
}

static Status check_outputs(Instance *instance, const char *call, double t)
{
    size_t i;
    for (i = 0; i < MODEL.n_variables; i++) {
        const VariableInfo *v = &MODEL.variables[i];
        if (v->causality == CAUSALITY_OUTPUT && v->type == VARIABLE_REAL) {
            const double x = *(const double *)MODEL_DATA(instance, v->offset);
            char value[PYTHON_REPR_SIZE], time[PYTHON_REPR_SIZE];
            if (!isfinite(x))
                return instance_log(instance, STATUS_ERROR, call,
                                    "output %s = %s is not finite at t = %s s", v->name,
                                    python_repr(x, value), python_repr(t, time));
        }
    }
    return STATUS_OK;
}

static const VariableInfo *variable(Instance *instance, const char *call, uint32_t vr,
                                    VariableType type)
{
    const VariableInfo *v;
    if (vr >= MODEL.n_variables) {
        instance_log(instance, STATUS_ERROR, call, "no variable has value reference %lu",
                     (unsigned long)vr);
        return NULL;
    }
    v = &MODEL.variables[vr];
    if (v->type != type) {
        instance_log(instance, STATUS_ERROR, call, "%s (value reference %lu) is %s variable",
                     v->name, (unsigned long)vr,
                     v->type == VARIABLE_REAL ? "a Real (Float64)" : "an Integer (Int32)");
        return NULL;
    }
    return v;
}

static Status check_arrays(Instance *instance, const char *call, const uint32_t vr[],
                           size_t n, const void *values)
{
    if (n > 0 && (vr == NULL || values == NULL))
        return instance_log(instance, STATUS_ERROR, call,
                            "NULL value reference or value array for %lu values",
                            (unsigned long)n);
    return STATUS_OK;
}

/* While initializing, outputs follow the parameters and inputs set so far (FMI 2.0 lets
 * an importer read them before exitInitializationMode); nothing is logged while values
 * may still be half set. */
static void preview_outputs(Instance *instance)
{
    size_t i;
    for (i = 0; i < MODEL.n_variables; i++) {
        const VariableInfo *v = &MODEL.variables[i];
        if (v->causality != CAUSALITY_OUTPUT) {
            const double x = v->type == VARIABLE_REAL
                ? *(const double *)MODEL_DATA(instance, v->offset)
                : (double)*(const int32_t *)MODEL_DATA(instance, v->offset);
            int ok = isfinite(x) && (v->min_exclusive ? x > v->min : x >= v->min)
                     && x <= v->max;
            if (ok && v->allowed != NULL) {
                size_t j;
                ok = 0;
                for (j = 0; j < v->n_allowed; j++)
                    ok |= v->allowed[j] == (int32_t)x;
            }
            if (!ok)
                return;
        }
    }
    MODEL.initialize(instance->core, instance->values, instance->start_time,
                     &instance->message);
}

static Status before_get(Instance *instance, const char *call)
{
    if (require(instance, call, IN(STATE_INSTANTIATED) | IN(STATE_INITIALIZATION)
                | IN(STATE_STEP) | IN(STATE_TERMINATED) | IN(STATE_ERROR)) != STATUS_OK)
        return STATUS_ERROR;
    if (instance->state == STATE_INITIALIZATION)
        preview_outputs(instance);
    return STATUS_OK;
}

static Status check_settable(Instance *instance, const char *call, const VariableInfo *v)
{
    if (v->causality == CAUSALITY_OUTPUT)
        return instance_log(instance, STATUS_ERROR, call, "output %s cannot be set", v->name);
    if (instance->state == STATE_TERMINATED || instance->state == STATE_ERROR)
        return instance_log(instance, STATUS_ERROR, call, "%s cannot be set in state %s",
                            v->name, state_name(instance->state));
    if (v->causality == CAUSALITY_PARAMETER && instance->state == STATE_STEP)
        return instance_log(instance, STATUS_ERROR, call,
                            "parameter %s is fixed: it can be set only before "
                            "ExitInitializationMode", v->name);
    return STATUS_OK;
}

Status instance_get_real(Instance *instance, const char *call, const uint32_t vr[], size_t n,
                         double values[])
{
    size_t i;
    if (check_arrays(instance, call, vr, n, values) != STATUS_OK
        || before_get(instance, call) != STATUS_OK)
        return STATUS_ERROR;
    for (i = 0; i < n; i++) {
        const VariableInfo *v;
        if (vr[i] == instance->time_reference) {
            values[i] = instance->time;
            continue;
        }
        v = variable(instance, call, vr[i], VARIABLE_REAL);
        if (v == NULL)
            return STATUS_ERROR;
        values[i] = *(const double *)MODEL_DATA(instance, v->offset);
    }
    return STATUS_OK;
}

Status instance_get_integer(Instance *instance, const char *call, const uint32_t vr[],
                            size_t n, int32_t values[])
{
    size_t i;
    if (check_arrays(instance, call, vr, n, values) != STATUS_OK
        || before_get(instance, call) != STATUS_OK)
        return STATUS_ERROR;
    for (i = 0; i < n; i++) {
        const VariableInfo *v = variable(instance, call, vr[i], VARIABLE_INTEGER);
        if (v == NULL)
            return STATUS_ERROR;
        values[i] = *(const int32_t *)MODEL_DATA(instance, v->offset);
    }
    return STATUS_OK;
}

Status instance_set_real(Instance *instance, const char *call, const uint32_t vr[], size_t n,
                         const double values[])
{
    size_t i;
    if (check_arrays(instance, call, vr, n, values) != STATUS_OK)
        return STATUS_ERROR;
    for (i = 0; i < n; i++) {
        const VariableInfo *v;
        if (vr[i] == instance->time_reference)
            return instance_log(instance, STATUS_ERROR, call, "time cannot be set");
        v = variable(instance, call, vr[i], VARIABLE_REAL);
        if (v == NULL || check_settable(instance, call, v) != STATUS_OK)
            return STATUS_ERROR;
        *(double *)MODEL_DATA(instance, v->offset) = values[i];
    }
    return STATUS_OK;
}

Status instance_set_integer(Instance *instance, const char *call, const uint32_t vr[],
                            size_t n, const int32_t values[])
{
    size_t i;
    if (check_arrays(instance, call, vr, n, values) != STATUS_OK)
        return STATUS_ERROR;
    for (i = 0; i < n; i++) {
        const VariableInfo *v = variable(instance, call, vr[i], VARIABLE_INTEGER);
        if (v == NULL || check_settable(instance, call, v) != STATUS_OK)
            return STATUS_ERROR;
        *(int32_t *)MODEL_DATA(instance, v->offset) = values[i];
    }
    return STATUS_OK;
}

Status instance_no_variables(Instance *instance, const char *call, const uint32_t vr[],
                             size_t n, const char *type)
{
    if (n == 0)
        return STATUS_OK;
    if (vr == NULL)
        return instance_log(instance, STATUS_ERROR, call, "NULL value reference array");
    if (vr[0] < MODEL.n_variables)
        return instance_log(instance, STATUS_ERROR, call, "%s (value reference %lu) is not "
                            "a %s variable", MODEL.variables[vr[0]].name,
                            (unsigned long)vr[0], type);
    return instance_log(instance, STATUS_ERROR, call, "no variable has value reference %lu",
                        (unsigned long)vr[0]);
}

Status instance_unsupported(Instance *instance, const char *call)
{
    return instance_log(instance, STATUS_ERROR, call, "not supported by this FMU");
}

/* -- the state machine ------------------------------------------------------------------ */

Status instance_setup(Instance *instance, const char *call, double start_time)
{
    char value[PYTHON_REPR_SIZE];
    if (require(instance, call, IN(STATE_INSTANTIATED)) != STATUS_OK)
        return STATUS_ERROR;
    if (!isfinite(start_time))
        return instance_log(instance, STATUS_ERROR, call, "start time %s is not finite",
                            python_repr(start_time, value));
    instance->start_time = instance->time = start_time;
    return STATUS_OK;
}

Status instance_enter_initialization(Instance *instance, const char *call)
{
    if (require(instance, call, IN(STATE_INSTANTIATED)) != STATUS_OK)
        return STATUS_ERROR;
    instance->state = STATE_INITIALIZATION;
    return STATUS_OK;
}

Status instance_exit_initialization(Instance *instance, const char *call)
{
    if (require(instance, call, IN(STATE_INITIALIZATION)) != STATUS_OK
        || check_causality(instance, call, CAUSALITY_PARAMETER) != STATUS_OK
        || check_causality(instance, call, CAUSALITY_INPUT) != STATUS_OK)
        return STATUS_ERROR;
    instance->message.text[0] = '\0';
    if (MODEL.initialize(instance->core, instance->values, instance->start_time,
                         &instance->message) != MODEL_OK)
        return instance_log(instance, STATUS_ERROR, call, "%s", instance->message.text);
    if (check_outputs(instance, call, instance->start_time) != STATUS_OK)
        return STATUS_ERROR;
    instance->time = instance->start_time;
    instance->state = STATE_STEP;
    return STATUS_OK;
}

Status instance_do_step(Instance *instance, const char *call, double t, double dt)
{
    char a[PYTHON_REPR_SIZE], b[PYTHON_REPR_SIZE];
    if (instance->state != STATE_STEP)
        return require(instance, call, IN(STATE_STEP));
    if (!(dt > 0.0 && isfinite(dt)))
        return instance_log(instance, STATUS_ERROR, call,
                            "communication step %s s: it must be finite and > 0",
                            python_repr(dt, a));
    if (!(fabs(t - instance->time) <= TIME_TOLERANCE * dt))
        return instance_log(instance, STATUS_ERROR, call,
                            "step at t = %s s, but the instance is at t = %s s (a step "
                            "starts where the last one ended, or at a restored state's time)",
                            python_repr(t, a), python_repr(instance->time, b));
    if (check_causality(instance, call, CAUSALITY_INPUT) != STATUS_OK)
        return STATUS_ERROR;
    instance->message.text[0] = '\0';
    if (MODEL.do_step(instance->core, instance->values, t, dt, &instance->message)
        != MODEL_OK)
        return instance_log(instance, STATUS_ERROR, call, "at t = %s s: %s",
                            python_repr(t, a), instance->message.text);
    if (check_outputs(instance, call, t + dt) != STATUS_OK)
        return STATUS_ERROR;
    instance->time = t + dt;
    return STATUS_OK;
}

Status instance_terminate(Instance *instance, const char *call)
{
    /* After an error FMI allows only Reset/FreeInstance (and a state restore); accepting
     * Terminate too is the lenient reading, as the Python FMUs do. */
    if (require(instance, call, IN(STATE_INITIALIZATION) | IN(STATE_STEP) | IN(STATE_ERROR))
        != STATUS_OK)
        return STATUS_ERROR;
    instance->state = STATE_TERMINATED;
    return STATUS_OK;
}

Status instance_reset(Instance *instance, const char *call)
{
    set_start_values(instance);
    instance->state = STATE_INSTANTIATED;
    return STATUS_OK;
}

/* -- FMU states ------------------------------------------------------------------------- */

size_t instance_state_size(void)
{
    return sizeof(StateHeader) + MODEL.values_size + MODEL.core_size;
}

static void write_header(const Instance *instance, StateHeader *header)
{
    memset(header, 0, sizeof *header);
    memcpy(header->magic, STATE_MAGIC, sizeof header->magic);
    strncpy(header->identifier, MODEL.identifier, sizeof header->identifier - 1);
    header->values_size = MODEL.values_size;
    header->core_size = MODEL.core_size;
    header->fmi_state = (int32_t)instance->state;
    header->start_time = instance->start_time;
    header->time = instance->time;
}

/* NULL if `bytes` are a state of this model saved in initialization or step mode, else
 * why not (a static string, or `why` filled in). */
static const char *foreign_state(const unsigned char *bytes, size_t size, char *why,
                                 size_t why_size)
{
    StateHeader header;
    StateHeader expected;
    if (bytes == NULL || size < sizeof header)
        return "has the wrong size for a state of this model";
    memcpy(&header, bytes, sizeof header);
    if (memcmp(header.magic, STATE_MAGIC, sizeof header.magic) != 0)
        return "is not a state of this model";
    memset(&expected, 0, sizeof expected);
    strncpy(expected.identifier, MODEL.identifier, sizeof expected.identifier - 1);
    if (memcmp(header.identifier, expected.identifier, sizeof header.identifier) != 0) {
        header.identifier[sizeof header.identifier - 1] = '\0';
        snprintf(why, why_size, "is a state of %s, not of this model", header.identifier);
        return why;
    }
    if (size != instance_state_size() || header.values_size != MODEL.values_size
        || header.core_size != MODEL.core_size)
        return "has the wrong size for a state of this model (another build?)";
    if (header.fmi_state != STATE_INITIALIZATION && header.fmi_state != STATE_STEP)
        return "was not saved in initialization or step mode";
    if (!isfinite(header.time) || !isfinite(header.start_time))
        return "holds a non-finite time";
    return NULL;
}

Status instance_get_state(Instance *instance, const char *call, void **state)
{
    unsigned char *blob;
    StateHeader header;
    char why[128];
    if (state == NULL)
        return instance_log(instance, STATUS_ERROR, call, "NULL state pointer");
    if (require(instance, call, IN(STATE_INITIALIZATION) | IN(STATE_STEP)) != STATUS_OK)
        return STATUS_ERROR;
    blob = *state;  /* FMI: a non-NULL *state is a state of ours to overwrite */
    if (blob == NULL || foreign_state(blob, instance_state_size(), why, sizeof why) != NULL) {
        blob = instance->allocate(1, instance_state_size());
        if (blob == NULL)
            return instance_log(instance, STATUS_ERROR, call, "out of memory");
    }
    write_header(instance, &header);
    memcpy(blob, &header, sizeof header);
    memcpy(blob + sizeof header, instance->values, MODEL.values_size);
    memcpy(blob + sizeof header + MODEL.values_size, instance->core, MODEL.core_size);
    *state = blob;
    return STATUS_OK;
}

Status instance_set_state(Instance *instance, const char *call, const void *state)
{
    const unsigned char *blob = state;
    char text[128];
    const char *why = foreign_state(blob, instance_state_size(), text, sizeof text);
    StateHeader header;
    if (why != NULL)
        return instance_log(instance, STATUS_ERROR, call, "the FMU state to restore %s", why);
    memcpy(&header, blob, sizeof header);
    memcpy(instance->values, blob + sizeof header, MODEL.values_size);
    memcpy(instance->core, blob + sizeof header + MODEL.values_size, MODEL.core_size);
    instance->state = (FmiState)header.fmi_state;
    instance->start_time = header.start_time;
    instance->time = header.time;
    return STATUS_OK;
}

Status instance_free_state(Instance *instance, const char *call, void **state)
{
    if (state == NULL || *state == NULL)
        return STATUS_OK;
    instance->release(*state);
    *state = NULL;
    return STATUS_OK;
}

Status instance_serialize_state(Instance *instance, const char *call, const void *state,
                                unsigned char bytes[], size_t size)
{
    char text[128];
    const char *why = foreign_state(state, instance_state_size(), text, sizeof text);
    if (why != NULL)
        return instance_log(instance, STATUS_ERROR, call, "the FMU state %s", why);
    if (bytes == NULL || size < instance_state_size())
        return instance_log(instance, STATUS_ERROR, call,
                            "buffer of %lu bytes for a state of %lu bytes",
                            (unsigned long)size, (unsigned long)instance_state_size());
    memcpy(bytes, state, instance_state_size());
    return STATUS_OK;
}

Status instance_deserialize_state(Instance *instance, const char *call,
                                  const unsigned char bytes[], size_t size, void **state)
{
    char text[128];
    const char *why = foreign_state(bytes, size, text, sizeof text);
    unsigned char *blob;
    if (state == NULL)
        return instance_log(instance, STATUS_ERROR, call, "NULL state pointer");
    if (why != NULL)
        return instance_log(instance, STATUS_ERROR, call, "the serialized FMU state %s", why);
    blob = instance->allocate(1, instance_state_size());
    if (blob == NULL)
        return instance_log(instance, STATUS_ERROR, call, "out of memory");
    memcpy(blob, bytes, instance_state_size());
    *state = blob;
    return STATUS_OK;
}
