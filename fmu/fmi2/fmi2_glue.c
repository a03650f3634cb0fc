/*
 * fmi2_glue.c - generic FMI 2.0 Co-Simulation functions for one model.
 *
 * Implements every common and co-simulation function of FMI 2.0 (no Model
 * Exchange functions: the FMUs are co-simulation only) on top of the narrow
 * model interface in model_interface.h. It owns the instance state machine,
 * argument checks, logging, FMU state copies and their serialisation; it has
 * no knowledge of any particular model. Build it together with one model
 * adapter, with the FMI 2.0 headers on the include path:
 *
 *   gcc -shared -fPIC -std=c11 -Wall -Wextra -Werror -O2 -I<fmi2 headers> \
 *       -Ifmu/fmi2 fmu/fmi2/fmi2_glue.c <adapter>.c -o <modelIdentifier>.so -lm
 *
 * Policies (see also fmu/fmi2/README.md):
 *
 *  State machine. Each function checks the current state against the FMI 2.0
 *  co-simulation table (CALLS[] below). A call in a state where it is not
 *  allowed logs "<function>: not allowed in state <state> (allowed in: ...)"
 *  and returns fmi2Error. Every fmi2Error puts the instance into the Error
 *  state, where only the calls the standard allows there work (get values
 *  for debugging, get/set/free/serialise FMU states, fmi2Reset,
 *  fmi2FreeInstance, fmi2SetDebugLogging). fmi2SetFMUstate with a state
 *  saved earlier, or fmi2Reset, leaves the Error state. fmi2Fatal is never
 *  returned: a failed allocation in fmi2Instantiate returns NULL, a failed
 *  allocation of an FMU state copy returns fmi2Error (the instance itself is
 *  intact). DoStep runs synchronously, so StepInProgress, StepFailed and
 *  StepCanceled never occur; they are in the table for completeness.
 *
 *  Logging. Categories: logStatusWarning, logStatusError, logCalls (a trace
 *  of every FMI call with its arguments, status fmi2OK) and logAll. Error
 *  messages are ALWAYS passed to the logger, whatever loggingOn and the
 *  enabled categories say: the return code alone cannot tell the user why a
 *  call failed. Every other message is passed only when debug logging is on
 *  and its category is enabled. fmi2Instantiate(loggingOn) and
 *  fmi2SetDebugLogging(on, 0, NULL) enable all categories and set logging
 *  on/off; fmi2SetDebugLogging(fmi2True, n, list) turns logging on with
 *  exactly the listed categories; fmi2SetDebugLogging(fmi2False, n, list)
 *  disables the listed categories. Unknown category names are ignored with
 *  fmi2Warning. fmi2Reset keeps the logging settings. Messages are escaped
 *  for the logger's printf-style and #-reference conventions ('%' -> "%%",
 *  '#' -> "##").
 *
 *  Time. The glue keeps the time of the last communication point (the start
 *  time after fmi2SetupExperiment, which may be omitted: start time 0, no
 *  stop time). fmi2DoStep rejects a non-finite currentCommunicationPoint, a
 *  communicationStepSize that is not finite and > 0 (FMI 2.0 does not allow
 *  zero steps), a currentCommunicationPoint that differs from that time by
 *  more than 1e-9 * max(1, |time|), and a step that ends after a defined
 *  stopTime by more than that tolerance. Within the tolerance the master's
 *  clock wins: the new time is currentCommunicationPoint + step size.
 *  The tolerance value is ignored (the model integrates exactly or with its
 *  own fixed method).
 *
 *  Values. NULL vr[]/value[] with nvr > 0 is an error. Non-finite Reals are
 *  rejected in fmi2SetReal with a message naming the variable and value
 *  reference. Booleans are normalised to 0/1. The model adapter decides
 *  which variables may be set in which phase and names them in its messages.
 *  There are no String variables: fmi2GetString/fmi2SetString accept nvr = 0.
 *
 *  FMU states. An FMU state is a copy of the FMI state, the clock and the
 *  ModelData bytes, allocated through the importer's callbacks and kept in
 *  a list owned by the instance: fmi2SetFMUstate/... accept only states
 *  that this instance created and has not freed (checked by pointer
 *  comparison before the pointer is dereferenced), and fmi2FreeInstance
 *  frees states the importer forgot. fmi2SetFMUstate restores the FMI state
 *  saved with the copy (so it also recovers from the Error state).
 *
 *  Serialised FMU state (all integers and doubles in host byte order):
 *    offset  size  content
 *         0     8  magic "FMI2GLUE"
 *         8     4  format version (1)
 *        12     4  byte-order mark 0x01020304
 *        16     8  FNV-1a 64-bit hash of the model GUID
 *        24     8  model data size in bytes
 *        32     4  FMI state code
 *        36     4  stopTimeDefined (0/1)
 *        40     8  time of the last communication point
 *        48     8  start time
 *        56     8  stop time
 *        64     8  FNV-1a 64-bit checksum of bytes [0, 64) and [72, end)
 *        72     *  the ModelData bytes
 *  fmi2DeSerializeFMUstate checks the size, magic, version, byte order,
 *  GUID hash, model data size, checksum and state code, and names the check
 *  that failed.
 *
 *  Instances are independent: all per-instance data lives in Instance, the
 *  only file-scope objects are const tables.
 */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "model_interface.h"

/* ------------------------------------------------------------------------ */
/* States and the table of allowed calls                                     */
/* ------------------------------------------------------------------------ */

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

static const struct {
    FmiState state;
    const char *name;
} STATE_NAMES[] = {
    {ST_INSTANTIATED, "Instantiated"},
    {ST_INITIALIZATION, "InitializationMode"},
    {ST_STEP_COMPLETE, "StepComplete"},
    {ST_STEP_IN_PROGRESS, "StepInProgress"},
    {ST_STEP_FAILED, "StepFailed"},
    {ST_STEP_CANCELED, "StepCanceled"},
    {ST_TERMINATED, "Terminated"},
    {ST_ERROR, "Error"},
    {ST_FATAL, "Fatal"},
};

/* Shorthands for the rows of the table below. */
#define S_AFTER_INIT (ST_STEP_COMPLETE | ST_STEP_FAILED | ST_STEP_CANCELED | ST_TERMINATED)
#define S_ALIVE (ST_INSTANTIATED | ST_INITIALIZATION | S_AFTER_INIT | ST_ERROR)
#define S_GET (ST_INITIALIZATION | S_AFTER_INIT | ST_ERROR)
#define S_SET (ST_INSTANTIATED | ST_INITIALIZATION | ST_STEP_COMPLETE)
#define S_STATUS (ST_STEP_COMPLETE | ST_STEP_IN_PROGRESS | ST_STEP_FAILED | ST_TERMINATED)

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

