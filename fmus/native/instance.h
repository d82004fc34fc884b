/* One FMU instance of the model (MODEL, model.h), independent of the FMI version: the
 * FMI state machine, the values and their checks, the log, FMU states. The C counterpart
 * of fmus/framework.py's CoreSlave; fmi2_functions.c and fmi3_functions.c map the FMI
 * 2.0 and 3.0 entry points onto it. Nothing here aborts or exits: every misuse is a
 * status with a log message naming the call, the variable and the value. */
#ifndef PASSIVE_ARM_INSTANCE_H
#define PASSIVE_ARM_INSTANCE_H

#include <stddef.h>
#include <stdint.h>

#include "model.h"

/* The numeric values of fmi2Status and fmi3Status alike. */
typedef enum {
    STATUS_OK = 0,
    STATUS_WARNING = 1,
    STATUS_DISCARD = 2,
    STATUS_ERROR = 3,
    STATUS_FATAL = 4
} Status;

typedef enum {
    STATE_INSTANTIATED,
    STATE_INITIALIZATION,
    STATE_STEP,
    STATE_TERMINATED,
    STATE_ERROR
} FmiState;

/* The host's logger, called with a finished message (no format string). */
typedef void (*LogSink)(void *host, const char *instance_name, Status status,
                        const char *category, const char *message);
typedef void *(*Allocate)(size_t count, size_t size);
typedef void (*Release)(void *pointer);

typedef struct Instance {
    uint32_t magic;
    char *name;
    LogSink log;
    void *host;
    int debug_logging;
    Allocate allocate;
    Release release;
    FmiState state;
    double start_time;
    double time;                 /* where the next step must start */
    void *values;                /* ModelValues */
    void *core;
    ModelMessage message;
    /* FMI 3.0 declares the independent variable time: its value reference, read as a
     * Float64 (NO_TIME_REFERENCE in FMI 2.0, which does not). */
    uint32_t time_reference;
} Instance;

#define NO_TIME_REFERENCE UINT32_MAX

/* NULL (nothing to free) if memory is short or `name` is NULL. */
Instance *instance_new(const char *name, LogSink log, void *host, int debug_logging,
                       Allocate allocate, Release release);
void instance_free(Instance *instance);
/* Logs "call: text" with status (errors always, the rest with debug logging on); returns
 * the status. An error status also puts the instance in STATE_ERROR. */
Status instance_log(Instance *instance, Status status, const char *call, const char *format,
                    ...);
/* STATUS_ERROR, logged, when the instance is NULL or freed; else STATUS_OK. */
Status instance_check(Instance *instance, const char *call);

Status instance_setup(Instance *instance, const char *call, double start_time);
Status instance_enter_initialization(Instance *instance, const char *call);
Status instance_exit_initialization(Instance *instance, const char *call);
Status instance_do_step(Instance *instance, const char *call, double t, double dt);
Status instance_terminate(Instance *instance, const char *call);
Status instance_reset(Instance *instance, const char *call);

Status instance_get_real(Instance *instance, const char *call, const uint32_t vr[], size_t n,
                         double values[]);
Status instance_set_real(Instance *instance, const char *call, const uint32_t vr[], size_t n,
                         const double values[]);
Status instance_get_integer(Instance *instance, const char *call, const uint32_t vr[],
                            size_t n, int32_t values[]);
Status instance_set_integer(Instance *instance, const char *call, const uint32_t vr[],
                            size_t n, const int32_t values[]);
/* A getter or setter of a type no variable has: OK for n = 0, else the unknown reference. */
Status instance_no_variables(Instance *instance, const char *call, const uint32_t vr[],
                             size_t n, const char *type);
/* A call the model does not support. */
Status instance_unsupported(Instance *instance, const char *call);

/* FMU states: opaque blobs holding the FMI state, the time, the values and the core. */
Status instance_get_state(Instance *instance, const char *call, void **state);
Status instance_set_state(Instance *instance, const char *call, const void *state);
Status instance_free_state(Instance *instance, const char *call, void **state);
size_t instance_state_size(void);
Status instance_serialize_state(Instance *instance, const char *call, const void *state,
                                unsigned char bytes[], size_t size);
Status instance_deserialize_state(Instance *instance, const char *call,
                                  const unsigned char bytes[], size_t size, void **state);

#endif
