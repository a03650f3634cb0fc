/*
 * fmi2_step.c - fmi2DoStep, fmi2CancelStep and the status inquiry of the generic
 * FMI 2.0 glue, and the functions it does not provide (directional and input or
 * output derivatives). fmi2_instance.c says what the glue is.
 *
 * Time. The glue keeps the time of the last communication point (the start time
 * after fmi2SetupExperiment, which may be omitted: start time 0, no stop time).
 * fmi2DoStep rejects a non-finite currentCommunicationPoint, a
 * communicationStepSize that is not finite and > 0 (FMI 2.0 does not allow zero
 * steps), a currentCommunicationPoint that differs from that time by more than
 * 1e-9 * max(1, |time|), and a step that ends after a defined stopTime by more
 * than that tolerance. Within the tolerance the master's clock wins: the new
 * time is currentCommunicationPoint + step size. The tolerance value is ignored
 * (the model integrates exactly or with its own fixed method).
 */
#include <math.h>
#include <string.h>

#include "fmi2_glue.h"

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
    Instance *inst = glue_begin(c, CALL_GET_DIRECTIONAL_DERIVATIVE);
    if (inst == NULL) {
        return fmi2Error;
    }
    return glue_fail(inst, CALL_GET_DIRECTIONAL_DERIVATIVE,
                     "not provided by %s (providesDirectionalDerivative=\"false\")", model_identifier());
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    Instance *inst = glue_begin(c, CALL_SET_REAL_INPUT_DERIVATIVES);
    if (inst == NULL) {
        return fmi2Error;
    }
    return glue_fail(inst, CALL_SET_REAL_INPUT_DERIVATIVES,
                     "not supported: %s cannot interpolate inputs (canInterpolateInputs=\"false\")", model_identifier());
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    Instance *inst = glue_begin(c, CALL_GET_REAL_OUTPUT_DERIVATIVES);
    if (inst == NULL) {
        return fmi2Error;
    }
    return glue_fail(inst, CALL_GET_REAL_OUTPUT_DERIVATIVES,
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
    Instance *inst = glue_begin(c, CALL_DO_STEP);
    if (inst == NULL) {
        return fmi2Error;
    }
    const double t = currentCommunicationPoint;
    const double h = communicationStepSize;
    if (TRACING(inst)) {
        glue_log(inst, fmi2OK, LOG_CALLS, "fmi2DoStep(currentCommunicationPoint=%.17g, communicationStepSize=%.17g)",
                 t, h);
    }
    if (!isfinite(t)) {
        return glue_fail(inst, CALL_DO_STEP, "currentCommunicationPoint = %g is not finite", t);
    }
    if (!(isfinite(h) && h > 0.0)) {
        return glue_fail(inst, CALL_DO_STEP, "communicationStepSize = %g must be finite and > 0", h);
    }
    const double tolerance = 1e-9 * fmax(1.0, fabs(inst->time));
    if (fabs(t - inst->time) > tolerance) {
        return glue_fail(inst, CALL_DO_STEP,
                         "currentCommunicationPoint = %.17g does not match the FMU's time %.17g "
                         "(the end of the last step; difference %g > tolerance %g)",
                         t, inst->time, t - inst->time, tolerance);
    }
    if (inst->stop_time_defined && t + h > inst->stop_time + tolerance) {
        return glue_fail(inst, CALL_DO_STEP, "the step from %.17g by %.17g would end after stopTime = %.17g", t, h,
                         inst->stop_time);
    }
    memcpy(inst->backup, inst->model, inst->model_size);
    glue_clear_msg(inst);
    if (model_do_step(inst->model, t, h, inst->msg, sizeof inst->msg) != 0) {
        memcpy(inst->model, inst->backup, inst->model_size); /* keep the last good values */
        if (inst->msg[0] == '\0') {
            return glue_fail(inst, CALL_DO_STEP, "step from t = %.17g by h = %.17g failed (the model gave no reason)", t,
                             h);
        }
        return glue_fail(inst, CALL_DO_STEP, "step from t = %.17g by h = %.17g failed: %s", t, h, inst->msg);
    }
    inst->time = t + h;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    /* fmi2DoStep never returns fmi2Pending, so the state StepInProgress is
       never reached and this call is always out of sequence. */
    Instance *inst = glue_begin(c, CALL_CANCEL_STEP);
    if (inst == NULL) {
        return fmi2Error;
    }
    return fmi2OK;
}

/* ------------------------------------------------------------------------ */
/* Status inquiry                                                            */
/* ------------------------------------------------------------------------ */

/* No status kind: what fmi2GetIntegerStatus and fmi2GetStringStatus answer. */
#define NO_KIND (-1)

static fmi2Status not_available(Instance *inst, CallId call, fmi2StatusKind s)
{
    /* fmi2Discard: the status information is not available (no state change). */
    static const char *const KIND_NAMES[] = {"fmi2DoStepStatus", "fmi2PendingStatus", "fmi2LastSuccessfulTime",
                                             "fmi2Terminated"};
    glue_log(inst, fmi2Discard, LOG_WARNING, "%s: status kind %s is not available from this function",
             glue_call_name(call), KIND_NAMES[s]);
    return fmi2Discard;
}

/* The common part of the status inquiry: fmi2OK (and *inst) when `call` may answer
   kind s, which is the one kind `answered`; fmi2Discard for another known kind;
   fmi2Error for a bad call. */
static fmi2Status inquire(fmi2Component c, CallId call, fmi2StatusKind s, const void *value,
                          int answered, Instance **inst)
{
    *inst = glue_begin(c, call);
    if (*inst == NULL) {
        return fmi2Error;
    }
    if (value == NULL) {
        return glue_fail(*inst, call, "value is NULL");
    }
    if ((int)s < (int)fmi2DoStepStatus || (int)s > (int)fmi2Terminated) {
        return glue_fail(*inst, call, "unknown fmi2StatusKind %d", (int)s);
    }
    return (int)s == answered ? fmi2OK : not_available(*inst, call, s);
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    Instance *inst;
    const fmi2Status status = inquire(c, CALL_GET_STATUS, s, value, fmi2DoStepStatus, &inst);
    if (status == fmi2OK) {
        /* Steps are synchronous: the last fmi2DoStep has completed. */
        *value = inst->state == ST_STEP_FAILED ? fmi2Discard : fmi2OK;
    }
    return status;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    Instance *inst;
    const fmi2Status status = inquire(c, CALL_GET_REAL_STATUS, s, value, fmi2LastSuccessfulTime, &inst);
    if (status == fmi2OK) {
        *value = inst->time;
    }
    return status;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    Instance *inst;
    return inquire(c, CALL_GET_INTEGER_STATUS, s, value, NO_KIND, &inst); /* FMI 2.0 defines none */
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    Instance *inst;
    const fmi2Status status = inquire(c, CALL_GET_BOOLEAN_STATUS, s, value, fmi2Terminated, &inst);
    if (status == fmi2OK) {
        *value = fmi2False; /* the model never asks to end the simulation */
    }
    return status;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    Instance *inst;
    return inquire(c, CALL_GET_STRING_STATUS, s, value, NO_KIND, &inst); /* never a pending step */
}