/* FMI 2.0 co-simulation: the states in which each instance function may be
   called. fmi2GetTypesPlatform/fmi2GetVersion (any time), fmi2Instantiate
   (no instance yet) and fmi2FreeInstance (always frees) are not listed. */
static const struct {
    const char *name;
    unsigned allowed;
} CALLS[] = {
    [CALL_SET_DEBUG_LOGGING] = {"fmi2SetDebugLogging", S_ALIVE | ST_STEP_IN_PROGRESS},
    [CALL_SETUP_EXPERIMENT] = {"fmi2SetupExperiment", ST_INSTANTIATED},
    [CALL_ENTER_INITIALIZATION_MODE] = {"fmi2EnterInitializationMode", ST_INSTANTIATED},
    [CALL_EXIT_INITIALIZATION_MODE] = {"fmi2ExitInitializationMode", ST_INITIALIZATION},
    [CALL_TERMINATE] = {"fmi2Terminate", ST_STEP_COMPLETE | ST_STEP_FAILED},
    [CALL_RESET] = {"fmi2Reset", S_ALIVE},
    [CALL_GET_REAL] = {"fmi2GetReal", S_GET},
    [CALL_GET_INTEGER] = {"fmi2GetInteger", S_GET},
    [CALL_GET_BOOLEAN] = {"fmi2GetBoolean", S_GET},
    [CALL_GET_STRING] = {"fmi2GetString", S_GET},
    [CALL_SET_REAL] = {"fmi2SetReal", S_SET},
    [CALL_SET_INTEGER] = {"fmi2SetInteger", S_SET},
    [CALL_SET_BOOLEAN] = {"fmi2SetBoolean", S_SET},
    [CALL_SET_STRING] = {"fmi2SetString", S_SET},
    [CALL_GET_FMU_STATE] = {"fmi2GetFMUstate", S_ALIVE},
    [CALL_SET_FMU_STATE] = {"fmi2SetFMUstate", S_ALIVE},
    [CALL_FREE_FMU_STATE] = {"fmi2FreeFMUstate", S_ALIVE},
    [CALL_SERIALIZED_FMU_STATE_SIZE] = {"fmi2SerializedFMUstateSize", S_ALIVE},
    [CALL_SERIALIZE_FMU_STATE] = {"fmi2SerializeFMUstate", S_ALIVE},
    [CALL_DESERIALIZE_FMU_STATE] = {"fmi2DeSerializeFMUstate", S_ALIVE},
    [CALL_GET_DIRECTIONAL_DERIVATIVE] = {"fmi2GetDirectionalDerivative", S_GET},
    [CALL_SET_REAL_INPUT_DERIVATIVES] = {"fmi2SetRealInputDerivatives", S_SET},
    [CALL_GET_REAL_OUTPUT_DERIVATIVES] = {"fmi2GetRealOutputDerivatives", S_AFTER_INIT | ST_ERROR},
    [CALL_DO_STEP] = {"fmi2DoStep", ST_STEP_COMPLETE},
    [CALL_CANCEL_STEP] = {"fmi2CancelStep", ST_STEP_IN_PROGRESS},
    [CALL_GET_STATUS] = {"fmi2GetStatus", S_STATUS},
    [CALL_GET_REAL_STATUS] = {"fmi2GetRealStatus", S_STATUS},
    [CALL_GET_INTEGER_STATUS] = {"fmi2GetIntegerStatus", S_STATUS},
    [CALL_GET_BOOLEAN_STATUS] = {"fmi2GetBooleanStatus", S_STATUS},
    [CALL_GET_STRING_STATUS] = {"fmi2GetStringStatus", S_STATUS},
};

/* ------------------------------------------------------------------------ */
/* Log categories                                                            */
/* ------------------------------------------------------------------------ */

#define LOG_WARNING 1u
#define LOG_ERROR   2u
#define LOG_CALLS   4u
#define LOG_ALL     (LOG_WARNING | LOG_ERROR | LOG_CALLS)

/* Must match <LogCategories> of every model description built on the glue. */
static const struct {
    const char *name;
    unsigned bits;
} LOG_CATEGORIES[] = {
    {"logStatusWarning", LOG_WARNING},
    {"logStatusError", LOG_ERROR},
    {"logCalls", LOG_CALLS},
    {"logAll", LOG_ALL},
};

#define N_ELEMS(a) (sizeof(a) / sizeof((a)[0]))

/* Let GCC/Clang check the printf-style formats of the logging helpers. */
#if defined(__GNUC__)
#define PRINTF_LIKE(fmt_index, first_arg) __attribute__((format(printf, fmt_index, first_arg)))
#else
#define PRINTF_LIKE(fmt_index, first_arg)
#endif

/* ------------------------------------------------------------------------ */
/* Instance and FMU state copies                                             */
/* ------------------------------------------------------------------------ */

#define INSTANCE_MAGIC 0x49324746u /* "FG2I" */
#define SNAPSHOT_MAGIC 0x53324746u /* "FG2S" */
#define MODEL_MSG_SIZE 512
#define LOG_LINE_SIZE 1024

typedef struct Snapshot Snapshot;

struct Snapshot {
    unsigned magic;
    Snapshot *prev;
    Snapshot *next;
    FmiState state;
    int stop_time_defined;
    double time;
    double start_time;
    double stop_time;
    /* the ModelData bytes follow at SNAPSHOT_MODEL_OFFSET */
};

/* Offset of the ModelData copy inside a snapshot allocation, rounded up so
   that the copy is suitably aligned for any type. */
#define SNAPSHOT_MODEL_OFFSET \
    (((sizeof(Snapshot) + _Alignof(max_align_t) - 1) / _Alignof(max_align_t)) * _Alignof(max_align_t))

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

/* ------------------------------------------------------------------------ */
/* Logging helpers                                                           */
/* ------------------------------------------------------------------------ */

static const char *state_name(FmiState state)
{
    for (size_t i = 0; i < N_ELEMS(STATE_NAMES); i++) {
        if (STATE_NAMES[i].state == state) {
            return STATE_NAMES[i].name;
        }
    }
    return "unknown";
}

static const char *category_name(unsigned bits)
{
    for (size_t i = 0; i < N_ELEMS(LOG_CATEGORIES); i++) {
        if (LOG_CATEGORIES[i].bits == bits) {
            return LOG_CATEGORIES[i].name;
        }
    }
    return "logAll";
}

/* Copy text into out, doubling '%' (printf-style message) and '#'
   (FMI value-reference syntax #r12#) so the importer shows it verbatim. */
