/* The contract between the shared FMI layer (fmi2_functions.c, fmi3_functions.c over
 * instance.c) and one model, the C counterpart of fmus/framework.py's CoreSlave hooks.
 *
 * A model's variables are declared once, in Python (fmus/models/<name>.py); the build
 * generates from them "model_variables.h": the struct ModelValues with one field per
 * variable (double for Real/Float64, int32_t for Integer/Int32, named as the variable) and
 * the table MODEL_VARIABLES (value reference = index) the layer reads and checks values
 * through. A model's glue (fmus/native/models/<name>.c) maps ModelValues onto a C core
 * from plant/native/ or controller/native/ and defines the one ModelClass MODEL.
 *
 * The core is plain data (no pointers, no allocation): an FMU state is a copy of the
 * values and the core, so get/set/serialize FMU state need nothing from the model.
 * ISO C99, libm only. */
#ifndef PASSIVE_ARM_MODEL_H
#define PASSIVE_ARM_MODEL_H

#include <stddef.h>
#include <stdint.h>

typedef enum { VARIABLE_REAL, VARIABLE_INTEGER } VariableType;
typedef enum { CAUSALITY_PARAMETER, CAUSALITY_INPUT, CAUSALITY_OUTPUT } Causality;

typedef struct {
    const char *name;
    VariableType type;
    Causality causality;
    size_t offset;             /* of the value in ModelValues */
    const char *unit;          /* "" for none */
    double start;
    double min, max;           /* -HUGE_VAL / HUGE_VAL when unbounded */
    int min_exclusive;         /* the value must be > min, not >= min */
    const int32_t *allowed;    /* an enumeration's values, or NULL */
    size_t n_allowed;
} VariableInfo;

/* Where a model writes why it refused: the layer logs it with the FMI status. */
typedef struct {
    char text[512];
} ModelMessage;

/* Write a message (printf format) and return MODEL_ERROR: `return model_error(m, ...)`. */
int model_error(ModelMessage *message, const char *format, ...);

enum { MODEL_OK = 0, MODEL_ERROR = 1 };

typedef struct {
    const char *identifier;            /* the FMI model identifier */
    size_t values_size;                /* sizeof(ModelValues) */
    size_t core_size;                  /* sizeof the model's core struct */
    const VariableInfo *variables;
    size_t n_variables;
    /* Build the core from the parameters and inputs in `values` (each already checked
     * against its declared range and found finite), set the outputs to their values at
     * `start_time`; MODEL_ERROR with a message naming the variable and value to refuse. */
    int (*initialize)(void *core, void *values, double start_time, ModelMessage *message);
    /* Advance over [t, t + dt] on the inputs in `values` (finite, in range), write the
     * outputs; MODEL_ERROR with a message to refuse (e.g. too many internal steps). */
    int (*do_step)(void *core, void *values, double t, double dt, ModelMessage *message);
} ModelClass;

/* Defined by the model's glue; the layer serves this one model. */
extern const ModelClass MODEL;

#endif
