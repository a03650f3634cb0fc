/*
 * fmi2_glue.h - what the files of the generic FMI 2.0 co-simulation glue share
 * (fmu/fmi2/README.md): the instance with its FMI state, the ids of the calls in
 * the state-machine table, the log categories, and the helpers every FMI
 * function starts and fails with. Internal to the glue: a model sees only
 * model_interface.h, an importer only the fmi2* functions.
 *
 *   fmi2_instance.c  state machine, logging, instantiation, setup, init, reset
 *   fmi2_values.c    get and set of Real, Integer, Boolean and String values
 *   fmi2_state.c     FMU state copies and their serialisation
 *   fmi2_step.c      doStep, status inquiry, the functions not provided
 */
#ifndef FMI2_GLUE_H
#define FMI2_GLUE_H

#include <stddef.h>

#include "fmi2Functions.h"
#include "model_interface.h"

/* Hidden as the model_* functions are, so the library exports only fmi2*. */
#define GLUE_API MODEL_API

/* The FMI 2.0 co-simulation states, as bits, so a set of them is a mask. */
typedef enum {
    ST_INSTANTIATED     = 1u << 0,
    ST_INITIALIZATION   = 1u << 1,
    ST_STEP_COMPLETE    = 1u << 2,
    ST_STEP_IN_PROGRESS = 1u << 3,
    ST_STEP_FAILED      = 1u << 4,
    ST_STEP_CANCELED    = 1u << 5,
    ST_TERMINATED       = 1u << 6,
    ST_ERROR            = 1u << 7,
    ST_FATAL            = 1u << 8
} FmiState;

/* Shorthands for the rows of the table of allowed calls (fmi2_instance.c). */
#define S_AFTER_INIT (ST_STEP_COMPLETE | ST_STEP_FAILED | ST_STEP_CANCELED | ST_TERMINATED)
#define S_ALIVE (ST_INSTANTIATED | ST_INITIALIZATION | S_AFTER_INIT | ST_ERROR)
#define S_GET (ST_INITIALIZATION | S_AFTER_INIT | ST_ERROR)
#define S_SET (ST_INSTANTIATED | ST_INITIALIZATION | ST_STEP_COMPLETE)
#define S_STATUS (ST_STEP_COMPLETE | ST_STEP_IN_PROGRESS | ST_STEP_FAILED | ST_TERMINATED)

/* The instance functions, indices into the table of allowed calls. */
typedef enum {
    CALL_SET_DEBUG_LOGGING,
    CALL_SETUP_EXPERIMENT,
    CALL_ENTER_INITIALIZATION_MODE,
    CALL_EXIT_INITIALIZATION_MODE,
    CALL_TERMINATE,
    CALL_RESET,
    CALL_GET_REAL,
    CALL_GET_INTEGER,
    CALL_GET_BOOLEAN,
    CALL_GET_STRING,
    CALL_SET_REAL,
    CALL_SET_INTEGER,
    CALL_SET_BOOLEAN,
    CALL_SET_STRING,
    CALL_GET_FMU_STATE,
    CALL_SET_FMU_STATE,
    CALL_FREE_FMU_STATE,
    CALL_SERIALIZED_FMU_STATE_SIZE,
    CALL_SERIALIZE_FMU_STATE,
    CALL_DESERIALIZE_FMU_STATE,
    CALL_GET_DIRECTIONAL_DERIVATIVE,
    CALL_SET_REAL_INPUT_DERIVATIVES,
    CALL_GET_REAL_OUTPUT_DERIVATIVES,
    CALL_DO_STEP,
    CALL_CANCEL_STEP,
    CALL_GET_STATUS,
    CALL_GET_REAL_STATUS,
    CALL_GET_INTEGER_STATUS,
    CALL_GET_BOOLEAN_STATUS,
    CALL_GET_STRING_STATUS
} CallId;

/* Log categories, as bits of Instance.log_mask. */
#define LOG_WARNING 1u
#define LOG_ERROR   2u
#define LOG_CALLS   4u
#define LOG_ALL     (LOG_WARNING | LOG_ERROR | LOG_CALLS)

#define N_ELEMS(a) (sizeof(a) / sizeof((a)[0]))

/* Let GCC/Clang check the printf-style formats of the logging helpers. */
#if defined(__GNUC__)
#define PRINTF_LIKE(fmt_index, first_arg) __attribute__((format(printf, fmt_index, first_arg)))
#else
#define PRINTF_LIKE(fmt_index, first_arg)
#endif

#define MODEL_MSG_SIZE 512

/* An FMU state copy; its layout is fmi2_state.c's. */
typedef struct Snapshot Snapshot;

typedef struct {
    unsigned magic;
    fmi2CallbackFunctions cb; /* copy of the importer's callbacks */
    char *name;               /* copy of instanceName */
    FmiState state;
    int logging_on;
    unsigned log_mask;
    double time;              /* last communication point */
    double start_time;
    double stop_time;
    int stop_time_defined;
    size_t model_size;
    ModelData *model;
    ModelData *backup;        /* ModelData before the running fmi2DoStep */
    Snapshot *snapshots;      /* FMU states owned by this instance */
    char msg[MODEL_MSG_SIZE]; /* message buffer handed to the model */
} Instance;

/* The name of `call` in messages ("fmi2DoStep"). */
GLUE_API const char *glue_call_name(CallId call);
GLUE_API const char *glue_state_name(FmiState state);
/* 1 if a message of this status and category reaches the logger. */
GLUE_API int glue_log_enabled(const Instance *inst, fmi2Status status, unsigned category);
PRINTF_LIKE(4, 5)
GLUE_API void glue_log(Instance *inst, fmi2Status status, unsigned category, const char *fmt, ...);
#define TRACING(inst) glue_log_enabled((inst), fmi2OK, LOG_CALLS)
/* Log an error for `call`, put the instance into the Error state and
   return fmi2Error. */
PRINTF_LIKE(3, 4)
GLUE_API fmi2Status glue_fail(Instance *inst, CallId call, const char *fmt, ...);
/* Common prologue: the instance behind c if it is one and `call` is allowed in
   its state, else NULL (after logging why, when there is an instance). */
GLUE_API Instance *glue_begin(fmi2Component c, CallId call);
/* Fail with the model's message, or a generic one if it left msg empty. */
GLUE_API fmi2Status glue_model_failed(Instance *inst, CallId call, const char *what);

static inline void glue_clear_msg(Instance *inst)
{
    inst->msg[0] = '\0';
}

/* Free every FMU state copy of the instance (fmi2FreeInstance). */
GLUE_API void glue_free_snapshots(Instance *inst);

#endif /* FMI2_GLUE_H */