static void escape_message(const char *text, char *out, size_t n)
{
    size_t j = 0;
    for (size_t i = 0; text[i] != '\0' && j + 3 < n; i++) {
        if (text[i] == '%' || text[i] == '#') {
            out[j++] = text[i];
        }
        out[j++] = text[i];
    }
    out[j] = '\0';
}

PRINTF_LIKE(6, 0)
static void emit(fmi2CallbackLogger logger, fmi2ComponentEnvironment env, const char *name,
                 fmi2Status status, unsigned category, const char *fmt, va_list args)
{
    char text[LOG_LINE_SIZE];
    char escaped[2 * LOG_LINE_SIZE];
    vsnprintf(text, sizeof text, fmt, args);
    escape_message(text, escaped, sizeof escaped);
    logger(env, name, status, category_name(category), escaped);
}

static int log_enabled(const Instance *inst, fmi2Status status, unsigned category)
{
    if (status >= fmi2Error) {
        return 1; /* errors are always reported */
    }
    return inst->logging_on && (inst->log_mask & category) != 0;
}

PRINTF_LIKE(4, 5)
static void log_message(Instance *inst, fmi2Status status, unsigned category, const char *fmt, ...)
{
    if (!log_enabled(inst, status, category)) {
        return;
    }
    va_list args;
    va_start(args, fmt);
    emit(inst->cb.logger, inst->cb.componentEnvironment, inst->name, status, category, fmt, args);
    va_end(args);
}

#define TRACING(inst) log_enabled((inst), fmi2OK, LOG_CALLS)

/* Log an error for `call`, put the instance into the Error state and
   return fmi2Error. */
PRINTF_LIKE(3, 4)
static fmi2Status fail(Instance *inst, CallId call, const char *fmt, ...)
{
    char text[LOG_LINE_SIZE];
    va_list args;
    va_start(args, fmt);
    vsnprintf(text, sizeof text, fmt, args);
    va_end(args);
    log_message(inst, fmi2Error, LOG_ERROR, "%s: %s", CALLS[call].name, text);
    inst->state = ST_ERROR;
    return fmi2Error;
}

/* ------------------------------------------------------------------------ */
/* Entry checks                                                              */
/* ------------------------------------------------------------------------ */

/* The instance behind c, or NULL if c is NULL or not a live instance (best
   effort: a freed instance has its magic cleared). Nothing can be logged
   without an instance. */
static Instance *instance_of(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    if (inst == NULL || inst->magic != INSTANCE_MAGIC) {
        return NULL;
    }
    return inst;
}

/* 1 if `call` is allowed in the current state; otherwise log why, enter the
   Error state and return 0. */
static int state_allows(Instance *inst, CallId call)
{
    if (inst->state & CALLS[call].allowed) {
        return 1;
    }
    char allowed[256] = "";
    size_t used = 0;
    for (size_t i = 0; i < N_ELEMS(STATE_NAMES); i++) {
        if (CALLS[call].allowed & STATE_NAMES[i].state) {
            int k = snprintf(allowed + used, sizeof allowed - used, "%s%s", used ? ", " : "",
                             STATE_NAMES[i].name);
            if (k < 0 || (size_t)k >= sizeof allowed - used) {
                break;
            }
            used += (size_t)k;
        }
    }
    fail(inst, call, "not allowed in state %s (allowed in: %s)", state_name(inst->state), allowed);
    return 0;
}

/* Common prologue: valid instance and allowed state. */
static Instance *begin(fmi2Component c, CallId call)
{
    Instance *inst = instance_of(c);
    if (inst == NULL) {
        return NULL;
    }
    return state_allows(inst, call) ? inst : NULL;
}

static int model_phase(FmiState state)
{
    switch (state) {
    case ST_INSTANTIATED:
        return MODEL_PHASE_INSTANTIATED;
    case ST_INITIALIZATION:
        return MODEL_PHASE_INITIALIZATION;
    default:
        return MODEL_PHASE_STEP;
    }
}

static const char *variable_name(int type, fmi2ValueReference vr)
{
    const char *name = model_variable_name(type, vr);
    return name != NULL ? name : "<unknown>";
}

/* Fail with the model's message, or a generic one if it left msg empty. */
static fmi2Status model_failed(Instance *inst, CallId call, const char *what)
{
    if (inst->msg[0] == '\0') {
        return fail(inst, call, "%s failed (the model gave no reason)", what);
    }
    return fail(inst, call, "%s", inst->msg);
}

static void clear_msg(Instance *inst)
{
    inst->msg[0] = '\0';
}

/* ------------------------------------------------------------------------ */
/* Inquiry                                                                   */
/* ------------------------------------------------------------------------ */

const char *fmi2GetTypesPlatform(void)
{
    return fmi2TypesPlatform;
}

const char *fmi2GetVersion(void)
{
    return fmi2Version;
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    Instance *inst = begin(c, CALL_SET_DEBUG_LOGGING);
    if (inst == NULL) {
        return fmi2Error;
    }
    if (nCategories > 0 && categories == NULL) {
        return fail(inst, CALL_SET_DEBUG_LOGGING, "categories[] is NULL with nCategories = %zu", nCategories);
    }
    if (TRACING(inst)) {
        log_message(inst, fmi2OK, LOG_CALLS, "fmi2SetDebugLogging(loggingOn=%d, nCategories=%zu)",
                    loggingOn, nCategories);
    }
    if (nCategories == 0) {
        inst->logging_on = loggingOn ? 1 : 0;
        inst->log_mask = LOG_ALL;
        return fmi2OK;
    }

    fmi2Status status = fmi2OK;
    unsigned bits = 0;
    for (size_t i = 0; i < nCategories; i++) {
        unsigned found = 0;
        for (size_t k = 0; categories[i] != NULL && k < N_ELEMS(LOG_CATEGORIES); k++) {
            if (strcmp(categories[i], LOG_CATEGORIES[k].name) == 0) {
                found = LOG_CATEGORIES[k].bits;
            }
        }
        if (found == 0) {
            log_message(inst, fmi2Warning, LOG_WARNING,
                        "fmi2SetDebugLogging: unknown log category \"%s\" ignored (known: "
                        "logStatusWarning, logStatusError, logCalls, logAll)",
                        categories[i] != NULL ? categories[i] : "(NULL)");
            status = fmi2Warning;
        }
        bits |= found;
    }
    if (loggingOn) {
        inst->logging_on = 1;
        inst->log_mask = bits;
    } else {
        inst->log_mask &= ~bits;
    }
    return status;
}

/* ------------------------------------------------------------------------ */
/* Creation and destruction                                                  */
/* ------------------------------------------------------------------------ */

PRINTF_LIKE(3, 4)
static void instantiate_error(const fmi2CallbackFunctions *functions, const char *name, const char *fmt, ...)
{
    va_list args;
    va_start(args, fmt);
    emit(functions->logger, functions->componentEnvironment, name, fmi2Error, LOG_ERROR, fmt, args);
    va_end(args);
}

static void free_instance_memory(Instance *inst)
{
    fmi2CallbackFreeMemory free_memory = inst->cb.freeMemory;
    Snapshot *s = inst->snapshots;
    while (s != NULL) {
        Snapshot *next = s->next;
        s->magic = 0;
        free_memory(s);
        s = next;
    }
    if (inst->model != NULL) {
        free_memory(inst->model);
    }
    if (inst->backup != NULL) {
        free_memory(inst->backup);
    }
    if (inst->name != NULL) {
        free_memory(inst->name);
    }
    inst->magic = 0;
    free_memory(inst);
}

static void reset_to_defaults(Instance *inst)
{
    memset(inst->model, 0, inst->model_size);
    model_set_defaults(inst->model);
    inst->state = ST_INSTANTIATED;
    inst->time = 0.0;
    inst->start_time = 0.0;
    inst->stop_time = 0.0;
    inst->stop_time_defined = 0;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    (void)fmuResourceLocation; /* the models need no resources */
    (void)visible;             /* no user interface */

    if (functions == NULL || functions->logger == NULL) {
        return NULL; /* nothing to report the problem with */
    }
    const char *name = instanceName != NULL ? instanceName : "";
    if (functions->allocateMemory == NULL || functions->freeMemory == NULL) {
        instantiate_error(functions, name, "fmi2Instantiate: allocateMemory and freeMemory callbacks must not be NULL");
        return NULL;
    }
    if (instanceName == NULL || instanceName[0] == '\0') {
        instantiate_error(functions, name, "fmi2Instantiate: instanceName must be a non-empty string");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        instantiate_error(functions, name,
                          "fmi2Instantiate: fmuType = %d, but %s supports only fmi2CoSimulation (%d)",
                          (int)fmuType, model_identifier(), (int)fmi2CoSimulation);
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, model_guid()) != 0) {
        instantiate_error(functions, name,
                          "fmi2Instantiate: GUID \"%s\" does not match the GUID \"%s\" of %s "
                          "(model description and binary are from different builds?)",
                          fmuGUID != NULL ? fmuGUID : "(NULL)", model_guid(), model_identifier());
        return NULL;
    }

    Instance *inst = (Instance *)functions->allocateMemory(1, sizeof(Instance));
    if (inst == NULL) {
        instantiate_error(functions, name, "fmi2Instantiate: out of memory");
        return NULL;
    }
    memset(inst, 0, sizeof *inst);
    inst->magic = INSTANCE_MAGIC;
    inst->cb = *functions;
    inst->model_size = model_data_size();
    inst->name = (char *)functions->allocateMemory(strlen(instanceName) + 1, 1);
    inst->model = (ModelData *)functions->allocateMemory(1, inst->model_size);
    inst->backup = (ModelData *)functions->allocateMemory(1, inst->model_size);
    if (inst->name == NULL || inst->model == NULL || inst->backup == NULL) {
        instantiate_error(functions, name, "fmi2Instantiate: out of memory");
        free_instance_memory(inst);
        return NULL;
    }
    strcpy(inst->name, instanceName);
    inst->logging_on = loggingOn ? 1 : 0;
    inst->log_mask = LOG_ALL;
    reset_to_defaults(inst);
    if (TRACING(inst)) {
        log_message(inst, fmi2OK, LOG_CALLS, "fmi2Instantiate(instanceName=\"%s\", GUID=\"%s\") -> %p",
                    instanceName, fmuGUID, (void *)inst);
    }
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    Instance *inst = instance_of(c);
    if (inst == NULL) {
        return;
    }
    if (TRACING(inst)) {
        log_message(inst, fmi2OK, LOG_CALLS, "fmi2FreeInstance");
    }
    free_instance_memory(inst);
}

/* ------------------------------------------------------------------------ */
/* Experiment setup, initialization, termination, reset                      */
/* ------------------------------------------------------------------------ */

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    Instance *inst = begin(c, CALL_SETUP_EXPERIMENT);
    if (inst == NULL) {
        return fmi2Error;
    }
    if (TRACING(inst)) {
        log_message(inst, fmi2OK, LOG_CALLS,
                    "fmi2SetupExperiment(toleranceDefined=%d, tolerance=%g, startTime=%.17g, "
                    "stopTimeDefined=%d, stopTime=%.17g)",
                    toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime);
    }
    if (!isfinite(startTime)) {
        return fail(inst, CALL_SETUP_EXPERIMENT, "startTime = %g is not finite", startTime);
    }
    if (stopTimeDefined && !(isfinite(stopTime) && stopTime >= startTime)) {
        return fail(inst, CALL_SETUP_EXPERIMENT, "stopTime = %g must be finite and >= startTime = %.17g",
                    stopTime, startTime);
    }
    inst->start_time = startTime;
    inst->time = startTime;
    inst->stop_time_defined = stopTimeDefined ? 1 : 0;
    inst->stop_time = stopTimeDefined ? stopTime : 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    Instance *inst = begin(c, CALL_ENTER_INITIALIZATION_MODE);
    if (inst == NULL) {
        return fmi2Error;
    }
    if (TRACING(inst)) {
        log_message(inst, fmi2OK, LOG_CALLS, "fmi2EnterInitializationMode");
    }
    clear_msg(inst);
    if (model_enter_initialization(inst->model, inst->msg, sizeof inst->msg) != 0) {
        return model_failed(inst, CALL_ENTER_INITIALIZATION_MODE, "entering initialization");
    }
    inst->state = ST_INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Instance *inst = begin(c, CALL_EXIT_INITIALIZATION_MODE);
    if (inst == NULL) {
        return fmi2Error;
    }
    if (TRACING(inst)) {
        log_message(inst, fmi2OK, LOG_CALLS, "fmi2ExitInitializationMode");
    }
    clear_msg(inst);
    if (model_exit_initialization(inst->model, inst->msg, sizeof inst->msg) != 0) {
        return model_failed(inst, CALL_EXIT_INITIALIZATION_MODE, "initialization");
    }
    inst->state = ST_STEP_COMPLETE;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    Instance *inst = begin(c, CALL_TERMINATE);
    if (inst == NULL) {
        return fmi2Error;
    }
    if (TRACING(inst)) {
        log_message(inst, fmi2OK, LOG_CALLS, "fmi2Terminate");
    }
    inst->state = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    Instance *inst = begin(c, CALL_RESET);
    if (inst == NULL) {
        return fmi2Error;
    }
    if (TRACING(inst)) {
        log_message(inst, fmi2OK, LOG_CALLS, "fmi2Reset");
    }
    reset_to_defaults(inst);
    return fmi2OK;
}

/* ------------------------------------------------------------------------ */
/* Getting and setting values                                                */
/* ------------------------------------------------------------------------ */

static int null_arrays(Instance *inst, CallId call, size_t nvr, const void *vr, const void *value)
{
    if (nvr > 0 && (vr == NULL || value == NULL)) {
        fail(inst, call, "%s is NULL with nvr = %zu", vr == NULL ? "vr[]" : "value[]", nvr);
        return 1;
    }
    return 0;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    Instance *inst = begin(c, CALL_GET_REAL);
    if (inst == NULL || null_arrays(inst, CALL_GET_REAL, nvr, vr, value)) {
        return fmi2Error;
    }
    for (size_t i = 0; i < nvr; i++) {
        clear_msg(inst);
        if (model_get_real(inst->model, vr[i], &value[i], inst->msg, sizeof inst->msg) != 0) {
            return model_failed(inst, CALL_GET_REAL, "reading a Real");
        }
        if (TRACING(inst)) {
            log_message(inst, fmi2OK, LOG_CALLS, "fmi2GetReal: %s (vr %u) = %.17g",
                        variable_name(MODEL_TYPE_REAL, vr[i]), vr[i], value[i]);
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    Instance *inst = begin(c, CALL_GET_INTEGER);
    if (inst == NULL || null_arrays(inst, CALL_GET_INTEGER, nvr, vr, value)) {
        return fmi2Error;
    }
    for (size_t i = 0; i < nvr; i++) {
        clear_msg(inst);
        int v = 0;
        if (model_get_integer(inst->model, vr[i], &v, inst->msg, sizeof inst->msg) != 0) {
            return model_failed(inst, CALL_GET_INTEGER, "reading an Integer");
        }
        value[i] = v;
        if (TRACING(inst)) {
            log_message(inst, fmi2OK, LOG_CALLS, "fmi2GetInteger: %s (vr %u) = %d",
                        variable_name(MODEL_TYPE_INTEGER, vr[i]), vr[i], v);
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    Instance *inst = begin(c, CALL_GET_BOOLEAN);
    if (inst == NULL || null_arrays(inst, CALL_GET_BOOLEAN, nvr, vr, value)) {
        return fmi2Error;
    }
    for (size_t i = 0; i < nvr; i++) {
        clear_msg(inst);
        int v = 0;
        if (model_get_boolean(inst->model, vr[i], &v, inst->msg, sizeof inst->msg) != 0) {
            return model_failed(inst, CALL_GET_BOOLEAN, "reading a Boolean");
        }
        value[i] = v ? fmi2True : fmi2False;
        if (TRACING(inst)) {
            log_message(inst, fmi2OK, LOG_CALLS, "fmi2GetBoolean: %s (vr %u) = %d",
                        variable_name(MODEL_TYPE_BOOLEAN, vr[i]), vr[i], value[i]);
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    Instance *inst = begin(c, CALL_GET_STRING);
    if (inst == NULL || null_arrays(inst, CALL_GET_STRING, nvr, vr, value)) {
        return fmi2Error;
    }
    if (nvr > 0) {
        return fail(inst, CALL_GET_STRING, "value reference %u: %s has no String variables", vr[0],
                    model_identifier());
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    Instance *inst = begin(c, CALL_SET_REAL);
    if (inst == NULL || null_arrays(inst, CALL_SET_REAL, nvr, vr, value)) {
        return fmi2Error;
    }
    for (size_t i = 0; i < nvr; i++) {
        if (!isfinite(value[i])) {
            return fail(inst, CALL_SET_REAL, "%s (value reference %u): value %g rejected, NaN and Inf are not allowed",
                        variable_name(MODEL_TYPE_REAL, vr[i]), vr[i], value[i]);
        }
    }
    const int phase = model_phase(inst->state);
    for (size_t i = 0; i < nvr; i++) {
        if (TRACING(inst)) {
            log_message(inst, fmi2OK, LOG_CALLS, "fmi2SetReal: %s (vr %u) = %.17g",
                        variable_name(MODEL_TYPE_REAL, vr[i]), vr[i], value[i]);
        }
        clear_msg(inst);
        if (model_set_real(inst->model, vr[i], value[i], phase, inst->msg, sizeof inst->msg) != 0) {
            return model_failed(inst, CALL_SET_REAL, "setting a Real");
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    Instance *inst = begin(c, CALL_SET_INTEGER);
    if (inst == NULL || null_arrays(inst, CALL_SET_INTEGER, nvr, vr, value)) {
        return fmi2Error;
    }
    const int phase = model_phase(inst->state);
    for (size_t i = 0; i < nvr; i++) {
        if (TRACING(inst)) {
            log_message(inst, fmi2OK, LOG_CALLS, "fmi2SetInteger: %s (vr %u) = %d",
                        variable_name(MODEL_TYPE_INTEGER, vr[i]), vr[i], value[i]);
        }
        clear_msg(inst);
        if (model_set_integer(inst->model, vr[i], value[i], phase, inst->msg, sizeof inst->msg) != 0) {
            return model_failed(inst, CALL_SET_INTEGER, "setting an Integer");
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    Instance *inst = begin(c, CALL_SET_BOOLEAN);
    if (inst == NULL || null_arrays(inst, CALL_SET_BOOLEAN, nvr, vr, value)) {
        return fmi2Error;
    }
    const int phase = model_phase(inst->state);
    for (size_t i = 0; i < nvr; i++) {
        const int v = value[i] ? 1 : 0;
        if (TRACING(inst)) {
            log_message(inst, fmi2OK, LOG_CALLS, "fmi2SetBoolean: %s (vr %u) = %d",
                        variable_name(MODEL_TYPE_BOOLEAN, vr[i]), vr[i], v);
        }
        clear_msg(inst);
        if (model_set_boolean(inst->model, vr[i], v, phase, inst->msg, sizeof inst->msg) != 0) {
            return model_failed(inst, CALL_SET_BOOLEAN, "setting a Boolean");
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    Instance *inst = begin(c, CALL_SET_STRING);
    if (inst == NULL || null_arrays(inst, CALL_SET_STRING, nvr, vr, value)) {
        return fmi2Error;
    }
    if (nvr > 0) {
        return fail(inst, CALL_SET_STRING, "value reference %u: %s has no String variables", vr[0],
                    model_identifier());
    }
    return fmi2OK;
}

/* ------------------------------------------------------------------------ */
/* FMU state: copies                                                         */
/* ------------------------------------------------------------------------ */

static ModelData *snapshot_model(Snapshot *s)
{
    return (ModelData *)((unsigned char *)s + SNAPSHOT_MODEL_OFFSET);
}

/* The snapshot behind `state` if this instance owns it, else NULL. The list
   is searched by pointer value, so a foreign or stale pointer is never
   dereferenced. */
static Snapshot *find_snapshot(const Instance *inst, fmi2FMUstate state)
{
    for (Snapshot *s = inst->snapshots; s != NULL; s = s->next) {
        if ((void *)s == state) {
            return s->magic == SNAPSHOT_MAGIC ? s : NULL;
        }
    }
    return NULL;
}

static Snapshot *new_snapshot(Instance *inst)
{
    Snapshot *s = (Snapshot *)inst->cb.allocateMemory(1, SNAPSHOT_MODEL_OFFSET + inst->model_size);
    if (s == NULL) {
        return NULL;
    }
    memset(s, 0, sizeof *s);
    s->magic = SNAPSHOT_MAGIC;
    s->prev = NULL;
    s->next = inst->snapshots;
    if (inst->snapshots != NULL) {
        inst->snapshots->prev = s;
    }
    inst->snapshots = s;
    return s;
}

static fmi2Status unknown_state(Instance *inst, CallId call, fmi2FMUstate state)
{
    return fail(inst, call, "FMUstate %p was not created by this instance or was already freed", state);
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    Instance *inst = begin(c, CALL_GET_FMU_STATE);
    if (inst == NULL) {
        return fmi2Error;
    }
    if (FMUstate == NULL) {
        return fail(inst, CALL_GET_FMU_STATE, "FMUstate is NULL");
    }
    Snapshot *s;
    if (*FMUstate != NULL) {
        s = find_snapshot(inst, *FMUstate); /* reuse the copy given */
        if (s == NULL) {
            return unknown_state(inst, CALL_GET_FMU_STATE, *FMUstate);
        }
    } else {
        s = new_snapshot(inst);
        if (s == NULL) {
            return fail(inst, CALL_GET_FMU_STATE, "out of memory for an FMU state of %zu bytes",
                        SNAPSHOT_MODEL_OFFSET + inst->model_size);
        }
    }
    s->state = inst->state;
    s->time = inst->time;
    s->start_time = inst->start_time;
    s->stop_time = inst->stop_time;
    s->stop_time_defined = inst->stop_time_defined;
    memcpy(snapshot_model(s), inst->model, inst->model_size);
    *FMUstate = s;
    if (TRACING(inst)) {
        log_message(inst, fmi2OK, LOG_CALLS, "fmi2GetFMUstate -> %p (state %s, time %.17g)", (void *)s,
                    state_name(s->state), s->time);
    }
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    Instance *inst = begin(c, CALL_SET_FMU_STATE);
    if (inst == NULL) {
        return fmi2Error;
    }
    if (FMUstate == NULL) {
        return fail(inst, CALL_SET_FMU_STATE, "FMUstate is NULL");
    }
    Snapshot *s = find_snapshot(inst, FMUstate);
    if (s == NULL) {
        return unknown_state(inst, CALL_SET_FMU_STATE, FMUstate);
    }
    memcpy(inst->model, snapshot_model(s), inst->model_size);
    inst->state = s->state;
    inst->time = s->time;
    inst->start_time = s->start_time;
    inst->stop_time = s->stop_time;
    inst->stop_time_defined = s->stop_time_defined;
    if (TRACING(inst)) {
        log_message(inst, fmi2OK, LOG_CALLS, "fmi2SetFMUstate(%p) (state %s, time %.17g)", FMUstate,
                    state_name(s->state), s->time);
    }
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    Instance *inst = begin(c, CALL_FREE_FMU_STATE);
    if (inst == NULL) {
        return fmi2Error;
    }
    if (FMUstate == NULL || *FMUstate == NULL) {
        return fmi2OK; /* the standard: a NULL state is ignored */
    }
    Snapshot *s = find_snapshot(inst, *FMUstate);
    if (s == NULL) {
        return unknown_state(inst, CALL_FREE_FMU_STATE, *FMUstate);
    }
    if (s->prev != NULL) {
        s->prev->next = s->next;
    } else {
        inst->snapshots = s->next;
    }
    if (s->next != NULL) {
        s->next->prev = s->prev;
    }
    if (TRACING(inst)) {
        log_message(inst, fmi2OK, LOG_CALLS, "fmi2FreeFMUstate(%p)", (void *)s);
    }
    s->magic = 0;
    inst->cb.freeMemory(s);
    *FMUstate = NULL;
    return fmi2OK;
}

/* ------------------------------------------------------------------------ */
/* FMU state: serialisation                                                  */
/* ------------------------------------------------------------------------ */

#define BLOB_MAGIC "FMI2GLUE"
#define BLOB_VERSION 1u
#define BLOB_BYTE_ORDER 0x01020304u
#define OFF_MAGIC 0
#define OFF_VERSION 8
#define OFF_BYTE_ORDER 12
#define OFF_GUID_HASH 16
#define OFF_MODEL_SIZE 24
#define OFF_STATE 32
#define OFF_STOP_DEFINED 36
#define OFF_TIME 40
#define OFF_START_TIME 48
#define OFF_STOP_TIME 56
#define OFF_CHECKSUM 64
#define BLOB_HEADER_SIZE 72

#define FNV_OFFSET 0xcbf29ce484222325ull
#define FNV_PRIME 0x100000001b3ull

static uint64_t fnv1a(uint64_t hash, const unsigned char *bytes, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        hash ^= bytes[i];
        hash *= FNV_PRIME;
    }
    return hash;
}

static uint64_t guid_hash(void)
{
    const char *guid = model_guid();
    return fnv1a(FNV_OFFSET, (const unsigned char *)guid, strlen(guid));
}

static uint64_t blob_checksum(const unsigned char *blob, size_t size)
{
    uint64_t h = fnv1a(FNV_OFFSET, blob, OFF_CHECKSUM);
    return fnv1a(h, blob + BLOB_HEADER_SIZE, size - BLOB_HEADER_SIZE);
}

static void put(unsigned char *blob, size_t offset, const void *value, size_t n)
{
    memcpy(blob + offset, value, n);
}

static void get(const unsigned char *blob, size_t offset, void *value, size_t n)
{
    memcpy(value, blob + offset, n);
}

static size_t blob_size(const Instance *inst)
{
    return BLOB_HEADER_SIZE + inst->model_size;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    Instance *inst = begin(c, CALL_SERIALIZED_FMU_STATE_SIZE);
    if (inst == NULL) {
        return fmi2Error;
    }
    if (size == NULL) {
        return fail(inst, CALL_SERIALIZED_FMU_STATE_SIZE, "size is NULL");
    }
    if (find_snapshot(inst, FMUstate) == NULL) {
        return unknown_state(inst, CALL_SERIALIZED_FMU_STATE_SIZE, FMUstate);
    }
    *size = blob_size(inst);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size)
{
    Instance *inst = begin(c, CALL_SERIALIZE_FMU_STATE);
    if (inst == NULL) {
        return fmi2Error;
    }
    Snapshot *s = find_snapshot(inst, FMUstate);
    if (s == NULL) {
        return unknown_state(inst, CALL_SERIALIZE_FMU_STATE, FMUstate);
    }
    const size_t needed = blob_size(inst);
    if (serializedState == NULL) {
        return fail(inst, CALL_SERIALIZE_FMU_STATE, "serializedState is NULL");
    }
    if (size < needed) {
        return fail(inst, CALL_SERIALIZE_FMU_STATE,
                    "buffer of %zu bytes is too small, %zu needed (see fmi2SerializedFMUstateSize)", size, needed);
    }
    unsigned char *blob = (unsigned char *)serializedState;
    const uint32_t version = BLOB_VERSION;
    const uint32_t byte_order = BLOB_BYTE_ORDER;
    const uint64_t hash = guid_hash();
    const uint64_t model_size = inst->model_size;
    const int32_t state = (int32_t)s->state;
    const int32_t stop_defined = s->stop_time_defined;
    put(blob, OFF_MAGIC, BLOB_MAGIC, 8);
    put(blob, OFF_VERSION, &version, 4);
    put(blob, OFF_BYTE_ORDER, &byte_order, 4);
    put(blob, OFF_GUID_HASH, &hash, 8);
    put(blob, OFF_MODEL_SIZE, &model_size, 8);
    put(blob, OFF_STATE, &state, 4);
    put(blob, OFF_STOP_DEFINED, &stop_defined, 4);
    put(blob, OFF_TIME, &s->time, 8);
    put(blob, OFF_START_TIME, &s->start_time, 8);
    put(blob, OFF_STOP_TIME, &s->stop_time, 8);
    memcpy(blob + BLOB_HEADER_SIZE, snapshot_model(s), inst->model_size);
    const uint64_t checksum = blob_checksum(blob, needed);
    put(blob, OFF_CHECKSUM, &checksum, 8);
    return fmi2OK;
}

/* NULL if the blob is acceptable, else a description of the first check
   that failed. */
static const char *blob_problem(const Instance *inst, const unsigned char *blob, size_t size)
{
    if (size < BLOB_HEADER_SIZE) {
        return "too short for the header: not a serialised FMU state of this FMU";
    }
    if (memcmp(blob + OFF_MAGIC, BLOB_MAGIC, 8) != 0) {
        return "bad magic: not a serialised FMU state of this FMU";
    }
    uint32_t version, byte_order;
    uint64_t hash, model_size, checksum;
    int32_t state;
    get(blob, OFF_VERSION, &version, 4);
    get(blob, OFF_BYTE_ORDER, &byte_order, 4);
    get(blob, OFF_GUID_HASH, &hash, 8);
    get(blob, OFF_MODEL_SIZE, &model_size, 8);
    get(blob, OFF_STATE, &state, 4);
    get(blob, OFF_CHECKSUM, &checksum, 8);
    if (version != BLOB_VERSION) {
        return "unsupported format version";
    }
    if (byte_order != BLOB_BYTE_ORDER) {
        return "written on a machine with a different byte order";
    }
    if (hash != guid_hash()) {
        return "GUID hash differs: the state was saved by a different FMU or build";
    }
    if (model_size != inst->model_size) {
        return "model data size differs from this build's";
    }
    if (size != blob_size(inst)) {
        return "size does not match header plus model data";
    }
    if (checksum != blob_checksum(blob, size)) {
        return "checksum mismatch: the data is corrupted";
    }
    if (state <= 0 || ((uint32_t)state & (uint32_t)S_ALIVE) != (uint32_t)state || (state & (state - 1)) != 0) {
        return "invalid FMI state code";
    }
    return NULL;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    Instance *inst = begin(c, CALL_DESERIALIZE_FMU_STATE);
    if (inst == NULL) {
        return fmi2Error;
    }
    if (FMUstate == NULL) {
        return fail(inst, CALL_DESERIALIZE_FMU_STATE, "FMUstate is NULL");
    }
    if (serializedState == NULL && size > 0) {
        return fail(inst, CALL_DESERIALIZE_FMU_STATE, "serializedState is NULL with size = %zu", size);
    }
    const unsigned char *blob = (const unsigned char *)serializedState;
    const char *problem = blob != NULL ? blob_problem(inst, blob, size) : "empty";
    if (problem != NULL) {
        return fail(inst, CALL_DESERIALIZE_FMU_STATE, "serialised FMU state rejected (%zu bytes): %s", size,
                    problem);
    }
    Snapshot *s;
    if (*FMUstate != NULL) {
        s = find_snapshot(inst, *FMUstate);
        if (s == NULL) {
            return unknown_state(inst, CALL_DESERIALIZE_FMU_STATE, *FMUstate);
        }
    } else {
        s = new_snapshot(inst);
        if (s == NULL) {
            return fail(inst, CALL_DESERIALIZE_FMU_STATE, "out of memory for an FMU state of %zu bytes",
                        SNAPSHOT_MODEL_OFFSET + inst->model_size);
        }
    }
    int32_t state, stop_defined;
    get(blob, OFF_STATE, &state, 4);
    get(blob, OFF_STOP_DEFINED, &stop_defined, 4);
    get(blob, OFF_TIME, &s->time, 8);
    get(blob, OFF_START_TIME, &s->start_time, 8);
    get(blob, OFF_STOP_TIME, &s->stop_time, 8);
    s->state = (FmiState)state;
    s->stop_time_defined = stop_defined ? 1 : 0;
    memcpy(snapshot_model(s), blob + BLOB_HEADER_SIZE, inst->model_size);
    *FMUstate = s;
    return fmi2OK;
}

/* ------------------------------------------------------------------------ */
/* Not provided                                                              */
/* ------------------------------------------------------------------------ */

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    Instance *inst = begin(c, CALL_GET_DIRECTIONAL_DERIVATIVE);
    if (inst == NULL) {
        return fmi2Error;
    }
    return fail(inst, CALL_GET_DIRECTIONAL_DERIVATIVE,
                "not provided by %s (providesDirectionalDerivative=\"false\")", model_identifier());
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    Instance *inst = begin(c, CALL_SET_REAL_INPUT_DERIVATIVES);
    if (inst == NULL) {
        return fmi2Error;
    }
    return fail(inst, CALL_SET_REAL_INPUT_DERIVATIVES,
                "not supported: %s cannot interpolate inputs (canInterpolateInputs=\"false\")", model_identifier());
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    Instance *inst = begin(c, CALL_GET_REAL_OUTPUT_DERIVATIVES);
    if (inst == NULL) {
        return fmi2Error;
    }
    return fail(inst, CALL_GET_REAL_OUTPUT_DERIVATIVES,
                "not supported: %s provides no output derivatives (maxOutputDerivativeOrder=\"0\")",
                model_identifier());
}

/* ------------------------------------------------------------------------ */
/* Stepping                                                                  */
/* ------------------------------------------------------------------------ */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    (void)noSetFMUStatePriorToCurrentPoint; /* no history is kept */
    Instance *inst = begin(c, CALL_DO_STEP);
    if (inst == NULL) {
        return fmi2Error;
    }
    const double t = currentCommunicationPoint;
    const double h = communicationStepSize;
    if (TRACING(inst)) {
        log_message(inst, fmi2OK, LOG_CALLS, "fmi2DoStep(currentCommunicationPoint=%.17g, communicationStepSize=%.17g)",
                    t, h);
    }
    if (!isfinite(t)) {
        return fail(inst, CALL_DO_STEP, "currentCommunicationPoint = %g is not finite", t);
    }
    if (!(isfinite(h) && h > 0.0)) {
        return fail(inst, CALL_DO_STEP, "communicationStepSize = %g must be finite and > 0", h);
    }
    const double tolerance = 1e-9 * fmax(1.0, fabs(inst->time));
    if (fabs(t - inst->time) > tolerance) {
        return fail(inst, CALL_DO_STEP,
                    "currentCommunicationPoint = %.17g does not match the FMU's time %.17g "
                    "(the end of the last step; difference %g > tolerance %g)",
                    t, inst->time, t - inst->time, tolerance);
    }
    if (inst->stop_time_defined && t + h > inst->stop_time + tolerance) {
        return fail(inst, CALL_DO_STEP, "the step from %.17g by %.17g would end after stopTime = %.17g", t, h,
                    inst->stop_time);
    }
    memcpy(inst->backup, inst->model, inst->model_size);
    clear_msg(inst);
    if (model_do_step(inst->model, t, h, inst->msg, sizeof inst->msg) != 0) {
        memcpy(inst->model, inst->backup, inst->model_size); /* keep the last good values */
        if (inst->msg[0] == '\0') {
            return fail(inst, CALL_DO_STEP, "step from t = %.17g by h = %.17g failed (the model gave no reason)", t,
                        h);
        }
        return fail(inst, CALL_DO_STEP, "step from t = %.17g by h = %.17g failed: %s", t, h, inst->msg);
    }
    inst->time = t + h;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    /* fmi2DoStep never returns fmi2Pending, so the state StepInProgress is
       never reached and this call is always out of sequence. */
    Instance *inst = begin(c, CALL_CANCEL_STEP);
    if (inst == NULL) {
        return fmi2Error;
    }
    return fmi2OK;
}

/* ------------------------------------------------------------------------ */
/* Status inquiry                                                            */
/* ------------------------------------------------------------------------ */

static fmi2Status status_kind_check(Instance *inst, CallId call, fmi2StatusKind s, const void *value)
{
    if (value == NULL) {
        return fail(inst, call, "value is NULL");
    }
    if ((int)s < (int)fmi2DoStepStatus || (int)s > (int)fmi2Terminated) {
        return fail(inst, call, "unknown fmi2StatusKind %d", (int)s);
    }
    return fmi2OK;
}

static fmi2Status not_available(Instance *inst, CallId call, fmi2StatusKind s)
{
    /* fmi2Discard: the status information is not available (no state change). */
    static const char *const KIND_NAMES[] = {"fmi2DoStepStatus", "fmi2PendingStatus", "fmi2LastSuccessfulTime",
                                             "fmi2Terminated"};
    log_message(inst, fmi2Discard, LOG_WARNING, "%s: status kind %s is not available from this function",
                CALLS[call].name, KIND_NAMES[s]);
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    Instance *inst = begin(c, CALL_GET_STATUS);
    if (inst == NULL || status_kind_check(inst, CALL_GET_STATUS, s, value) != fmi2OK) {
        return fmi2Error;
    }
    if (s != fmi2DoStepStatus) {
        return not_available(inst, CALL_GET_STATUS, s);
    }
    /* Steps are synchronous: the last fmi2DoStep has completed. */
    *value = inst->state == ST_STEP_FAILED ? fmi2Discard : fmi2OK;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    Instance *inst = begin(c, CALL_GET_REAL_STATUS);
    if (inst == NULL || status_kind_check(inst, CALL_GET_REAL_STATUS, s, value) != fmi2OK) {
        return fmi2Error;
    }
    if (s != fmi2LastSuccessfulTime) {
        return not_available(inst, CALL_GET_REAL_STATUS, s);
    }
    *value = inst->time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    Instance *inst = begin(c, CALL_GET_INTEGER_STATUS);
    if (inst == NULL || status_kind_check(inst, CALL_GET_INTEGER_STATUS, s, value) != fmi2OK) {
        return fmi2Error;
    }
    return not_available(inst, CALL_GET_INTEGER_STATUS, s); /* FMI 2.0 defines no Integer status */
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    Instance *inst = begin(c, CALL_GET_BOOLEAN_STATUS);
    if (inst == NULL || status_kind_check(inst, CALL_GET_BOOLEAN_STATUS, s, value) != fmi2OK) {
        return fmi2Error;
    }
    if (s != fmi2Terminated) {
        return not_available(inst, CALL_GET_BOOLEAN_STATUS, s);
    }
    *value = fmi2False; /* the model never asks to end the simulation */
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    Instance *inst = begin(c, CALL_GET_STRING_STATUS);
    if (inst == NULL || status_kind_check(inst, CALL_GET_STRING_STATUS, s, value) != fmi2OK) {
        return fmi2Error;
    }
    return not_available(inst, CALL_GET_STRING_STATUS, s); /* no asynchronous step is ever pending */
}
